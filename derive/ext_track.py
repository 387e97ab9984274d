"""Extension (our design, not the paper's): the tracking mode ``wmr_track_step``.

Why not the normal-form law of Sec. 4
-------------------------------------
The paper's law steers the lateral coordinate xi3 through the heading rate: its virtual
control phi2 = -N / D (43) divides by D = theta_r' - k1 (theta - theta_r).  For a reference
with its tangent heading (the usual case: a path a robot can follow) theta_r' is the path's
curvature times its speed, zero on a straight line, so D is zero as soon as the heading has
converged (record T0); and every torque of the law is a product of the gains k1..k5 with the
errors (about 0.5 N m per centimetre of z2 at Table 2), so under a torque limit of a real
floor (0.5 N m for the Table 1 robot) it saturates for any start that is not on the
reference, and clipping it loses the cancellation it relies on.  The tracking mode therefore
keeps the structure of integral backstepping but chooses its first virtual control in the
robot frame, where no division occurs:

Kinematic step (virtual control nu_c = (v_c, omega_c) for the body velocities (7))
---------------------------------------------------------------------------------
e_x = cos(theta) (x_r - x0) + sin(theta) (y_r - y0),
e_y = -sin(theta) (x_r - x0) + cos(theta) (y_r - y0),
e_theta = atan2(sin(theta_r - theta), cos(theta_r - theta)),
v_r = cos(theta_r) x_r' + sin(theta_r) y_r'  (reference speed along its heading),
g = 1 / sqrt(1 + (e_x^2 + e_y^2) / l_y^2),
v_c = cos(theta) x_r' + sin(theta) y_r' + k_x e_x,
omega_c = theta_r' + k_theta' sin(e_theta) + k_y v_r g e_y + k_iy chi_y,  chi_y' = v_r e_y,
k_theta' = sqrt(k_theta^2 + 4 k_y v_r^2) (the heading gain scheduled on the reference
speed: the heading-lateral loop is never less than critically damped).

With l_y = +inf (g = 1) and a reference that obeys (31) (x_r' sin theta_r = y_r' cos theta_r)
this is Kanayama's law (v_c = v_r cos(e_theta) + k_x e_x); g bounds the heading rate a large
position error asks (|g e_y| < l_y), which keeps the heading loop within what the torque
limit can turn.  For a reference that does not obey (31) (the Sec. 6 references, whose
heading turns at 5 rad/s) v_c passes the part of the reference velocity along the present
heading, which is all the robot can follow (the rest is the residual (31) admits).

Dynamic step (integral backstepping on z = nu - nu_f)
------------------------------------------------------
a = nu_f' - k_v z - k_i chi_nu + (g e_x, sin(e_theta) / k_y),  chi_nu' = z,
tau = Bbar^-1 (Mbar W^-1 a + Cbar omega)     (the inverse of (12) in body velocities),
with nu_f = nu_c and nu_f' = nu_c' (exact total derivative along the kinematics and the
reference) while no limit is active.  The term (g e_x, sin(e_theta)/k_y) is the
backstepping cross term that cancels the coupling of the kinematic Lyapunov function to z
(record T2).

Bounded by design (what keeps |tau_i| within the limit)
-------------------------------------------------------
The torque (12) of a body acceleration a at body velocity nu is linear in a plus the
velocity terms; at rest its coefficients per unit v', per unit omega' and per unit omega^2
(the centripetal force m d omega^2 of a centre of mass off the axle) are c_v, c_w, c_c
(record T4).  The limit tau_b per wheel is split into budgets: the commanded accelerations
are limited to |v_f'| <= PHI_A tau_b / c_v and |omega_f'| <= PHI_W tau_b / c_w (the command
filter nu_f' = sat(nu_c' + l_f (nu_c - nu_f)), after Farrell, Polycarpou, Sharma, Dong,
IEEE TAC 54(6), 2009), the heading rate to |omega_c| <= sqrt(PHI_C tau_b / c_c) and, with a
motor line, the wheel speeds to WHEEL_FRACTION omega_free (1 - tau_b / tau_stall), where the
motor still gives tau_b; the rest of the budget (1 - PHI_A - PHI_W - PHI_C) is left to the
feedback k_v z + k_i chi_nu.  Only then is the torque scaled, tau <- sigma tau with
sigma = min(1, lim_i / |tau_i|) (the contract: |tau_i| <= min(tau_max, the motor line at
the measured wheel speed) at every call); the integrators advance at the rate sigma z
(anti-windup) and are bounded.

What is proven and what is measured
-----------------------------------
Proven symbolically (records T0-T4; T5 checks T2 along simulated loops): the inverse
dynamics gives nu' = a along (12); along the closed loop with the model matched, no limit
active and k_iy = 0, V = S(e_x, e_y) + (1 - cos e_theta)/k_y + |z|^2/2 + k_i |chi_nu|^2/2 with
S = l_y^2 (sqrt(1 + |e|^2 / l_y^2) - 1) has
V' = -k_x g e_x^2 - (k_theta'/k_y) sin^2(e_theta) - k_v |z|^2 - rho g e_y cos(e_theta) with
rho = x_r' sin(theta_r) - y_r' cos(theta_r) of (31): negative semidefinite for a reference
that obeys (31) (rho = 0) only; e_y then converges when v_r does not vanish (Kanayama's
argument), and not at all for a reference standing still (Brockett: no smooth law parks).
Measured only: everything with a limit active (filter, saturations, scaling), the
integrator chi_y, the wheel-speed observer, sampling, a plant other than the model (MuJoCo),
the Sec. 6 references (rho != 0): docs/benchmarks.md and the harness.
"""
from __future__ import annotations


import sympy as sp

from . import memo
from . import sec2_model as s2
from .symbols import (REF, REF_RATE, STATE, TAU, L, d, m, r, I_, theta, thr, thr_d, thr_dd,
                      x0, xr, xr_d, xr_dd, y0, yr, yr_d, yr_dd, omega_r, omega_l,
                      lambdify, time_derivative)

# ----------------------------------------------------------------------------- symbols
k_x, k_th, k_y, l_y, k_iy, k_v, k_i, l_f, l_w = sp.symbols(
    "k_x k_theta k_y l_y k_iy k_v k_i l_f l_w", positive=True)
#: gains of the tracking mode (ctx->kt), in this order
TGAINS = (k_x, k_th, k_y, l_y, k_iy, k_v, k_i, l_f, l_w)
TGAIN_NAMES = ("k_x", "k_theta", "k_y", "l_y", "k_iy", "k_v", "k_i", "l_f", "l_w")
TGAIN_UNITS = ("1/s", "1/s", "1/m^2", "m", "1/(m^2*s)", "1/s", "1/s^2", "1/s", "1/s")
TGAIN_DOC = ("longitudinal error gain", "heading error gain", "lateral error gain (Kanayama)",
             "position error beyond which the lateral term is bounded", "lateral integral gain (0: off)",
             "velocity-loop gain", "velocity-loop integral gain", "command-filter bandwidth",
             "wheel-speed observer gain")
#: default gains (our choice, measured on MuJoCo with both robots of robots/ at their
#: traction limits; time constants and lengths: the robot's size and limits enter through
#: the budgets).  The lateral loop's rate is k_y v_r^2 / k_theta, so a small k_theta lets
#: a slow path (0.05 m/s) converge in tens of seconds; the lateral integral is off (with
#: it the Sec. 6 circle's heading settles off by its bound and the tangent circle ends
#: 1 cm off at mu = 0.3, measured); the observer gain l_w = 10 1/s filters encoder counts
#: and noise enough that the paper's wheel-speed noise no longer lets a wheel slip on the
#: Sec. 6 lemniscate at 0.5 N m (at 20 1/s it slid once, at 34 s).
DEFAULT_TGAINS = (5.0, 1.0, 30.0, 0.1, 0.0, 20.0, 50.0, 50.0, 10.0)

#: budget fractions of the torque limit (accelerations v', omega', centripetal omega^2; the
#: rest is the feedback's), the fraction of the motor's speed the wheels may be commanded,
#: and the share of that speed the heading rate may take
PHI_A, PHI_W, PHI_C = 0.3, 0.3, 0.3
WHEEL_FRACTION = 0.9
TURN_SHARE = 0.8
#: the integrators' bounds: k_i |chi_nu| within CHI_NU_SHARE of the acceleration budget,
#: k_iy |chi_y| within CHI_Y_SHARE of the heading-rate limit
CHI_NU_SHARE = 0.5
CHI_Y_SHARE = 0.05
#: with a motor line and no torque limit, the budget is this share of the stall torque
STALL_SHARE = 0.5

chi_y = sp.Symbol("chi_y", real=True)
a_v, a_w = sp.symbols("a_v a_w", real=True)          # commanded body accelerations
z_v, z_w = sp.symbols("z_v z_w", real=True)          # velocity errors nu - nu_f
chi_v, chi_w = sp.symbols("chi_v chi_w", real=True)  # their integrals


def body_velocity():
    """(v, omega) of eq. (7) from the wheel speeds in the state."""
    v, w = s2.body_velocities()
    return sp.simplify(v), sp.simplify(w)


def tracking_errors():
    """(e_x, e_y, e_theta): the position error in the robot frame and the heading error.

    Notes
    -----
    .. math:: e_x = \\cos\\theta\\,(x_r - x_0) + \\sin\\theta\\,(y_r - y_0),\\quad
              e_y = -\\sin\\theta\\,(x_r - x_0) + \\cos\\theta\\,(y_r - y_0),

    :math:`e_\\theta = \\mathrm{atan2}(\\sin(\\theta_r-\\theta), \\cos(\\theta_r-\\theta))`,
    in :math:`(-\\pi, \\pi]` whatever the representation of either heading.
    """
    ex = sp.cos(theta) * (xr - x0) + sp.sin(theta) * (yr - y0)
    ey = -sp.sin(theta) * (xr - x0) + sp.cos(theta) * (yr - y0)
    eth = sp.atan2(sp.sin(thr - theta), sp.cos(thr - theta))
    return ex, ey, eth


def reference_speed():
    """v_r = cos(theta_r) x_r' + sin(theta_r) y_r', the reference speed along its heading."""
    return sp.cos(thr) * xr_d + sp.sin(thr) * yr_d


def error_weight(ex, ey):
    """g = 1 / sqrt(1 + (e_x^2 + e_y^2) / l_y^2): the gradient of the radial potential
    S = l_y^2 (sqrt(1 + |e|^2 / l_y^2) - 1) is g (e_x, e_y), so g e_y is bounded by l_y and
    the rotation terms omega (e_x e_y - e_y e_x) of S' still cancel."""
    return 1 / sp.sqrt(1 + (ex**2 + ey**2) / l_y**2)


def position_potential(ex, ey):
    """S(e) = l_y^2 (sqrt(1 + |e|^2 / l_y^2) - 1): positive definite, radially unbounded,
    gradient g (e_x, e_y) (:func:`error_weight`)."""
    return l_y**2 * (sp.sqrt(1 + (ex**2 + ey**2) / l_y**2) - 1)


def heading_gain(vr):
    """sqrt(k_theta^2 + 4 k_y v_r^2): the heading gain, scheduled on the reference speed so
    that the linearised heading-lateral loop e_y' = v_r e_theta, e_theta' = -k_theta'
    e_theta - k_y v_r e_y (damping ratio k_theta' / (2 abs(v_r) sqrt(k_y))) is never less
    than critically damped, and k_theta at rest.  V has no k_theta, so T2 holds for any
    positive schedule."""
    return sp.sqrt(k_th**2 + 4 * k_y * vr**2)


def command(eth=None):
    """The kinematic virtual control (v_c, omega_c).

    Parameters
    ----------
    eth : sympy.Expr, optional
        The heading error to use (default: the atan2 form of :func:`tracking_errors`).

    Notes
    -----
    .. math:: v_c = \\cos\\theta\\,\\dot x_r + \\sin\\theta\\,\\dot y_r + k_x e_x,\\quad
              \\omega_c = \\dot\\theta_r + k_\\theta \\sin e_\\theta
              + k_y v_r\\,g\\,e_y + k_{iy}\\chi_y,

    g of :func:`error_weight`.  With l_y = +inf (g = 1) this is Kanayama's law; g keeps the
    heading rate a large position error asks within k_y abs(v_r) l_y.
    """
    ex, ey, eth0 = tracking_errors()
    eth = eth0 if eth is None else eth
    g = error_weight(ex, ey)
    vc = sp.cos(theta) * xr_d + sp.sin(theta) * yr_d + k_x * ex
    vr = reference_speed()
    wc = thr_d + heading_gain(vr) * sp.sin(eth) + k_y * vr * g * ey + k_iy * chi_y
    return vc, wc


def kinematic_rates():
    """d/dt of the pose, the reference jet and chi_y along the kinematics (8)."""
    v, w = body_velocity()
    _, ey, _ = tracking_errors()
    rates = dict(REF_RATE)
    rates.update({x0: v * sp.cos(theta), y0: v * sp.sin(theta), theta: w, chi_y: chi_y_rate()})
    return rates


def chi_y_rate():
    """chi_y' = v_r e_y: the lateral integral, weighted by the reference speed as the lateral
    term k_y v_r e_y is (for a heading reference of its own, whose v_r oscillates, it averages
    out; for a path, the loop's damping does not depend on the speed)."""
    _, ey, _ = tracking_errors()
    return reference_speed() * ey


@memo.step
def command_rate():
    """The exact total time derivative (v_c', omega_c') along the kinematics and the jet.

    Notes
    -----
    Uses x_r'', y_r'' and theta_r'' of the reference jet.  Taken with e_theta written as
    theta_r - theta inside sin/cos (the same values and derivative as the atan2 form, which
    enters only through sin and cos), so no atan2 is differentiated.
    """
    rates = kinematic_rates()
    vc, wc = command(eth=thr - theta)
    return tuple(time_derivative(c, rates) for c in (vc, wc))


def cross_terms():
    """The backstepping cross terms (g e_x, sin(e_theta) / k_y) of the dynamic step (they
    cancel the coupling of the kinematic Lyapunov function to z)."""
    ex, ey, eth = tracking_errors()
    return error_weight(ex, ey) * ex, sp.sin(eth) / k_y


@memo.step
def inverse_dynamics():
    """Wheel torques of a body acceleration a = (a_v, a_w) at the state x, from (12).

    Notes
    -----
    .. math:: \\tau = \\bar B^{-1}(\\bar M\\,W^{-1} a + \\bar C\\,\\omega),

    :math:`\\omega = (\\omega_r, \\omega_l)`, :math:`W` of eq. (7).
    """
    Mbar, Cbar, Bbar = s2.reduced_matrices()
    W = s2.wheel_to_body()
    w = sp.Matrix([omega_r, omega_l])
    wdot = W.inv() * sp.Matrix([a_v, a_w])
    tau = Bbar.inv() * (Mbar * wdot + Cbar * w)
    return tuple(sp.simplify(t) for t in tau)


@memo.step
def budget_coefficients():
    """(c_v, c_w, c_c): wheel torque per unit v', per unit omega', per unit omega^2 at rest.

    Notes
    -----
    c_v = |tau_r| for a = (1, 0) at rest, c_w = |tau_r| for a = (0, 1) at rest (by the
    symmetry of (12) |tau_l| is the same), c_c = |tau_r| for a = 0 while turning in place
    at omega = 1 rad/s (omega_r = -omega_l = L/r): the centripetal force m d omega^2 on a
    centre of mass at d from p0.
    """
    tau = sp.Matrix(inverse_dynamics())
    rest = {omega_r: 0, omega_l: 0}
    spin = {omega_r: L / r, omega_l: -L / r}
    cv = sp.simplify(tau[0].subs(rest).subs({a_v: 1, a_w: 0}))
    cw = sp.simplify(tau[0].subs(rest).subs({a_v: 0, a_w: 1}))
    cc = sp.simplify(tau[0].subs(spin).subs({a_v: 0, a_w: 0}))
    return cv, cw, sp.Abs(cc) if cc.is_negative else cc


def lyapunov():
    """V = S(e_x, e_y) + (1 - cos e_theta)/k_y + |z|^2/2 + k_i |chi_nu|^2/2."""
    ex, ey, eth = sp.symbols("e_x e_y e_theta", real=True)
    return (position_potential(ex, ey) + (1 - sp.cos(eth)) / k_y
            + (z_v**2 + z_w**2) / 2 + k_i * (chi_v**2 + chi_w**2) / 2)


@memo.step
def closed_loop_lyapunov_rate():
    """(V' along the closed loop, the claimed right-hand side) with the model matched, no
    limit active, nu_f = nu_c and k_iy = 0 (record T2).

    Notes
    -----
    The error dynamics in the robot frame, for any reference:
    :math:`\\dot e_x = \\omega e_y + h(\\theta)\\cdot\\dot p_r - v`,
    :math:`\\dot e_y = -\\omega e_x + n(\\theta)\\cdot\\dot p_r`,
    :math:`\\dot e_\\theta = \\dot\\theta_r - \\omega`, with
    :math:`n(\\theta)\\cdot\\dot p_r = v_r\\sin e_\\theta - \\rho\\cos e_\\theta`;
    v = v_c + z_v, omega = omega_c + z_w, z' = a - nu_c' (the inverse dynamics gives nu' = a).
    Claimed: :math:`\\dot V = -k_x g e_x^2 - (k_\\theta/k_y)\\sin^2 e_\\theta - k_v|z|^2
    - \\rho\\,g\\,e_y\\cos e_\\theta`.
    """
    ex, ey, eth = sp.symbols("e_x e_y e_theta", real=True)
    vr, rho = sp.symbols("v_r rho", real=True)
    thd = thr_d
    # the reference velocity in the robot frame: along h(theta), along n(theta)
    along = vr * sp.cos(eth) + rho * sp.sin(eth)      # h(theta) . p_r'
    across = vr * sp.sin(eth) - rho * sp.cos(eth)     # n(theta) . p_r'
    g = error_weight(ex, ey)
    kth = heading_gain(vr)
    wc = thd + kth * sp.sin(eth) + k_y * vr * g * ey
    vc = along + k_x * ex
    v = vc + z_v
    w = wc + z_w
    dex = w * ey + along - v
    dey = -w * ex + across
    deth = thd - w
    # z' = a - nu_c' with a = nu_c' - k_v z - k_i chi + cross terms
    dzv = -k_v * z_v - k_i * chi_v + g * ex
    dzw = -k_v * z_w - k_i * chi_w + sp.sin(eth) / k_y
    V = lyapunov()
    Vdot = (sp.diff(V, ex) * dex + sp.diff(V, ey) * dey + sp.diff(V, eth) * deth
            + sp.diff(V, z_v) * dzv + sp.diff(V, z_w) * dzw
            + sp.diff(V, chi_v) * z_v + sp.diff(V, chi_w) * z_w)
    claimed = (-k_x * g * ex**2 - kth / k_y * sp.sin(eth)**2 - k_v * (z_v**2 + z_w**2)
               - rho * g * ey * sp.cos(eth))
    return sp.expand(Vdot), claimed


def error_dynamics_residual():
    """The robot-frame error dynamics used in T2, against the kinematics (8) (record T1b).

    Returns the residuals of e_x', e_y', e_theta' (computed by the chain rule from the
    definitions of :func:`tracking_errors` with e_theta = theta_r - theta) minus the forms
    of :func:`closed_loop_lyapunov_rate` (with v, omega the body velocities)."""
    v, w = body_velocity()
    rates = kinematic_rates()
    ex, ey, _ = tracking_errors()
    u = thr - theta
    vr = reference_speed()
    from .sec4_tracking import reference_feasibility_residual
    rho = reference_feasibility_residual()
    along = vr * sp.cos(u) + rho * sp.sin(u)
    across = vr * sp.sin(u) - rho * sp.cos(u)
    res = [time_derivative(ex, rates) - (w * ey + along - v),
           time_derivative(ey, rates) - (-w * ex + across),
           time_derivative(u, rates) - (thr_d - w)]
    return sp.Matrix([sp.simplify(sp.expand_trig(sp.expand(e))) for e in res])


def inverse_dynamics_residual():
    """nu' along (12) under tau = inverse_dynamics() minus a (record T1): zero."""
    f, g = s2.state_space()
    tau = sp.Matrix(inverse_dynamics())
    wdot = (f + g * tau)[3:, :]
    W = s2.wheel_to_body()
    return sp.simplify(W * wdot - sp.Matrix([a_v, a_w]))


def straight_line_D():
    """D of (43) for a reference whose heading does not turn, theta_r' = 0 (record T0)."""
    from . import sec4_tracking as trk
    from .symbols import xi2r
    return sp.expand(trk.abstract_laws("exact")["D"].subs(xi2r, 0))


__all__ = ["TGAINS", "TGAIN_NAMES", "TGAIN_UNITS", "DEFAULT_TGAINS", "tracking_errors",
           "command", "command_rate", "cross_terms", "inverse_dynamics",
           "budget_coefficients", "closed_loop_lyapunov_rate", "inverse_dynamics_residual",
           "error_dynamics_residual"]


# ----------------------------------------------------------------------------- closed loop
def simulate_lyapunov(shape="circle", tangent=True, t_end=20.0, seed=0, params=None, grid=1000):
    """V along a simulated closed loop against the claimed right-hand side (record T5).

    The continuous closed loop of the design assumptions: the kinematics (8), the inverse
    dynamics realised exactly (nu' = a), nu_f = nu_c (no limit active), k_iy = 0; the
    reference (74)/(75) with its tangent heading (rho = 0) or the heading rate of Table 2.

    Returns
    -------
    dict
        ``t``, ``V``, ``Vdot_fd`` (central differences of V), ``claim`` (the feasible
        right-hand side -k_x g e_x^2 - (k_theta'/k_y) sin^2 e_theta - k_v |z|^2) and
        ``rho_term`` (-rho g e_y cos e_theta), on the same grid.
    """
    import math

    import numpy as np
    from scipy.integrate import solve_ivp
    from . import params as P
    from . import sec6_simulation as s6
    from .symbols import PARAMS
    p = P.table1().as_tuple() if params is None else params
    kt = dict(zip(TGAINS, DEFAULT_TGAINS))
    kt[k_iy] = 0.0
    refs = P.load_tables()["references"][shape]
    A, w = refs["A"], refs["w"]
    if tangent:
        jet = s6.tangent_jet_raw(shape)
        sub = {s6.A: A, s6.w: w, s6.th0: 0.0, s6.thd: 0.0}
    else:
        jet = s6.reference_jet(shape)
        rate = P.table2_extra("tracking")["theta_r_d"]["value"]
        sub = {s6.A: A, s6.w: w, s6.th0: refs["theta_r0"], s6.thd: rate}
    jet_e = [sp.sympify(e).subs(sub) for e in jet]
    jet_f = lambdify(s6.t, jet_e, "numpy")
    jet_s = lambdify(s6.t, jet_e, "math", cse=True)    # scalar t: the right-hand side
    fixed = {**dict(zip(PARAMS, p)), **kt, chi_y: 0}
    # the state carries (v, omega); the expressions take the wheel speeds W^-1 (v, omega)
    Winv = np.array(lambdify(PARAMS, s2.wheel_to_body().inv(), "numpy")(*p), dtype=float)
    ex, ey, eth = tracking_errors()
    vc, wc = command()
    dvc, dwc = command_rate()
    xv, xw = cross_terms()
    g = error_weight(ex, ey)
    from .sec4_tracking import reference_feasibility_residual
    rho = reference_feasibility_residual()
    args = [x0, y0, theta, omega_r, omega_l, chi_v, chi_w, *REF]
    consts = list(fixed)
    cvals = [fixed[c] for c in consts]

    def lam(e, modules="numpy"):
        f = lambdify(args + consts, sp.sympify(e), modules, cse=modules == "math")
        return lambda *a: f(*a, *cvals)

    def point(s, jet):
        wr, wl = Winv[0, 0] * s[3] + Winv[0, 1] * s[4], Winv[1, 0] * s[3] + Winv[1, 1] * s[4]
        return [s[0], s[1], s[2], wr, wl, s[5], s[6], *jet]
    F = {n: lam(e) for n, e in (("vc", vc), ("wc", wc), ("ex", ex), ("ey", ey),
                                 ("eth", eth), ("g", g), ("rho", rho))}
    # one call per right-hand side, on floats: the math module's functions, shared terms once
    law = lam([vc, wc, dvc, dwc, xv, xw], "math")
    kv, ki = fixed[k_v], fixed[k_i]

    def rhs(t, s):
        s = [float(v) for v in s]
        vc_, wc_, dvc_, dwc_, xv_, xw_ = law(*point(s, jet_s(t)))
        zv, zw = s[3] - vc_, s[4] - wc_
        av = dvc_ - kv * zv - ki * s[5] + xv_
        aw = dwc_ - kv * zw - ki * s[6] + xw_
        th = s[2]
        return [s[3] * math.cos(th), s[3] * math.sin(th), s[4], av, aw, zv, zw]
    rng = np.random.default_rng([7, seed])
    r0 = jet_f(0.0)
    # a start off the reference, at rest: position within 0.3 m, heading within 0.5 rad
    s0 = [r0[0] + rng.uniform(-0.3, 0.3), r0[3] + rng.uniform(-0.3, 0.3),
          r0[6] + rng.uniform(-0.5, 0.5), 0.0, 0.0, 0.0, 0.0]
    tt = np.linspace(0.0, t_end, int(t_end * grid) + 1)
    sol = solve_ivp(rhs, (0.0, t_end), s0, t_eval=tt, rtol=1e-10, atol=1e-12, method="DOP853")
    S = sol.y
    a = point(S, np.array([np.broadcast_to(np.asarray(v, float), tt.shape) for v in jet_f(tt)]))
    e_x, e_y, e_t, gg = F["ex"](*a), F["ey"](*a), F["eth"](*a), F["g"](*a)
    zv, zw = S[3] - F["vc"](*a), S[4] - F["wc"](*a)
    Vn = lambdify([sp.Symbol("e_x", real=True), sp.Symbol("e_y", real=True),
                   sp.Symbol("e_theta", real=True), z_v, z_w, chi_v, chi_w],
                  lyapunov().subs(fixed), "numpy")
    V = Vn(e_x, e_y, e_t, zv, zw, S[5], S[6])
    kth_n = lam(heading_gain(reference_speed()))(*a)
    claim = (-fixed[k_x] * gg * e_x**2 - kth_n / fixed[k_y] * np.sin(e_t)**2
             - kv * (zv**2 + zw**2))
    rho_term = -F["rho"](*a) * gg * e_y * np.cos(e_t)
    Vdot = np.gradient(V, tt)
    return {"t": tt, "V": V, "Vdot_fd": Vdot, "claim": claim, "rho_term": rho_term}


def records():
    """The records of the report section of the tracking mode (extension, not the paper's):
    :func:`records_kernel`, then :func:`records_closed_loop`."""
    return records_kernel() + records_closed_loop()


def records_kernel():
    """The records T0-T4 of the tracking mode's section."""
    from .checks import compare
    from .symbols import k1, xi1e
    sec = "T"
    out = []
    out.append(compare("T0", "why the tracking mode does not use the normal-form law: D of (43) "
                       "for a reference whose heading does not turn (theta_r' = 0, a straight "
                       "path with its tangent heading) is -k1 xi1e, zero once the heading has "
                       "converged", -k1 * xi1e, straight_line_D(), section=sec, identity=True,
                       note="phi2 = -N / D then divides by zero: the paper's law is singular on "
                            "every straight stretch of a feasible path and ill-conditioned on "
                            "every slowly turning one (theta_r' = v_r kappa)."))
    out.append(compare("T1", "extension: the inverse dynamics tau = Bbar^-1 (Mbar W^-1 a + Cbar "
                       "omega) gives (v', omega') = a along the plant (12)",
                       sp.zeros(2, 1), inverse_dynamics_residual(), section=sec, identity=True))
    out.append(compare("T1b", "extension: error dynamics in the robot frame along (8): e_x' = "
                       "omega e_y + h.p_r' - v, e_y' = -omega e_x + v_r sin e_theta - rho cos "
                       "e_theta, e_theta' = theta_r' - omega", sp.zeros(3, 1),
                       error_dynamics_residual(), section=sec, identity=True,
                       note="rho = x_r' sin(theta_r) - y_r' cos(theta_r) of (31)."))
    Vdot, claimed = closed_loop_lyapunov_rate()
    out.append(compare("T2", "extension: along the closed loop V' = -k_x g e_x^2 - (k_theta'/k_y) "
                       "sin^2 e_theta - k_v |z|^2 - rho g e_y cos e_theta",
                       claimed, Vdot, section=sec,
                       note="Assumptions: the model is the plant (the inverse dynamics cancels "
                            "(12) exactly), no limit is active (nu_f = nu_c, sigma = 1), "
                            "k_iy = 0, continuous time. For a reference that obeys (31) "
                            "(rho = 0) V' <= 0: only semidefinite (no term in e_y, chi_nu); "
                            "e_y converges when v_r does not tend to 0 (Kanayama's argument), "
                            "never for a reference standing still. For the Sec. 6 references "
                            "(rho != 0) the last term is indefinite: only bounded errors follow "
                            "(T5). Everything with a limit active, the lateral integral, the "
                            "observer and the sampling is measured, not proven."))
    from .records import _heading_record
    from .model import spec as model_spec
    spec = model_spec("track")
    outs = [e for p in spec.outputs if p.name in ("cmd", "err", "dyn", "V") for e in p.entries]
    out.append(_heading_record("T3", "the tracking mode's kernel (virtual control, its "
                               "derivative, errors, cross terms, inverse dynamics)",
                               outs, sec, 5,
                               use="So wmr_track_step gives the same torques for a heading "
                                   "wrapped as a sensor gives it and for a continuous one; "
                                   "its state (filter, integrators, observer) does not hold "
                                   "the heading."))
    cv, cw, cc, *_ = (*budget_coefficients(),)
    out.append(compare("T4", "extension: budget coefficients at rest: torque per wheel per unit "
                       "v' is r/2 of m v', per unit omega' r/(2L) of I omega', per unit omega^2 "
                       "r/2 of the centripetal force m d omega^2",
                       sp.Matrix([r * m / 2, r * I_ / (2 * L), r * m * d / 2]),
                       sp.Matrix([cv, cw, cc]), section=sec,
                       note="Newton and Euler for the whole robot (I about p0, the centre of "
                            "mass at d from p0), each wheel carrying half the force; the "
                            "budgets of wmr_track_step divide the torque limit by these."))
    return out


def records_closed_loop():
    """The record T5 of the tracking mode's section: T2's claim along simulated closed loops
    (a part of its own: it needs neither the model nor the normal form)."""
    import numpy as np
    from .checks import claim
    sec = "T"
    out = []
    # closed-loop checks of T2 (the claim along simulated trajectories)
    lines = []
    worst = 0.0
    for j, shape in enumerate(("circle", "lemniscate")):
        sim = simulate_lyapunov(shape, tangent=True, seed=j)
        inner = slice(2, -2)
        err = np.abs(sim["Vdot_fd"] - sim["claim"])[inner]
        scale = max(1e-9, float(np.max(np.abs(sim["claim"][inner]))))
        worst = max(worst, float(np.max(err)) / scale)
        lines.append(f"{shape} with its tangent heading from a start 0.3 m / 0.5 rad off: "
                     f"max |V'_fd - claim| / max |claim| = {float(np.max(err)) / scale:.2e}, "
                     f"V from {sim['V'][0]:.3g} to {sim['V'][-1]:.3g} in 20 s")
    if not worst < 1e-3:
        from .checks import DerivationFailure
        raise DerivationFailure(f"(T5) V' along the closed loop differs from the claim: {worst:.3g}")
    sim = simulate_lyapunov("circle", tangent=False, seed=2)
    inner = slice(2, -2)
    res = np.abs(sim["Vdot_fd"] - sim["claim"] - sim["rho_term"])[inner]
    rel = float(np.max(res)) / max(1e-12, float(np.max(np.abs(sim["Vdot_fd"][inner]))))
    pos = float(np.mean(sim["Vdot_fd"][inner][sim["t"][inner] > 10] > 0))
    if not rel < 1e-2:
        from .checks import DerivationFailure
        raise DerivationFailure(f"(T5) V' on the Sec. 6 circle differs from T2: {rel:.3g}")
    lines.append(f"Sec. 6 circle (theta_r = 5 t, rho != 0): V' = claim + rho term within "
                 f"{rel:.1e} of max |V'|, V' > 0 at {100 * pos:.0f} % of the samples after "
                 f"10 s (the feasible claim fails there, as T2 says)")
    out.append(claim("T5", "extension: T2 checked along simulated closed loops (finite "
                     "differences of V against the claimed right-hand side)", "verified",
                     "; ".join(lines) + ". The simulation is the continuous loop of T2's "
                     "assumptions (model matched, no limits, k_iy = 0), integrated with DOP853 "
                     "(rtol 1e-10), V differentiated by central differences on a 1 ms grid (their error is second order: 6e-3 on a 5 ms grid, 2.5e-4 on 1 ms).",
                     section=sec))
    return out


# ----------------------------------------------------------------------------- approach
#: the share of the tracking mode's limits a planned approach uses (the rest is feedback's)
PLAN_SHARE = 0.5
#: below this distance the approach does not turn toward the goal position first [m]
D_MIN = 1e-3
#: a segment is never timed shorter than this (keeps the profile's derivatives finite) [s]
T_MIN = 1e-3
#: the posture mode redoes an approach that ended outside its inner tolerances after this [s]
SETTLE = 2.0
#: the limit a plan takes where the context has none (v, omega, a, alpha in SI units)
PLAN_CAP = 1e3

# plan inputs and the plan
xs_, ys_, ths_ = sp.symbols("x_s y_s theta_s", real=True)
xg_, yg_, thg_ = sp.symbols("x_g y_g theta_g", real=True)
v_pl, w_pl, a_pl, al_pl = sp.symbols("v_max omega_max a_max alpha_max", positive=True)
dir_ = sp.Symbol("dir", real=True)
PLAN_NAMES = ("x_s", "y_s", "theta_s", "dtheta1", "dist", "dtheta2", "T1", "T2", "T3")
PLAN_UNITS = ("m", "m", "rad", "rad", "m", "rad", "s", "s", "s")
PLAN = tuple(sp.Symbol(n, real=True) for n in PLAN_NAMES)
t_ap = sp.Symbol("t", real=True)


def _wrap(a):
    return sp.atan2(sp.sin(a), sp.cos(a))


def profile(u):
    """The rest-to-rest profile s(u) = u - sin(2 pi u) / (2 pi) on [0, 1] and its first two
    derivatives in u: 1 - cos(2 pi u), 2 pi sin(2 pi u) (zero at both ends, so a clipped u
    gives zero rates outside the segment)."""
    return (u - sp.sin(2 * sp.pi * u) / (2 * sp.pi), 1 - sp.cos(2 * sp.pi * u),
            2 * sp.pi * sp.sin(2 * sp.pi * u))


def segment_time(delta, vmax, amax):
    """Shortest time of the profile over abs(delta) within a rate vmax and a second
    derivative amax: its peak rate is 2 delta / T, its peak second derivative 2 pi delta / T^2."""
    return sp.Max(2 * sp.Abs(delta) / vmax, sp.sqrt(2 * sp.pi * sp.Abs(delta) / amax))


def approach_plan():
    """The turn - drive - turn approach from the pose (x_s, y_s, theta_s) to the goal, driving
    forward (dir = 1) or backward (dir = -1), within the limits (v_max, omega_max, a_max,
    alpha_max) times PLAN_SHARE.

    Notes
    -----
    psi = atan2(y_g - y_s, x_g - x_s) + (1 - dir) pi / 2 (the heading to drive with);
    dtheta1 = wrap(psi - theta_s) min(1, D / D_MIN) (no turn toward a goal position closer than
    D_MIN), dist = dir D cos(wrap(psi - theta_s) - dtheta1), dtheta2 = wrap(theta_g - theta_s -
    dtheta1); each segment timed by :func:`segment_time`.  Returns the plan and its duration.
    """
    dx, dy = xg_ - xs_, yg_ - ys_
    D = sp.sqrt(dx**2 + dy**2)
    psi = sp.atan2(dy, dx) + (1 - dir_) * sp.pi / 2
    turn = _wrap(psi - ths_)
    dth1 = turn * sp.Min(1, D / D_MIN)
    dist = dir_ * D * sp.cos(turn - dth1)
    dth2 = _wrap(thg_ - ths_ - dth1)
    s = PLAN_SHARE
    T1 = segment_time(dth1, s * w_pl, s * al_pl)
    T2 = segment_time(dist, s * v_pl, s * a_pl)
    T3 = segment_time(dth2, s * w_pl, s * al_pl)
    plan = (xs_, ys_, ths_, dth1, dist, dth2, T1, T2, T3)
    return plan, T1 + T2 + T3


def approach_reference():
    """The reference jet of a plan at time t since its start (in the order of REF).

    Notes
    -----
    theta_r = theta_s + dtheta1 s(u1) + dtheta2 s(u3), (x_r, y_r) = (x_s, y_s) + dist s(u2)
    h(theta_s + dtheta1), u_i = min(max((t - t_i) / max(T_i, T_MIN), 0), 1); the rates by the
    chain rule (u_i' = 1 / max(T_i, T_MIN) inside the segment; the profile's rates vanish at
    both ends).  theta_r''' is not provided (0): the tracking mode does not use it.
    """
    xs, ys, ths, dth1, dist, dth2, T1, T2, T3 = PLAN
    starts = (0, T1, T1 + T2)
    Ts = [sp.Max(T, T_MIN) for T in (T1, T2, T3)]
    us = [sp.Min(sp.Max((t_ap - t0) / T, 0), 1) for t0, T in zip(starts, Ts)]
    (s1, d1, dd1), (s2, d2, dd2), (s3, d3, dd3) = (profile(u) for u in us)
    th1 = ths + dth1
    th = ths + dth1 * s1 + dth2 * s3
    thd = dth1 * d1 / Ts[0] + dth2 * d3 / Ts[2]
    thdd = dth1 * dd1 / Ts[0]**2 + dth2 * dd3 / Ts[2]**2
    c, s_ = sp.cos(th1), sp.sin(th1)
    pos, vel, acc = dist * s2, dist * d2 / Ts[1], dist * dd2 / Ts[1]**2
    return (xs + pos * c, vel * c, acc * c, ys + pos * s_, vel * s_, acc * s_,
            th, thd, thdd, sp.Integer(0))
