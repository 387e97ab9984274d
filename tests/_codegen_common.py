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


def sincos_of(name, tmpdir):
    """The double build's sin/cos routine (codegen/c/sincos.c.in) of controller ``name`` as
    shipped, reached by building its file with ``-Dstatic=``: a function (a, b) -> [sin a,
    cos a, sin b, cos b] and the loaded library (for errno)."""
    import ctypes
    import pathlib
    import subprocess
    root = pathlib.Path(__file__).resolve().parents[1]
    so = pathlib.Path(tmpdir) / f"static_{name}.so"
    if not so.exists():
        subprocess.run(["gcc", "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared",
                        "-Dstatic=", f"-I{root / 'generated_c'}", "-o", str(so),
                        str(root / "generated_c" / f"wmr_{name}.c"), "-lm"], check=True)
    fn = getattr(ctypes.CDLL(str(so), use_errno=True), f"wmr_{name}_sincos")
    fn.argtypes = [ctypes.POINTER(ctypes.c_double)] * 2

    def call(a, b):
        ang, out = (ctypes.c_double * 2)(a, b), (ctypes.c_double * 4)()
        fn(ang, out)
        return list(out)
    return call


def c_carry_reference(name, inputs, tmpdir):
    """The law of controller ``name`` evaluated by CasADi on the carry the double C entry
    point computes (its sin/cos routine, codegen/c/sincos.c.in, exposed by building its file
    with ``-Dstatic=``) and on theta_r in the representation it picks: the generated C
    without its own sines and cosines, for comparisons where an ulp of a sine is amplified
    far beyond the tolerance (near-singular points)."""
    import numpy as np

    from codegen.registry import cfunction
    from derive import symbols as S
    sincos = sincos_of(name, tmpdir)
    x, ref = (np.array(a, dtype=float) for a in inputs[:2])
    ith, ithr = S.STATE.index(S.theta), S.REF.index(S.thr)
    two_pi = 6.283185307179586
    e = x[:, ith] - ref[:, ithr]
    thr = ref[:, ithr].copy()
    wrap = ~((e > -3.141592653589793) & (e <= 3.141592653589793))
    thr[wrap] += two_pi * np.ceil(e[wrap] / two_pi - 0.5)
    carry = np.array([sincos(x[i, ith], thr[i]) for i in range(len(x))]).reshape(len(x), 4)
    refw = ref.copy()
    refw[:, ithr] = thr
    return sampling.casadi_eval(cfunction(build_model().function(name)).law,
                                [x, refw, *inputs[2:], carry])
