"""Cycles per controller step on a real Cortex-M4F, estimated from the generated object.

QEMU counts instructions, not cycles.  This module estimates cycles with LLVM's machine-code
analyser and its Cortex-M4 scheduling model (``llvm-mca -mtriple=thumbv7em-none-eabihf
-mcpu=cortex-m4``):

1. ``arm-none-eabi-gcc -S`` of the float controller file with the flags of ``make mcu``;
   the functions the step links (:func:`codegen.mcu.reachable_text`) are cut out of the
   assembly, their calls (``bl``: newlib's ``sinf``/``cosf``/``ceilf``) removed and counted;
2. ``llvm-mca`` on that code as one straight block: cycles of one pass (total cycles of
   :data:`ITERATIONS` back-to-back passes / :data:`ITERATIONS`) and its cycles per
   instruction (CPI).  Every instruction is counted once; branches are modelled as
   executed in order, the loops of the finiteness checks once per pass (so the model
   is path-insensitive);
3. per call on the target: the controller's own instructions (QEMU ``-icount`` count of
   the step minus the libm instructions) times the model's CPI, plus the libm calls:
   instructions per ``sinf``/``cosf`` call measured on QEMU, times the same CPI (an
   estimate: newlib's code is not analysed), without flash wait states (code in
   zero-wait-state memory or cache, as on an STM32F4 with its ART accelerator).

Results in microseconds at :data:`F_CPU` (168 MHz, an STM32F407-class part) and as a
share of a 1 ms control period.
"""
from __future__ import annotations

import pathlib
import re

from . import common

ITERATIONS = 100
F_CPU = 168e6
PERIOD = 1e-3
MCA = ("llvm-mca", "-mtriple=thumbv7em-none-eabihf", "-mcpu=cortex-m4")


def llvm_mca():
    """The llvm-mca executable (plain or versioned name)."""
    for name in ("llvm-mca", "llvm-mca-16", "llvm-mca-15", "llvm-mca-14"):
        if common.have(name):
            return name
    raise common.BenchError("llvm-mca not found (Debian package llvm, tools/sysdeps.sh)")


def function_asm(asm, name):
    """The instruction lines of function ``name`` in gcc's assembly output ``asm``.

    Returns
    -------
    lines : list of str
        Instructions (labels kept, directives dropped, calls removed).
    calls : list of str
        The callees of the removed ``bl`` instructions.
    """
    start = re.search(rf"^{re.escape(name)}:\s*$", asm, re.M)
    end = re.search(rf"^\s*\.size\s+{re.escape(name)},", asm[start.end():], re.M) if start else None
    if not start or not end:
        raise common.BenchError(f"function {name} not found in the assembly")
    lines, calls = [], []
    for line in asm[start.end():start.end() + end.start()].splitlines():
        s = line.split("@")[0].strip()
        if not s or (s.startswith(".") and not s.endswith(":")):
            continue
        mt = re.match(r"bl\s+([\w.$]+)", s)
        if mt:
            calls.append(mt.group(1))
            continue
        lines.append(s)
    return lines, calls


def mca(lines, tmpdir):
    """llvm-mca on ``lines``: (instructions per pass, cycles per pass, CPI)."""
    src = pathlib.Path(tmpdir) / "block.s"
    src.write_text("\t.syntax unified\n\t.thumb\n" + "\n".join(lines) + "\n")
    exe = llvm_mca()
    out = common.run([exe, *MCA[1:], f"-iterations={ITERATIONS}", src]).stdout
    ins = int(re.search(r"^Instructions:\s+(\d+)", out, re.M).group(1))
    cyc = int(re.search(r"^Total Cycles:\s+(\d+)", out, re.M).group(1))
    return ins / ITERATIONS, cyc / ITERATIONS, cyc / ins


def estimate(mcu_res, outdir=common.BUILD / "cycles"):
    """Cycle estimate of the float step functions.

    Parameters
    ----------
    mcu_res : dict
        The ``mcu`` section of bench.json (:func:`bench.mcubench.build_and_run`), for the
        QEMU instruction counts of the steps and of ``sinf``/``cosf``.

    Returns
    -------
    dict
        Per step function: the model's instructions, cycles and CPI per pass, libm calls,
        QEMU instructions, estimated cycles per call, microseconds at F_CPU and the share
        of a 1 ms period.
    """
    from codegen import mcu
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    res = {"tool": f"{llvm_mca()} {' '.join(MCA[1:])} -iterations={ITERATIONS}",
           "f_cpu_hz": F_CPU, "period_s": PERIOD, "steps": {}}
    libm = {n[len("libm_"):]: v["instructions_per_call"] for n, v in mcu_res["libm"].items()}
    res["libm_instructions_per_call"] = libm
    for variant in ("exact", "paper"):
        name = f"ctrl_{variant}_f"
        src = common.GENERATED / f"wmr_{name}.c"
        asm_path = outdir / f"wmr_{name}.s"
        obj = outdir / f"wmr_{name}.o"
        flags = [*mcu.CFLAGS, "-fcallgraph-info=su", "-I", common.GENERATED]
        common.run(["arm-none-eabi-gcc", *flags, "-S", src, "-o", asm_path])
        common.run(["arm-none-eabi-gcc", *flags, "-c", src, "-o", obj])
        step = f"wmr_ctrl_{variant}_step_f"
        _, fns = mcu.reachable_text(obj, obj.with_suffix(".ci"), step)
        asm = asm_path.read_text()
        lines, calls = [], []
        for fn in fns:
            ls, cs = function_asm(asm, fn)
            lines += ls
            calls += cs
        ins, cyc, cpi = mca(lines, outdir)
        q = mcu_res["functions"][f"ctrl_{variant}_step_f"]["instructions_per_call"]
        lib_calls = {c: calls.count(c) for c in sorted(set(calls) - set(fns))}
        unknown = [c for c in lib_calls if c not in libm]
        if unknown:
            raise common.BenchError(f"{step} calls {unknown}, not measured on QEMU")
        lib_ins = sum(n * libm[c] for c, n in lib_calls.items())
        own = q - lib_ins
        est = cpi * q
        res["steps"][step] = {
            "functions": fns, "mca_instructions_per_pass": ins, "mca_cycles_per_pass": cyc,
            "mca_cpi": cpi, "libm_calls": lib_calls, "qemu_instructions_per_call": q,
            "qemu_own_instructions": own, "qemu_libm_instructions": lib_ins,
            "cycles_per_call": est, "us_at_f_cpu": est / F_CPU * 1e6,
            "share_of_period": est / F_CPU / PERIOD}
    return res
