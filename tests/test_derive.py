"""Tests of the derivation: symbolic results against numeric evidence."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from derive import checks, paper, params, records, report
from derive import sec2_model as s2, sec3_normal_form as s3, sec4_tracking as s4
from derive.symbols import (NORMAL, STATE, TAU, eta_e, k3, k4, k5, u1, u2, xi1e,
                            z1, z2, z3)

RNG_SEED = 7


def _num(expr, *groups):
    syms = [s for g in groups for s in g]
    return sp.lambdify(syms, expr, modules="numpy", dummify=True)


@pytest.fixture(scope="module")
def plant():
    """Numeric f(x), g(x) at the Table 1 parameters."""
    f, g = s2.state_space()
    p = params.table1().subs()
    fn = _num(f.subs(p), STATE)
    gn = _num(g.subs(p), STATE)
    return (lambda x: np.asarray(fn(*x), float).ravel(),
            lambda x: np.asarray(gn(*x), float).reshape(5, 2), p)


@pytest.fixture(scope="module")
def all_records():
    return records.all_records()


def _random_states(n, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-np.pi, np.pi, n),
                            rng.uniform(-20, 20, n), rng.uniform(-20, 20, n)])


# ----------------------------------------------------------------- Lie derivatives / Jacobian
def test_lie_derivatives_match_finite_differences(plant):
    """L_f h, L_f^2 h, L_g L_f h of (15)-(21) against directional finite differences."""
    f, g, p = plant
    hn = _num(s3.outputs(), STATE)
    h = lambda x: np.asarray(hn(*x), float).ravel()  # noqa: E731
    ld = s3.lie_derivatives()
    Lfh = _num(ld["Lfh"].subs(p), STATE)
    Lf2h = _num(ld["Lf2h"].subs(p), STATE)
    LgLfh = _num(ld["LgLfh"].subs(p), STATE)
    eps = 1e-5

    def dd(fun, x, v):
        return (fun(x + eps * v) - fun(x - eps * v)) / (2 * eps)

    def lfh_fd(x):
        return dd(h, x, f(x))

    for x in _random_states(60):
        np.testing.assert_allclose(lfh_fd(x), np.ravel(Lfh(*x)), rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(dd(lambda y: np.ravel(Lfh(*y)), x, f(x)), np.ravel(Lf2h(*x)),
                                   rtol=1e-6, atol=1e-6)
        G = g(x)
        fd = np.column_stack([dd(lambda y: np.ravel(Lfh(*y)), x, G[:, j]) for j in range(2)])
        np.testing.assert_allclose(fd, np.asarray(LgLfh(*x), float), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(dd(h, x, G[:, 0]), 0.0, atol=1e-9)  # L_g h = 0


def test_jacobian_of_T_matches_finite_differences(plant):
    _, _, p = plant
    Tn = _num(s3.diffeomorphism().subs(p), STATE)
    Jn = _num(s3.jacobian_T().subs(p), STATE)
    eps = 1e-6
    for x in _random_states(60, seed=3):
        J = np.asarray(Jn(*x), float)
        fd = np.column_stack([(np.ravel(Tn(*(x + eps * e))) - np.ravel(Tn(*(x - eps * e)))) / (2 * eps)
                              for e in np.eye(5)])
        np.testing.assert_allclose(fd, J, rtol=1e-7, atol=1e-7)
        assert abs(np.linalg.det(J)) == pytest.approx(float(s3.jacobian_determinant().subs(p)), rel=1e-9)


def test_T_round_trips_numerically(plant):
    _, _, p = plant
    Tn = _num(s3.diffeomorphism().subs(p), STATE)
    Tin = _num(s3.inverse_T().subs(p), NORMAL)
    for x in _random_states(500, seed=11):
        z = np.ravel(Tn(*x))
        np.testing.assert_allclose(np.ravel(Tin(*z)), x, rtol=1e-10, atol=1e-10)
    rng = np.random.default_rng(5)
    for z in rng.uniform(-5, 5, (500, 5)):
        np.testing.assert_allclose(np.ravel(Tn(*np.ravel(Tin(*z)))), z, rtol=1e-10, atol=1e-10)


def test_T_round_trip_is_a_symbolic_identity():
    T, Tinv = s3.diffeomorphism(), s3.inverse_T()
    back = Tinv.subs(dict(zip(NORMAL, T)), simultaneous=True)
    assert checks.all_zero(back - sp.Matrix(STATE))
    fwd = T.subs(dict(zip(STATE, Tinv)), simultaneous=True)
    assert checks.all_zero(fwd - sp.Matrix(NORMAL))


# ----------------------------------------------------------------- normal form vs plant
def test_plant_integration_matches_normal_form(plant):
    """x' = f + g tau under random torques; T(x(t)) equals the integrated normal form (29)."""
    f, g, p = plant
    alpha, beta = s3.alpha_beta()
    back = dict(zip(STATE, s3.inverse_T()))
    v = (alpha + beta * sp.Matrix(TAU)).subs(back).subs(p)
    vn = _num(v, NORMAL, TAU)
    Tn = _num(s3.diffeomorphism().subs(p), STATE)
    rng = np.random.default_rng(42)
    amp, freq, phase = rng.uniform(0.2, 1.0, 2), rng.uniform(0.5, 3.0, 2), rng.uniform(0, 6, 2)

    def tau(t):
        return amp * np.sin(freq * t + phase)

    def rhs_x(t, x):
        return f(x) + g(x) @ tau(t)

    def rhs_z(t, z):
        vv = np.ravel(vn(*z, *tau(t)))
        return [z[2] * z[3], z[2], vv[0], z[4], vv[1]]

    x0 = np.array([0.4, -0.3, 0.7, 1.0, -0.5])
    ts = np.linspace(0, 4, 41)
    sx = solve_ivp(rhs_x, (0, 4), x0, t_eval=ts, rtol=1e-11, atol=1e-12)
    sz = solve_ivp(rhs_z, (0, 4), np.ravel(Tn(*x0)), t_eval=ts, rtol=1e-11, atol=1e-12)
    Tx = np.array([np.ravel(Tn(*x)) for x in sx.y.T])
    np.testing.assert_allclose(Tx, sz.y.T, rtol=1e-7, atol=1e-8)
    assert np.ptp(sz.y[0]) > 1e-2  # eta really moved: the test is not vacuous


def test_linearizing_feedback_decouples(plant):
    """With tau from (23) the outputs obey y'' = u exactly (numeric check at random points)."""
    _, _, p = plant
    alpha, beta = s3.alpha_beta()
    yddot = (alpha + beta * s3.linearizing_feedback()).subs(p)
    fn = _num(yddot, STATE, (u1, u2))
    rng = np.random.default_rng(9)
    for x, u in zip(_random_states(200), rng.uniform(-5, 5, (200, 2))):
        np.testing.assert_allclose(np.ravel(fn(*x, *u)), u, rtol=1e-10, atol=1e-10)


# ----------------------------------------------------------------- backstepping
def test_exact_variant_lyapunov_derivative_on_the_manifold():
    """Exact variant: V5' = -k3 eta_e^2 - k4 z2^2 - k5 z3^2 when xi1e = z1 = 0 (symbolic + numeric)."""
    ex = s4.abstract_laws("exact")
    V5 = eta_e**2 / 2 + ex["z2"]**2 / 2 + ex["z3"]**2 / 2
    Vd = s4.lyapunov_derivative(V5, "exact").subs({xi1e: 0, z1: 0})
    target = -k3 * eta_e**2 - k4 * z2**2 - k5 * z3**2
    assert checks.is_zero(Vd - target)
    err, n = checks.numeric_agreement(Vd, target, overrides={s4.xi2r: (0.5, 2.0)})
    assert n >= 100 and err < 1e-9


def test_paper_variant_lyapunov_derivative_is_not_negative_definite():
    pa = s4.abstract_laws("paper")
    V5 = eta_e**2 / 2 + pa["z2"]**2 / 2 + pa["z3"]**2 / 2
    Vd = s4.lyapunov_derivative(V5, "paper").subs({xi1e: 0, z1: 0, s4.u1r: 0})
    target = -k3 * eta_e**2 - k4 * z2**2 - k5 * z3**2
    assert not checks.is_zero(Vd - target)
    # a point with eta_e = z2 = 0 where V5' > 0: k3 z3^2 beats -k5 z3^2 + ...?  evaluate
    f = sp.lambdify(sorted(Vd.free_symbols, key=sp.default_sort_key), Vd, dummify=True)
    vals = {s: 0.0 for s in Vd.free_symbols}
    vals.update({s: 1.0 for s in Vd.free_symbols if s.name.startswith("k")})
    vals[s4.xi2r] = 1.0
    vals[k3] = 10.0
    vals[z3] = 1.0
    assert f(*[vals[s] for s in sorted(Vd.free_symbols, key=sp.default_sort_key)]) > 0


def test_exact_phi3dot_has_no_u2():
    """phi3_dot must not depend on u2, else the law has an algebraic loop."""
    assert u2 not in s4.abstract_laws("exact")["phi3_dot"].free_symbols
    assert u2 not in sp.Matrix(s4.controller("exact")["tau"]).free_symbols


def test_concrete_and_abstract_laws_agree_for_feasible_reference():
    """The state-space controller equals the error-coordinate law when (31) holds (rho = 0)."""
    from derive import symbols as S
    rng = np.random.default_rng(2)
    law_c = s4.backstepping(s4.concrete_signals(), "exact")
    law_a = s4.abstract_laws("exact")
    ref = s4.reference_normal_coordinates()
    ref_fn = {k: sp.lambdify(list(S.NORMAL) + list(S.REF), ref[k], modules="math")
              for k in ("eta_r", "xi3r", "xi4r", "u2r")}
    feas = sp.lambdify(list(S.NORMAL) + list(S.REF), s4.reference_feasibility_residual(),
                       modules="math")
    points_a, points_c = [], []
    for _ in range(20):
        vals = dict(zip(S.NORMAL, rng.uniform(-1, 1, 5)))
        thr_, thd = rng.uniform(-1, 1), rng.uniform(1, 2)
        v = rng.uniform(0.2, 1.0)  # reference moving along its heading: rho = 0
        vals.update({S.thr: thr_, S.thr_d: thd, S.thr_dd: 0.0, S.thr_ddd: 0.0,
                     S.xr: rng.uniform(-1, 1), S.yr: rng.uniform(-1, 1),
                     S.xr_d: v * math.cos(thr_), S.yr_d: v * math.sin(thr_)})
        # accelerations consistent with constant speed and heading rate
        vals[S.xr_dd] = -v * thd * math.sin(thr_)
        vals[S.yr_dd] = v * thd * math.cos(thr_)
        at = [vals[q] for q in (*S.NORMAL, *S.REF)]
        assert abs(feas(*at)) < 1e-12
        r = {k: f(*at) for k, f in ref_fn.items()}
        sub_a = {S.eta_e: vals[S.eta] - r["eta_r"],
                 S.xi1e: vals[S.xi1] - thr_, S.xi2e: vals[S.xi2] - thd,
                 S.xi3e: vals[S.xi3] - r["xi3r"], S.xi4e: vals[S.xi4] - r["xi4r"],
                 S.xi2r: thd, S.xi3r: r["xi3r"], S.xi4r: r["xi4r"],
                 S.u1r: 0.0, S.u2r: r["u2r"], S.u1r_d: 0.0}
        gains = dict(zip(S.GAINS, rng.uniform(0.5, 3, 5)))
        points_a.append({**gains, **sub_a})
        points_c.append({**gains, **vals})
    for key in ("u1", "u2", "phi2", "phi3", "z3", "V"):
        ea, ec = sp.sympify(law_a[key]), sp.sympify(law_c[key])
        sa, sc = sorted(ea.free_symbols, key=str), sorted(ec.free_symbols, key=str)
        fa = sp.lambdify(sa, ea, modules="math")
        fc = sp.lambdify(sc, ec, modules="math")
        for pa, pc in zip(points_a, points_c):
            a, c = fa(*[pa[q] for q in sa]), fc(*[pc[q] for q in sc])
            assert c == pytest.approx(a, rel=1e-9, abs=1e-9), key


# ----------------------------------------------------------------- the checker itself
def test_checker_flags_a_corrupted_printed_equation():
    """Corrupt the printed (22) and (27): the checker must not call them verified."""
    alpha, beta = s3.alpha_beta()
    good = checks.compare("22", "det beta", paper.get("detbeta").expr, beta.det())
    assert good.verdict == "verified"
    bad = checks.compare("22", "det beta (corrupted)", paper.get("detbeta").expr * 2, beta.det())
    assert bad.verdict == "erratum"
    T = s3.diffeomorphism()
    corrupted = paper.get("psi").expr.subs(sp.Symbol("y0", real=True), -sp.Symbol("y0", real=True))
    assert checks.compare("27", "psi (corrupted)", corrupted, T[0]).verdict == "erratum"


def test_checker_distinguishes_approximation_from_erratum():
    x, y = sp.symbols("x y", real=True)
    rec = checks.compare("0", "drops a term", x, x + y**2, condition={y: 0})
    assert rec.verdict == "approximation"
    rec = checks.compare("0", "wrong even on y = 0", 2 * x, x + y**2, condition={y: 0})
    assert rec.verdict == "erratum"


def test_a_counterexample_decides_an_inequality_and_only_a_true_one():
    """A witness point proves printed != derived without simplification; a difference
    that float evaluation makes up (cancellation) is not one, and the symbolic test
    then decides."""
    x, y = sp.symbols("x y", positive=True)
    w = checks.counterexample(sp.sin(x) ** 2, 1 - sp.cos(x) ** 2 + y / 1000)
    assert w is not None
    point, comp, rel = w
    assert comp == 0 and rel > checks.DISPROOF_RTOL and set(point) == {x, y}
    assert abs((sp.sin(x) ** 2 - (1 - sp.cos(x) ** 2 + y / 1000)).evalf(50, subs=point)) > 0
    assert checks.counterexample(sp.sin(x) ** 2 + sp.cos(x) ** 2, sp.Integer(1)) is None
    # (e^{40x} + 1)(e^{40x} - 1) = e^{80x} - 1: in doubles the left side loses everything
    lhs = (sp.exp(40 * x) + 1) * (sp.exp(40 * x) - 1) - sp.exp(80 * x)
    err, _ = checks.numeric_agreement([lhs], [sp.Integer(-1)])
    assert err > checks.DISPROOF_RTOL           # the float test alone would call it unequal
    assert checks.counterexample([lhs], [sp.Integer(-1)]) is None
    assert checks.is_zero(lhs + 1)
    rec = checks.compare("0", "corrupted", x * y, x * y + x ** 3 / 7)
    assert rec.verdict == "erratum" and "witness point" in rec.detail


def test_the_pythagorean_normal_form_proves_trig_identities_and_only_those():
    """Zero for identities that need sin^2 + cos^2 = 1 after expanding sums and multiples
    (what trigsimp was used for), nonzero for expressions that are not zero; canonical:
    p and p + q (sin^2 + cos^2 - 1) for random trig polynomials p, q have the same form."""
    x, y, a = sp.symbols("x y a", real=True)
    nf = checks.pythagorean_normal_form
    for e in (sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1,
              sp.sin(2 * x) - 2 * sp.sin(x) * sp.cos(x),
              sp.sin(x) ** 5 - sp.sin(x) * (1 - sp.cos(x) ** 2) ** 2,
              sp.cos(x - y) - sp.cos(x) * sp.cos(y) - sp.sin(x) * sp.sin(y),
              (sp.sin(x) ** 4 - sp.cos(x) ** 4 - sp.sin(x) ** 2 + sp.cos(x) ** 2)
              / (a + sp.cos(y))):
        assert nf(e) == 0 and checks.is_zero(e)
    for e in (sp.sin(x) ** 2 - sp.cos(x) ** 2, sp.sin(x) ** 2 + sp.cos(x) ** 2,
              sp.sin(x) ** 3 - sp.sin(x), sp.sin(2 * x) - sp.sin(x) * sp.cos(x)):
        assert nf(e) != 0 and not checks.is_zero(e)
    rng = np.random.default_rng(3)
    S, C = sp.sin(x), sp.cos(x)
    pyth = S ** 2 + C ** 2 - 1
    for _ in range(20):
        p, q = (sum(int(rng.integers(-3, 4)) * S ** int(i) * C ** int(j) * y ** int(k)
                    for i, j, k in rng.integers(0, 5, (6, 3))) for _ in range(2))
        assert nf(p + q * pyth - p) == 0
        if sp.expand(p) != 0:
            assert nf(p) != 0 or abs(float(p.subs({x: 0.7, y: 1.3}))) < 1e-12


def test_the_tree_evaluator_gives_lambdify_s_values():
    """checks.evaluate (node by node in NumPy) against sympy.lambdify on the controller's
    torques and on every power and function it handles: the same values (1e-12 relative),
    NaN at the same points (a square root of a negative number), a relation through
    lambdify."""
    from derive.symbols import lambdify
    x, y = sp.symbols("x y", real=True)
    exprs = list(s4.controller("exact")["tau"]) + [
        sp.sqrt(x), 1 / sp.sqrt(x), x ** sp.Rational(3, 2), x ** -3, y ** 5, x ** y,
        sp.exp(y) / (1 + x ** 2), sp.atan2(y, x), sp.Abs(x) * sp.sign(y), sp.tan(x) + sp.tanh(y),
        sp.log(1 + x ** 2) + sp.atan(y) + sp.asin(y / 3) + sp.acos(x / 3), sp.pi * x + sp.E,
        x + sp.I * y ** 2, sp.Integer(2)]
    syms = sorted(set().union(*[e.free_symbols for e in exprs]), key=sp.default_sort_key)
    rng = np.random.default_rng(11)
    vals = {s: rng.uniform(-2, 2, 300) for s in syms}
    got = checks.evaluate(exprs, vals, 300)
    with np.errstate(all="ignore"):
        ref = np.array([np.broadcast_to(np.asarray(v, complex), (300,)) for v in
                        lambdify(syms, exprs, "numpy")(*[vals[s] for s in syms])])
    assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    assert (~np.isfinite(ref[len(exprs) - 14])).sum() > 50       # sqrt(x), x < 0: NaN
    ok = np.isfinite(ref)
    assert np.max(np.abs(got[ok] - ref[ok]) / (1 + np.abs(ref[ok]))) < 1e-12
    where = checks.evaluate([sp.And(x > 0, y < 1)], vals, 300)[0].real.astype(bool)
    assert np.array_equal(where, (vals[x] > 0) & (vals[y] < 1))


def test_the_raw_tangent_jet_is_the_tangent_jet():
    """The unsimplified jet the closed-loop simulations use equals the simplified one of
    the generated C (symbolically, entry by entry, and at random times)."""
    from derive import sec6_simulation as s6
    from derive.model import load_cached
    load_cached()                   # the simplified jet from the model's cache when it is there
    for shape in s6.SHAPES:
        raw, jet = s6.tangent_jet_raw(shape), s6.tangent_jet(shape)
        assert len(raw) == len(jet) == 10
        assert checks.all_zero([a - b for a, b in zip(raw, jet)]), shape
        err, n = checks.numeric_agreement(list(raw), list(jet),
                                          overrides={s6.t: (0.0, 200.0), s6.w: (0.01, 1.0)})
        assert n == checks.N_POINTS and err < 1e-9, shape


def test_model_identity_failure_raises():
    x = sp.Symbol("x", real=True)
    with pytest.raises(checks.DerivationFailure):
        checks.compare("0", "broken identity", x, x + 1, identity=True)


def test_special_point_domain_check():
    th, e, c = sp.symbols("theta eta c", real=True)
    printed = (c * sp.cos(th) * sp.sin(th) - e * sp.cos(th)**2) / sp.cos(th)
    derived = c * sp.sin(th) - e * sp.cos(th)
    assert checks.compare("0", "x", printed, derived).verdict == "verified"
    assert checks.compare("0", "x", printed, derived, special={th: sp.pi / 2}).verdict == "erratum"


def test_dimension_analysis_finds_gamma1_units():
    from derive.symbols import I_, L, d, m, r
    dims = {r: (0, 1, 0), L: (0, 1, 0), d: (0, 1, 0), m: (1, 0, 0), I_: (1, 2, 0)}
    g1_derived, g2, g3 = s3.gammas()
    assert checks.dimension(g1_derived, dims) == (0, 0, 0)
    a, b = s2.a_b()
    assert checks.dimension(a * b * d * m / L, dims) == (1, 1, 0)
    with pytest.raises(ValueError):
        checks.dimension(m + d, dims)


# ----------------------------------------------------------------- the report
def test_every_record_has_a_verdict_and_every_equation_a_record(all_records):
    assert all(r.verdict in checks.VERDICTS for r in all_records)
    assert report.missing_equations(all_records) == []
    for key in ("Jacobian(27)", "Mbar", "Cbar", "Bbar", "phi1dot(37)", "phi2dot(58)", "phi3dot(58)",
                "C1(Thm3)", "C1(Prop5)"):
        assert any(r.eq == key for r in all_records), key


def test_identities_all_verified(all_records):
    assert all(r.verdict == "verified" for r in all_records if r.identity)


def test_known_errata_are_found_with_their_corrections(all_records):
    by = {(r.eq, r.what): r for r in all_records}
    g1 = by[("20", "gamma1")]
    assert g1.verdict == "erratum" and "Corrected form verified" in g1.detail
    u2_69 = [r for r in all_records if r.eq == "69" and r.what.startswith("u2")][0]
    assert u2_69.verdict == "erratum" and "Corrected form verified" in u2_69.detail


def test_committed_report_is_fresh(all_records):
    md = report.render_markdown(all_records, records.SECTIONS)
    assert report.MD_PATH.read_text() == md, "docs/derivation.md is stale: run make derive and commit"


def test_checks_json_schema(all_records, tmp_path):
    path = report.write_json(all_records, tmp_path / "checks.json")
    data = json.loads(path.read_text())
    assert len(data) == len(all_records)
    for rec in data:
        assert set(rec) == {"eq", "what", "verdict", "detail", "printed", "derived"}
        assert rec["verdict"] in checks.VERDICTS and rec["detail"]


# ----------------------------------------------------------------- parameters
def test_tables_load_with_derived_quantities():
    t1 = params.table1()
    assert t1.L == pytest.approx(0.135)
    g1, g2, g3 = s3.gammas()
    sub = t1.subs()
    assert float(g2.subs(sub)) == pytest.approx(t1.L / (t1.r * t1.I))
    assert params.table2("tracking").theorem3_c1() > 0 and params.table2("posture").theorem3_c1() > 0


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["r", "L", "m", "I", "k"]), st.one_of(
    st.floats(max_value=0.0), st.just(float("nan")), st.just(float("inf"))))
def test_invalid_parameters_are_rejected(name, bad):
    t1 = params.table1()
    if name == "k":
        with pytest.raises(params.InvalidParameter):
            params.Gains(bad, 1.0, 1.0, 1.0, 1.0)
    else:
        vals = {n: getattr(t1, n) for n in ("r", "L", "m", "I", "d")}
        vals[name] = bad
        with pytest.raises(params.InvalidParameter):
            params.Physical(**vals)


def test_unknown_task_is_rejected():
    with pytest.raises(params.InvalidParameter):
        params.table2("parking")


def test_every_model_expression_is_rational_in_the_signed_offset_d():
    """The offset d of the centre of mass is signed (d > 0 behind the axle, d < 0 ahead) and
    declared positive only for the derivation's simplifications.  Every expression of the
    model and of both controllers is a rational function of d (no Abs, sqrt or sign of d that
    a positivity assumption could have produced), so it holds for either sign: a rational
    identity on d > 0 holds for all real d where it is defined."""
    import sympy as sp

    from derive import sec2_model as M2, sec3_normal_form as nf, sec4_tracking as trk
    from derive.symbols import d

    alpha, beta = nf.alpha_beta()
    pieces = {"M(q)": M2.mass_matrix(), "C(q, qdot)": M2.coriolis_matrix(),
              "state space": M2.xdot(), "alpha": alpha, "beta": beta,
              "T(x)": nf.diffeomorphism(), "T^-1(z)": nf.inverse_T()}
    for variant in ("paper", "exact"):
        c = trk.controller(variant)
        pieces[f"{variant} tau"] = c["tau"]
        pieces[f"{variant} D, N"] = sp.Matrix([c["D"], c["phi2_num"]])
    assert any(sp.Matrix(v).has(d) for v in pieces.values())
    for name, val in pieces.items():
        for e in sp.Matrix(val):
            assert sp.sympify(e).is_rational_function(d) is True, name


def test_substitute_is_the_simultaneous_substitution():
    """symbols.substitute (xreplace) gives what subs(simultaneous=True) gives for symbol keys,
    on the controller's law and on a swap (x -> y, y -> x); other keys are refused."""
    from derive import symbols as S
    law = s4.abstract_laws("exact")["z3"]
    xs, ys, th, wr, wl = STATE
    to_x = dict(zip(NORMAL, (xs * sp.cos(th) + ys * sp.sin(th), th, wr - wl, ys * wr, xs**2 - wl)))
    a, b = S.substitute(sp.Matrix([law]), to_x), sp.Matrix([law]).subs(to_x, simultaneous=True)
    assert sp.expand(a[0] - b[0]) == 0 and sp.srepr(a) == sp.srepr(b)
    x, y = sp.symbols("x y")
    e = x**2 * sp.sin(y) + y
    assert S.substitute(e, {x: y, y: x}) == y**2 * sp.sin(x) + x
    with pytest.raises(TypeError):
        S.substitute(e, {x**2: y})
