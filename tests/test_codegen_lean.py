"""The lean controller graph (codegen/lean.py: the Sec. 4 recursion on CasADi SX with
CasADi derivatives) against the SymPy derivation, the source of truth."""
import casadi as ca
import numpy as np
import pytest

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


def test_full_kernel_matches_sympy(case):
    """tau and every diagnostic (D among them) at N_POINTS >= 1000 points to 1e-12."""
    v, spec, ins, want = case
    assert N_POINTS >= 1000
    got = sampling.casadi_eval(lean.kernels(v)["full"], ins)
    for port, g, w in zip(spec.outputs, got, want):
        assert sampling.rel_error(g, w).max() <= REL_DOUBLE, (v, port.name)
    # D alone, entry by entry (relative to |D|, which is >= 0.05 on this domain)
    d = trk.DIAGNOSTICS.index("D")
    rel_d = np.abs(got[1][:, d] - want[1][:, d]) / np.abs(want[1][:, d])
    assert rel_d.max() <= REL_DOUBLE


def test_tau_kernel_matches_sympy(case):
    """The kernel without diagnostics: tau and the guard entries (D, eta_e)."""
    v, spec, ins, want = case
    tau, guard = sampling.casadi_eval(lean.kernels(v)["tau"], ins)
    assert sampling.rel_error(tau, want[0]).max() <= REL_DOUBLE
    for j, name in enumerate(lean.GUARD):
        w = want[1][:, trk.DIAGNOSTICS.index(name)]
        assert np.abs(guard[:, j] - w).max() <= REL_DOUBLE * max(np.abs(w).max(), 1.0), name


def test_lean_graph_against_sympy_converted_graph(case):
    """Same check against the SymPy expressions converted to SX (another evaluator)."""
    v, spec, ins, _ = case
    want = sampling.casadi_eval(function_to_casadi(spec), ins)
    got = sampling.casadi_eval(lean.kernels(v)["full"], ins)
    for g, w in zip(got, want):
        assert sampling.rel_error(g, w).max() <= REL_DOUBLE


def test_lean_graph_is_smaller_than_the_expanded_one():
    """The point of the lean graph: fewer SX instructions than the SymPy expansion."""
    for v in VARIANTS:
        spec = model().function(f"ctrl_{v}")
        big = function_to_casadi(spec).n_instructions()
        ks = lean.kernels(v)
        assert ks["tau"].n_instructions() < ks["full"].n_instructions() < big, v


def test_registry_emits_the_lean_kernels():
    from codegen.registry import cfunction
    for v in VARIANTS:
        cf = cfunction(model().function(f"ctrl_{v}"))
        assert cf.fun.n_instructions() == lean.kernels(v)["full"].n_instructions()
        assert cf.tau is not None and cf.tau.n_out() == 2


def test_derivative_beyond_the_jet_is_refused():
    z, jet, k, u = ca.SX.sym("z", 5), ca.SX.sym("j", 10), ca.SX.sym("k", 5), ca.SX.sym("u", 2)
    s = lean.sx_signals(z, jet, k, u)
    with pytest.raises(S.ReferenceJetTooShort):
        s.dt(jet[S.REF.index(S.thr_ddd)])
    # one level below the end of the jet is fine: d/dt theta_r'' = theta_r'''
    d = s.dt(jet[S.REF.index(S.thr_dd)])
    assert ca.is_equal(ca.simplify(d - jet[S.REF.index(S.thr_ddd)]), ca.SX(0))


def test_ports_are_checked():
    import dataclasses
    spec = model().function("ctrl_exact")
    bad = dataclasses.replace(spec, inputs=spec.inputs[::-1])
    with pytest.raises(ValueError, match="ports differ"):
        lean.kernels_for(bad)
