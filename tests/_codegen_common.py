"""Shared helpers of the codegen tests (not a test module)."""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from derive.model import build_model

N_POINTS = 1000
REL_DOUBLE = 1e-12


@functools.lru_cache(maxsize=None)
def model():
    return build_model()


def spec_names():
    return [f.name for f in model().functions]


@functools.lru_cache(maxsize=None)
def lambdified(name):
    """SymPy outputs of one function as numpy callables (dummify: the symbol named "I")."""
    spec = model().function(name)
    syms = [s for p in spec.inputs for s in p.entries]
    return [sp.lambdify(syms, list(p.entries), modules="numpy", dummify=True)
            for p in spec.outputs]


def sympy_eval(name, inputs):
    """Evaluate the SymPy outputs on rows; one ``(n, size)`` array per output port."""
    cols = [a[:, i] for a in inputs for i in range(a.shape[1])]
    n = inputs[0].shape[0]
    out = []
    for f in lambdified(name):
        vals = f(*cols)
        out.append(np.column_stack([np.broadcast_to(np.asarray(v, dtype=float), (n,))
                                    for v in vals]))
    return out
