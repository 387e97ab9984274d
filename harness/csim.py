"""Build and run the C closed-loop simulator ``harness/c/wmr_sim.c``.

The simulator links the generated controller and plant of ``generated_c/`` (override
with the environment variable ``WMR_GENERATED_C``); the binary lives in
``build/harness/`` and is rebuilt when any source changes (content hash in its name).
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import pathlib
import shutil
import threading
import subprocess

import numpy as np

from .scenarios import Scenario, check

ROOT = pathlib.Path(__file__).resolve().parent.parent
SIM_SOURCE = ROOT / "harness" / "c" / "wmr_sim.c"
#: the closed loop of one case, shared by the simulator and the batch driver
LOOP_SOURCE = ROOT / "harness" / "c" / "wmr_loop.c"
#: the robot on MuJoCo (the loop's second plant)
MJ_SOURCE = ROOT / "harness" / "c" / "wmr_mj.c"
#: the loop's sources by role: the loop, a case's validation, the controllers, the actuators
#: of the derived plant, the MuJoCo plant
LOOP_SOURCES = (LOOP_SOURCE, *(ROOT / "harness" / "c" / f for f in
                               ("wmr_case.c", "wmr_control.c", "wmr_actuate.c")), MJ_SOURCE)
#: the simulator's number format (the text of "%.17g", without glibc's multi-precision
#: conversion)
FMT_SOURCE = ROOT / "harness" / "c" / "wmr_fmt.c"
SIM_SOURCES = (SIM_SOURCE, FMT_SOURCE, *LOOP_SOURCES)
BUILD = ROOT / "build" / "harness"
def _host_isa():
    """``-mavx2`` when this machine has AVX2 (the loop's lane kernels then run 4 cases per
    instruction instead of 2; the build is for the machine that runs it)."""
    try:
        flags = pathlib.Path("/proc/cpuinfo").read_text().split()
    except OSError:
        return ()
    return ("-mavx2",) if "avx2" in flags else ()


#: the loop's lane kernels vectorise with -fopenmp-simd; sin/cos stay separate SIMD calls
#: (glibc libmvec) instead of a fused scalar sincos
LOOP_FLAGS = ("-fopenmp-simd", "-fno-builtin-sin", "-fno-builtin-cos", *_host_isa())
CFLAGS = ("-std=c99", "-O3", "-ffp-contract=off", "-Wall", "-Wextra", *LOOP_FLAGS)


class BuildError(RuntimeError):
    """The generated C is missing or the simulator does not compile."""


@functools.lru_cache(maxsize=None)
def mujoco_dir():
    """The ``mujoco`` package's folder: its wheel ships ``libmujoco`` and the C headers."""
    import importlib.util
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("the mujoco package (pinned in requirements.txt) is not installed: "
                         "run `make venv`")
    return pathlib.Path(list(spec.submodule_search_locations)[0])


@functools.lru_cache(maxsize=None)
def mujoco_flags():
    """Include and link flags for MuJoCo's C API from the installed wheel."""
    d = mujoco_dir()
    libs = sorted(d.glob("libmujoco.so*"))
    if not libs or not (d / "include" / "mujoco" / "mujoco.h").is_file():
        raise BuildError(f"{d} has no libmujoco / include/mujoco/mujoco.h")
    return ("-isystem", str(d / "include")), (str(libs[0]), f"-Wl,-rpath,{d}", "-lpthread")


LIBS = ("-lmvec", "-lm", *mujoco_flags()[1])


class SimulationError(RuntimeError):
    """The simulator refused the scenario or failed."""


def generated_dir():
    """Directory of the generated C (``WMR_GENERATED_C`` or ``generated_c/``)."""
    return pathlib.Path(os.environ.get("WMR_GENERATED_C", ROOT / "generated_c")).resolve()


def headers(gdir):
    """The generated headers the loop includes (the library's and the lane kernels)."""
    return [*sorted(gdir.glob("*.h")), *sorted((gdir / "sim").glob("*.h"))]


def includes(gdir):
    """Include flags of the loop's build: the library, its lane kernels, harness/c."""
    return [f"-I{gdir}", f"-I{gdir / 'sim'}", f"-I{SIM_SOURCE.parent}", *mujoco_flags()[0]]


#: One compilation at a time in a process (the sim and report run cases in threads).
BUILD_LOCK = threading.Lock()


#: Flags of the object files the simulator and the batch library share (position
#: independent for the library; the same code in both, so their results are the same).
OBJ_FLAGS = (*CFLAGS, "-fPIC")


def objects(sources, cc, gdir):
    """Object files of ``sources`` compiled with :data:`OBJ_FLAGS` and the loop's includes,
    in parallel (one compiler per CPU) and kept in ``build/harness/obj`` by the hash of the
    compiler, the flags, the source and every header it may include: the simulator and the
    batch library compile the generated C once between them.  An object is kept only when
    its source and the headers still hash the same after its compilation (codegen may
    rewrite generated_c/ beside a build); otherwise it is compiled again."""
    import concurrent.futures as cf
    inc = includes(gdir)

    def base_hash():
        base = hashlib.sha256(" ".join((cc, *OBJ_FLAGS, *inc)).encode())
        for p in [*sorted(SIM_SOURCE.parent.glob("*.h")), *headers(gdir)]:
            base.update(p.name.encode())
            base.update(p.read_bytes())
        return base

    def src_hash(base, src):
        h = base.copy()
        h.update(src.name.encode())
        h.update(src.read_bytes())
        return h.hexdigest()[:16]
    (BUILD / "obj").mkdir(parents=True, exist_ok=True)

    def one(src):
        for _ in range(3):
            key = src_hash(base_hash(), src)
            obj = BUILD / "obj" / f"{src.stem}-{key}.o"
            if obj.is_file():
                return obj
            tmp = obj.with_suffix(f".tmp{os.getpid()}-{threading.get_ident()}")
            cmd = [cc, *OBJ_FLAGS, *inc, "-c", str(src), "-o", str(tmp)]
            res = subprocess.run(cmd, capture_output=True, text=True)
            if res.returncode != 0:
                tmp.unlink(missing_ok=True)
                raise BuildError(f"compiling {src.name} failed:\n" + " ".join(cmd) + "\n"
                                 + res.stderr)
            if src_hash(base_hash(), src) == key:
                os.replace(tmp, obj)
                return obj
            tmp.unlink(missing_ok=True)     # changed while compiling: not this content's object
        raise BuildError(f"{src} or a header kept changing while it was compiled")
    with cf.ThreadPoolExecutor(max_workers=len(os.sched_getaffinity(0))) as ex:
        return list(ex.map(one, sources))


def build(cc=None):
    """Compile the simulator against the generated C; return the binary's path.

    Parameters
    ----------
    cc : str, optional
        C compiler (default ``$CC`` or ``cc``).
    """
    with BUILD_LOCK:
        return _build(cc)


def link_cached(stem, suffix, own_sources, link_flags, cc, gdir, what):
    """``build/harness/<stem>-<hash><suffix>``: the generated C of ``gdir`` and
    ``own_sources`` compiled (:func:`objects`) and linked with ``link_flags``, named by the
    hash of every source, header and flag; kept only when nothing changed while it was made
    (else made again)."""
    sources = sorted(gdir.glob("*.c"))
    if not sources:
        raise BuildError(f"no generated C sources in {gdir}")

    def digest():
        h = hashlib.sha256()
        for p in [*own_sources, *sorted(SIM_SOURCE.parent.glob("*.h")), *headers(gdir),
                  *sources]:
            h.update(p.name.encode())
            h.update(p.read_bytes())
        h.update(" ".join((cc, *OBJ_FLAGS, *includes(gdir), *LIBS, *link_flags)).encode())
        return h.hexdigest()[:12]
    BUILD.mkdir(parents=True, exist_ok=True)
    for _ in range(3):
        key = digest()
        out = BUILD / f"{stem}-{key}{suffix}"
        if out.is_file():
            return out
        tmp = out.with_name(f"{out.name}.tmp{os.getpid()}-{threading.get_ident()}")
        cmd = [cc, *link_flags, *map(str, objects([*sources, *own_sources], cc, gdir)), *LIBS,
               "-o", str(tmp)]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise BuildError(f"linking {what} failed:\n" + " ".join(cmd) + "\n" + res.stderr)
        if digest() == key:             # the sources did not change during the build
            os.replace(tmp, out)
            return out
        tmp.unlink(missing_ok=True)
    raise BuildError(f"the sources of {what} kept changing while it was built")


def _build(cc):
    gdir = generated_dir()
    header = gdir / "wmr.h"
    if not header.is_file():
        raise BuildError(f"{header} not found: run `make codegen` first (the harness links the "
                         f"generated controller and plant)")
    cc = cc or os.environ.get("CC", "cc")
    exe = link_cached("wmr_sim", "", SIM_SOURCES, (), cc, gdir, "the simulator")
    link = BUILD / "wmr_sim"
    try:
        if link.is_symlink() or link.exists():
            link.unlink()
        shutil.copy2(exe, link)
    except OSError:
        pass
    return exe


def write_scenario_file(sc: Scenario, path, csv_path):
    """Write the ``key=value`` file the C simulator reads."""
    path = pathlib.Path(path)
    path.write_text("\n".join(sc.to_lines(csv_path)) + "\n")
    return path


def run(sc: Scenario, out_csv, force=False, exe=None, validate=True):
    """Validate ``sc`` (unless ``validate=False``), run it in C, return the meta dict.

    Parameters
    ----------
    sc : Scenario
    out_csv : path-like
        CSV to write; the scenario file and ``<csv>.meta.json`` go next to it.
    force : bool
        Run even if :func:`harness.scenarios.problems` finds problems (marks the run).

    Returns
    -------
    dict
        The simulator's meta data (``diverged``, ``worst_status``, ``forced``, ...) plus
        ``csv`` and ``scenario_file``.
    """
    if validate:
        sc = check(sc, force=force)
    exe = exe or build()
    out_csv = pathlib.Path(out_csv)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    scn = write_scenario_file(sc, out_csv.with_suffix(".scn"), out_csv.name)
    res = subprocess.run([str(exe), scn.name], capture_output=True, text=True, cwd=out_csv.parent)
    if res.returncode not in (0, 3):
        raise SimulationError(f"wmr_sim failed ({res.returncode}) on {scn}:\n{res.stderr}")
    meta = json.loads(pathlib.Path(str(out_csv) + ".meta.json").read_text())
    meta["csv"] = str(out_csv)
    meta["scenario_file"] = str(scn)
    return meta


def load_csv(path):
    """The simulator's CSV as a dict of column name -> numpy array (float64).

    Parsed by pyarrow's CSV reader (correctly rounded, as ``numpy.loadtxt``, and about ten
    times faster: the 68 runs of ``make sim`` load in 0.4 s instead of 4.4 s).
    """
    import pyarrow as pa
    from pyarrow import csv as pacsv
    path = pathlib.Path(path)
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    tab = pacsv.read_csv(path, convert_options=pacsv.ConvertOptions(
        column_types={name: pa.float64() for name in header}))
    return {name: tab.column(name).to_numpy() for name in header}
