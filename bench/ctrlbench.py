"""Controller cost per call on the host: ns/call, callgrind instructions/call, CasADi ops.

Implementations (all built with :data:`bench.common.HOST_CFLAGS` by the same compiler,
into one driver ``bench/c/bench_ctrl.c``):

* ``gen``: the generated entry points ``wmr_ctrl_{paper,exact}[_f]`` (input checks, D
  guard, output finiteness check, diagnostics included);
* ``sym``: reference (a), :mod:`bench.refgen` (SymPy cse + C99 printer, tau and diag, no
  checks);
* ``hand``: reference (b), ``bench/c/ref_hand.c`` (the printed (57)/(58), paper variant
  only, tau only, no checks).

Timing: median over ``reps`` repetitions of ``calls`` calls cycling over 64 valid input
rows of :func:`codegen.sampling.sample_inputs`.  The repetitions are interleaved (rep 1
of every implementation, then rep 2, ...), so that a background load on the shared
machine hits all implementations alike and the ratios stay meaningful.  Instructions: callgrind's total ``Ir`` of a
run with ``3 n`` calls minus one with ``n`` calls, divided by ``2 n``, minus the same for
the empty loop (so the loop overhead is not counted).
"""
from __future__ import annotations

import pathlib
import re
import statistics
import subprocess

import numpy as np

from . import common, direct, refgen

IMPLS = ("gen_paper", "gen_exact", "gen_paper_f", "gen_exact_f", "sym_paper", "sym_exact",
         "sym_paper_f", "sym_exact_f", "hand_paper", "hand_paper_f",
         "gen_paper_step", "gen_exact_step", "gen_exact_step_diag", "gen_paper_step_f",
         "gen_exact_step_f", "gen_track_step", "direct_paper", "direct_exact")


def build(outdir=common.BUILD, compiler=None):
    """Generate reference (a), compile the driver; returns (exe, inputs file, refgen info)."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    compiler = compiler or common.cc()
    csrc, info = refgen.generate(outdir)
    dsrc, dinfo = direct.generate(outdir)
    info = {"sympy": info, "direct": dinfo}
    exe = outdir / "bench_ctrl"
    hand_f = outdir / "ref_hand_f.o"
    common.run([compiler, *common.HOST_CFLAGS, "-DHAND_FLOAT", "-c",
                common.BENCH_C / "ref_hand.c", "-o", hand_f])
    common.run([compiler, *common.HOST_CFLAGS, f"-I{common.GENERATED}", f"-I{outdir}",
                "-o", exe, common.BENCH_C / "bench_ctrl.c", common.BENCH_C / "ref_hand.c",
                hand_f, csrc, dsrc, *common.generated_sources(), "-lm"])
    inputs = outdir / "ctrl_inputs.bin"
    write_inputs(inputs)
    return exe, inputs, info


def build_kernels(outdir=common.BUILD, compiler=None):
    """The driver with the CasADi kernels of the double controllers exposed (``-Dstatic=``)."""
    outdir = pathlib.Path(outdir)
    compiler = compiler or common.cc()
    objs = []
    for v in ("paper", "exact"):
        obj = outdir / f"kern_{v}.o"
        common.run([compiler, *common.HOST_CFLAGS, "-Dstatic=", f"-I{common.GENERATED}", "-c",
                    common.GENERATED / f"wmr_ctrl_{v}.c", "-o", obj])
        objs.append(obj)
    rest = [s for s in common.generated_sources()
            if s.name not in ("wmr_ctrl_paper.c", "wmr_ctrl_exact.c")]
    exe = outdir / "bench_ctrl_kernels"
    common.run([compiler, *common.HOST_CFLAGS, "-DBENCH_KERNELS", f"-I{common.GENERATED}",
                f"-I{outdir}", "-o", exe, common.BENCH_C / "bench_ctrl.c",
                common.BENCH_C / "ref_hand.c", outdir / "ref_hand_f.o", outdir / "ref_sympy.c", outdir / "ref_direct.c",
                *objs, *rest, "-lm"])
    return exe


def write_inputs(path, seed=5):
    """64 valid controller input rows (x, ref, p, k) as raw doubles."""
    from codegen import sampling
    from derive.model import build_model
    spec = build_model().function("ctrl_exact")
    ins = sampling.sample_inputs(spec, 64, seed)
    np.ascontiguousarray(np.hstack(ins), dtype=np.float64).tofile(path)


def time_impl(exe, inputs, impl, calls, reps):
    """ns/call of every repetition."""
    out = common.run([exe, inputs, impl, calls, reps]).stdout
    return [float(v) for v in re.findall(r"ns_per_call ([0-9.eE+-]+)", out)]


def callgrind_ir(exe, inputs, impl, n, tmpdir):
    """Total Ir of one callgrind run of ``n`` calls."""
    out = pathlib.Path(tmpdir) / f"cg.{impl}.{n}.out"
    common.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                exe, inputs, impl, n, 1])
    for line in out.read_text().splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1])
    raise common.BenchError(f"no Ir total in {out}")


def ir_per_call(exe, inputs, impl, tmpdir, n=1000):
    """Callgrind instructions per call (loop overhead not subtracted here)."""
    a = callgrind_ir(exe, inputs, impl, n, tmpdir)
    b = callgrind_ir(exe, inputs, impl, 3 * n, tmpdir)
    return (b - a) / (2 * n)


def casadi_stats():
    """CasADi instruction count and operation histogram of every model function."""
    import casadi as ca
    from codegen.registry import cfunction
    from derive.model import build_model
    names = {}
    for attr in dir(ca):
        if attr.startswith("OP_"):
            names.setdefault(getattr(ca, attr), attr[3:].lower())
    out = {}
    for spec in build_model().functions:
        f = cfunction(spec).fun
        hist = {}
        for k in range(f.n_instructions()):
            op = names.get(f.instruction_id(k), str(f.instruction_id(k)))
            hist[op] = hist.get(op, 0) + 1
        arith = {o: c for o, c in hist.items()
                 if o not in ("input", "output", "const", "parameter")}
        out[spec.name] = {"n_instructions": f.n_instructions(), "n_nodes": f.n_nodes(),
                          "histogram": dict(sorted(hist.items(), key=lambda kv: -kv[1])),
                          "arithmetic_ops": int(sum(arith.values()))}
    return out


def measure(calls=200_000, reps=7, valgrind=True, outdir=common.BUILD, log=print):
    """Run the controller benchmark; returns the ``controller`` section of bench.json."""
    exe, inputs, info = build(outdir)
    res = {"calls_per_rep": calls, "reps": reps, "cflags": " ".join(common.HOST_CFLAGS),
           "compiler": common.compiler_version(common.cc()), "refgen": info["sympy"],
           "direct": info["direct"],
           "impls": {}}
    runs = {impl: [] for impl in ("none", *IMPLS)}
    for _ in range(reps):
        for impl in runs:
            runs[impl] += time_impl(exe, inputs, impl, calls, 1)
    base = statistics.median(runs["none"])
    res["loop_overhead_ns"] = base
    ir_base = ir_per_call(exe, inputs, "none", outdir) if valgrind else None
    res["loop_overhead_ir"] = ir_base
    for impl in IMPLS:
        ts = runs[impl]
        entry = {"ns_runs": ts, "ns_median": statistics.median(ts), "ns_min": min(ts)}
        if valgrind:
            entry["ir_per_call"] = ir_per_call(exe, inputs, impl, outdir) - ir_base
        res["impls"][impl] = entry
        log(f"bench: {impl:13s} {entry['ns_median']:8.1f} ns/call"
            + (f"  {entry['ir_per_call']:8.1f} Ir/call" if valgrind else ""))
    if valgrind:
        kexe = build_kernels(outdir)
        res["kernels_only"] = {}
        for v in ("paper", "exact"):
            ir = ir_per_call(kexe, inputs, f"kern_{v}", outdir) - ir_base
            res["kernels_only"][v] = {"ir_per_call": ir}
            log(f"bench: CasADi kernel of ctrl_{v} alone: {ir:.0f} Ir/call")
    res["casadi"] = casadi_stats()
    return res
