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


def _compacted_expressions():
    """What codegen.lean converts through compact: T(x), alpha, beta^-1, the reference
    chains, and the sum and difference of the torques in W = u - alpha."""
    from codegen import lean
    from derive import sec3_normal_form as nf
    alpha, beta = nf.alpha_beta()
    binv = beta.inv()
    W = sp.symbols("W0:2", real=True)
    row = [sum(binv[i, j] * W[j] for j in range(2)) for i in range(2)]
    chains, _ = lean.reference_chains()
    return (list(nf.diffeomorphism()) + [sp.factor(a) for a in alpha]
            + [sp.factor(b) for b in binv] + [e for es in chains.values() for e in es]
            + [row[0] + row[1], row[0] - row[1]])


def test_compact_is_an_identity_and_never_longer():
    """compact(e) - e expands to 0 (proof), agrees at random points (spot check), and
    before the orientation of its sums (which may move a sign into a coefficient) has no
    more operations than e."""
    from codegen.sx import _compact, compact
    rng = np.random.default_rng(7)
    for e in _compacted_expressions():
        c = compact(e)
        assert sp.expand(c - e) == 0, e
        assert sp.count_ops(_compact(e)) <= sp.count_ops(e), e
        syms = sorted(e.free_symbols, key=str)
        fe, fc = sp.lambdify(syms, e), sp.lambdify(syms, c)
        for _ in range(50):
            v = rng.uniform(0.3, 2.0, len(syms))
            assert np.isclose(fc(*v), fe(*v), rtol=1e-12, atol=1e-12), e


def test_compact_pulls_common_factors_and_orients_sums():
    """The example of its docstring (23 operations to 9), deterministic, and a - b, b - a
    inside products become one sum and its negation."""
    from codegen.sx import compact
    L, m, wl, wr, x0, y0, th = sp.symbols("L m omega_l omega_r x0 y0 theta", real=True)
    e = (L * m * wl * x0 * sp.sin(th) - L * m * wl * y0 * sp.cos(th)
         + L * m * wr * x0 * sp.sin(th) - L * m * wr * y0 * sp.cos(th))
    c = compact(e)
    assert sp.count_ops(e) == 23 and sp.count_ops(c) == 9
    assert sp.expand(c - e) == 0
    assert compact(e) == c and str(compact(e)) == str(c)
    a, b, z = sp.symbols("a b z", real=True)
    p, q = compact(z * (a - b)), compact(z * (b - a))
    assert p == -q
    sums = {s for s in sp.preorder_traversal(p) if s.is_Add}
    assert sums == {s for s in sp.preorder_traversal(-q) if s.is_Add}


def test_to_sx_shares_a_negation():
    """A sum and its negation converted into one table: one node more (the negation), not
    a second computation."""
    import casadi as ca
    a, b, c = sp.symbols("a b c", real=True)
    e = a * b - c
    sym = ca.SX.sym("v", 3)
    table = {a: sym[0], b: sym[1], c: sym[2]}
    one = ca.Function("one", [sym], [to_sx(e, dict(table))])
    t = dict(table)
    both = ca.Function("both", [sym], [ca.vertcat(to_sx(e, t), to_sx(-e, t))])
    assert both.n_instructions() == one.n_instructions() + 2    # the negation, an output
    assert float(both(np.array([2.0, 3.0, 1.0]))[1]) == -5.0
