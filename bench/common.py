"""Paths, compiler flags and small helpers shared by the benchmark modules."""
from __future__ import annotations

import os
import pathlib
import platform
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated_c"
BENCH_C = ROOT / "bench" / "c"
BUILD = ROOT / "build" / "bench"
SWEEP_OUT = ROOT / "build" / "sweep"
FIGURES = ROOT / "docs" / "figures"
DOC = ROOT / "docs" / "benchmarks.md"

#: Flags of every host timing build (the generated C, reference (a), reference (b), driver):
#: portable -O2 (no -march=native), strict C99, no FP contraction (so that the three
#: implementations evaluate the same operations).
HOST_CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off")


class BenchError(RuntimeError):
    """A build or measurement step failed."""


class UsageError(ValueError):
    """Invalid command-line option (reported with exit status 2)."""


def run(cmd, **kw):
    """``subprocess.run`` with ``check``; raises :class:`BenchError` with stderr on failure."""
    cmd = [str(c) for c in cmd]
    res = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if res.returncode != 0:
        raise BenchError(f"command failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr[-4000:]}")
    return res


def cc():
    """Host C compiler (``$CC`` or ``cc``)."""
    return os.environ.get("CC", "cc")


def compiler_version(compiler):
    """First line of ``compiler --version``."""
    try:
        return subprocess.run([compiler, "--version"], capture_output=True,
                              text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "?"


def host_cpu():
    """Host CPU model name from ``/proc/cpuinfo`` and the number of CPUs."""
    info = {}
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if ":" in line:
                k, v = (a.strip() for a in line.split(":", 1))
                if k and k not in info:
                    info[k] = v
    except OSError:
        pass
    name = info.get("model name", platform.processor() or "?")
    detail = ", ".join(f"{k} {info[k]}" for k in ("cpu family", "model", "stepping", "cpu MHz",
                                                  "cache size") if k in info)
    flags = set(info.get("flags", "").split())
    isa = " ".join(f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flags)
    return {"model": name, "detail": detail, "isa": isa, "cpus": os.cpu_count(),
            "machine": platform.machine()}


def generated_sources(precision=None):
    """Library sources of ``generated_c/`` (``precision`` 'double', 'float' or None = all)."""
    srcs = sorted(GENERATED.glob("wmr_*.c"))
    if precision == "float":
        srcs = [s for s in srcs if s.stem.endswith("_f")]
    elif precision == "double":
        srcs = [s for s in srcs if not s.stem.endswith("_f")]
    return srcs


def have(tool):
    """Whether an executable is on PATH."""
    return shutil.which(tool) is not None


class Progress:
    """A hand-written progress bar on stderr (only drawn when stderr is a terminal).

    Parameters
    ----------
    total : int
    label : str
    """

    def __init__(self, total, label):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self.tty = sys.stderr.isatty()
        self._last = -1

    def step(self, n=1):
        self.done += n
        pct = int(100 * self.done / self.total)
        if self.tty and pct != self._last:
            self._last = pct
            fill = pct * 30 // 100
            sys.stderr.write(f"\r{self.label:24s} [{'#' * fill}{'.' * (30 - fill)}] "
                             f"{self.done}/{self.total}")
            sys.stderr.flush()

    def close(self):
        if self.tty:
            sys.stderr.write("\n")
        else:
            sys.stderr.write(f"{self.label}: {self.done}/{self.total} done\n")
        sys.stderr.flush()
