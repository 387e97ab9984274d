"""``python -m bench`` (``make bench``): measurements of the code, one run.

Writes ``build/bench/bench.json`` and ``docs/benchmarks.md``.  Sections: controller cost on
the host (ns/call, callgrind Ir/call, vs references (a) SymPy cse and (b) hand-written
(57)/(58)), CasADi op counts, closed-loop throughput (C harness and batch driver vs
Python/CasADi loop vs solve_ivp), Cortex-M4F instructions/call and sizes on QEMU, wall time
of ``make derive`` and ``make codegen``.  The robustness studies of the controller are
``python -m studies`` (``make studies``).  Invalid options are refused with a message and
exit status 2.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time

from . import common


def _num(name, lo=None, hi=None, integer=False, lo_open=False):
    def conv(v):
        try:
            f = float(v)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {v!r}") from None
        if not math.isfinite(f):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {v!r}")
        if integer and f != int(f):
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {v!r}")
        if lo is not None and (f <= lo if lo_open else f < lo):
            raise argparse.ArgumentTypeError(f"{name} must be {'>' if lo_open else '>='} {lo:g}, "
                                             f"got {v!r}")
        if hi is not None and f > hi:
            raise argparse.ArgumentTypeError(f"{name} must be <= {hi:g}, got {v!r}")
        return int(f) if integer else f
    return conv


def parse_args(argv=None):
    """Parse and validate the command line (exit status 2 with a message on error)."""
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=_num("--calls", 100_000, integer=True), default=200_000,
                    help="controller calls per timing repetition (>= 1e5)")
    ap.add_argument("--reps", type=_num("--reps", 5, integer=True), default=7,
                    help="timing repetitions, the median is reported (>= 5)")
    ap.add_argument("--skip", action="append", default=[],
                    choices=("controller", "valgrind", "throughput", "mcu", "walltime"),
                    help="leave a section out (repeatable; the report says so)")
    args = ap.parse_args(argv)
    return args


#: ``make derive`` target (this 2-core machine), with the model cache present and without.
DERIVE_TARGET_S = 20.0


def wall_times():
    """Wall time of ``make derive`` and ``make codegen`` (their Python commands, run once).

    ``derive`` runs with ``--check`` (the same work, but the committed report is only
    compared, not rewritten), once with the model cache of ``build/cache`` (``derive``)
    and once with an empty cache folder (``derive_cold``, as in a fresh clone: the records
    compute the derivation steps they need, the model is not built); ``codegen`` writes into
    ``build/bench/codegen_out`` (the committed ``generated_c/`` is not touched).
    """
    import os
    import tempfile
    out = {}
    with tempfile.TemporaryDirectory() as empty:
        for name, cmd, env in (
                ("derive", [sys.executable, "-m", "derive", "--check", "--quiet"], {}),
                ("derive_cold", [sys.executable, "-m", "derive", "--check", "--quiet"],
                 {"WMR_CACHE_DIR": empty}),
                ("codegen", [sys.executable, "-m", "codegen", "--out",
                             str(common.BUILD / "codegen_out")], {})):
            t0 = time.perf_counter()
            p = subprocess.run(cmd, cwd=common.ROOT, capture_output=True, text=True,
                               env={**os.environ, **env})
            out[name] = {"wall_s": time.perf_counter() - t0, "exit": p.returncode,
                         "command": " ".join([*(f"{k}=<empty folder>" for k in env),
                                              "python", *cmd[1:]])}
    for name in ("derive", "derive_cold"):
        out[name]["target_s"] = DERIVE_TARGET_S
        out[name]["met"] = out[name]["wall_s"] <= DERIVE_TARGET_S
    return out


def main(argv=None):
    args = parse_args(argv)
    common.BUILD.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = {"host": common.host_cpu(), "compiler": common.compiler_version(common.cc()),
           "cflags": " ".join(common.HOST_CFLAGS), "skipped": sorted(set(args.skip)),
           "options": {k: v for k, v in vars(args).items() if k != "skip"}}

    def log(msg):
        print(msg, flush=True)
    try:
        if "controller" not in args.skip:
            from . import ctrlbench
            res["controller"] = ctrlbench.measure(args.calls, args.reps,
                                                  valgrind="valgrind" not in args.skip, log=log)
        if "throughput" not in args.skip:
            from . import throughput
            res["throughput"] = throughput.measure(reps=args.reps, log=log)
        if "mcu" not in args.skip:
            from . import mcubench
            res["mcu"] = mcubench.build_and_run()
            for n, f in res["mcu"]["functions"].items():
                log(f"bench: M4F {n:13s} {f['instructions_per_call']:9.1f} instructions/call, "
                    f"text {f['text']} B, stack {f['stack_static']}/{f['stack_measured']} B")
            from . import cycles
            res["cycles"] = cycles.estimate(res["mcu"])
            for n, f in res["cycles"]["steps"].items():
                log(f"bench: M4F {n} ~{f['cycles_per_call']:.0f} cycles/call (llvm-mca CPI "
                    f"{f['mca_cpi']:.2f}), {f['us_at_f_cpu']:.2f} us at "
                    f"{res['cycles']['f_cpu_hz'] / 1e6:.0f} MHz, "
                    f"{100 * f['share_of_period']:.2f} % of a 1 ms period")
        if "walltime" not in args.skip:
            res["wall_times"] = wall_times()
            log("bench: wall time " + ", ".join(f"{k} {v['wall_s']:.1f} s"
                                                for k, v in res["wall_times"].items()))
    except common.BenchError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return 1
    res["bench_wall_s"] = time.perf_counter() - t0
    pj = common.ROOT / "build" / "pil" / "pil.json"
    if pj.exists():
        try:
            res["pil"] = json.loads(pj.read_text())
        except ValueError:
            pass
    fz = common.ROOT / "build" / "fuzz" / "fuzz.json"
    if fz.is_file():
        try:
            res["fuzz"] = json.loads(fz.read_text())
        except ValueError:
            pass
    (common.BUILD / "bench.json").write_text(json.dumps(res, indent=2) + "\n")
    from . import report
    report.write(res)
    log(f"bench: wrote {common.BUILD / 'bench.json'} and {common.DOC} "
        f"({res['bench_wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
