"""Symbols of the paper, named as the paper names them.

Every module of :mod:`derive` takes its symbols from here, so that one SymPy
``Symbol`` stands for one quantity of the paper across the whole derivation,
and codegen can map them to C inputs in a fixed, documented order.

Notes
-----
The paper uses ``m`` both for the number of constraints and for the mass; here
``m`` is the mass only (the constraint count is the literal 1).  The moment of
inertia is the SymPy symbol named ``I`` (held in the Python name ``I_``, since
``sympy.I`` is the imaginary unit).  Symbols are real; physical parameters and
gains are positive, as Table 1 and Table 2 require.
"""
from __future__ import annotations

import sympy as sp

from .constants import GAIN_NAMES, PARAM_NAMES, PARAM_UNITS  # noqa: F401 (re-exported)

# --- generalized coordinates and wheel velocities: x = (x0, y0, theta, omega_r, omega_l), eq. (13)
x0, y0, theta = sp.symbols("x0 y0 theta", real=True)
omega_r, omega_l = sp.symbols("omega_r omega_l", real=True)
STATE = (x0, y0, theta, omega_r, omega_l)
STATE_NAMES = ("x0", "y0", "theta", "omega_r", "omega_l")
STATE_UNITS = ("m", "m", "rad", "rad/s", "rad/s")

# --- generalized velocities (used for the Lagrangian of Sec. 2.2 only)
x0_d, y0_d, theta_d = sp.symbols("x0_d y0_d theta_d", real=True)
QDOT = (x0_d, y0_d, theta_d)
Q = (x0, y0, theta)

# --- wheel torques tau = (tau_r, tau_l), eq. (9)
tau_r, tau_l = sp.symbols("tau_r tau_l", real=True)
TAU = (tau_r, tau_l)

# --- physical parameters, Table 1
r, L, m, d = sp.symbols("r L m d", positive=True)
I_ = sp.Symbol("I", positive=True)
PARAMS = (r, L, m, I_, d)
# multi-body constituents named in the text below eq. (9)
I_c, I_m, m_c, m_w = sp.symbols("I_c I_m m_c m_w", positive=True)

# --- controller gains, Table 2
k1, k2, k3, k4, k5 = sp.symbols("k1 k2 k3 k4 k5", positive=True)
GAINS = (k1, k2, k3, k4, k5)

# --- auxiliary inputs of the linearized system, eq. (23)
u1, u2 = sp.symbols("u1 u2", real=True)

# --- normal-form coordinates z = T(x) = (eta, xi1, xi2, xi3, xi4), eq. (27)
eta, xi1, xi2, xi3, xi4 = sp.symbols("eta xi1 xi2 xi3 xi4", real=True)
NORMAL = (eta, xi1, xi2, xi3, xi4)
NORMAL_NAMES = ("eta", "xi1", "xi2", "xi3", "xi4")

# --- reference jet: position (x_r, y_r), heading theta_r and the time derivatives the
#     exact controller needs (position up to the 2nd, heading up to the 3rd derivative).
xr, xr_d, xr_dd = sp.symbols("x_r x_r_d x_r_dd", real=True)
yr, yr_d, yr_dd = sp.symbols("y_r y_r_d y_r_dd", real=True)
thr, thr_d, thr_dd, thr_ddd = sp.symbols("theta_r theta_r_d theta_r_dd theta_r_ddd", real=True)
REF = (xr, xr_d, xr_dd, yr, yr_d, yr_dd, thr, thr_d, thr_dd, thr_ddd)
REF_NAMES = ("x_r", "x_r_d", "x_r_dd", "y_r", "y_r_d", "y_r_dd",
             "theta_r", "theta_r_d", "theta_r_dd", "theta_r_ddd")
REF_UNITS = ("m", "m/s", "m/s^2", "m", "m/s", "m/s^2", "rad", "rad/s", "rad/s^2", "rad/s^3")
#: d/dt of each reference-jet symbol; ``None`` marks a derivative beyond the jet.
REF_RATE = {xr: xr_d, xr_d: xr_dd, xr_dd: None,
            yr: yr_d, yr_d: yr_dd, yr_dd: None,
            thr: thr_d, thr_d: thr_dd, thr_dd: thr_ddd, thr_ddd: None}

# --- abstract error / reference-model coordinates of Sec. 4, eqs. (31)-(34)
eta_e, xi1e, xi2e, xi3e, xi4e = sp.symbols("eta_e xi1e xi2e xi3e xi4e", real=True)
eta_r, xi1r, xi2r, xi3r, xi4r = sp.symbols("eta_r xi1r xi2r xi3r xi4r", real=True)
u1r, u2r = sp.symbols("u1r u2r", real=True)  # reference inputs of (31): xi2r_dot, xi4r_dot
u1r_d, u2r_d = sp.symbols("u1r_d u2r_d", real=True)  # their derivatives (exact phi3 dot)
z1, z2, z3 = sp.symbols("z1 z2 z3", real=True)


class ReferenceJetTooShort(ValueError):
    """A time derivative needed a reference derivative beyond the documented jet."""


def substitute(expr, mapping):
    """``expr`` (an expression or a matrix) with the symbols of ``mapping`` replaced by
    their values, all at once.

    Notes
    -----
    By structure (``xreplace``): for symbol keys the substitution
    ``subs(mapping, simultaneous=True)`` makes, without its pattern matching on every
    node (several times faster on the controllers' expressions).
    """
    mapping = {sp.sympify(k): sp.sympify(v) for k, v in dict(mapping).items()}
    bad = [k for k in mapping if not isinstance(k, sp.Symbol)]
    if bad:
        raise TypeError(f"substitute replaces symbols only, not {bad}")
    return (expr if isinstance(expr, sp.MatrixBase) else sp.sympify(expr)).xreplace(mapping)


def lambdify(args, expr, modules="numpy", **kwargs):
    """:func:`sympy.lambdify` without the docstring of the generated function.

    The same callable (same printed code, same values); SymPy's docstring quotes the
    expression, a ``str()`` of it per call, which was a sixth of the derivation's numeric
    checks.
    """
    return sp.lambdify(args, expr, modules, docstring_limit=0, **kwargs)


def time_derivative(expr, rates):
    """Total time derivative of ``expr`` along a vector field.

    Parameters
    ----------
    expr : sympy.Expr
        Expression in the symbols that appear as keys of ``rates`` (others are constant).
    rates : dict
        Map ``symbol -> d(symbol)/dt``; a value ``None`` means the derivative is not
        available (for example beyond the reference jet).

    Returns
    -------
    sympy.Expr

    Notes
    -----
    :math:`\\dot e = \\sum_s \\frac{\\partial e}{\\partial s}\\,\\dot s`, the chain rule used for
    every "exact" derivative of a virtual control (phi1dot, phi2dot, phi3dot).
    """
    expr = sp.sympify(expr)
    total = sp.Integer(0)
    for s in sorted(expr.free_symbols & set(rates), key=lambda q: q.name):
        ds = sp.diff(expr, s)
        if ds == 0:
            continue
        if rates[s] is None:
            raise ReferenceJetTooShort(f"d/dt needs the derivative of {s}, which is not in the jet")
        total += ds * rates[s]
    return total
