"""The lean controller graph (codegen/lean.py: the Sec. 4 recursion on CasADi SX with
CasADi derivatives) against the SymPy derivation, the source of truth."""
import casadi as ca
import numpy as np
import pytest
import sympy as sp

from codegen import lean, sampling
from codegen.sx import function_to_casadi
from derive import sec4_tracking as trk
from derive import symbols as S

from _codegen_common import N_POINTS, REL_DOUBLE, model, sympy_eval

VARIANTS = ("paper", "exact")


@pytest.fixture(scope="module", params=VARIANTS)
def case(request):
    v = request.param
    spec = model().function(f"ctrl_{v}")
    ins = sampling.sample_inputs(spec, N_POINTS, seed=31)
    return v, spec, ins, sympy_eval(spec.name, ins)


def _kernels(v):
    return lean.kernels_for(model().function(f"ctrl_{v}"))


def test_full_kernel_matches_sympy(case):
    """tau and every diagnostic (D among them) at N_POINTS >= 1000 points to 1e-12."""
    v, spec, ins, want = case
    assert N_POINTS >= 1000
    got = sampling.casadi_eval(_kernels(v)["fun"], ins)
    for port, g, w in zip(spec.outputs, got, want):
        assert sampling.rel_error(g, w).max() <= REL_DOUBLE, (v, port.name)
    # D alone, entry by entry (relative to |D|, which is >= 0.05 on this domain)
    d = trk.DIAGNOSTICS.index("D")
    rel_d = np.abs(got[1][:, d] - want[1][:, d]) / np.abs(want[1][:, d])
    assert rel_d.max() <= REL_DOUBLE


def test_emitted_kernels_compose_to_the_law(case):
    """The C path: den -> (D, N, carry); the law kernels fed with that carry."""
    v, spec, ins, want = case
    ks = _kernels(v)
    (den,) = sampling.casadi_eval(ks["den"], ins)
    d = trk.DIAGNOSTICS.index("D")
    np.testing.assert_allclose(den[:, 0], want[1][:, d], rtol=REL_DOUBLE, atol=0)
    num = sampling.sympy_eval(
        __import__("dataclasses").replace(spec, outputs=(spec.outputs[0].__class__(
            "n", (spec.singular_numerator,), ("N",), ("-",), "N"),)), ins)[0][:, 0]
    np.testing.assert_allclose(den[:, 1], num, rtol=REL_DOUBLE, atol=1e-15)
    carry = den[:, 2:]
    assert carry.shape[1] == len(lean.CARRY)
    tau_full, diag = sampling.casadi_eval(ks["full"], ins + [carry])
    (tau,) = sampling.casadi_eval(ks["tau"], ins + [carry])
    assert sampling.rel_error(tau_full, want[0]).max() <= REL_DOUBLE
    assert sampling.rel_error(diag, want[1]).max() <= REL_DOUBLE
    assert sampling.rel_error(tau, want[0]).max() <= REL_DOUBLE


def test_carry_is_what_it_claims(case):
    """The carry entries are sin/cos of theta and theta_r (the inputs named in CARRY)."""
    v, spec, ins, _ = case
    (den,) = sampling.casadi_eval(_kernels(v)["den"], ins)
    th, thr = ins[0][:, S.STATE.index(S.theta)], ins[1][:, S.REF.index(S.thr)]
    want = np.column_stack([np.sin(th), np.cos(th), np.sin(thr), np.cos(thr)])
    np.testing.assert_allclose(den[:, 2:], want, rtol=0, atol=1e-15)


def test_lean_graph_against_sympy_converted_graph(case):
    """Same check against the SymPy expressions converted to SX (another evaluator)."""
    v, spec, ins, _ = case
    want = sampling.casadi_eval(function_to_casadi(spec), ins)
    got = sampling.casadi_eval(_kernels(v)["fun"], ins)
    for g, w in zip(got, want):
        assert sampling.rel_error(g, w).max() <= REL_DOUBLE


def test_lean_graph_is_smaller_than_the_expanded_one():
    """The point of the lean graph: fewer SX instructions than the SymPy expansion."""
    for v in VARIANTS:
        spec = model().function(f"ctrl_{v}")
        big = function_to_casadi(spec).n_instructions()
        ks = _kernels(v)
        assert ks["tau"].n_instructions() < ks["full"].n_instructions() < big, v


def test_registry_emits_the_lean_kernels():
    from codegen.registry import cfunction
    for v in VARIANTS:
        cf = cfunction(model().function(f"ctrl_{v}"))
        names = [sfx for sfx, _ in cf.emitted()]
        assert names == ["_kernel", "_kernel_den"]
        assert [f for _, f in cf.emitted()] == [cf.law, cf.guard]
        assert cf.law.n_in() == 5 and cf.law.n_out() == 2 and cf.den.size1_out(0) == 6
        assert cf.guard.n_in() == 5 and cf.guard.size1_out(0) == 2
        # neither emitted kernel computes a sine or cosine: the entry point's carry does
        for f in (cf.law, cf.guard):
            ops = {f.instruction_id(i) for i in range(f.n_instructions())}
            assert not ops & {ca.OP_SIN, ca.OP_COS}


def test_guard_on_the_carry_is_the_den_kernel(case):
    v, spec, ins, _ = case
    ks = _kernels(v)
    (den,) = sampling.casadi_eval(ks["den"], ins)
    (guard,) = sampling.casadi_eval(ks["guard"], ins + [den[:, 2:]])
    np.testing.assert_array_equal(guard, den[:, :2])


def test_propagation_rule_on_small_graphs():
    """Non-finite values survive +, -, *, sin, sqrt and numerators; divisors, fmax and
    comparisons may absorb them (x / Inf = 0, fmax(NaN, 1) = 1)."""
    x = ca.SX.sym("x", 6)
    f = ca.Function("f", [x], [ca.vertcat(x[0] * ca.sin(x[1]) - ca.sqrt(x[2]) / x[3],
                                          ca.fmax(x[4], 1) + (x[5] > 0))], ["x"], ["y"])
    assert lean.propagating_inputs(f, [(0, None)]) == {("x", 0), ("x", 1), ("x", 2)}
    assert lean.propagating_inputs(f, [(0, 1)]) == set()
    assert lean.propagating_inputs(f, [(0, 0)]) == {("x", 0), ("x", 1), ("x", 2)}
    import math
    for i, bad in ((3, math.inf), (4, math.nan), (5, math.nan)):
        v = [1.0] * 6
        v[i] = bad
        assert np.isfinite(np.asarray(f(v))).all()      # absorbed: why they do not count


def test_unchecked_entries():
    """Every entry of x and ref reaches tau, D or N through propagating operations, but the
    paper variant's third derivative of theta_r, which its law does not use."""
    assert lean.unchecked_entries(model().function("ctrl_exact")) == []
    assert lean.unchecked_entries(model().function("ctrl_paper")) == [("ref", 9)]


def test_derivative_beyond_the_jet_is_refused():
    z, jet, k, u = ca.SX.sym("z", 5), ca.SX.sym("j", 10), ca.SX.sym("k", 5), ca.SX.sym("u", 2)
    s, (csym, cval) = lean.sx_signals(z, jet, k, u)
    with pytest.raises(S.ReferenceJetTooShort):
        s.dt(jet[S.REF.index(S.thr_ddd)])
    # one level below the end of the jet is fine: d/dt theta_r'' = theta_r'''
    d = s.dt(jet[S.REF.index(S.thr_dd)])
    assert ca.is_equal(ca.simplify(d - jet[S.REF.index(S.thr_ddd)]), ca.SX(0))
    # the chains of the reference normal coordinates end where the jet does: u2r is
    # d^2/dt^2 xi3r (x_r'', y_r''), its derivative would need x_r''', y_r'''
    with pytest.raises(S.ReferenceJetTooShort):
        s.dt(s.u2r)
    # within a chain the derivative is the next symbol: d/dt xi3r = xi4r
    assert ca.is_equal(ca.simplify(s.dt(s.xi3r) - csym[4]), ca.SX(0))


def test_reference_chains_are_the_derivation_s_reference_coordinates():
    """The chain symbols stand for the reference normal coordinates of
    derive.sec4_tracking and their time derivatives: every entry is found (the jet entries
    as themselves), each chain element is the derivative of the one before, and the values
    substituted for the symbols agree with those expressions at random jets."""
    chains, where = lean.reference_chains()
    ref = trk.reference_normal_coordinates()
    assert set(where) == set(ref)
    assert list(chains) == ["eta_r", "xi3r"]
    for key, (root, i) in where.items():
        got = i if root == "jet" else chains[root][i]
        assert sp.expand(got - ref[key]) == 0, key
    for es in chains.values():
        assert len(es) == 3
        for a, b in zip(es, es[1:]):
            assert sp.expand(S.time_derivative(a, S.REF_RATE) - b) == 0
    z, jet, k, u = ca.SX.sym("z", 5), ca.SX.sym("j", 10), ca.SX.sym("k", 5), ca.SX.sym("u", 2)
    _, (csym, cval) = lean.sx_signals(z, jet, k, u)
    f = ca.Function("f", [jet], [cval])
    exprs = [e for es in chains.values() for e in es]
    assert csym.numel() == len(exprs)
    rng = np.random.default_rng(4)
    for _ in range(50):
        j = rng.uniform(-3, 3, 10)
        vals = np.asarray(f(j)).ravel()
        want = [float(e.subs(dict(zip(S.REF, j)))) for e in exprs]
        np.testing.assert_allclose(vals, want, rtol=1e-12, atol=1e-12)


def test_ports_are_checked():
    import dataclasses
    spec = model().function("ctrl_exact")
    bad = dataclasses.replace(spec, inputs=spec.inputs[::-1])
    with pytest.raises(ValueError, match="ports differ"):
        lean.kernels_for(bad)


def test_the_law_reads_theta_r_from_its_own_port_and_ref_is_not_copied():
    """The controllers' kernels read theta_r (ref[WMR_REF_THETA]) from a port after the
    others, where the step passes theta_r nearest theta; the rest of ref is read where the
    caller keeps it (no copy, 40 B less stack on the Cortex-M4F)."""
    import pathlib
    import re
    from codegen import cpost
    from derive.symbols import REF, thr
    j = REF.index(thr)
    gen = pathlib.Path(__file__).resolve().parents[1] / "generated_c"
    for name in ("wmr_ctrl_exact", "wmr_ctrl_paper", "wmr_ctrl_exact_f", "wmr_ctrl_paper_f"):
        text = (gen / f"{name}.c").read_text()
        assert not re.search(rf"\barg\[1\]\[{j}\]", text), name
        assert len(re.findall(r"\barg\[5\]\[0\]", text)) == 2, name   # den kernel and law
        assert "arg[1] = ref;" in text and "arg[5] = &thr;" in text and "refn" not in text
    k = "a1=arg[1][6];\n  a2=arg[1][5];\n"
    assert cpost.move_input(k, 1, 6, 5) == "a1=arg[5][0];\n  a2=arg[1][5];\n"
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.move_input(k, 1, 7, 5)                 # no such read
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.move_input(k + "a3=arg[5][1];\n", 1, 6, 5)   # the port is taken


def test_reads_before_writes():
    """The law kernels read every input before their first write to diag (the entry
    points let them write it in place); a function that reads after a write is told."""
    for v in VARIANTS:
        assert lean.reads_before_writes(_kernels(v)["full"], 1)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    late = ca.Function("late", [a, b], [a * 2, a * b])   # output 0 before b is read
    order = [late.instruction_id(i) for i in range(late.n_instructions())]
    if order.index(ca.OP_OUTPUT) < max(i for i, op in enumerate(order) if op == ca.OP_INPUT):
        assert not lean.reads_before_writes(late, 0)
    assert lean.reads_before_writes(late, 1)
