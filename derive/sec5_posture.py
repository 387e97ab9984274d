"""Section 5: posture stabilization, eqs. (59)-(73) and Theorem 3.

Posture stabilization is the tracking law of :mod:`derive.sec4_tracking` with every
reference signal set to zero (as the paper argues): ``xi_ie -> xi_i``, ``eta_e -> eta``.
"""
from __future__ import annotations


import sympy as sp

from . import memo
from . import sec4_tracking as trk
from .symbols import (substitute, eta, eta_e, u1, u1r, u1r_d, u2, u2r, xi1, xi1e, xi2, xi2e,
                      xi2r, xi3, xi3e, xi3r, xi4, xi4e, xi4r, z1, z2, z3)

#: Zero reference: the error coordinates become the normal coordinates.
ZERO_REFERENCE = {xi2r: 0, xi3r: 0, xi4r: 0, u1r: 0, u2r: 0, u1r_d: 0}
TO_NORMAL = {eta_e: eta, xi1e: xi1, xi2e: xi2, xi3e: xi3, xi4e: xi4}


def on_zero_reference(expr):
    """Set the reference to zero and rename errors to normal coordinates."""
    return substitute(sp.sympify(expr).subs(ZERO_REFERENCE), TO_NORMAL)


@memo.step
def posture_laws(variant):
    """The laws of :func:`derive.sec4_tracking.abstract_laws` on the zero reference."""
    return {k: on_zero_reference(v) for k, v in trk.abstract_laws(variant).items()}


#: Rates of (59)-(60), u1 and u2 symbolic.
POSTURE_RATES = {eta: xi2 * xi3, xi1: xi2, xi2: u1, xi3: xi4, xi4: u2}


def closed_loop_xi_matrix():
    """The matrix of (70): (xi1, xi2)' = A (xi1, xi2) under u1 of (69)."""
    law = posture_laws("exact")
    rhs = sp.Matrix([xi2, sp.expand(law["u1"])])
    return rhs.jacobian([xi1, xi2])


@memo.step
def eigenvalues_70():
    """Decay rates lambda with eigenvalues -lambda of :func:`closed_loop_xi_matrix`."""
    A = closed_loop_xi_matrix()
    s = sp.Symbol("s")
    return tuple(sorted((sp.simplify(-root) for root in sp.solve(A.charpoly(s).as_expr(), s)),
                        key=sp.default_sort_key))


def expAt():
    """exp(A t) of (71) for distinct real decay rates, by Sylvester's formula."""
    A = closed_loop_xi_matrix()
    lam1, lam2, t = sp.symbols("lambda1 lambda2 t", real=True)
    Id = sp.eye(2)
    # eigenvalues -lam1, -lam2; A satisfies A^2 + (lam1+lam2) A + lam1 lam2 = 0
    E = ((A + lam2 * Id) * sp.exp(-lam1 * t) - (A + lam1 * Id) * sp.exp(-lam2 * t)) / (lam2 - lam1)
    return E, (lam1, lam2, t)


def c1_theorem3():
    """Discriminant of the characteristic polynomial of (70): C1 of Theorem 3."""
    A = closed_loop_xi_matrix()
    s = sp.Symbol("s")
    return sp.discriminant(A.charpoly(s).as_expr(), s)


@memo.step
def xi1_zero_crossing_condition():
    """When does xi1(t) of (71) cross zero for t > 0?

    Notes
    -----
    With decay rates lambda1 > lambda2 > 0, xi1(t) = c1 exp(-lambda1 t) + c2 exp(-lambda2 t)
    crosses zero at some t > 0 iff xi2(0)/xi1(0) < -lambda1 (derivation in the report).
    Returns the closed-form crossing time t*(xi1(0), xi2(0)).
    """
    E, (lam1, lam2, t) = expAt()
    x10, x20 = sp.symbols("xi1_0 xi2_0", real=True)
    e1, e2 = sp.symbols("e1 e2")
    xi1_t = (E * sp.Matrix([x10, x20]))[0]
    lin = sp.expand(xi1_t.subs({sp.exp(-lam1 * t): e1, sp.exp(-lam2 * t): e2}))
    c1 = sp.factor(lin.coeff(e1))
    c2 = sp.factor(lin.coeff(e2))
    xi1_t = c1 * sp.exp(-lam1 * t) + c2 * sp.exp(-lam2 * t)
    tstar = sp.log(-c1 / c2) / (lam1 - lam2)
    return xi1_t, (c1, c2), tstar, (x10, x20)


def lyapunov_73_derivative(variant="exact"):
    """dV/dt of V (73) along the closed loop (67)-(68) with the controls (69).

    Returns the derivative expressed in (xi1, z1, eta, z2, z3).
    """
    law = posture_laws(variant)
    V = law["V"]
    rates = dict(POSTURE_RATES)
    rates[xi2] = law["u1"]
    rates[xi4] = law["u2"]
    Vdot = sum(sp.diff(V, s) * rates[s] for s in (eta, xi1, xi2, xi3, xi4))
    return to_z_coordinates(Vdot, variant)


def to_z_coordinates(expr, variant="exact"):
    """Rewrite an expression of (eta, xi1..xi4) in (eta, xi1, z1, z2, z3)."""
    law = posture_laws(variant)
    sub = {xi2: z1 + law["phi1"]}
    xi3_of = sp.solve(sp.Eq(z2, law["z2"]), xi3)[0]
    sub[xi3] = xi3_of
    phi3 = sp.sympify(law["phi3"]).subs(sub)
    sub[xi4] = z3 + phi3
    return sp.sympify(expr).subs(sub)


# --------------------------------------------------------------------------- extension: parking
# Not in the paper: what the shipped posture mode adds around the law (62)/(69).
x_g, y_g, theta_g = sp.symbols("x_g y_g theta_g", real=True)
#: Goal pose (x_g, y_g, theta_g) of the posture mode.
GOAL = (x_g, y_g, theta_g)
#: Terminal-mode parameters (pos_in, pos_out, th_in, th_out, w_in, k_d, k_p, phi2_park,
#: phi2_turn, th_turn): inner/outer position tolerance [m], inner/outer heading tolerance
#: [rad], wheel-speed entry bound [rad/s], damping [N m s/rad] and stiffness [N m/rad] of the
#: hold, the bound on |phi2| of (62) beyond which the mode parks early inside the outer
#: tolerances [m], and the turn in place outside them: when the law asks for |phi2| >=
#: phi2_turn [m] the mode first rotates the robot (the hold about its own position) to
#: th_turn [rad] off the goal heading, once per approach.
PARK = sp.symbols("pos_in pos_out th_in th_out w_in k_d k_p phi2_park phi2_turn th_turn",
                  real=True)
PARK_NAMES = ("pos_in", "pos_out", "th_in", "th_out", "w_in", "k_d", "k_p", "phi2_park",
              "phi2_turn", "th_turn")
PARK_UNITS = ("m", "m", "rad", "rad", "rad/s", "N*m*s/rad", "N*m/rad", "m", "m", "rad")


def goal_frame_state(wrap=True):
    """The state x expressed in the frame of the goal pose.

    Parameters
    ----------
    wrap : bool
        Wrap the heading error into (-pi, pi] (as the generated code does); without it the
        heading is theta - theta_g (the same pose, used for the invariance proof).

    Returns
    -------
    tuple of sympy.Expr
        (x0', y0', theta', omega_r, omega_l).

    Notes
    -----
    :math:`(x_0', y_0') = R(-\\theta_g)\\,(x_0 - x_g, y_0 - y_g)`,
    :math:`\\theta' = \\mathrm{atan2}(\\sin(\\theta-\\theta_g), \\cos(\\theta-\\theta_g))`;
    the wheel speeds are frame-independent.  The plant (13) is invariant under this rigid
    motion (:func:`plant_goal_frame_residual`), so the posture law (62)/(69) with the zero
    reference, applied to x', parks the robot at the goal.  The normal coordinates (27)
    themselves are not invariant (eta and xi3 depend on the world frame), which is why the
    state is moved, not the reference.
    """
    from .symbols import omega_l, omega_r, theta, x0, y0
    c, s = sp.cos(theta_g), sp.sin(theta_g)
    dx, dy = x0 - x_g, y0 - y_g
    dth = theta - theta_g
    th = sp.atan2(sp.sin(dth), sp.cos(dth)) if wrap else dth
    return (c * dx + s * dy, -s * dx + c * dy, th, omega_r, omega_l)


def plant_goal_frame_residual():
    """d/dt G(x) - f(G(x), tau) along the plant, for the goal-frame map G (no wrap).

    Zero means: the state in the goal frame obeys the very same model (13), for every goal.
    """
    from . import sec2_model
    from .symbols import STATE, TAU
    G = sp.Matrix(goal_frame_state(wrap=False))
    f = sp.Matrix(sec2_model.xdot())
    Gdot = G.jacobian(STATE) * f
    fG = substitute(f, dict(zip(STATE, G)))
    return sp.simplify(Gdot - fG), TAU


def park_errors():
    """Distances the terminal mode compares with its tolerances.

    Returns
    -------
    tuple of sympy.Expr
        In the state symbols, to be evaluated on the state in the goal frame
        (:func:`goal_frame_state`): (distance to the goal [m], absolute heading error
        [rad], largest absolute wheel speed [rad/s]).

    Notes
    -----
    :math:`e_p = \\sqrt{x_0'^2 + y_0'^2}`, :math:`e_\\theta = |\\theta'|`,
    :math:`w = \\max(|\\omega_r|, |\\omega_l|)`.
    """
    from .symbols import omega_l, omega_r, theta, x0, y0
    return (sp.sqrt(x0 ** 2 + y0 ** 2), sp.Abs(theta), sp.Max(sp.Abs(omega_r), sp.Abs(omega_l)))


def phi2_terms():
    """(D, N) of phi2 = -N / D (62) on the zero reference, in the state symbols.

    The posture mode weighs them against its ``phi2_park`` bound: inside the outer
    tolerances a law that asks for |phi2| beyond it is about to make an excursion much
    larger than the remaining error (its exact cancellation is lost to rounding or noise),
    so the mode parks instead.
    """
    from . import sec4_tracking as trk
    from .symbols import REF
    c = trk.controller("exact")
    zero = {s_: 0 for s_ in REF}
    return tuple(sp.simplify(sp.sympify(c[k]).subs(zero)) for k in ("D", "phi2_num"))


def hold_angles():
    """Wheel rolling angles phi = W^-1 (x0', theta') of the parked hold, in the state symbols.

    Evaluated on the state in the goal frame: the angles the wheels would roll to carry the
    robot from the goal along its heading to (x0', theta'), by the inverse of (7).
    """
    from . import sec2_model
    from .symbols import theta, x0
    return tuple(sp.simplify(e) for e in sec2_model.wheel_to_body().inv()
                 * sp.Matrix([x0, theta]))


def hold_torque():
    """Torque of the parked mode: a spring-damper on the wheels' rolling angles.

    Notes
    -----
    :math:`\\tau = -k_p\\,\\varphi - k_d\\,(\\omega_r, \\omega_l)`, with
    :math:`\\varphi = W^{-1}(x_0', \\theta')` (:func:`hold_angles`).  With
    :math:`V = \\tfrac12 \\omega^T \\bar M \\omega + \\tfrac12 k_p |\\varphi|^2` the plant (12)
    and the kinematics (8) give :math:`\\dot V = -k_d|\\omega|^2 + k_p (\\varphi_r+\\varphi_l)
    \\, v(\\cos\\theta' - 1)/r` (record (P2)): the last term is of second order in
    theta', so the hold is a passive spring-damper near the goal; it pulls the longitudinal
    and heading errors to zero and leaves the (small) lateral error of the entry.
    """
    from .symbols import omega_l, omega_r
    k_d, k_p = PARK[5], PARK[6]
    ph = hold_angles()
    return (-k_p * ph[0] - k_d * omega_r, -k_p * ph[1] - k_d * omega_l)


def hold_energy_rate():
    """(dV/dt along the plant under the hold, the claimed form) of :func:`hold_torque`."""
    from . import sec2_model
    from .symbols import STATE, TAU, omega_l, omega_r, r, theta
    Mbar, _, _ = sec2_model.reduced_matrices()
    w = sp.Matrix([omega_r, omega_l])
    ph = sp.Matrix(hold_angles())
    k_d, k_p = PARK[5], PARK[6]
    V = (w.T * Mbar * w)[0] / 2 + k_p * (ph.T * ph)[0] / 2
    f = substitute(sp.Matrix(sec2_model.xdot()), dict(zip(TAU, hold_torque())))
    Vdot = sp.simplify(sum(sp.diff(V, s_) * f[i] for i, s_ in enumerate(STATE)))
    v = sec2_model.body_velocities()[0]
    claimed = -k_d * (omega_r ** 2 + omega_l ** 2) + k_p * (ph[0] + ph[1]) * v * (
        sp.cos(theta) - 1) / r
    return Vdot, claimed


x_p, y_p, theta_p = sp.symbols("x_p y_p theta_p", real=True)
#: Pose at the previous control sample (x_p, y_p, theta_p).
POSE_PREV = (x_p, y_p, theta_p)
dt_s = sp.Symbol("dt", positive=True)


@memo.step
def wheel_speeds_from_pose():
    """Mean wheel speeds over the last control period, from two successive poses.

    Returns
    -------
    tuple of sympy.Expr
        (omega_r, omega_l) estimates in the pose symbols of the state, :data:`POSE_PREV`
        and the period ``dt``.

    Notes
    -----
    :math:`\\Delta\\theta = \\mathrm{atan2}(\\sin(\\theta-\\theta_p), \\cos(\\theta-\\theta_p))`,
    :math:`\\theta_m = \\theta_p + \\Delta\\theta/2`,
    :math:`\\Delta s = (x_0 - x_p)\\cos\\theta_m + (y_0 - y_p)\\sin\\theta_m`, then the inverse
    of the wheel-to-body map (7) applied to :math:`(\\Delta s, \\Delta\\theta)/dt`.  On a circular
    arc (constant v, omega over the period) this returns omega exactly and
    :math:`v\\,\\sin(u)/u`, :math:`u = \\omega\\,dt/2` (:func:`arc_estimate`): a relative error
    :math:`(\\omega\\,dt)^2/24`, 4e-8 at 1 rad/s and 1 ms.  Used by the posture mode when the
    pose is measured much better than the wheel speeds (the paper's noise model: noise on the
    wheel speeds only).
    """
    from . import sec2_model
    from .symbols import theta, x0, y0
    dth = sp.atan2(sp.sin(theta - theta_p), sp.cos(theta - theta_p))
    thm = theta_p + dth / 2
    ds = (x0 - x_p) * sp.cos(thm) + (y0 - y_p) * sp.sin(thm)
    W = sec2_model.wheel_to_body()
    w = W.inv() * sp.Matrix([ds / dt_s, dth / dt_s])
    return tuple(sp.simplify(e) for e in w)


def arc_estimate():
    """The estimate of :func:`wheel_speeds_from_pose` on an exact circular arc.

    Returns ``(estimate, exact)`` as body velocities (v, omega), with the arc's v, omega and
    the start pose symbolic, for |omega dt| < pi (no wrap of the heading increment).
    """
    from . import sec2_model
    from .symbols import theta, x0, y0
    v, w = sp.symbols("v omega", positive=True)
    th1 = theta_p + w * dt_s
    arc = {x0: x_p + v / w * (sp.sin(th1) - sp.sin(theta_p)),
           y0: y_p - v / w * (sp.cos(th1) - sp.cos(theta_p)), theta: th1}
    est = substitute(sec2_model.wheel_to_body() * sp.Matrix(wheel_speeds_from_pose()), arc)
    # |omega dt| < pi: atan2(sin(omega dt), cos(omega dt)) = omega dt
    est = est.replace(sp.atan2(sp.sin(w * dt_s), sp.cos(w * dt_s)), w * dt_s)
    u = w * dt_s / 2
    return est, sp.Matrix([v * sp.sin(u) / u, w])
