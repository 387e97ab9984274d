"""Section 4: recursive integral backstepping for trajectory tracking, eqs. (31)-(58).

The backstepping recursion is written once, in :func:`backstepping`, over a
:class:`Signals` bundle (errors, reference quantities and a time-derivative
operator).  It is evaluated on two bundles:

* :func:`abstract_signals` -- the paper's own setting: error coordinates
  (eta_e, xi1e..xi4e) as symbols and the reference model (31) as the law of the
  reference.  All printed equations of Secs. 4-5 are checked in this setting.
* :func:`concrete_signals` -- the controller that codegen emits: the state
  x = (x0, y0, theta, omega_r, omega_l) through z = T(x) (27), and the reference as
  the jet (x_r, y_r, theta_r and derivatives) of :data:`derive.symbols.REF`.  Here the
  reference need not obey (31): the "exact" variant differentiates the actual
  reference signals.

Two controller variants
-----------------------
``paper``
    The virtual-control derivatives as printed below eq. (58):
    phi2dot = (dphi2/deta_e) eta_e_dot and
    phi3dot = -(xi2r + k3 k4/D) eta_e_dot - k4 z2dot, with eta_e_dot from the error model
    (34) and z2dot from (49).  Substituted into (54) this gives the closed form (58).
``exact``
    phi1dot, phi2dot, phi3dot are total time derivatives along the closed loop (all
    arguments, including the time-varying reference), so that (42) and (56) hold with
    only the cross terms of (49) left.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from . import memo
from . import sec3_normal_form as nf
from .symbols import (substitute, NORMAL, REF_RATE, STATE, eta, eta_e, k1, k2, k3, k4, k5, theta,
                      thr, thr_d, thr_dd, time_derivative, u1, u1r, u1r_d, u2, u2r,
                      x0, xi1, xi1e, xi1r, xi2, xi2e, xi2r, xi3, xi3e, xi3r, xi4, xi4e,
                      xi4r, xr, y0, yr, eta_r)

VARIANTS = ("paper", "exact")


@dataclass(frozen=True)
class Algebra:
    """The few symbolic operations the recursion needs beyond arithmetic.

    The recursion of :func:`backstepping` is written once; it runs on SymPy expressions
    (:data:`SYMPY`, the derivation) and, in :mod:`codegen.lean`, on CasADi SX graphs whose
    total derivatives come from CasADi's automatic differentiation.

    Attributes
    ----------
    gains : tuple
        (k1, ..., k5) in the algebra.
    u : tuple
        (u1, u2), the symbolic inputs of the normal form (30).
    partial : callable
        ``partial(f, at)``: d f(e)/de evaluated at ``e = at``, for a one-argument ``f``.
    depends : callable
        ``depends(expr, sym)``: whether ``expr`` depends on the symbol ``sym``.
    subs : callable
        ``subs(expr, sym, value)``: ``expr`` with ``sym`` replaced by ``value``.
    """

    gains: tuple
    u: tuple
    partial: Callable
    depends: Callable
    subs: Callable


def _sympy_partial(f, at):
    e = sp.Dummy("e")
    return sp.diff(f(e), e).subs(e, at)


#: The SymPy algebra (the derivation).
SYMPY = Algebra(gains=(k1, k2, k3, k4, k5), u=(u1, u2), partial=_sympy_partial,
                depends=lambda e, s: s in sp.sympify(e).free_symbols,
                subs=lambda e, s, v: sp.sympify(e).subs(s, v))


@dataclass(frozen=True)
class Signals:
    """What the backstepping recursion needs, as SymPy expressions.

    Attributes
    ----------
    eta_e, xi1e, xi2e, xi3e, xi4e : errors of eq. (32)
    xi2r, xi3r : reference heading rate and h2 of the reference
    u1r, u2r : xi2r-dot and xi4r-dot (the reference inputs of (31))
    eta_e_dot_actual : the true d(eta_e)/dt
    dt : callable, total time derivative along the plant with u1, u2 symbolic
    alg : Algebra, the symbolic operations (SymPy unless stated)
    """

    eta_e: sp.Expr
    xi1e: sp.Expr
    xi2e: sp.Expr
    xi3e: sp.Expr
    xi4e: sp.Expr
    xi2r: sp.Expr
    xi3r: sp.Expr
    u1r: sp.Expr
    u2r: sp.Expr
    eta_e_dot_actual: sp.Expr
    dt: Callable[[sp.Expr], sp.Expr]
    alg: Algebra = SYMPY


def eta_e_dot_model(s: Signals):
    """eta_e-dot of the error model (34), from eta-dot = xi2 xi3 (30) and (31).

    Notes
    -----
    :math:`\\dot\\eta_e = (\\xi_{2e}+\\xi_{2r})(\\xi_{3e}+\\xi_{3r}) - \\xi_{2r}\\xi_{3r}`.
    """
    return (s.xi2e + s.xi2r) * (s.xi3e + s.xi3r) - s.xi2r * s.xi3r


def backstepping(s: Signals, variant: str):
    """The recursion of Sec. 4 (and, with zero reference, Sec. 5) for one variant.

    Parameters
    ----------
    s : Signals
    variant : {"paper", "exact"}

    Returns
    -------
    dict
        ``phi1, z1, phi1_dot, u1, D, phi2, z2, phi2_dot, phi3, z3, phi3_dot, u2, V``.

    Notes
    -----
    phi1 = -k1 xi1e (35); z1 = xi2e - phi1; u1 = -xi1e + phi1dot + xi2r_dot - k2 z1 (39);
    D = xi2r - k1 xi1e; phi2 = -k3 eta_e / D (43); z2 = xi3e - phi2;
    phi3 = -eta_e xi2r + phi2dot - k4 z2 (50); z3 = xi4e - phi3;
    u2 = -k5 z3 - z2 + xi4r_dot + phi3dot (54);
    V = (xi1e^2 + z1^2 + eta_e^2 + z2^2 + z3^2)/2 = V2 + V5 (40), (73).
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
    out = {}
    k1, k2, k3, k4, k5 = s.alg.gains
    u1, u2 = s.alg.u
    phi1 = -k1 * s.xi1e                                  # (35)
    z1_ = s.xi2e - phi1
    phi1_dot = s.dt(phi1)                                # exact; printed as k1^2 xi1e - k1 z1
    u1_law = -s.xi1e + phi1_dot + s.u1r - k2 * z1_       # (39)
    D = s.xi2r - k1 * s.xi1e                             # denominator of (43) / (62)

    def phi2_of(e):
        return -k3 * e / D                               # (43)
    phi2 = phi2_of(s.eta_e)
    z2_ = s.xi3e - phi2
    if variant == "exact":
        phi2_dot = s.dt(phi2)
    else:
        phi2_dot = s.alg.partial(phi2_of, s.eta_e) * eta_e_dot_model(s)  # dphi2/deta_e * eta_e_dot, below (58)
    phi3 = -s.eta_e * s.xi2r + phi2_dot - k4 * z2_       # (50)
    z3_ = s.xi4e - phi3
    if variant == "exact":
        phi3_dot = s.dt(phi3)
        if s.alg.depends(phi3_dot, u2):
            raise AssertionError("phi3dot must not depend on u2 (algebraic loop)")
        phi3_dot = s.alg.subs(phi3_dot, u1, u1_law)
    else:
        z2_dot = s.xi4e - phi2_dot                       # (49)
        phi3_dot = -(s.xi2r + k3 * k4 / D) * eta_e_dot_model(s) - k4 * z2_dot  # below (58)
    u2_law = -k5 * z3_ - z2_ + s.u2r + phi3_dot          # (54)
    V = (s.xi1e**2 + z1_**2 + s.eta_e**2 + z2_**2 + z3_**2) / 2
    out.update(phi1=phi1, z1=z1_, phi1_dot=phi1_dot, u1=u1_law, D=D, phi2=phi2, z2=z2_,
               phi2_dot=phi2_dot, phi3=phi3, z3=z3_, phi3_dot=phi3_dot, u2=u2_law, V=V)
    return out


# --------------------------------------------------------------------------- abstract setting
#: Rates of the error coordinates along (30)-(31), with u1, u2 symbolic.
ABSTRACT_RATES = {
    eta_e: (xi2e + xi2r) * (xi3e + xi3r) - xi2r * xi3r,
    xi1e: xi2e, xi2e: u1 - u1r, xi3e: xi4e, xi4e: u2 - u2r,
    eta_r: xi2r * xi3r, xi1r: xi2r, xi2r: u1r, xi3r: xi4r, xi4r: u2r,
    u1r: u1r_d, u2r: None, u1r_d: None,
}


def abstract_signals():
    """Signals in the paper's error coordinates; the reference obeys (31)."""
    def dt(e):
        return time_derivative(e, ABSTRACT_RATES)
    return Signals(eta_e=eta_e, xi1e=xi1e, xi2e=xi2e, xi3e=xi3e, xi4e=xi4e, xi2r=xi2r,
                   xi3r=xi3r, u1r=u1r, u2r=u2r, eta_e_dot_actual=ABSTRACT_RATES[eta_e], dt=dt)


@memo.step
def abstract_laws(variant):
    """:func:`backstepping` on :func:`abstract_signals`."""
    return backstepping(abstract_signals(), variant)


# --------------------------------------------------------------------------- concrete setting
def reference_normal_coordinates():
    """(eta_r, xi1r, xi2r, xi3r, xi4r, xi2r-dot, xi4r-dot) from the reference jet.

    Notes
    -----
    eta_r = psi(x_r, y_r, theta_r), xi1r = theta_r, xi2r = theta_r', xi3r = h2(x_r, y_r,
    theta_r), xi4r = d/dt xi3r, u1r = theta_r'', u2r = d^2/dt^2 xi3r (time derivatives of
    the actual reference signals).
    """
    on_ref = {x0: xr, y0: yr, theta: thr}
    eta_r_ = substitute(nf.psi(), on_ref)
    xi3r_ = substitute(nf.outputs()[1], on_ref)
    xi4r_ = time_derivative(xi3r_, REF_RATE)
    u2r_ = time_derivative(xi4r_, REF_RATE)
    return {"eta_r": eta_r_, "xi1r": thr, "xi2r": thr_d, "xi3r": xi3r_, "xi4r": xi4r_,
            "u1r": thr_dd, "u2r": u2r_}


@memo.step
def reference_feasibility_residual():
    """rho = d(eta_r)/dt - xi2r xi3r = x_r' sin(theta_r) - y_r' cos(theta_r).

    Notes
    -----
    The reference model (31) requires rho = 0 (the reference heading is tangent to the
    reference path).  A reference with rho != 0 (for instance the circle (74) with the
    heading rate of Table 2) cannot be tracked exactly by a nonholonomic robot.
    """
    ref = reference_normal_coordinates()
    return sp.simplify(time_derivative(ref["eta_r"], REF_RATE) - ref["xi2r"] * ref["xi3r"])


#: Rates of the normal coordinates along the closed plant (30) (u1, u2 symbolic) and of
#: the reference jet.
CONCRETE_RATES = {eta: xi2 * xi3, xi1: xi2, xi2: u1, xi3: xi4, xi4: u2, **REF_RATE}


def concrete_signals():
    """Signals in normal coordinates of the state and the reference jet."""
    ref = reference_normal_coordinates()

    def dt(e):
        return time_derivative(e, CONCRETE_RATES)
    e_eta = eta - ref["eta_r"]
    return Signals(eta_e=e_eta, xi1e=xi1 - ref["xi1r"], xi2e=xi2 - ref["xi2r"],
                   xi3e=xi3 - ref["xi3r"], xi4e=xi4 - ref["xi4r"], xi2r=ref["xi2r"],
                   xi3r=ref["xi3r"], u1r=ref["u1r"], u2r=ref["u2r"],
                   eta_e_dot_actual=dt(e_eta), dt=dt)


@memo.step
def controller(variant):
    """The full controller in state coordinates for ``variant``: torques and diagnostics.

    Returns
    -------
    dict
        ``tau`` (2x1, eq. (23)), ``u`` (2x1), and the scalars ``D``, ``xi1e``, ``z1``, ``z2``,
        ``z3``, ``eta_e``, ``V`` and ``phi2_num`` (phi2 = -phi2_num / D) as functions of (x, reference jet, parameters, gains).

    Notes
    -----
    :math:`\\tau = \\beta(x)^{-1}(u - \\alpha(x))` (23) with u = (u1, u2) from (39), (54).
    """
    s = concrete_signals()
    law = backstepping(s, variant)
    to_x = dict(zip(NORMAL, nf.diffeomorphism()))
    alpha, beta = nf.alpha_beta()
    u = substitute(sp.Matrix([law["u1"], law["u2"]]), to_x)
    tau = beta.inv() * (u - alpha)
    diag = {"D": law["D"], "xi1e": s.xi1e, "z1": law["z1"], "z2": law["z2"], "z3": law["z3"],
            "eta_e": s.eta_e, "V": law["V"]}
    # numerator N of phi2 = -N / D (43): what the singularity test weighs against D
    diag["phi2_num"] = sp.cancel(-law["phi2"] * law["D"])
    diag = {k: substitute(v, to_x) for k, v in diag.items()}
    return {"tau": tau, "u": u, **diag}


DIAGNOSTICS = ("D", "xi1e", "z1", "z2", "z3", "eta_e", "V")
"""Diagnostic outputs of the controller, in this order (see :func:`controller`)."""

__all__ = ["VARIANTS", "Algebra", "SYMPY", "Signals", "eta_e_dot_model", "backstepping", "abstract_signals",
           "abstract_laws", "reference_normal_coordinates", "reference_feasibility_residual",
           "concrete_signals", "controller", "DIAGNOSTICS", "STATE", "xi1r", "xi4r", "u1r_d"]


# --------------------------------------------------------------------------- Lyapunov analysis
def to_z(expr, variant):
    """Rewrite an expression of the abstract errors in (eta_e, xi1e, z1, z2, z3).

    Notes
    -----
    xi2e = z1 + phi1, xi3e = z2 + phi2, xi4e = z3 + phi3 (the changes of variables of
    (37), (49), (53)); the reference symbols stay.
    """
    law = abstract_laws(variant)
    sub = {xi2e: sp.Symbol("z1", real=True) + law["phi1"]}
    z2s, z3s = sp.symbols("z2 z3", real=True)
    sub[xi3e] = z2s + law["phi2"]
    phi3 = sp.sympify(law["phi3"]).subs(sub)
    out = sp.sympify(expr).subs(sub)
    return out.subs(xi4e, z3s + phi3)


def lyapunov_derivative(V, variant, *, close_u1=True, close_u2=True):
    """dV/dt along the error dynamics (33)-(34), with the laws of ``variant`` plugged in.

    Parameters
    ----------
    V : sympy.Expr in the abstract errors (and z's through the laws)
    close_u1, close_u2 : substitute the control laws (39), (54) for u1, u2 (else keep them)

    Returns
    -------
    sympy.Expr in (eta_e, xi1e, z1, z2, z3), the reference symbols and gains.
    """
    law = abstract_laws(variant)
    Vdot = abstract_signals().dt(V)
    if close_u1:
        Vdot = Vdot.subs(u1, law["u1"])
    if close_u2:
        Vdot = Vdot.subs(u2, law["u2"])
    return to_z(Vdot, variant)




def heading_form(expr):
    """``expr`` (the tracking torques, a state update, ...) as F(sin theta, cos theta,
    theta - theta_r, other inputs).

    Returns
    -------
    (F, (S, C, e)) : sympy Matrix, symbols
        ``F`` in the symbols ``S`` = sin theta, ``C`` = cos theta, ``e`` = theta - theta_r
        and the other inputs (no theta, no theta_r).

    Raises
    ------
    ValueError
        If theta remains outside sin/cos once theta_r = theta - e: the expression would then
        depend on the representation of the heading.

    Notes
    -----
    With theta_r = theta - e, :func:`sympy.expand_trig` turns every sin/cos of theta_r and of
    the angles built from it into polynomials in sin(theta), cos(theta) and trig functions of
    e; if theta then appears only in sin(theta) and cos(theta), the expression is
    F(sin theta, cos theta, theta - theta_r, other inputs), so a shift of both theta and
    theta_r by 2 pi n leaves it unchanged, and the C step functions may take theta_r in the
    representation nearest theta (heading error in (-pi, pi]) whatever representation the
    caller uses for either.
    """
    from .symbols import thr
    e = sp.Symbol("e_theta", real=True)
    S, C = sp.symbols("S_theta C_theta", real=True)
    F = sp.Matrix(expr).subs(thr, theta - e).applyfunc(sp.expand_trig).subs(
        {sp.sin(theta): S, sp.cos(theta): C})
    if theta in F.free_symbols or thr in F.free_symbols:
        raise ValueError("theta appears outside sin/cos at fixed theta - theta_r")
    return F, (S, C, e)
