"""Shared helpers of the codegen round-trip tests (test_codegen_c.py, test_codegen_sx.py)."""
from codegen import sampling
from derive.model import build_model

N_POINTS = 1000      # random valid points per function
REL_DOUBLE = 1e-12   # relative tolerance of the double comparisons


def model():
    return build_model()


def spec_names():
    """Functions with the plain-array signature (the posture and tracking modes have a
    context API)."""
    return [f.name for f in build_model().functions if f.kind not in ("posture", "track")]


def sympy_eval(name, inputs):
    return sampling.sympy_eval(build_model().function(name), inputs)
