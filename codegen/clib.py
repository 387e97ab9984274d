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


def build_shared(outdir, srcdir=GENERATED, cc="cc", extra=()):
    """Compile every ``*.c`` of ``srcdir`` into ``outdir/libwmr.so``; returns its path."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lib = outdir / "libwmr.so"
    srcs = sorted(str(p) for p in pathlib.Path(srcdir).glob("*.c"))
    subprocess.run([cc, *CFLAGS, *extra, "-shared", "-o", str(lib), *srcs, "-lm"], check=True)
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
