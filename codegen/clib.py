"""Load the generated C as a host shared library and call it through :mod:`ctypes`.

Used by the round-trip tests and by :mod:`codegen.mcu` (golden vectors of the float build
on the host).  The entry points are called with the documented plain-array signature of
``generated_c/wmr.h``; nothing here knows a formula.
"""
from __future__ import annotations

import ctypes
import pathlib
import subprocess

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated_c"
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror", "-pedantic")


#: Built libraries by content: ``build/cache/clib/libwmr-<hash>.so``
CACHE = ROOT / "build" / "cache" / "clib"


def build_shared(outdir, srcdir=GENERATED, cc="cc", extra=()):
    """Compile every ``*.c`` of ``srcdir`` into ``outdir/libwmr.so``; returns its path.

    The library is compiled once per content: it is kept in :data:`CACHE` under the hash
    of the compiler (its name and ``--version``), the flags, and the names and text of
    every source and header of ``srcdir``, and ``outdir/libwmr.so`` is a copy of it (the
    round-trip tests of several files, and their processes, load the same build).
    """
    import hashlib
    import os
    import shutil
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lib = outdir / "libwmr.so"
    srcdir = pathlib.Path(srcdir)
    srcs = sorted(srcdir.glob("*.c"))
    ver = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    h = hashlib.sha256("\0".join((cc, ver, *CFLAGS, *extra)).encode())
    for f in [*srcs, *sorted(srcdir.rglob("*.h"))]:
        h.update(f.relative_to(srcdir).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    cached = CACHE / f"libwmr-{h.hexdigest()[:20]}.so"
    if not cached.is_file():
        CACHE.mkdir(parents=True, exist_ok=True)
        tmp = cached.with_name(f"{cached.name}.{os.getpid()}.tmp")
        subprocess.run([cc, *CFLAGS, *extra, "-shared", "-o", str(tmp), *map(str, srcs), "-lm"],
                       check=True)
        os.replace(tmp, cached)
    tmp = lib.with_name(f"{lib.name}.{os.getpid()}.tmp")
    shutil.copyfile(cached, tmp)
    os.replace(tmp, lib)                # a new file: a loaded one under that name stays as is
    return lib


class WMRLib:
    """ctypes view of a built ``libwmr.so``.

    Parameters
    ----------
    path : path-like
        The shared library.
    specs : iterable of derive.model.FunctionSpec
        The functions it exports (their port sizes fix the array lengths).
    """

    def __init__(self, path, specs):
        self.lib = ctypes.CDLL(str(path))
        self.specs = {s.name: s for s in specs}

    def call(self, name, inputs, real="double"):
        """Evaluate ``wmr_<name>`` (or ``wmr_<name>_f``) row by row.

        Parameters
        ----------
        name : str
        inputs : list of ndarray, shape (n, size) each
        real : {"double", "float"}

        Returns
        -------
        status : ndarray of int, shape (n,)
        outputs : list of ndarray, shape (n, size), float64
        """
        spec = self.specs[name]
        ctype = ctypes.c_double if real == "double" else ctypes.c_float
        dtype = np.float64 if real == "double" else np.float32
        fn = getattr(self.lib, f"wmr_{name}" + ("" if real == "double" else "_f"))
        fn.restype = ctypes.c_int
        fn.argtypes = [ctypes.POINTER(ctype)] * (len(spec.inputs) + len(spec.outputs))
        n = inputs[0].shape[0]
        ins = [np.ascontiguousarray(a, dtype=dtype) for a in inputs]
        outs = [np.zeros((n, p.size), dtype=dtype) for p in spec.outputs]
        status = np.zeros(n, dtype=int)
        for i in range(n):
            ptrs = [a[i].ctypes.data_as(ctypes.POINTER(ctype)) for a in ins]
            ptrs += [o[i].ctypes.data_as(ctypes.POINTER(ctype)) for o in outs]
            status[i] = fn(*ptrs)
        return status, [o.astype(np.float64) for o in outs]
