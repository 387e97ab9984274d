"""The benchmark's references compute the same law as the generated controller:
(b) the hand-written (57)/(58) against wmr_ctrl_paper(_f), (a) the SymPy-cse print against
both generated variants, and the mismatch driver against the harness at zero mismatch."""
import ctypes

import numpy as np
import pytest

from bench import common, refgen
from codegen import sampling
from derive.model import build_model

N = 300


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    d = tmp_path_factory.mktemp("benchref")
    csrc, _ = refgen.generate(d)
    hf = d / "hand_f.o"
    common.run([common.cc(), *common.HOST_CFLAGS, "-fPIC", "-DHAND_FLOAT", "-c",
                common.BENCH_C / "ref_hand.c", "-o", hf])
    so = d / "libref.so"
    common.run([common.cc(), *common.HOST_CFLAGS, "-fPIC", "-shared", f"-I{common.GENERATED}",
                f"-I{d}", "-o", so, common.BENCH_C / "ref_hand.c", hf, csrc,
                *common.generated_sources(), "-lm"])
    return ctypes.CDLL(str(so))


def _call(fn, rows, ctype, nout):
    outs = [np.zeros(n, dtype=np.float64 if ctype is ctypes.c_double else np.float32)
            for n in nout]
    ptr = ctypes.POINTER(ctype)
    st = fn(*[r.ctypes.data_as(ptr) for r in rows], *[o.ctypes.data_as(ptr) for o in outs])
    return st, outs


def _rows(spec, seed, dtype=np.float64):
    ins = sampling.sample_inputs(spec, N, seed)
    return [[np.ascontiguousarray(a[i], dtype=dtype) for a in ins] for i in range(N)]


def test_hand_written_matches_generated_paper_double(lib):
    spec = build_model().function("ctrl_paper")
    worst = 0.0
    for rows in _rows(spec, 11):
        st, (tau, _diag) = _call(lib.wmr_ctrl_paper, rows, ctypes.c_double, (2, 7))
        assert st == 0
        _, (hand,) = _call(lib.hand_ctrl_paper, rows, ctypes.c_double, (2,))
        worst = max(worst, np.abs(hand - tau).max() / np.abs(tau).max())
    assert worst < 1e-10, worst


def test_hand_written_matches_generated_paper_float(lib):
    spec = build_model().function("ctrl_paper")
    worst = 0.0
    for rows in _rows(spec, 12, np.float32):
        st, (tau, _diag) = _call(lib.wmr_ctrl_paper_f, rows, ctypes.c_float, (2, 7))
        assert st == 0
        _, (hand,) = _call(lib.hand_ctrl_paper_f, rows, ctypes.c_float, (2,))
        worst = max(worst, float(np.abs(hand - tau).max() / np.abs(tau).max()))
    assert worst < 1e-3, worst


def test_hand_written_is_not_the_exact_variant(lib):
    """Sanity: the check above can fail -- the exact variant differs from (57)/(58)."""
    spec = build_model().function("ctrl_exact")
    worst = 0.0
    for rows in _rows(spec, 13)[:50]:
        _, (tau, _d) = _call(lib.wmr_ctrl_exact, rows, ctypes.c_double, (2, 7))
        _, (hand,) = _call(lib.hand_ctrl_paper, rows, ctypes.c_double, (2,))
        worst = max(worst, np.abs(hand - tau).max() / np.abs(tau).max())
    assert worst > 1e-3


@pytest.mark.parametrize("name", refgen.FUNCTIONS)
def test_sympy_reference_matches_generated(lib, name):
    spec = build_model().function(name)
    worst = 0.0
    for rows in _rows(spec, 14)[:150]:
        st, (tau, diag) = _call(getattr(lib, f"wmr_{name}"), rows, ctypes.c_double, (2, 7))
        assert st == 0
        _, (t2, d2) = _call(getattr(lib, f"ref_sympy_{name}"), rows, ctypes.c_double, (2, 7))
        worst = max(worst, np.abs(t2 - tau).max() / np.abs(tau).max(),
                    np.abs(d2 - diag).max() / np.abs(diag).max())
    assert worst < 1e-10, worst


def test_sympy_reference_source_is_generated_not_committed():
    assert not list((common.ROOT / "bench").rglob("ref_sympy*"))
    proto, src, ntemp = refgen.function_source(build_model().function("ctrl_paper"), "float")
    assert "sinf(" in src and " sin(" not in src and ntemp > 0
    assert "const float p_3 = p[3];" in src      # the inertia symbol I is renamed


@pytest.mark.parametrize("variant", ("paper", "exact"))
def test_direct_casadi_construction_matches_the_derivation(variant):
    """Reference (c), the hand-built CasADi graph of bench/direct.py, is the derived law."""
    from bench import direct
    spec = build_model().function(f"ctrl_{variant}")
    ins = sampling.sample_inputs(spec, 1000, 13)
    want = sampling.sympy_eval(spec, ins)
    tau, den = sampling.casadi_eval(direct.function(variant), ins)
    assert sampling.rel_error(tau, want[0]).max() < 1e-12
    np.testing.assert_allclose(den[:, 0], want[1][:, 0], rtol=1e-12)
