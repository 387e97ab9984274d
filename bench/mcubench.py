"""Instructions per controller call on the emulated Cortex-M4F, and text/stack sizes.

Builds ``bench/c/mcu_bench.c`` with the start-up code and linker script of
``codegen/c/mcu/`` (imported, not copied) and the generated controller in both builds:
float (``wmr_ctrl_*_f.c``, FPv4-SP hardware float) and double (``wmr_ctrl_*.c``: the M4F has
no double-precision FPU, so gcc calls the soft-double helpers of libgcc and newlib's double
``sin``/``cos``).  Runs it on ``qemu-system-arm -machine mps2-an386 -icount shift=0``: with
``shift=0`` virtual time advances one ns per guest instruction, SysTick counts the
(virtual) processor clock, and the instructions per tick are calibrated on a block of nops.
Instructions/call = (ticks of NCALLS calls - ticks of the empty loop) * instructions/tick
/ NCALLS (deterministic; resolution one tick per NCALLS calls).

Sizes: ``arm-none-eabi-size`` of each object (-O2, same flags as ``make mcu``); stack: the
worst path of the function's own code (``-fstack-usage``/``-fcallgraph-info``, via
:func:`codegen.mcu.static_stack`) and the high-water mark measured on QEMU by stack
painting (includes libm and, for double, the soft-float helpers).
"""
from __future__ import annotations

import pathlib
import re
import subprocess

import numpy as np

from . import common

#: Targets for the exact controller as float on the Cortex-M4F.
TARGET_TEXT = 2048
TARGET_STACK = 256
#: Targets of the exact step function (float, diag NULL) on the Cortex-M4F: text linked for
#: a program that calls only the step (reachable functions of its object), stack
#: (measured, with libm) and instructions per call.
STEP_TARGET = {"text": 1536, "stack": 200, "instructions": 900}
#: Targets of the tracking mode wmr_track_step_f on the Cortex-M4F (text linked for a
#: program that calls only it, with the limits of the context file (wmr_internal_apply_limits_f); stack measured
#: with libm; instructions per call on a limited context).
TRACK_TARGET = {"text": 6144, "stack": 512, "instructions": 2000}


def _inputs_source(path):
    from codegen import sampling
    from derive.model import build_model
    ins = sampling.sample_inputs(build_model().function("ctrl_exact"), 8, 11)
    rows = np.hstack(ins).astype(np.float32).astype(np.float64)

    def fmt(v, suf):
        return f"{v:.9g}{suf}" if ("." in f"{v:.9g}" or "e" in f"{v:.9g}") else f"{v:.9g}.0{suf}"
    lines = ["/* valid controller inputs for mcu_bench.c, made by bench/mcubench.py */"]
    for ctype, suf, name in (("float", "f", "bench_in_f"), ("double", "", "bench_in_d")):
        lines.append(f"extern const {ctype} {name}[8][25];")
        lines.append(f"const {ctype} {name}[8][25] = {{")
        lines += ["  {" + ", ".join(fmt(v, suf) for v in row) + "}," for row in rows]
        lines.append("};")
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def build_and_run(outdir=common.BUILD / "mcu"):
    """Cross-compile, run on QEMU, return the ``mcu`` section of bench.json."""
    from codegen import mcu
    outdir = pathlib.Path(outdir)
    (outdir / "obj").mkdir(parents=True, exist_ok=True)
    flags = [f for f in mcu.CFLAGS if f not in ("-pedantic", "-Wdouble-promotion", "-Werror")]
    inc = ["-I", common.GENERATED, "-I", mcu.MCU_SRC]
    objs, sizes = [], {}
    for name in ("ctrl_paper_f", "ctrl_exact_f", "ctrl_paper", "ctrl_exact"):
        obj = outdir / "obj" / f"wmr_{name}.o"
        common.run(["arm-none-eabi-gcc", *flags, "-fstack-usage", "-fcallgraph-info=su", *inc,
                    "-c", common.GENERATED / f"wmr_{name}.c", "-o", obj])
        text, data, bss = mcu.sizes(obj)
        stack, ext = mcu.static_stack(obj.with_suffix(".ci"), f"wmr_{name}")
        sizes[name] = {"text": text, "data": data, "bss": bss, "stack_static": stack,
                       "stack_static_excludes": ext}
        objs.append(obj)
        if name in ("ctrl_paper_f", "ctrl_exact_f"):
            step = f"wmr_{name[:-2]}_step_f"
            text_s, fns = mcu.reachable_text(obj, obj.with_suffix(".ci"), step)
            stack_s, ext_s = mcu.static_stack(obj.with_suffix(".ci"), step)
            entry = {"text": text_s, "text_functions": fns, "data": data, "bss": bss,
                     "stack_static": stack_s, "stack_static_excludes": ext_s}
            sizes[name[:-2] + "_step_f"] = entry
            sizes[name[:-2] + "_step_diag_f"] = dict(entry)
    objs.append(outdir / "obj" / "wmr_ctx_f.o")
    common.run(["arm-none-eabi-gcc", *flags, "-fstack-usage", "-fcallgraph-info=su", *inc,
                "-c", common.GENERATED / "wmr_ctx_f.c", "-o", objs[-1]])
    tobj = outdir / "obj" / "wmr_track_f.o"
    common.run(["arm-none-eabi-gcc", *flags, "-fstack-usage", "-fcallgraph-info=su", *inc,
                "-c", common.GENERATED / "wmr_track_f.c", "-o", tobj])
    objs.append(tobj)
    text_t, fns_t = mcu.reachable_text(tobj, tobj.with_suffix(".ci"), "wmr_track_step_f")
    text_l, fns_l = mcu.reachable_text(objs[-2], objs[-2].with_suffix(".ci"),
                                       "wmr_internal_apply_limits_f")
    stack_t, ext_t = mcu.static_stack(tobj.with_suffix(".ci"), "wmr_track_step_f")
    stack_l, _ = mcu.static_stack(objs[-2].with_suffix(".ci"), "wmr_internal_apply_limits_f")
    sizes["track_step_f"] = {"text": text_t + text_l, "text_functions": fns_t + fns_l,
                             "data": 0, "bss": 0, "stack_static": stack_t + stack_l,
                             "stack_static_excludes": [e for e in ext_t
                                                       if e != "wmr_internal_apply_limits_f"]}
    _inputs_source(outdir / "bench_inputs.c")
    from . import refgen
    rsrc, _ = refgen.generate(outdir)
    inc += ["-I", outdir]
    refs = {"sym_ctrl_paper_f": ("ref_sympy_ctrl_paper_f", rsrc, ()),
            "sym_ctrl_exact_f": ("ref_sympy_ctrl_exact_f", rsrc, ()),
            "hand_ctrl_paper_f": ("hand_ctrl_paper_f", common.BENCH_C / "ref_hand.c",
                                  ("-DHAND_FLOAT",))}
    for src, extra in ((rsrc, ()), (common.BENCH_C / "ref_hand.c", ("-DHAND_FLOAT",))):
        obj = outdir / "obj" / (pathlib.Path(src).stem + "_arm.o")
        common.run(["arm-none-eabi-gcc", *flags, "-fstack-usage", *extra, *inc, "-c", src,
                    "-o", obj])
        objs.append(obj)
        su = obj.with_suffix(".su").read_text()
        sec = common.run(["arm-none-eabi-size", "-A", obj]).stdout
        for name, (fn, s_, _e) in refs.items():
            if pathlib.Path(s_) != pathlib.Path(src):
                continue
            ms = re.search(rf"\.text\.{fn}\s+(\d+)", sec)
            mt = re.search(rf":{fn}\s+(\d+)\s+static", su)
            sizes[name] = {"text": int(ms.group(1)) if ms else None, "data": 0, "bss": 0,
                           "stack_static": int(mt.group(1)) if mt else None,
                           "stack_static_excludes": ["libm"], "reference": True}
    for src in (common.BENCH_C / "mcu_bench.c", mcu.MCU_SRC / "startup.c",
                outdir / "bench_inputs.c"):
        obj = outdir / "obj" / (pathlib.Path(src).stem + ".o")
        common.run(["arm-none-eabi-gcc", *flags, *inc, "-c", src, "-o", obj])
        objs.append(obj)
    elf = outdir / "mcu_bench.elf"
    common.run(["arm-none-eabi-gcc", *mcu.ARCH, "-O2", "-nostartfiles", "-T",
                mcu.MCU_SRC / "link.ld", "-Wl,--gc-sections", "--specs=nano.specs",
                "--specs=nosys.specs", "-o", elf, *objs, "-lm"])
    cmd = ["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
           "-monitor", "none", "-serial", "none", "-icount", "shift=0",
           "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    out = p.stdout + p.stderr
    (outdir / "qemu.log").write_text(out)
    if p.returncode != 0 or "mcu_bench: done" not in out:
        raise common.BenchError(f"mcu_bench failed on QEMU ({p.returncode}):\n{out[-2000:]}")
    cal = re.search(r"^cal (\d+) (\d+)$", out, re.M)
    nops, ticks = int(cal.group(1)), int(cal.group(2))
    per_tick = nops / ticks
    fns = {m.group(1): (int(m.group(2)), int(m.group(3)), int(m.group(4)))
           for m in re.finditer(r"^fn (\w+) (\d+) (\d+) (\d+)$", out, re.M)}
    calls0, ticks0, _ = fns.pop("empty_loop")
    res = {"qemu": " ".join(cmd[:-1]) + " <elf>", "cflags": " ".join(flags),
           "instructions_per_tick": per_tick, "calibration": {"nops": nops, "ticks": ticks},
           "empty_loop_instructions_per_call": ticks0 * per_tick / calls0, "functions": {},
           "libm": {}}
    for name, (calls, tk, stack) in fns.items():
        ipc = (tk - ticks0 * calls / calls0) * per_tick / calls
        entry = {"calls": calls, "ticks": tk, "instructions_per_call": ipc,
                 "resolution_instructions": per_tick / calls, "stack_measured": stack,
                 **sizes.get(name, {})}
        res["libm" if name.startswith("libm_") else "functions"].setdefault(name, {})
        res["libm" if name.startswith("libm_") else "functions"][name] = entry
    ex = res["functions"]["ctrl_exact_f"]
    res["targets"] = {"text": TARGET_TEXT, "stack": TARGET_STACK,
                      "text_met": ex["text"] <= TARGET_TEXT,
                      "stack_met": max(ex["stack_static"], ex["stack_measured"]) <= TARGET_STACK}
    st = res["functions"]["ctrl_exact_step_f"]
    res["step_targets"] = {**STEP_TARGET, "text_met": st["text"] <= STEP_TARGET["text"],
                           "stack_met": max(st["stack_static"], st["stack_measured"])
                           <= STEP_TARGET["stack"],
                           "instructions_met": st["instructions_per_call"]
                           <= STEP_TARGET["instructions"]}
    tr = res["functions"]["track_step_f"]
    res["track_targets"] = {**TRACK_TARGET, "text_met": tr["text"] <= TRACK_TARGET["text"],
                            "stack_met": max(tr["stack_static"], tr["stack_measured"])
                            <= TRACK_TARGET["stack"],
                            "instructions_met": tr["instructions_per_call"]
                            <= TRACK_TARGET["instructions"]}
    return res
