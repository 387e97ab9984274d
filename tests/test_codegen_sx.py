"""SymPy vs CasADi SX: the conversion of :mod:`codegen.sx` and the CSE'd functions the C is
generated from agree with the SymPy expressions of the derivation."""
import numpy as np
import pytest
import sympy as sp

from codegen import sampling
from codegen.registry import cfunction
from codegen.sx import UnsupportedExpression, casadi_functions, function_to_casadi, to_sx


from _codegen_common import N_POINTS, REL_DOUBLE, model, spec_names, sympy_eval  # noqa: F401


@pytest.mark.parametrize("name", [f.name for f in model().functions])
def test_sympy_and_casadi_agree(name):
    spec = model().function(name)
    ins = sampling.sample_inputs(spec, N_POINTS, seed=11)
    want = sympy_eval(name, ins)
    for fun in (function_to_casadi(spec), cfunction(spec).fun):
        got = sampling.casadi_eval(fun, ins)
        for port, g, w in zip(spec.outputs, got, want):
            err = sampling.rel_error(g, w)
            assert np.all(np.isfinite(g)), (name, port.name)
            assert err.max() <= REL_DOUBLE, (name, port.name, err.max())


def test_casadi_functions_cover_the_model():
    fs = casadi_functions(model())
    assert list(fs) == [f.name for f in model().functions]
    for spec in model().functions:
        f = fs[spec.name]
        assert f.name_in() == [p.name for p in spec.inputs]
        assert [f.size1_out(i) for i in range(f.n_out())] == [p.size for p in spec.outputs]


def test_guarded_denominator_is_the_model_entry():
    """The denominator kernel computes the model's D output (not a retyped formula)."""
    for name in ("ctrl_paper", "ctrl_exact"):
        spec = model().function(name)
        cf = cfunction(spec)
        ins = sampling.sample_inputs(spec, 200, seed=5)
        full = sampling.casadi_eval(cf.fun, ins)[cf.den_port][:, cf.den_index]
        den = sampling.casadi_eval(cf.den, ins)[0][:, 0]
        np.testing.assert_array_equal(full, den)


def test_unknown_sympy_function_is_rejected():
    x = sp.Symbol("x", real=True)
    import casadi as ca
    with pytest.raises(UnsupportedExpression):
        to_sx(sp.gamma(x), {x: ca.SX.sym("x")})
