"""``python -m bench.fuzz`` (``make fuzz``): libFuzzer over every generated C entry point.

Builds ``bench/c/fuzz_wmr.c`` with every ``generated_c/wmr_*.c`` using
``clang -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all`` into
``build/fuzz/`` (objects compiled in parallel and kept in ``build/fuzz/obj/`` by the hash of
what makes them), copies the committed seed corpus ``bench/corpus/`` into a working corpus
``build/fuzz/corpus/`` (new inputs land there, the repository stays small), and runs the
fuzzer for ``--seconds`` (default ``$FUZZ_SECONDS`` or 60) or ``--runs`` executions.
Prints a summary (executions, coverage, features, corpus size, crashes) and writes
``build/fuzz/fuzz.json``.  Exit status: 0 clean, 1 the fuzzer found a crash (the input is
in ``build/fuzz/crashes/``), 2 invalid options.

The input format and the asserted contract are documented in ``bench/c/fuzz_wmr.c``.
Inputs that once broke a contract stay in ``bench/corpus/`` as ``regress-*`` files (kept by
``--seed-corpus``, replayed with every run).
``--seed-corpus`` rewrites ``bench/corpus/`` (valid points of :mod:`codegen.sampling`
for every entry point, raw and scaled, plus NaN/Inf/denormal/huge/singular cases).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import pathlib
import re
import shutil
import struct
import subprocess
import sys

from . import common

CORPUS = common.ROOT / "bench" / "corpus"
OUT = common.ROOT / "build" / "fuzz"
SAN = ("-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all")
#: Order of the entry points in fuzz_wmr.c (selector = index; +8 for the float build;
#: ctrl_robust has its own selector, 0x10 / 0x12 for the float build; the tracking mode
#: and the limits 0x20 / 0x22).
FUNCTIONS = ("ctrl_paper", "ctrl_exact", "plant", "T", "Tinv", "body_vel", "ref_circle",
             "ref_lemniscate")
MAX_LEN = 640   # the tracking mode reads 74 values (592 bytes as doubles)


def clang():
    """clang executable (``$FUZZ_CC``, ``clang`` or ``clang-14``)."""
    for c in (os.environ.get("FUZZ_CC"), "clang", "clang-14"):
        if c and shutil.which(c):
            return c
    raise common.BenchError("clang not found (tools/sysdeps.sh installs clang and "
                            "libclang-rt-14-dev)")


#: Compile flags of every object: the fuzzer's coverage instrumentation and the sanitizers
#: (linked with SAN into the fuzz target, with the sanitizers alone into the replay tool).
OBJ_FLAGS = ("-std=c99", "-g", "-O1", "-fsanitize=fuzzer-no-link,address,undefined",
             "-fno-sanitize-recover=all")
#: Objects by the hash of what makes them (compiler, flags, source, headers): shared by the
#: fuzz target, the replay tool and builds against a modified copy of the generated C.
OBJ_CACHE = OUT / "obj"


def objects(sources, gdir=common.GENERATED, defines=()):
    """Compile ``sources`` (against the headers of ``gdir``) to objects, those not already
    in :data:`OBJ_CACHE`, in parallel; returns their paths in order."""
    import concurrent.futures as cf
    cc = clang()
    flags = (*OBJ_FLAGS, *defines)
    head = hashlib.sha256(" ".join((common.compiler_version(cc), *flags)).encode())
    for h in sorted([*pathlib.Path(gdir).glob("*.h"), *common.BENCH_C.glob("*.h")]):
        head.update(h.name.encode() + h.read_bytes())
    OBJ_CACHE.mkdir(parents=True, exist_ok=True)
    out, todo = [], []
    for src in map(pathlib.Path, sources):
        key = head.copy()
        key.update(src.name.encode() + src.read_bytes())
        obj = OBJ_CACHE / f"{src.stem}-{key.hexdigest()[:16]}.o"
        out.append(obj)
        if not obj.is_file():
            todo.append((src, obj))

    def compile_one(job):
        src, obj = job
        tmp = obj.with_suffix(f".tmp{os.getpid()}-{id(job)}")
        common.run([cc, *flags, f"-I{gdir}", "-c", src, "-o", tmp])
        os.replace(tmp, obj)
    with cf.ThreadPoolExecutor(max_workers=max(1, len(os.sched_getaffinity(0)))) as ex:
        list(ex.map(compile_one, todo))
    return out


def build(outdir=OUT, gdir=common.GENERATED):
    """Compile the fuzz target against the generated C of ``gdir``; returns its path."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    exe = outdir / "fuzz_wmr"
    objs = objects([common.BENCH_C / "fuzz_wmr.c", *sorted(pathlib.Path(gdir).glob("wmr_*.c"))],
                   gdir)
    common.run([clang(), *SAN, "-o", exe, *objs, "-lm"])
    return exe


def status_coverage(corpus_dir, outdir=OUT):
    """Replay a corpus (ASan+UBSan build, no libFuzzer) and count the status codes reached.

    Returns
    -------
    coverage : dict
        entry point -> list of 5 counts (status 0..4).
    steps : dict
        step function (``_garbage``: on a raw context image) -> list of 6 counts (0..5).
    """
    outdir = pathlib.Path(outdir)
    exe = outdir / "fuzz_wmr_replay"
    objs = (objects([common.BENCH_C / "fuzz_wmr.c"], defines=("-DFUZZ_REPLAY_MAIN",))
            + objects(common.generated_sources()))
    common.run([clang(), "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-o",
                exe, *objs, "-lm"])
    files = sorted(str(f) for f in pathlib.Path(corpus_dir).glob("*") if f.is_file())
    out = common.run([exe, *files]).stdout
    cov = {m.group(1): [int(v) for v in m.group(2).split()]
           for m in re.finditer(r"^status (\w+) ((?:\d+ ?){5})$", out, re.M)}
    steps = {m.group(1): [int(v) for v in m.group(2).split()]
             for m in re.finditer(r"^(?:stepstatus|posturestatus) (\w+) ((?:\d+ ?){6})$", out,
                                  re.M)}
    return cov, steps


def _encode(sel, values, dbl):
    fmt = "<%d%s" % (len(values), "d" if dbl else "f")
    return bytes([sel]) + struct.pack(fmt, *values)


def _encode_scaled(sel, values):
    q = [max(-32768, min(32767, int(round(v * 256)))) for v in values]
    return bytes([sel | 0x80]) + struct.pack("<%dh" % len(q), *q)


def seed_corpus(path=CORPUS):
    """Write the seed corpus (file name = sha1 of the content); returns the file count."""
    from codegen import sampling
    from derive.model import build_model
    model = build_model()
    path = pathlib.Path(path)
    path.mkdir(parents=True, exist_ok=True)
    for old in path.glob("seed-*"):
        old.unlink()
    blobs = []
    for i, name in enumerate(FUNCTIONS):
        spec = model.function(name)
        row = [float(v) for a in sampling.sample_inputs(spec, 1, 100 + i) for v in a[0]]
        blobs.append(_encode(i, row, True))
        blobs.append(_encode(i + 8, row, False))
        if name.startswith("ctrl"):
            blobs.append(_encode_scaled(i, row))
            blobs.append(_encode_scaled(i + 8, row))
            sing = list(row)
            sing[5 + 6] = sing[2]        # theta_r = theta
            sing[5 + 7] = 0.0            # theta_r' = 0  ->  D = 0
            blobs.append(_encode(i, sing, True))
            for bad, j in ((float("nan"), 0), (float("inf"), 9), (5e-324, 15), (1e308, 20),
                           (-0.0, 19)):
                r = list(row)
                r[j] = bad
                blobs.append(_encode(i, r, True))
    # init + step mode (selector bit 6, see fuzz_wmr.c)
    spec = model.function("ctrl_exact")
    ins = sampling.sample_inputs(spec, 1, 200)
    x, ref, p, k = ([float(v) for v in a[0]] for a in ins)
    for sel in range(8):
        dbl = not (sel & 2)
        blobs.append(_encode(0x40 | sel, p + k + x + ref, dbl))
        blobs.append(_encode_scaled(0x40 | sel, p + k + x + ref))
        blobs.append(_encode(0x40 | sel, [-p[0]] + p[1:] + k + x + ref, dbl))   # refused init
        blobs.append(_encode(0x40 | sel, p + k + [float("nan")] + x[1:] + ref, dbl))
        blobs.append(bytes([0x40 | 0x08 | sel]) + bytes(range(200)))          # garbage image
        blobs.append(bytes([0x40 | 0x08 | sel]) + bytes(200))                 # zeros: before init
        for pick in (0, 7, 45, 79):                                           # changed after init
            blobs.append(_encode(0x40 | 0x10 | sel, p + k + x + ref, dbl) + bytes([pick, 0, 0x40]))
    # posture mode (selector bits 6 and 5): p, k, goal, park, period, four states
    from derive import params as P
    pk = list(P.table1().as_tuple()) + list(P.table2("posture").as_tuple())
    goal = [1.0, -2.0, 0.7]
    park = [0.005, 0.015, 0.0087, 0.026, 0.5, 0.5, 1.0, 0.05, 20.0, 0.785]
    near = [1.001, -2.002, 0.701, 0.01, -0.01]
    far = [-1.0, 1.0, 2.0, 0.0, 0.0]
    side = [1.0 - 2.0 * math.sin(0.7), -2.0 + 2.0 * math.cos(0.7), 0.7, 0.0, 0.0]   # turns first
    for sel in (0x00, 0x02, 0x04, 0x06):
        dbl = not (sel & 2)
        body = pk + goal + park + [1e-3] + far + near + near + far
        blobs.append(_encode(0x60 | sel, body, dbl))
        blobs.append(_encode(0x60 | sel, pk + goal + park + [1e-3] + side * 4, dbl))
        blobs.append(_encode_scaled(0x60 | sel, body))
        bad = pk + goal + [0.02, 0.01] + park[2:] + [-1.0] + near + [float("nan")] + far[1:] \
            + near + far
        blobs.append(_encode(0x60 | sel, bad, dbl))                              # bad setters, NaN
        blobs.append(bytes([0x60 | 0x08 | sel]) + bytes(range(64)))              # garbage state
        blobs.append(bytes([0x60 | 0x08 | sel]) + bytes(200))                    # zeros: before init
        for which, field in ((1, 0), (1, 3), (0, 0), (0, 3), (0, 12)):        # changed after init
            blobs.append(_encode(0x60 | 0x10 | sel, body, dbl)
                         + bytes([which, field, 1, 0, 0x08]))
    # robust variant (selector bit 4, bits 5, 6 clear): x, ref, p, k, g, cs, lim
    spec = model.function("ctrl_robust")
    names = [q.name for q in spec.inputs]
    row = [float(v) for a in sampling.sample_inputs(spec, 1, 300) for v in a[0]]
    off = {n: sum(q.size for q in spec.inputs[:j]) for j, n in enumerate(names)}
    lim, cs = off["lim"], off["cs"]
    sing = list(row)
    sing[off["ref"] + 6] = sing[2]                   # theta_r = theta
    sing[off["ref"] + 7] = 0.0                       # theta_r' = 0, chi1 = 0  ->  D = 0
    sing[cs] = 0.0
    limited = list(row)
    limited[lim] = 1e-3                              # a limit the law exceeds
    for sel in (0x10, 0x12):
        dbl = not (sel & 2)
        blobs.append(_encode(sel, row, dbl))
        blobs.append(_encode_scaled(sel, row))
        blobs.append(_encode(sel, sing, dbl))
        blobs.append(_encode(sel, limited, dbl))
        for j, bad in ((lim, float("inf")), (lim + 2, float("inf")), (lim, -float("inf")),
                       (lim + 4, 2.0), (cs, float("nan")), (cs + 3, 0.0), (off["g"] + 2, 0.0),
                       (0, 1e308 if dbl else 3e38), (off["p"], 5e-324 if dbl else 1e-45)):
            r = list(row)
            r[j] = bad
            blobs.append(_encode(sel, r, dbl))
    # tracking mode and limits (selector bit 5, bits 4, 6 clear): p, k, tau_max, tau_stall,
    # omega_free, h, four (x, ref) samples
    spec = model.function("ctrl_exact")
    xs = [[float(v) for v in a[0]] for a in sampling.sample_inputs(spec, 4, 400)[:2]]
    samples = []
    for j in range(4):
        ins = sampling.sample_inputs(spec, 1, 410 + j)
        samples += [float(v) for v in ins[0][0]] + [float(v) for v in ins[1][0]]
    pkt = list(P.table1().as_tuple()) + list(P.table2("tracking").as_tuple())
    del xs
    for sel in (0x20, 0x22, 0x24, 0x26, 0x2C, 0x2E):
        dbl = not (sel & 2)
        blobs.append(_encode(sel, pkt + [0.5, 0.0, 0.0, 1e-3] + samples, dbl))
        blobs.append(_encode(sel, pkt + [0.06, 1.4, 5.97, 1e-3] + samples, dbl))
        blobs.append(_encode(sel, pkt + [float("inf"), 1.4, 5.97, 1e-3] + samples, dbl))
        blobs.append(_encode(sel, pkt + [-1.0, 1.0, 0.0, 0.0] + samples, dbl))      # bad setters
        blobs.append(_encode(sel, pkt + [0.5, 0.0, 0.0, 1e-3] + [float("nan")] + samples[1:],
                             dbl))
        blobs.append(_encode_scaled(sel, pkt + [0.5, 1.0, 6.0, 0.01] + samples))
    for b in blobs:
        (path / f"seed-{hashlib.sha1(b).hexdigest()[:16]}").write_bytes(b)
    return len(blobs)


def run(seconds=None, runs=None, outdir=OUT, corpus=CORPUS, jobs=1, quiet=False):
    """Run the fuzzer; returns (exit status, stats dict)."""
    outdir = pathlib.Path(outdir)
    exe = build(outdir)
    work = outdir / "corpus"
    crashes = outdir / "crashes"
    work.mkdir(parents=True, exist_ok=True)
    crashes.mkdir(parents=True, exist_ok=True)
    for f in pathlib.Path(corpus).glob("*"):
        if f.is_file():
            shutil.copy2(f, work / f.name)
    n_seed = len([f for f in pathlib.Path(corpus).glob("*") if f.is_file()])
    cmd = [str(exe), f"-max_len={MAX_LEN}", "-print_final_stats=1",
           f"-artifact_prefix={crashes}/", str(work)]
    if runs is not None:
        cmd.insert(1, f"-runs={int(runs)}")
    else:
        cmd.insert(1, f"-max_total_time={int(seconds)}")
    p = subprocess.run(cmd, capture_output=True, text=True)
    log = p.stderr
    (outdir / "fuzz.log").write_text(log)
    stats = {"command": " ".join(cmd), "exit": p.returncode, "seed_files": n_seed,
             "sanitizers": " ".join(SAN), "compiler": common.compiler_version(clang())}
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    stats["executions"] = int(m.group(1)) if m else None
    m = re.search(r"stat::average_exec_per_sec:\s*(\d+)", log)
    stats["exec_per_sec"] = int(m.group(1)) if m else None
    covs = re.findall(r"cov: (\d+) ft: (\d+)(?: corp: (\d+)/)?", log)
    if covs:
        stats["coverage_edges"], stats["features"] = int(covs[-1][0]), int(covs[-1][1])
        stats["corpus_files"] = int(covs[-1][2]) if covs[-1][2] else None
    stats["crashes"] = sorted(f.name for f in crashes.glob("*") if f.is_file())
    stats["crash_report"] = ("\n".join(l for l in log.splitlines()
                                       if "fuzz_wmr:" in l or "ERROR" in l or "runtime error" in l)
                             if p.returncode else "")
    if p.returncode == 0:
        stats["status_coverage"], stats["step_status_coverage"] = status_coverage(work, outdir)
        stats["entry_points_reaching_all_their_codes"] = sum(
            all(c[s] > 0 for s in _codes(n)) for n, c in stats["status_coverage"].items())
    (outdir / "fuzz.json").write_text(json.dumps(stats, indent=2) + "\n")
    if not quiet:
        print(f"fuzz: {stats['executions']} executions ({stats['exec_per_sec']}/s), "
              f"coverage {stats.get('coverage_edges')} edges, {stats.get('features')} features, "
              f"corpus {stats.get('corpus_files')} files (seed {n_seed}), "
              f"crashes {len(stats['crashes'])}, exit {p.returncode}")
        if "status_coverage" in stats:
            print(f"fuzz: status codes reached by the corpus (0 OK, 1 non-finite input, "
                  f"2 singular, 3 non-finite output, 4 bad parameter); all documented codes "
                  f"reached by {stats['entry_points_reaching_all_their_codes']}/"
                  f"{len(stats['status_coverage'])} entry points")
            for n, c in stats["status_coverage"].items():
                print(f"  {n:22s} " + " ".join(f"{v:5d}" for v in c))
            print("fuzz: init + step (status 0..5, 5 = bad context; _garbage: raw context "
                  "images)")
            for n, c in stats.get("step_status_coverage", {}).items():
                print(f"  {n:30s} " + " ".join(f"{v:5d}" for v in c))
        if p.returncode:
            print(stats["crash_report"], file=sys.stderr)
            print(f"fuzz: crashing inputs in {crashes}", file=sys.stderr)
    return (0 if p.returncode == 0 else 1), stats


def _codes(name):
    """The status codes an entry point documents (wmr.h)."""
    if "ctrl" in name:
        return (0, 1, 2, 3, 4)
    if "ref_" in name:
        return (0, 1, 3)
    return (0, 1, 3, 4)


def _positive_int(name):
    def conv(v):
        try:
            f = float(v)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a positive integer, got {v!r}")
        if not (f == f and f >= 1 and f == int(f)):
            raise argparse.ArgumentTypeError(f"{name} must be a positive integer, got {v!r}")
        return int(f)
    return conv


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bench.fuzz", description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--seconds", type=_positive_int("--seconds"), default=None,
                   help="fuzzing time (default $FUZZ_SECONDS or 60)")
    g.add_argument("--runs", type=_positive_int("--runs"), default=None,
                   help="number of executions instead of a time bound")
    ap.add_argument("--seed-corpus", action="store_true", help="rewrite bench/corpus/ and exit")
    args = ap.parse_args(argv)
    if args.seed_corpus:
        print(f"fuzz: wrote {seed_corpus()} seed files into {CORPUS}")
        return 0
    seconds = args.seconds
    if seconds is None and args.runs is None:
        env = os.environ.get("FUZZ_SECONDS", "60")
        try:
            seconds = _positive_int("FUZZ_SECONDS")(env)
        except argparse.ArgumentTypeError as exc:
            print(f"python -m bench.fuzz: error: {exc}", file=sys.stderr)
            return 2
    try:
        rc, _ = run(seconds=seconds, runs=args.runs)
    except common.BenchError as exc:
        print(f"fuzz: error: {exc}", file=sys.stderr)
        return 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
