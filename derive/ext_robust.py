"""Extension (our design, not the paper's): the ``robust`` tracking controller.

Integral backstepping on top of the ``exact`` law of :mod:`derive.sec4_tracking`, in the
sense of Tan et al. (2000) and Skjetne and Fossen (2004), plus a torque limit with
command shaping and anti-windup.  Nothing here is claimed by the paper.

Why integral action, and where
------------------------------
Under a parameter mismatch the controller evaluates z = T(x) (27) and the cancellation
tau = beta^-1 (u - alpha) (23) with *its* parameters.  In T the heading rate
xi2 = b (omega_r - omega_l) uses b = r / (2L): a wrong b is a constant relative error on
the measured heading rate.  Tracking theta_r' = 5 rad/s, the measured xi2e is then biased
by 5 (b_c / b - 1), the heading loop (39) settles at a constant xi1e != 0, and since
eta_e, xi3e are the position errors in the frame of theta_r, a heading offset rotates the
whole position (about 0.5 m on the 1 m circle at 20 % mismatch).  An integrator on xi1e
removes that constant offset; an integrator on eta_e removes the remaining constant
lateral offset (with theta_r' != 0, eta_e constant forces xi3e -> 0 through eta_e' =
D xi3e + ...).

The law (chi1' = xi1e, chi2' = eta_e; integral gains c1, c2 >= 0)
---------------------------------------------------------------------
s1 = xi1e + c1 chi1;  phi1 = -chi1 - c1 xi1e - k1 s1;  z1 = xi2e - phi1;
u1 = xi2r' + phi1' - s1 - k2 z1;
D = xi2r + phi1;  s2 = eta_e + c2 chi2;  phi2 = -(chi2 + c2 eta_e + k3 s2) / D;
z2 = xi3e - phi2;  phi3 = -s2 xi2r + phi2' - k4 z2;  z3 = xi4e - phi3;
u2 = -k5 z3 - z2 + xi4r' + phi3'  (phi' exact total derivatives, chi' included);
V = (chi1^2 + s1^2 + z1^2 + chi2^2 + s2^2 + z2^2 + z3^2) / 2.
With c1 = c2 = 0 and chi = 0 every line is the ``exact`` law (checked).

Bounded virtual controls (what keeps the loop stable under the torque limit)
----------------------------------------------------------------------------
The damping terms k2 z1 (in u1), k4 z2 (in phi3) and k5 z3 (in u2) act through
sat(e) = e / sqrt(1 + (e/eps)^2) with eps = EPS_PER_NM tau_max (0.04 per N m); the phi'
stay exact total derivatives (sat' included).  The Lyapunov derivatives keep their form
with k_i e sat(e) >= 0 in place of k_i e^2 for those terms, and
tau_max = +inf gives eps = +inf, sat(e) = e: the unbounded law (both checked).  Without the
bounds the law asks ~95 N m at the Sec. 6 start and the scaled torque no longer cancels
the drift; with them the demand stays near the limit and the loop recovers (measured in
the mismatch sweep with 1.5 N m).

Torque limit (per wheel, tau_max > 0, +inf = no limit)
------------------------------------------------------
sigma = min(1, tau_max / max(|tau_r|, |tau_l|)); tau_cmd = sigma tau (the torque vector
is scaled, its direction kept).  Anti-windup: the integrators run at the rate sigma chi',
so they freeze while the limit is active, and are clamped to |chi_i| <= chi_max_i.  One
controller period h: chi_next = clamp(chi + h sigma chi', -chi_max, chi_max).
With tau_max = +inf, sigma = min(1, inf) = 1 exactly in IEEE arithmetic.
"""
from __future__ import annotations


import sympy as sp

from . import memo
from .constants import DEFAULT_B_RANGE, DEFAULT_CHI_MAX, DEFAULT_RGAINS  # noqa: F401
from . import sec3_normal_form as nf
from . import sec4_tracking as trk
from .symbols import (substitute, NORMAL, eta_e, u1, u2, xi1e, xi2e, xi3e, xi4e, xi2r, xi3r, u1r, u2r,
                      k1, k2, k3, k4, k5)

#: integrator states chi = (chi1, chi2): integrals of xi1e [rad s] and eta_e [m s]
chi1, chi2 = sp.symbols("chi1 chi2", real=True)
CHI = (chi1, chi2)
CHI_NAMES = ("chi1", "chi2")
CHI_UNITS = ("rad*s", "m*s")
#: integral gains (c1 on the heading chain, c2 on the eta chain)
c1, c2 = sp.symbols("c1 c2", nonnegative=True)
CGAINS = (c1, c2)
CGAIN_NAMES = ("c1", "c2")
#: torque limit per wheel, controller period, integrator bounds
tau_max, h = sp.symbols("tau_max h", positive=True)
chi1_max, chi2_max = sp.symbols("chi1_max chi2_max", positive=True)
LIMITS = (tau_max, h, chi1_max, chi2_max)
LIMIT_NAMES = ("tau_max", "h", "chi1_max", "chi2_max")
LIMIT_UNITS = ("N*m", "s", "rad*s", "m*s")

#: default integral gains (our choice; see the report's Extensions section)
DEFAULT_C = (1.0, 1.0)

DIAGNOSTICS = ("D", "xi1e", "z1", "z2", "z3", "eta_e", "V", "sigma")
"""Diagnostics of the robust variant: those of the paper's variants plus sigma."""

s1_sym, s2_sym = sp.symbols("s1 s2", real=True)


#: the signals whose damping term is bounded: the last one of each step whose virtual
#: control is not differentiated twice (z1 in u1, z2 in phi3, z3 in u2).  Bounding s1 and
#: s2 as well nearly doubles the code and the stack on a Cortex-M4F (8776 B, 712 B) for a
#: few per cent in the mismatch sweep with 1.5 N m.
BOUNDED = ("z1", "z2", "z3")
#: bound per N m of torque limit, eps = EPS_PER_NM tau_max (units of the bounded signal per
#: N m; our choice).  A compromise measured with 1.5 N m: a larger eps lets more circle runs
#: from the Sec. 6 start diverge, a smaller one leaves the noise-driven error on the
#: lemniscate larger (0.02: 97 % / 44 %, 0.04: 96 % / 76 %, 0.05: 94 % / 86 % success, circle
#: +-20 % / lemniscate with noise, 200 / 100 draws).
EPS_PER_NM = 0.04
#: the bound eps of the damping terms in the abstract setting (the report's claims)
eps = sp.Symbol("epsilon", positive=True)


def soft_sat(x, bound):
    """The smooth saturation of the bounded virtual controls.

    Parameters
    ----------
    x : sympy.Expr
    bound : sympy.Expr
        eps > 0, or +inf.

    Returns
    -------
    sympy.Expr
        :math:`x / \\sqrt{1 + (x/\\varepsilon)^2}`.

    Notes
    -----
    Odd, increasing, :math:`|\\mathrm{sat}(x)| < \\varepsilon`, slope 1 at 0 and
    :math:`x\\,\\mathrm{sat}(x) > 0` for x != 0 (so each damping term keeps its sign in
    V_dot); with :math:`\\varepsilon = +\\infty` it is x in IEEE arithmetic
    (x / inf = 0, sqrt(1) = 1), and so is its derivative.
    """
    return x / sp.sqrt(1 + (x / bound) ** 2)


def damping(tag, e, bound):
    """The signal a damping term of step ``tag`` (s1, z1, s2, z2, z3) acts through.

    Returns
    -------
    sympy.Expr
        ``soft_sat(e, bound)`` for the steps in :data:`BOUNDED` when ``bound`` is given,
        else ``e`` (the unbounded recursion).
    """
    return e if bound is None or tag not in BOUNDED else soft_sat(e, bound)


def integral_backstepping(s: trk.Signals, chi_rates, bound=None):
    """The robust recursion on a :class:`derive.sec4_tracking.Signals` bundle.

    Parameters
    ----------
    s : Signals
    chi_rates : dict
        ``{chi1: chi1', chi2: chi2'}`` (the design model: xi1e and eta_e).
    bound : sympy.Expr or None
        The bound eps of the damping terms (bounded virtual controls, :func:`soft_sat`);
        None for the unbounded recursion.

    Returns
    -------
    dict
        ``s1, phi1, z1, u1, D, s2, phi2, z2, phi3, z3, u2, V`` and the derivatives.

    Notes
    -----
    See the module docstring for the equations.
    """
    def dt(e):
        e = sp.sympify(e)
        return s.dt(e) + sum(sp.diff(e, c) * rate for c, rate in chi_rates.items())

    s1 = s.xi1e + c1 * chi1
    phi1 = -chi1 - c1 * s.xi1e - k1 * damping("s1", s1, bound)
    z1_ = s.xi2e - phi1
    phi1_dot = dt(phi1)
    u1_law = s.u1r + phi1_dot - s1 - k2 * damping("z1", z1_, bound)
    D = s.xi2r + phi1
    s2 = s.eta_e + c2 * chi2
    phi2 = -(chi2 + c2 * s.eta_e + k3 * damping("s2", s2, bound)) / D
    z2_ = s.xi3e - phi2
    phi2_dot = dt(phi2)
    phi3 = -s2 * s.xi2r + phi2_dot - k4 * damping("z2", z2_, bound)
    z3_ = s.xi4e - phi3
    phi3_dot = dt(phi3)
    if u2 in phi3_dot.free_symbols:
        raise AssertionError("phi3dot must not depend on u2 (algebraic loop)")
    phi3_dot = phi3_dot.subs(u1, u1_law)
    u2_law = -k5 * damping("z3", z3_, bound) - z2_ + s.u2r + phi3_dot
    V = (chi1**2 + s1**2 + z1_**2 + chi2**2 + s2**2 + z2_**2 + z3_**2) / 2
    return dict(s1=s1, phi1=phi1, z1=z1_, phi1_dot=phi1_dot, u1=u1_law, D=D, s2=s2, phi2=phi2,
                z2=z2_, phi2_dot=phi2_dot, phi3=phi3, z3=z3_, phi3_dot=phi3_dot, u2=u2_law, V=V,
                dt=dt)


# --------------------------------------------------------------------------- abstract setting
@memo.step
def abstract_law(bounded=False):
    """:func:`integral_backstepping` in the paper's error coordinates (reference obeys (31)).

    ``bounded``: with the bounded virtual controls of symbolic bound :data:`eps`.
    """
    s = trk.abstract_signals()
    return integral_backstepping(s, {chi1: xi1e, chi2: eta_e}, bound=eps if bounded else None)


def closed_loop_rates():
    """Rates of (chi, errors) along the abstract closed loop with u1, u2 of the law."""
    law = abstract_law()
    R = dict(trk.ABSTRACT_RATES)
    return law, R


@memo.step
def lyapunov_derivative(bounded=False):
    """V' along the closed loop, in (chi1, s1, z1, chi2, s2, z2, z3) and the reference.

    Returns
    -------
    (Vdot, base, cross) : sympy.Expr
        ``base`` = -c1 chi1^2 - k1 s1^2 - k2 z1^2 - c2 chi2^2 - k3 s2^2 - k4 z2^2 - k5 z3^2;
        ``cross`` = Vdot - base (the coupling of the eta chain to the heading chain).

    Notes
    -----
    Change of variables xi1e = s1 - c1 chi1, xi2e = z1 + phi1, eta_e = s2 - c2 chi2,
    xi3e = z2 + phi2, xi4e = z3 + phi3.  ``bounded``: the law with the bounded virtual
    controls; ``base`` then has k_i e sat(e) in place of k_i e^2 for e in BOUNDED.
    """
    law = abstract_law(bounded)
    Vdot = law["dt"](law["V"]).subs(u1, law["u1"]).subs(u2, law["u2"])
    Z1, Z2, Z3 = sp.symbols("z1 z2 z3", real=True)
    sub1 = {xi1e: s1_sym - c1 * chi1, eta_e: s2_sym - c2 * chi2}
    phi1 = law["phi1"].subs(sub1)
    phi2 = law["phi2"].subs(sub1)
    phi3 = law["phi3"].subs(sub1).subs(xi2e, Z1 + phi1).subs(xi3e, Z2 + phi2)
    e = Vdot.subs(sub1).subs(xi2e, Z1 + phi1).subs(xi3e, Z2 + phi2).subs(xi4e, Z3 + phi3)
    base = -c1 * chi1**2 - c2 * chi2**2 + _damping_terms(
        (("s1", k1, s1_sym), ("z1", k2, Z1), ("s2", k3, s2_sym), ("z2", k4, Z2), ("z3", k5, Z3)),
        eps if bounded else None)
    return e, base, e - base


def _damping_terms(steps, bound):
    """-sum k e damping(e) over (tag, k, e): what the damping terms contribute to V_dot."""
    return -sum(k * e * damping(tag, e, bound) for tag, k, e in steps)


def heading_lyapunov_derivative(bounded=False):
    """V_h' for V_h = (chi1^2 + s1^2 + z1^2)/2 along the heading chain with u1 of the law."""
    law = abstract_law(bounded)
    Vh = (chi1**2 + law["s1"]**2 + law["z1"]**2) / 2
    Z1 = sp.Symbol("z1", real=True)
    Vdot = law["dt"](Vh).subs(u1, law["u1"])
    sub1 = {xi1e: s1_sym - c1 * chi1}
    phi1 = law["phi1"].subs(sub1)
    return sp.expand(Vdot.subs(sub1).subs(xi2e, Z1 + phi1))


# --------------------------------------------------------------------------- adaptation of b
#: adaptation states: the heading estimate theta_hat [rad] and the estimate b_hat of
#: b = r / (2L) [-] (the ratio of eq. (8) that turns wheel speeds into the heading rate)
theta_hat, b_hat = sp.symbols("theta_hat b_hat", real=True)
#: observer gain l_o [1/s] and adaptation gain gamma_b [1/rad^2 ... see Notes]
l_o, gamma_b = sp.symbols("l_o gamma_b", positive=True)
b_lo, b_hi = sp.symbols("b_lo b_hi", positive=True)
b_true = sp.Symbol("b", positive=True)


def b_estimator():
    """The heading observer with gradient adaptation of b, continuous time.

    Returns
    -------
    dict
        ``theta_hat_dot``, ``b_hat_dot`` (with the measured wheel-speed difference
        ``dw`` = omega_r - omega_l and e = theta - theta_hat), and the observer's Lyapunov
        function ``Vo`` and derivative ``Vo_dot`` along theta' = b dw with b constant.

    Notes
    -----
    :math:`\\dot{\\hat\\theta} = \\hat b\\,\\Delta\\omega + l_o e`,
    :math:`\\dot{\\hat b} = \\gamma_b e\\,\\Delta\\omega` (projected on [b_lo, b_hi]),
    :math:`V_o = e^2/2 + (b-\\hat b)^2/(2\\gamma_b)`, :math:`\\dot V_o = -l_o e^2`.
    """
    from .symbols import omega_l, omega_r, theta
    dw = omega_r - omega_l
    e = theta - theta_hat
    th_dot = b_hat * dw + l_o * e
    bh_dot = gamma_b * e * dw
    Vo = e**2 / 2 + (b_true - b_hat)**2 / (2 * gamma_b)
    rates = {theta: b_true * dw, theta_hat: th_dot, b_hat: bh_dot}
    Vo_dot = sum(sp.diff(Vo, q) * v for q, v in rates.items())
    return {"theta_hat_dot": th_dot, "b_hat_dot": bh_dot, "Vo": Vo, "Vo_dot": sp.expand(Vo_dot),
            "e": e, "dw": dw}


# --------------------------------------------------------------------------- concrete setting
#: controller state of the robust variant (caller-owned): integrators and estimates
WSTATE = (chi1, chi2, theta_hat, b_hat)
WSTATE_NAMES = ("chi1", "chi2", "theta_hat", "b_hat")
WSTATE_UNITS = ("rad*s", "m*s", "rad", "-")
#: integral and adaptation gains
RGAINS = (c1, c2, l_o, gamma_b)
RGAIN_NAMES = ("c1", "c2", "l_o", "gamma_b")
RGAIN_UNITS = ("1/s", "1/s", "1/s", "1/rad")
#: run-time limits and bounds
RLIMITS = (tau_max, h, chi1_max, chi2_max, b_lo, b_hi)
RLIMIT_NAMES = ("tau_max", "h", "chi1_max", "chi2_max", "b_lo", "b_hi")
RLIMIT_UNITS = ("N*m", "s", "rad*s", "m*s", "-", "-")
#: defaults (our choice): c1, c2, l_o, gamma_b; chi bounds; b bounds relative to the
#: controller's r/(2L) (:mod:`derive.constants`)


def _nomin(*a):
    return sp.Min(*a, evaluate=False)


def _nomax(*a):
    return sp.Max(*a, evaluate=False)


@memo.step
def controller(bounded=True):
    """The robust controller in state coordinates: torques, diagnostics, state update.

    Parameters
    ----------
    bounded : bool
        With the bounded virtual controls (the shipped law, bound eps = EPS_PER_NM tau_max);
        False gives the unbounded recursion (what tau_max = +inf must reproduce).

    Returns
    -------
    dict
        ``tau`` (unlimited, 2x1), ``tau_cmd`` (limited), ``sigma``, ``w_next`` (4x1: chi1,
        chi2, theta_hat, b_hat after one period h) and the diagnostics of
        :data:`DIAGNOSTICS`, as functions of (x, ref, p, k, RGAINS, WSTATE, RLIMITS).

    Notes
    -----
    The law of :func:`integral_backstepping` in state coordinates through z = T(x) (27) and
    :math:`\\tau = \\beta(x)^{-1}(u - \\alpha(x))` (23), all evaluated with the controller's
    (r, m, I, d) and :math:`L = r/(2\\hat b)` (certainty equivalence);
    :math:`\\sigma = \\min(1, \\tau_{max}/\\max(|\\tau_r|, |\\tau_l|))`,
    :math:`\\tau_{cmd} = \\sigma\\tau`;
    :math:`\\chi^+ = \\mathrm{clamp}(\\chi + h\\,\\sigma\\,(\\xi_{1e}, \\eta_e), \\pm\\chi_{max})`;
    :math:`\\hat\\theta^+ = \\mathrm{wrap}(\\hat\\theta + h(\\hat b\\Delta\\omega + l_o e))`
    (wrapped to (-pi, pi] by atan2(sin, cos): e only sees theta - theta_hat modulo 2 pi, and
    a heading estimate that grows with the turns would lose its resolution in float),
    :math:`\\hat b^+ = \\mathrm{clamp}(\\hat b + h\\gamma_b e\\Delta\\omega, b_{lo}, b_{hi})` with
    e = atan2(sin(theta - theta_hat), cos(theta - theta_hat)).
    """
    from .symbols import L, r
    s = trk.concrete_signals()
    law = integral_backstepping(s, {chi1: s.xi1e, chi2: s.eta_e},
                                bound=None if not bounded else EPS_PER_NM * tau_max)
    to_x = dict(zip(NORMAL, nf.diffeomorphism()))
    alpha, beta = nf.alpha_beta()
    u = substitute(sp.Matrix([law["u1"], law["u2"]]), to_x)
    tau = beta.inv() * (u - alpha)
    on_bhat = {L: r / (2 * b_hat)}
    tau = tau.subs(on_bhat)
    sigma = _nomin(sp.Integer(1), tau_max / _nomax(sp.Abs(tau[0], evaluate=False),
                                                   sp.Abs(tau[1], evaluate=False)))
    tau_cmd = sp.Matrix([sp.Mul(sigma, tau[0], evaluate=False),
                         sp.Mul(sigma, tau[1], evaluate=False)])
    rates = [substitute(s.xi1e, to_x), substitute(s.eta_e, to_x)]
    chi_next = [_nomin(_nomax(c + h * sigma * rt, -cm), cm)
                for c, rt, cm in zip(CHI, rates, (chi1_max, chi2_max))]
    est = b_estimator()
    from .symbols import theta
    e_w = sp.atan2(sp.sin(theta - theta_hat), sp.cos(theta - theta_hat))
    th_raw = theta_hat + h * (b_hat * est["dw"] + l_o * e_w)
    th_next = sp.atan2(sp.sin(th_raw), sp.cos(th_raw))
    b_next = _nomin(_nomax(b_hat + h * gamma_b * e_w * est["dw"], b_lo), b_hi)
    diag = {"D": law["D"], "xi1e": s.xi1e, "z1": law["z1"], "z2": law["z2"], "z3": law["z3"],
            "eta_e": s.eta_e, "V": law["V"]}
    diag = {k: substitute(v, to_x).subs(on_bhat) for k, v in diag.items()}
    diag["sigma"] = sigma
    num = substitute(-law["phi2"] * law["D"], to_x).subs(on_bhat)
    return {"N": sp.expand(num), "tau": tau, "tau_cmd": tau_cmd, "sigma": sigma,
            "w_next": sp.Matrix([*chi_next, th_next, b_next]), "u": u, **diag}


__all__ = ["CHI", "CHI_NAMES", "CHI_UNITS", "CGAINS", "CGAIN_NAMES", "LIMITS", "LIMIT_NAMES",
           "LIMIT_UNITS", "DEFAULT_C", "DEFAULT_CHI_MAX", "WSTATE", "RGAINS", "RLIMITS", "b_estimator", "DIAGNOSTICS", "integral_backstepping",
           "abstract_law", "lyapunov_derivative", "heading_lyapunov_derivative", "controller"]


# --------------------------------------------------------------------------- report records
def records():
    """The records of the report section "Extensions (our design, not the paper's)".

    Each is a claim of our own design, decided like the paper's claims (symbolic zero test,
    numeric confirmation at random points) by :func:`derive.checks.compare`.
    """
    from .checks import compare
    sec = "X"
    out = []
    ex = trk.abstract_laws("exact")
    bare = integral_backstepping(trk.abstract_signals(), {})
    zero = {c1: 0, c2: 0, chi1: 0, chi2: 0}
    out.append(compare("X1", "robust recursion without integrators (chi = 0, chi' = 0, c1 = c2 = 0) "
                       "is the exact law (u1, u2)",
                       sp.Matrix([ex["u1"], ex["u2"]]),
                       sp.Matrix([bare["u1"], bare["u2"]]).subs(zero), section=sec, identity=True,
                       note="So the robust variant is the exact variant plus the integrator terms "
                            "(with chi' = (xi1e, eta_e) the terms -chi1 in phi1 and -chi2/D in phi2 "
                            "act even for c1 = c2 = 0: c1, c2 only add damping of chi)."))
    Vh_dot = heading_lyapunov_derivative()
    out.append(compare("X2", "heading chain: V_h = (chi1^2 + s1^2 + z1^2)/2 has "
                       "V_h_dot = -c1 chi1^2 - k1 s1^2 - k2 z1^2",
                       -c1 * chi1**2 - k1 * s1_sym**2 - k2 * sp.Symbol("z1", real=True)**2,
                       Vh_dot, section=sec,
                       note="Integral backstepping on (chi1, xi1e, xi2e) with chi1' = xi1e. "
                            "Assumptions: the model matched, the limit inactive (sigma = 1), "
                            "continuous time. For c1 > 0 V_h_dot is negative definite; with "
                            "c1 = 0 it is only semidefinite (no chi1 term): chi1 converges by "
                            "LaSalle's argument, not at a rate V_h_dot gives. A constant "
                            "disturbance of the heading chain then leaves no steady xi1e."))
    Vdot, base, cross = lyapunov_derivative()
    Z1 = sp.Symbol("z1", real=True)
    on = {chi1: 0, s1_sym: 0, Z1: 0}
    rec = compare("X3", "full V = V_h + (chi2^2 + s2^2 + z2^2 + z3^2)/2 on the converged heading "
                  "chain (chi1 = s1 = z1 = 0): V_dot = -c2 chi2^2 - k3 s2^2 - k4 z2^2 - k5 z3^2",
                  base.subs(on), Vdot.subs(on), section=sec)
    from .checks import numeric_agreement
    off, _ = numeric_agreement([base], [Vdot])
    rec.detail += (f" Off that set V_dot = (the quadratic form) + cross terms (numerically, max rel. "
                   f"difference {off:.2g} at random points): they couple the eta chain to the "
                   "heading chain as in the exact variant's (56). The heading chain converges "
                   "exponentially and independently (X2), so this is a cascade argument, not a "
                   "global Lyapunov proof. Assumptions: the reference obeys (31) (the abstract "
                   "setting takes eta_r' = xi2r xi3r, i.e. rho = x_r' sin(theta_r) - y_r' "
                   "cos(theta_r) = 0); the Sec. 6 references do not (rho of amplitude 0.05 m/s "
                   "on the circle), and for them a term in s2 rho enters V_dot that this record "
                   "does not cover, so it claims nothing there (record T2 shows the same "
                   "structure for the tracking mode, where V_dot > 0 at about half of the "
                   "Sec. 6 samples along a simulated loop, T5). Model matched, sigma = 1, "
                   "continuous time.")
    out.append(rec)
    est = b_estimator()
    e = sp.Symbol("e", real=True)
    from .symbols import theta
    out.append(compare("X4", "observer of b: V_o = e^2/2 + (b - b_hat)^2/(2 gamma_b) has "
                       "V_o_dot = -l_o e^2 (b constant)", -l_o * est["e"]**2, est["Vo_dot"],
                       section=sec,
                       note="theta_hat' = b_hat (omega_r - omega_l) + l_o e, b_hat' = gamma_b e "
                            "(omega_r - omega_l), e = theta - theta_hat. The projection on "
                            "[b_lo, b_hi] only removes updates that point out of the range, so "
                            "it does not increase V_o (for b in the range). b_hat -> b needs "
                            "omega_r - omega_l persistently non-zero (the robot turns). "
                            "Continuous time: the generated code advances the observer by one "
                            "explicit Euler step per period h, for which V_o can rise slightly "
                            "from sample to sample (by O(h^2) terms); b constant assumed."))
    bl, ub = abstract_law(True), abstract_law(False)
    out.append(compare("X5", "bounded virtual controls with eps = +inf (tau_max = +inf) are the "
                       "unbounded recursion (u1, u2)",
                       sp.Matrix([ub["u1"], ub["u2"]]),
                       sp.Matrix([bl["u1"], bl["u2"]]).subs(eps, sp.oo), section=sec,
                       identity=True,
                       note=f"sat(e) = e / sqrt(1 + (e/eps)^2) with eps = {EPS_PER_NM:g} "
                            f"tau_max per N m on {', '.join(BOUNDED)}; "
                            "the C code evaluates e / inf = 0 and sqrt(1) = 1, so an unlimited "
                            "call is the unbounded law (tested on the generated C)."))
    out.append(compare("X6", "bounded heading chain: V_h_dot = -c1 chi1^2 - k1 s1^2 "
                       "- k2 z1 sat(z1)",
                       -c1 * chi1**2 + _damping_terms((("s1", k1, s1_sym), ("z1", k2, Z1)), eps),
                       heading_lyapunov_derivative(True), section=sec,
                       note="e sat(e) > 0 for e != 0, so V_h_dot is negative definite in "
                            "(chi1, s1, z1) for every eps > 0: the bounds slow the heading "
                            "chain far from zero, they do not destabilize it. This holds while "
                            "the torque limit is inactive (sigma = 1); under the limit the "
                            "cancellation of (23) is lost and nothing here is claimed."))
    Vb, baseb, _ = lyapunov_derivative(True)
    out.append(compare("X7", "bounded law, converged heading chain (chi1 = s1 = z1 = 0): "
                       "V_dot = -c2 chi2^2 - k3 s2^2 - k4 z2 sat(z2) - k5 z3 sat(z3)",
                       baseb.subs(on), Vb.subs(on), section=sec,
                       overrides={xi2r: (0.5, 3.0)},
                       note="The same cascade argument as X3, with the bounded damping terms; "
                            "sigma = 1 (limit inactive) assumed. Numeric points with the "
                            "reference heading rate xi2r = D in [0.5, 3] (the law needs D != 0; "
                            "near D = 0 the 1/D^3 terms cancel to round-off)."))
    return out
