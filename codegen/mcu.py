"""``python -m codegen.mcu``: the float build on an (emulated) Cortex-M4F.

Steps (all outputs under ``build/mcu/`` or ``--out``):

1. cross-compile every ``generated_c/*_f.c`` with ``arm-none-eabi-gcc`` for a Cortex-M4F
   (``-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2``, plus
   ``-Wdouble-promotion -Werror``), with ``-fstack-usage -fcallgraph-info=su``;
2. check that no float object references a double-precision helper or libm function
   (``__aeabi_d*``, ``__aeabi_f2d``, ``__muldf3``, ``sin``, ``cos``, ...) or the heap;
3. make golden vectors on the host: random valid inputs of :mod:`codegen.sampling`, rounded
   to float, with the expected outputs from the CasADi (double) evaluation of the derived
   model, plus status-code vectors (NaN, Inf, singular D, bad parameter) whose expected
   outputs come from the host build of the same C; write them as ``golden.c``;
4. link the test program (``codegen/c/mcu/``) and run it on ``qemu-system-arm -machine
   mps2-an386`` with semihosting; it checks every vector within :data:`FLOAT_TOL` and
   prints the measured stack high-water mark of each function;
5. write ``size.json``: per function text/data/bss bytes of its object, the worst-case
   stack of its own code from ``-fstack-usage``/call graph, the measured stack (including
   the libm callees), the largest norm-wise relative error of the float build measured on
   the target (``float_err_max_target``), and the budget verdict for the controller.

Exit status is non-zero on any compile error, forbidden symbol, golden mismatch or budget
violation.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from . import clib, sampling
from .registry import GenerateContext

ROOT = pathlib.Path(__file__).resolve().parents[1]
MCU_SRC = pathlib.Path(__file__).with_name("c") / "mcu"
ARCH = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
CFLAGS = ARCH + ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                 "-Wdouble-promotion", "-ffunction-sections", "-fdata-sections")
#: Norm-wise relative tolerance of the float build against the double evaluation at the
#: float-rounded inputs, on the domain of :mod:`codegen.sampling` (|D| >= 0.05):
#: max_i |y_f,i - y_i| <= FLOAT_TOL * max_i |y_i| for every output port.
FLOAT_TOL = 1e-4
#: Budget of the controller (exact variant, float build).
BUDGET = {"function": "ctrl_exact", "text": 8192, "stack": 512}
#: text the posture mode may add on top of the controller (reported, see docs/benchmarks.md)
MODE_TEXT_BUDGET = 300
#: Symbols a float object must not reference (double-precision helpers and libm calls).
FORBIDDEN = re.compile(r"^(__aeabi_d\w*|__aeabi_f2d|__aeabi_[il]2d|__\w+df\d?|"
                       r"sin|cos|tan|sqrt|fabs|exp|log|pow|atan2|floor|ceil|fmin|fmax|"
                       r"malloc|calloc|realloc|free|_sbrk|sbrk)$")
N_GOLDEN = {"ctrl_paper": 40, "ctrl_exact": 40}
N_GOLDEN_DEFAULT = 16
SEED = 20240


def _run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True,
                          **kw)


def cross_compile(src, obj):
    """Compile one C file for the Cortex-M4F; ``.su`` and ``.ci`` files land next to ``obj``."""
    _run(["arm-none-eabi-gcc", *CFLAGS, "-fstack-usage", "-fcallgraph-info=su",
          "-I", ROOT / "generated_c", "-I", MCU_SRC, "-c", src, "-o", obj])


def undefined_symbols(obj):
    """Undefined symbols of an ARM object (``arm-none-eabi-nm -u``)."""
    out = _run(["arm-none-eabi-nm", "-u", obj]).stdout
    return sorted({line.split()[-1] for line in out.splitlines() if line.strip()})


def sizes(obj):
    """``(text, data, bss)`` of an object from ``arm-none-eabi-size`` (Berkeley format)."""
    line = _run(["arm-none-eabi-size", obj]).stdout.splitlines()[1].split()
    return int(line[0]), int(line[1]), int(line[2])


def static_stack(ci_path, entry):
    """Worst-case stack of ``entry`` over the call graph of one object (``-fcallgraph-info``).

    Returns
    -------
    bytes : int
        Own stack plus the deepest path through callees defined in the object.
    external : list of str
        Callees outside the object (libm), whose stack is not included.
    """
    text = pathlib.Path(ci_path).read_text()
    own, ext, edges = {}, set(), {}
    for mt in re.finditer(r'node: \{ title: "([^"]+)" label: "([^"]*)"( shape : ellipse)?', text):
        name, label, ellipse = mt.groups()
        su = re.search(r"(\d+) bytes \((static|dynamic|dynamic,bounded)\)", label)
        if ellipse or su is None:
            ext.add(name)
        else:
            if su.group(2) == "dynamic":
                raise RuntimeError(f"{name}: dynamic (unbounded) stack usage")
            own[name] = int(su.group(1))
    for mt in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        edges.setdefault(mt.group(1), set()).add(mt.group(2))
    used_ext = set()

    def depth(fn, seen):
        if fn in ext or fn not in own:
            used_ext.add(fn)
            return 0
        if fn in seen:
            raise RuntimeError(f"recursion through {fn}")
        return own[fn] + max([depth(c, seen | {fn}) for c in edges.get(fn, ())] or [0])
    return depth(entry, frozenset()), sorted(used_ext)


def reachable_text(obj, ci_path, entry):
    """Bytes of code a program calling only ``entry`` links from one object.

    With ``-ffunction-sections`` and ``--gc-sections`` the linker keeps the functions of the
    object reachable from ``entry`` (call graph of ``-fcallgraph-info``); their sizes come
    from ``arm-none-eabi-nm -S``.  libm callees are not counted.

    Returns
    -------
    bytes : int
    functions : list of str
        The functions counted (``entry`` first).
    """
    text = pathlib.Path(ci_path).read_text()
    edges = {}
    for mt in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        # static functions are titled "file:name"
        edges.setdefault(mt.group(1).split(":")[-1], set()).add(mt.group(2).split(":")[-1])
    size = {}
    for line in _run(["arm-none-eabi-nm", "-S", obj]).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2].lower() == "t":
            size[parts[3]] = int(parts[1], 16)
    seen, todo = [], [entry]
    while todo:
        fn = todo.pop()
        if fn in seen or fn not in size:
            continue
        seen.append(fn)
        todo += sorted(edges.get(fn, ()))
    return sum(size[f] for f in seen), seen


# ---------------------------------------------------------------------------- goldens
def _c_float(v):
    v = float(np.float32(v))
    if np.isnan(v):
        return "NAN"
    if np.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    return f"{v:.9g}f" if ("." in f"{v:.9g}" or "e" in f"{v:.9g}") else f"{v:.9g}.0f"


def _status_rows(spec, base):
    """Inputs exercising the status codes: NaN, +Inf, -Inf, bad parameter, singular D."""
    rows = []
    flat = [a[0].copy() for a in base]
    for val in (np.nan, np.inf, -np.inf):
        for j in range(len(flat)):
            r = [a.copy() for a in flat]
            r[j][-1] = val
            rows.append(r)
    for j, port in enumerate(spec.inputs):
        if port.name in ("p", "k"):
            r = [a.copy() for a in flat]
            r[j][0] = 0.0
            rows.append(r)
    if spec.singular_denominator is not None:
        names = {p.name: p for p in spec.inputs}
        r = [a.copy() for a in flat]
        ix = list(names).index("x")
        ir = list(names).index("ref")
        r[ir][names["ref"].names.index("theta_r")] = r[ix][names["x"].names.index("theta")]
        r[ir][names["ref"].names.index("theta_r_d")] = 0.0   # D = 0 - k1 * 0 = 0 exactly
        if spec.state_io is not None:   # robust variant: D also holds -chi1 (1 + k1 c1)
            cs = spec.inputs[list(names).index(spec.state_io[0])]
            for name in cs.names:
                if name.startswith("chi"):
                    r[list(names).index(cs.name)][cs.names.index(name)] = 0.0
        rows.append(r)
    return [np.array([row[j] for row in rows]) for j in range(len(spec.inputs))]


def golden_vectors(model, host_lib):
    """Golden inputs, expected statuses and outputs per function (float-rounded inputs).

    Returns
    -------
    dict name -> (inputs list, status ndarray, outputs list)
    """
    ctx = GenerateContext(model)
    out = {}
    for i, cf in enumerate(ctx.functions):
        spec = cf.spec
        if spec.kind in ("posture", "track"):   # context API: the closed-loop firmware tests
            continue
        n = N_GOLDEN.get(spec.name, N_GOLDEN_DEFAULT)
        ins = sampling.sample_inputs(spec, n, SEED + i)
        ins = [a.astype(np.float32).astype(np.float64) for a in ins]
        want = sampling.casadi_eval(cf.fun, ins)
        bad = _status_rows(spec, ins)
        bad = [a.astype(np.float32).astype(np.float64) for a in bad]
        st_bad, out_bad = host_lib.call(spec.name, bad, "float")
        st_ok, _ = host_lib.call(spec.name, ins, "float")
        if (st_ok != 0).any() or (st_bad == 0).any():
            raise RuntimeError(f"{spec.name}: unexpected host status {st_ok} {st_bad}")
        out[spec.name] = ([np.vstack([a, b]) for a, b in zip(ins, bad)],
                          np.concatenate([st_ok, st_bad]),
                          [np.vstack([a, b]) for a, b in zip(want, out_bad)])
    return out


#: Posture-mode golden sequence on the target: steps through one context and state.
N_POSTURE = 48


def posture_vectors(host_lib, seed=SEED):
    """A sequence of states for ``wmr_posture_step_f`` and the host's (status, tau, mode).

    One context (Table 1, Table 2 posture gains, a goal away from the origin, the period
    set) and one state are carried through the sequence, so the mode transitions (law,
    turn in place, parked) and the pose-increment speed estimate run on the target as on
    the host.
    """
    import ctypes
    from derive import params as P
    rng = np.random.default_rng(seed)
    goal = np.array([1.5, -2.0, 0.7], np.float32)
    seq = []
    for i in range(N_POSTURE):
        far = i < 16 or 32 <= i < 40
        scale = 2.0 if far else 0.004
        x = np.array([goal[0] + rng.uniform(-scale, scale), goal[1] + rng.uniform(-scale, scale),
                      goal[2] + (rng.uniform(0.3, 2.0) if far else rng.uniform(-0.005, 0.005)),
                      rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)], np.float32)
        seq.append(x)
    for i in range(12, 16):              # 2 m beside the goal, nearly aligned: the turn in place
        seq[i] = np.array([goal[0] + 2.0 * np.sin(goal[2]), goal[1] - 2.0 * np.cos(goal[2]),
                           goal[2] + 0.01 + 0.02 * (i - 12), 0.0, 0.0], np.float32)
    seq[20][0] = np.nan                  # a non-finite state: WMR_E_NONFINITE_INPUT
    fl = ctypes.c_float
    lib = host_lib.lib
    ctx = ctypes.create_string_buffer(4096)
    st = ctypes.create_string_buffer(4096)
    arr = lambda v: (fl * len(v))(*[fl(float(a)) for a in v])   # noqa: E731
    lib.wmr_set_period_f.argtypes = [ctypes.c_void_p, fl]
    ok = (lib.wmr_init_f(ctx, arr(P.table1().as_tuple()), arr(P.table2("posture").as_tuple())) == 0
          and lib.wmr_set_goal_f(ctx, arr(goal)) == 0 and lib.wmr_set_period_f(ctx, 1e-3) == 0
          and lib.wmr_state_init_f(ctx, st) == 0)
    if not ok:
        raise RuntimeError("host posture context refused")
    out = []
    for x in seq:
        tau, diag = (fl * 2)(), (fl * 8)()
        status = lib.wmr_posture_step_f(ctx, st, arr(x), tau, diag)
        out.append((status, [tau[0], tau[1]], int(diag[7])))
    return goal, seq, out


#: samples of the tracking-mode sequence run on the target
N_TRACK = 48
#: the limits of the target's tracking-mode context: tau_max, tau_stall, omega_free, period
TRACK_LIMITS = (0.5, 1.4, 20.0, 1e-3)


def track_vectors(host_lib, seed=SEED):
    """A sequence of (x, ref) for ``wmr_track_step_f`` through one context (Table 1, the
    limits of :data:`TRACK_LIMITS`) and one state, with the host's (status, tau): the
    filter, integrators, observer and limits run on the target as on the host."""
    import ctypes
    from derive import params as P
    rng = np.random.default_rng(seed + 1)
    seq = []
    for i in range(N_TRACK):
        t = 0.05 * i
        # near the reference and turning with it (wheel speeds +-L theta_r' / r), so that
        # most samples stay inside the limits and the torques compare to rounding
        x = np.array([np.cos(0.05 * t) + rng.uniform(-0.01, 0.01),
                      np.sin(0.05 * t) + rng.uniform(-0.01, 0.01),
                      5.0 * t + rng.uniform(-0.02, 0.02), 13.5 + rng.uniform(-0.2, 0.2),
                      -13.5 + rng.uniform(-0.2, 0.2)], np.float32)
        ref = np.array([np.cos(0.05 * t), -0.05 * np.sin(0.05 * t), -0.0025 * np.cos(0.05 * t),
                        np.sin(0.05 * t), 0.05 * np.cos(0.05 * t), -0.0025 * np.sin(0.05 * t),
                        5.0 * t, 5.0, 0.0, 0.0], np.float32)
        seq.append((x, ref))
    seq[30][0][2] = np.nan               # a non-finite state: WMR_E_NONFINITE_INPUT, state kept
    fl = ctypes.c_float
    lib = host_lib.lib
    ctx = ctypes.create_string_buffer(4096)
    st = ctypes.create_string_buffer(4096)
    arr = lambda v: (fl * len(v))(*[fl(float(a)) for a in v])   # noqa: E731
    for n in ("wmr_set_torque_limit_f", "wmr_set_track_period_f"):
        getattr(lib, n).argtypes = [ctypes.c_void_p, fl]
    lib.wmr_set_motor_f.argtypes = [ctypes.c_void_p, fl, fl]
    tm, ts, of, h = TRACK_LIMITS
    ok = (lib.wmr_init_f(ctx, arr(P.table1().as_tuple()), arr(P.table2("tracking").as_tuple())) == 0
          and lib.wmr_set_torque_limit_f(ctx, tm) == 0 and lib.wmr_set_motor_f(ctx, ts, of) == 0
          and lib.wmr_set_track_period_f(ctx, h) == 0 and lib.wmr_state_init_f(ctx, st) == 0)
    if not ok:
        raise RuntimeError("host tracking context refused")
    out = []
    for x, ref in seq:
        tau = (fl * 2)()
        status = lib.wmr_track_step_f(ctx, st, arr(x), arr(ref), tau, None)
        out.append((status, [tau[0], tau[1]]))
    return seq, out


def _track_source(seq, out):
    from derive import params as P
    f = _c_float
    tm, ts, of, h = TRACK_LIMITS
    lines = [f"static const float g_trk_x[{len(seq)}][15] = {{"]
    lines += ["  {" + ", ".join("NAN" if not np.isfinite(v) else f(v)
                                for v in np.concatenate([x, r])) + "}," for x, r in seq]
    lines += ["};", f"static const float g_trk_tau[{len(seq)}][2] = {{"]
    lines += ["  {" + f(t[0]) + ", " + f(t[1]) + "}," for _, t in out]
    lines += ["};", f"static const signed char g_trk_st[{len(seq)}] = {{"
              + ", ".join(str(s_) for s_, _ in out) + "};", "",
              "static int run_track(unsigned *stack, float *worst)", "{",
              "  wmr_ctx_f ctx;", "  wmr_state_f st;",
              "  const float p[WMR_NP] = {" + ", ".join(f(v) for v in P.table1().as_tuple()) + "};",
              "  const float k[WMR_NK] = {" + ", ".join(f(v) for v in P.table2("tracking").as_tuple())
              + "};", "  int i, fails = 0;",
              "  if (wmr_init_f(&ctx, p, k) != WMR_OK",
              f"      || wmr_set_torque_limit_f(&ctx, {f(tm)}) != WMR_OK",
              f"      || wmr_set_motor_f(&ctx, {f(ts)}, {f(of)}) != WMR_OK",
              f"      || wmr_set_track_period_f(&ctx, {f(h)}) != WMR_OK",
              "      || wmr_state_init_f(&ctx, &st) != WMR_OK) {", "    return 1;", "  }",
              f"  for (i = 0; i < {len(seq)}; ++i) {{", "    float tau[2];", "    unsigned used;",
              "    int s;", "    uintptr_t sp = mcu_sp();", "    (void)mcu_stack_paint();",
              "    s = wmr_track_step_f(&ctx, &st, &g_trk_x[i][0], &g_trk_x[i][5], tau, 0);",
              "    used = mcu_stack_used(sp);", "    if (used > *stack) { *stack = used; }",
              "    if (s != g_trk_st[i] || !close_enough(tau, g_trk_tau[i], 2, worst)) {",
              "      report(\"track\", i, used);", "      ++fails;", "    }", "  }",
              "  return fails;", "}", ""]
    return lines


def _posture_source(goal, seq, out):
    from derive import params as P
    f = _c_float
    lines = [f"static const float g_post_x[{len(seq)}][5] = {{"]
    lines += ["  {" + ", ".join("NAN" if not np.isfinite(v) else f(v) for v in x) + "},"
              for x in seq]
    lines += ["};", f"static const float g_post_tau[{len(seq)}][2] = {{"]
    lines += ["  {" + f(t[0]) + ", " + f(t[1]) + "}," for _, t, _ in out]
    lines += ["};", f"static const signed char g_post_st[{len(seq)}] = {{"
              + ", ".join(str(s_) for s_, _, _ in out) + "};",
              f"static const signed char g_post_mode[{len(seq)}] = {{"
              + ", ".join(str(m_) for _, _, m_ in out) + "};", "",
              "static int run_posture(unsigned *stack_ctx, unsigned *stack, float *worst)", "{",
              "  wmr_ctx_f ctx;", "  wmr_state_f st;",
              "  const float p[WMR_NP] = {" + ", ".join(f(v) for v in P.table1().as_tuple()) + "};",
              "  const float k[WMR_NK] = {" + ", ".join(f(v) for v in P.table2("posture").as_tuple())
              + "};",
              "  const float goal[3] = {" + ", ".join(f(v) for v in goal) + "};",
              "  int i, fails = 0;", "  uintptr_t sp = mcu_sp();", "  unsigned used;",
              "  (void)mcu_stack_paint();",
              "  if (wmr_init_f(&ctx, p, k) != WMR_OK || wmr_set_goal_f(&ctx, goal) != WMR_OK",
              "      || wmr_set_period_f(&ctx, 1e-3f) != WMR_OK || wmr_state_init_f(&ctx, &st) != WMR_OK) {",
              "    return 1;", "  }", "  *stack_ctx = mcu_stack_used(sp);",
              f"  for (i = 0; i < {len(seq)}; ++i) {{", "    float tau[2], diag[WMR_NDIAG_POSTURE];",
              "    int s;", "    sp = mcu_sp();", "    (void)mcu_stack_paint();",
              "    s = wmr_posture_step_f(&ctx, &st, g_post_x[i], tau, diag);",
              "    used = mcu_stack_used(sp);", "    if (used > *stack) { *stack = used; }",
              "    if (s != g_post_st[i] || (int)diag[WMR_DIAG_MODE] != g_post_mode[i]",
              "        || !close_enough(tau, g_post_tau[i], 2, worst)) {",
              "      report(\"posture\", i, used);", "      ++fails;", "    }", "  }",
              "  return fails;", "}", ""]
    return lines


def golden_source(model, vectors, posture=None, track=None):
    """``golden.c``: the vectors as ``static const`` tables and one runner per function."""
    lines = ["/* Golden vectors for the MCU test; made on the host by codegen.mcu from the",
             " * CasADi evaluation of the derived model.  Generated, do not edit. */",
             "#include <math.h>", "#include <stdint.h>", "", '#include "wmr.h"',
             '#include "mcu.h"', "", f"#define TOL {FLOAT_TOL!r}f", "",
             "/* norm-wise relative check: max|got - want| <= TOL * max|want|; the largest",
             " * relative error of the valid rows is kept in *worst */",
             "static int close_enough(const float *got, const float *want, int n, float *worst)",
             "{", "  float err = 0.0f, scale = 0.0f;", "  int i;",
             "  for (i = 0; i < n; ++i) {",
             "    float e = fabsf(got[i] - want[i]);", "    float s = fabsf(want[i]);",
             "    if (!(e <= err)) { err = e; }", "    if (s > scale) { scale = s; }", "  }",
             "  if (scale > 0.0f && err / scale > *worst) { *worst = err / scale; }",
             "  return err <= TOL * scale;", "}", "",
             "static void report(const char *name, int row, unsigned used)", "{",
             "  mcu_puts(name);", "  mcu_puts(\" row \");",
             "  mcu_put_uint((unsigned)row);", "  mcu_puts(\" mismatch (stack \");",
             "  mcu_put_uint(used);", "  mcu_puts(\")\\n\");", "}", ""]
    runners = []
    for spec in model.functions:
        if spec.name not in vectors:
            continue
        ins, st, outs = vectors[spec.name]
        n = len(st)
        nin = sum(p.size for p in spec.inputs)
        nout = sum(p.size for p in spec.outputs)
        name = spec.name
        flat_in = np.hstack(ins)
        flat_out = np.hstack(outs)
        lines.append(f"static const float g_{name}_in[{n}][{nin}] = {{")
        lines += ["  {" + ", ".join(_c_float(v) for v in row) + "}," for row in flat_in]
        lines.append("};")
        lines.append(f"static const float g_{name}_out[{n}][{nout}] = {{")
        lines += ["  {" + ", ".join(_c_float(v) for v in row) + "}," for row in flat_out]
        lines.append("};")
        lines.append(f"static const signed char g_{name}_st[{n}] = {{"
                     + ", ".join(str(int(s)) for s in st) + "};")
        offs_in = np.cumsum([0] + [p.size for p in spec.inputs])
        offs_out = np.cumsum([0] + [p.size for p in spec.outputs])
        args = [f"&g_{name}_in[i][{o}]" for o in offs_in[:-1]]
        args += [f"o{j}" for j in range(len(spec.outputs))]
        checks = " & ".join(f"close_enough(o{j}, &g_{name}_out[i][{offs_out[j]}], {p.size}, "
                            "worst)" for j, p in enumerate(spec.outputs))
        lines += [f"static int run_{name}(unsigned *stack, float *worst)", "{",
                  "  int i, fails = 0;"]
        lines += [f"  float o{j}[{p.size}];" for j, p in enumerate(spec.outputs)]
        lines += [f"  for (i = 0; i < {n}; ++i) {{",
                  "    uintptr_t sp = mcu_sp();", "    unsigned used;", "    int st;",
                  "    (void)mcu_stack_paint();",
                  f"    st = wmr_{name}_f({', '.join(args)});",
                  "    used = mcu_stack_used(sp);",
                  "    if (used > *stack) { *stack = used; }",
                  f"    if (st != g_{name}_st[i] || !({checks})) {{",
                  f"      report(\"{name}\", i, used);", "      ++fails;", "    }", "  }",
                  "  return fails;", "}", ""]
        runners.append(name)
    if posture is not None:
        lines += _posture_source(*posture)
    if track is not None:
        lines += _track_source(*track)
    lines += ["int wmr_golden_run(void);", "int wmr_golden_run(void)", "{", "  int fails = 0;",
              "  unsigned stack;", "  float worst;"]
    if posture is not None:
        lines += ["  {", "    unsigned sctx = 0;", "    stack = 0;", "    worst = 0.0f;",
                  "    fails += run_posture(&sctx, &stack, &worst);",
                  "    mcu_puts(\"stack ctx \");", "    mcu_put_uint(sctx);", "    mcu_puts(\"\\n\");",
                  "    mcu_puts(\"stack posture \");", "    mcu_put_uint(stack);",
                  "    mcu_puts(\"\\n\");", "    mcu_puts(\"err posture \");",
                  "    mcu_put_uint((unsigned)((worst < 4.0f ? worst : 4.0f) * 1e9f + 0.5f));",
                  "    mcu_puts(\"\\n\");", "  }"]
    if track is not None:
        lines += ["  stack = 0;", "  worst = 0.0f;", "  fails += run_track(&stack, &worst);",
                  "  mcu_puts(\"stack track \");", "  mcu_put_uint(stack);", "  mcu_puts(\"\\n\");",
                  "  mcu_puts(\"err track \");",
                  "  mcu_put_uint((unsigned)((worst < 4.0f ? worst : 4.0f) * 1e9f + 0.5f));",
                  "  mcu_puts(\"\\n\");"]
    for name in runners:
        lines += ["  stack = 0;", "  worst = 0.0f;", f"  fails += run_{name}(&stack, &worst);",
                  f"  mcu_puts(\"stack {name} \");", "  mcu_put_uint(stack);",
                  "  mcu_puts(\"\\n\");",
                  "  /* largest norm-wise relative error, in units of 1e-9 */",
                  f"  mcu_puts(\"err {name} \");",
                  "  mcu_put_uint((unsigned)((worst < 4.0f ? worst : 4.0f) * 1e9f + 0.5f));", "  mcu_puts(\"\\n\");"]
    lines += ["  return fails;", "}", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------- driver
def run_qemu(elf, timeout=120):
    """Run ``elf`` on qemu mps2-an386 with semihosting; returns (exit status, stdout)."""
    cmd = ["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
           "-monitor", "none", "-serial", "none", "-semihosting-config",
           "enable=on,target=native", "-kernel", str(elf)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


#: The minimal programs of codegen/c/mcu/programs.c whose linked size the README gives.
PROGRAMS = ("step", "track", "posture", "macros")
#: The flags of the generated toolchain file and the default build type (RelWithDebInfo:
#: -O2 -g) with which the programs are built: the sizes a user of the CMake build gets.
PROGRAM_CFLAGS = ARCH + ("-O2", "-g", "-DNDEBUG", "-std=c99", "-ffunction-sections",
                         "-fdata-sections")
PROGRAM_LDFLAGS = ("-nostartfiles", "-Wl,--gc-sections", "--specs=nano.specs",
                   "--specs=nosys.specs")


def code_symbols(obj):
    """Names of the functions an object or archive defines (without .constprop-like suffixes)."""
    out = set()
    for ln in _run(["arm-none-eabi-nm", "--defined-only", obj]).stdout.splitlines():
        parts = ln.split()
        if len(parts) == 3 and parts[1] in "tT":
            out.add(parts[2].split(".")[0])
    return out


def linked_text(elf, names):
    """Bytes of the functions of ``names`` that an ELF holds (``nm -S``)."""
    total = 0
    for ln in _run(["arm-none-eabi-nm", "-S", "--defined-only", elf]).stdout.splitlines():
        parts = ln.split()
        if len(parts) == 4 and parts[2] in "tT" and parts[3].split(".")[0] in names:
            total += int(parts[1], 16)
    return total


def macros_header(header_text, double=False):
    """``WMR_USE(NAME_F)`` for every float macro of ``wmr.h`` (``NAME`` with ``double``)."""
    names = re.findall(r"^#define (WMR_\w+)_F \(\(float\)", header_text, re.M)
    return "".join(f"WMR_USE({n}{'' if double else '_F'})\n" for n in names)


def programs(outdir, double_macros=False):
    """Link the programs of codegen/c/mcu/programs.c against the float library.

    Returns
    -------
    dict
        per program: ``text``, ``data``, ``bss`` of the ELF (``arm-none-eabi-size``) and
        ``double_helpers``, the double-precision helpers and double libm calls it holds.
    """
    outdir = pathlib.Path(outdir)
    (outdir / "prog").mkdir(parents=True, exist_ok=True)
    gen = ROOT / "generated_c"
    (outdir / "prog" / "macros.h").write_text(
        macros_header((gen / "wmr.h").read_text(), double_macros))
    inc = ["-I", gen, "-I", MCU_SRC, "-I", outdir / "prog"]
    lib, own = [], set()
    for src in [*sorted(gen.glob("wmr_*_f.c")), MCU_SRC / "startup.c"]:
        obj = outdir / "prog" / (src.stem + ".o")
        _run(["arm-none-eabi-gcc", *PROGRAM_CFLAGS, *inc, "-c", src, "-o", obj])
        lib.append(obj)
        if src.name != "startup.c":
            own |= code_symbols(obj)
    out = {}
    for name in PROGRAMS:
        obj = outdir / "prog" / f"program_{name}.o"
        _run(["arm-none-eabi-gcc", *PROGRAM_CFLAGS, f"-DWMR_PROGRAM_{name.upper()}", *inc,
              "-c", MCU_SRC / "programs.c", "-o", obj])
        elf = outdir / "prog" / f"program_{name}.elf"
        _run(["arm-none-eabi-gcc", *ARCH, *PROGRAM_LDFLAGS, "-T", MCU_SRC / "link.ld", "-o", elf,
              obj, *lib, "-lm"])
        text, data, bss = sizes(elf)
        syms = _run(["arm-none-eabi-nm", elf]).stdout.split()
        out[name] = {"text": text, "data": data, "bss": bss,
                     "library_text": linked_text(elf, own),
                     "double_helpers": sorted({s for s in syms if FORBIDDEN.match(s)
                                               or s.startswith("__aeabi_d")})}
    return out


def build(outdir, corrupt_golden=False):
    """Cross-compile, make goldens, link, run on QEMU, write ``size.json``.

    Parameters
    ----------
    outdir : path-like
    corrupt_golden : bool
        Perturb one expected controller output (for the test that a mismatch fails).

    Returns
    -------
    int
        Exit status (0 = everything passed and within budget).
    """
    from derive.model import build_model
    model = build_model()
    outdir = pathlib.Path(outdir)
    if outdir.exists():
        shutil.rmtree(outdir)
    (outdir / "obj").mkdir(parents=True)
    problems = []
    report = {"target": "cortex-m4f (" + " ".join(ARCH) + " -O2)", "float_tol": FLOAT_TOL,
              "budget": BUDGET, "functions": {}}
    objs = []
    entry = {"posture": "wmr_posture_step_f", "track": "wmr_track_step_f"}
    units = [(spec.name, entry.get(spec.kind, f"wmr_{spec.name}_f")) for spec in model.functions]
    units.append(("ctx", "wmr_init_f"))     # the context/state functions (no kernel)
    for name, symbol in units:
        src = ROOT / "generated_c" / f"wmr_{name}_f.c"
        obj = outdir / "obj" / f"wmr_{name}_f.o"
        cross_compile(src, obj)
        objs.append(obj)
        bad = [s for s in undefined_symbols(obj) if FORBIDDEN.match(s)]
        if bad:
            problems.append(f"{obj.name} references {bad}")
        text, data, bss = sizes(obj)
        stack, ext = static_stack(obj.with_suffix(".ci"), symbol)
        report["functions"][name] = {
            "text": text, "data": data, "bss": bss, "stack_static": stack,
            "stack_static_excludes": ext, "undefined": undefined_symbols(obj)}
    with tempfile.TemporaryDirectory() as tmp:
        host = clib.WMRLib(clib.build_shared(tmp), model.functions)
        vectors = golden_vectors(model, host)
        posture = posture_vectors(host)
        track = track_vectors(host)
    if corrupt_golden:
        ins, st, outs = vectors["ctrl_exact"]
        outs[0][0, 0] = outs[0][0, 0] * 1.01 + 1.0
    (outdir / "golden.c").write_text(golden_source(model, vectors, posture, track))
    for name in ("main.c", "startup.c"):
        obj = outdir / "obj" / name.replace(".c", ".o")
        flags = [f for f in CFLAGS if f != "-pedantic"]
        _run(["arm-none-eabi-gcc", *flags, "-I", ROOT / "generated_c", "-I", MCU_SRC, "-c",
              MCU_SRC / name, "-o", obj])
        objs.append(obj)
    gobj = outdir / "obj" / "golden.o"
    _run(["arm-none-eabi-gcc", *CFLAGS, "-I", ROOT / "generated_c", "-I", MCU_SRC, "-c",
          outdir / "golden.c", "-o", gobj])
    objs.append(gobj)
    elf = outdir / "wmr_mcu.elf"
    _run(["arm-none-eabi-gcc", *ARCH, "-O2", "-nostartfiles", "-T", MCU_SRC / "link.ld",
          "-Wl,--gc-sections", "--specs=nano.specs", "--specs=nosys.specs",
          f"-Wl,-Map={outdir / 'wmr_mcu.map'}", "-o", elf, *objs, "-lm"])
    elf_syms = _run(["arm-none-eabi-nm", elf]).stdout.split()
    report["elf_double_helpers"] = sorted({s for s in elf_syms if FORBIDDEN.match(s)})
    report["programs"] = programs(outdir)
    report["program_flags"] = " ".join(PROGRAM_CFLAGS) + " | " + " ".join(PROGRAM_LDFLAGS)
    for name, r in report["programs"].items():
        if r["double_helpers"]:
            problems.append(f"program {name} links {r['double_helpers']}")
    rc, out = run_qemu(elf)
    (outdir / "qemu.log").write_text(out)
    report["qemu_exit"] = rc
    for mt in re.finditer(r"^stack (\w+) (\d+)$", out, re.M):
        report["functions"][mt.group(1)]["stack_measured"] = int(mt.group(2))
    for mt in re.finditer(r"^err (\w+) (\d+)$", out, re.M):
        report["functions"][mt.group(1)]["float_err_max_target"] = round(int(mt.group(2)) * 1e-9, 12)
    if rc != 0 or "mcu: PASS" not in out:
        problems.append(f"qemu run failed (exit {rc}); see {outdir / 'qemu.log'}")
    ctrl = report["functions"][BUDGET["function"]]
    within = (ctrl["text"] <= BUDGET["text"] and ctrl["data"] == 0 and ctrl["bss"] == 0
              and ctrl["stack_static"] <= BUDGET["stack"]
              and ctrl.get("stack_measured", 0) <= BUDGET["stack"]
              and not any(FORBIDDEN.match(s) for s in ctrl["undefined"]))
    report["budget_ok"] = within
    if not within:
        problems.append(f"budget exceeded for {BUDGET['function']}: {ctrl}")
    # the posture mode: controller + mode + what it calls (goal frame, wheel speeds from
    # poses) + context within the controller's budget, and the mode itself (distances, hold
    # torque, state machine) small
    fns = report["functions"]
    mode_text = fns["posture"]["text"]
    total = sum(fns[n]["text"] for n in ("ctrl_exact", "posture", "goal_frame", "wheel_speeds",
                                         "ctx"))
    report["posture_mode"] = {"mode_text": mode_text, "ctrl_mode_ctx_text": total,
                              "mode_text_budget": MODE_TEXT_BUDGET,
                              "stack_measured": fns["posture"].get("stack_measured"),
                              "modes_covered": sorted({m for _, _, m in posture[2]})}
    # reported, not enforced: since the context carries the limits, the tracking mode's
    # setters and the check words, these objects together exceed 8 KiB (generated_c/README.md)
    report["posture_mode"]["within_budget"] = bool(
        total <= BUDGET["text"] and fns["posture"]["stack_static"] <= BUDGET["stack"])
    if fns["posture"]["stack_static"] > BUDGET["stack"]:
        problems.append(f"posture mode exceeds the controller's stack budget: {report['posture_mode']}")
    (outdir / "size.json").write_text(json.dumps(report, indent=2, sort_keys=True) + "\n")
    print(out.strip())
    for name, r in report["functions"].items():
        print(f"mcu: {name:15s} text {r['text']:5d} data {r['data']} bss {r['bss']} "
              f"stack {r['stack_static']} (own code) / {r.get('stack_measured', '?')} "
              f"(measured, with libm), float error "
              + (f"{r['float_err_max_target']:.2g}" if "float_err_max_target" in r else "-"))
    for p in problems:
        print("mcu: ERROR " + p, file=sys.stderr)
    return 1 if problems else 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m codegen.mcu", description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "build" / "mcu"))
    ap.add_argument("--corrupt-golden", action="store_true",
                    help="perturb one golden value (to check that a mismatch fails)")
    args = ap.parse_args(argv)
    return build(args.out, args.corrupt_golden)


if __name__ == "__main__":
    sys.exit(main())
