"""Section 3: input-output feedback linearization and the nontriangular normal form.

Eqs. (14)-(30) and Proposition 3, computed from the plant of :mod:`derive.sec2_model`
by Lie derivatives; nothing is read from the paper here.
"""
from __future__ import annotations


import sympy as sp

from . import memo
from . import sec2_model
from .symbols import (NORMAL, STATE, TAU, I_, L, d, eta, m, omega_l, omega_r, r, theta,
                      u1, u2, x0, xi1, xi2, xi3, xi4, y0)


def outputs():
    """h(x) of eq. (14): h1 = theta, h2 = x0 cos(theta) + y0 sin(theta)."""
    return sp.Matrix([theta, x0 * sp.cos(theta) + y0 * sp.sin(theta)])


def lie_derivative(h, vf):
    """L_vf h = (dh/dx) vf, row by row (vf may have several columns)."""
    h = sp.Matrix(h)
    return sp.simplify(h.jacobian(STATE) * vf)


@memo.step
def lie_derivatives():
    """L_f h, L_g h, L_f^2 h, L_g L_f h of eqs. (15)-(21).

    Returns
    -------
    dict with keys ``Lfh``, ``Lgh``, ``Lf2h``, ``LgLfh`` (SymPy matrices).
    """
    f, g = sec2_model.state_space()
    h = outputs()
    Lfh = lie_derivative(h, f)
    Lgh = lie_derivative(h, g)
    Lf2h = lie_derivative(Lfh, f)
    LgLfh = lie_derivative(Lfh, g)
    return {"Lfh": Lfh, "Lgh": Lgh, "Lf2h": Lf2h, "LgLfh": LgLfh}


def relative_degrees():
    """Relative degree of each output: the first k with L_g L_f^{k-1} h_i != 0.

    Row i of the Lie derivatives of h (those of :func:`lie_derivatives` for k <= 2, further
    ones computed when needed) is that of h_i.
    """
    f, g = sec2_model.state_space()
    ld = lie_derivatives()
    Lf = [outputs(), ld["Lfh"]]             # L_f^j h, j = 0, 1, ...
    LgLf = [ld["Lgh"], ld["LgLfh"]]         # L_g L_f^j h

    def lg_lf(j):
        while len(Lf) <= j:
            Lf.append(lie_derivative(Lf[-1], f))
        while len(LgLf) <= j:
            LgLf.append(lie_derivative(Lf[len(LgLf)], g))
        return LgLf[j]
    degs = []
    for i in range(len(Lf[0])):
        k = 1
        while sp.simplify(lg_lf(k - 1)[i, :]) == sp.zeros(1, 2):
            k += 1
            if k > 5:
                raise RuntimeError("relative degree exceeds the state dimension")
        degs.append(k)
    return tuple(degs)


def psi():
    """psi(x) = x0 sin(theta) - y0 cos(theta), the internal coordinate eta of eq. (27)."""
    return x0 * sp.sin(theta) - y0 * sp.cos(theta)


@memo.step
def varphi():
    """varphi(x) of eq. (17): ydot = varphi(x) omega (the printed 'phi(x)')."""
    Lfh = lie_derivatives()["Lfh"]
    return sp.simplify(Lfh.jacobian([omega_r, omega_l]))


def alpha_beta():
    """alpha(x) = L_f^2 h, beta(x) = L_g L_f h of eqs. (19)-(21)."""
    ld = lie_derivatives()
    return ld["Lf2h"], ld["LgLfh"]


@memo.step
def gammas():
    """gamma1, gamma2, gamma3 read off alpha and beta, eq. (20).

    Notes
    -----
    :math:`\\ddot y_1 = \\gamma_1(\\omega_r^2-\\omega_l^2) + \\gamma_2(\\tau_r-\\tau_l)` defines
    :math:`\\gamma_1, \\gamma_2`; :math:`\\gamma_3` is the common part of the second row of
    beta.  Derived: :math:`\\gamma_1 = abdm/I`, :math:`\\gamma_2 = L/(rI)`, :math:`\\gamma_3=1/(rm)`.
    """
    alpha, beta = alpha_beta()
    g1 = sp.simplify(sp.factor(alpha[0]) / (omega_r**2 - omega_l**2))
    g2 = sp.simplify(beta[0, 0])
    g3 = sp.simplify((beta[1, 0] + beta[1, 1]) / 2)
    return g1, g2, g3


@memo.step
def linearizing_feedback():
    """tau = beta(x)^-1 (u - alpha(x)), eq. (23), as adj(beta) (u - alpha) / det(beta)."""
    alpha, beta = alpha_beta()
    det = sp.simplify(beta.det())
    return (beta.adjugate() * (sp.Matrix([u1, u2]) - alpha)).applyfunc(lambda e: sp.expand(e / det))


@memo.step
def diffeomorphism():
    """z = T(x) = (psi, h1, L_f h1, h2, L_f h2) of eqs. (24), (27)."""
    Lfh = lie_derivatives()["Lfh"]
    h = outputs()
    return sp.Matrix([psi(), h[0], Lfh[0], h[1], Lfh[1]])


@memo.step
def jacobian_T():
    """dT/dx below eq. (27)."""
    return sp.simplify(diffeomorphism().jacobian(STATE))


@memo.step
def inverse_T():
    """x = T^-1(z), eq. (28), by solving z = T(x), written without the 1/cos of the print.

    Notes
    -----
    :math:`(\\eta, \\xi_3)` is the rotation of :math:`(x_0, y_0)` by :math:`\\theta=\\xi_1`, so
    :math:`x_0 = \\xi_3\\cos\\xi_1 + \\eta\\sin\\xi_1`, :math:`y_0 = \\xi_3\\sin\\xi_1-\\eta\\cos\\xi_1`;
    the wheel speeds solve :math:`(\\xi_2,\\xi_4) = \\varphi\\,\\omega` with :math:`\\psi=\\eta`.
    """
    X, Y = sp.symbols("X Y", real=True)
    T = diffeomorphism()
    rot = sp.solve([T[0].subs({x0: X, y0: Y, theta: xi1}) - eta,
                    T[3].subs({x0: X, y0: Y, theta: xi1}) - xi3], [X, Y], dict=True)[0]
    pos = {x0: sp.trigsimp(rot[X]), y0: sp.trigsimp(rot[Y]), theta: xi1}
    W1, W2 = sp.symbols("W1 W2", real=True)
    wsol = sp.solve([T[2].subs({omega_r: W1, omega_l: W2}) - xi2,
                     T[4].subs(pos).subs({omega_r: W1, omega_l: W2}) - xi4], [W1, W2], dict=True)[0]
    return sp.Matrix([pos[x0], pos[y0], xi1, sp.simplify(wsol[W1]), sp.simplify(wsol[W2])])


@memo.step
def jacobian_determinant():
    """det(dT/dx), which decides where T is a local diffeomorphism."""
    return sp.simplify(jacobian_T().det())


@memo.step
def normal_form_rhs():
    """z-dot = (dT/dx)(f + g tau) expressed in z, eqs. (25), (29).

    Returns
    -------
    sympy.Matrix
        The right-hand side in the normal coordinates with the torques symbolic.
    """
    xd = sec2_model.xdot()
    zdot = diffeomorphism().jacobian(STATE) * xd
    back = dict(zip(STATE, inverse_T()))
    return sp.simplify(zdot.subs(back))


@memo.step
def normal_form_closed(u=(u1, u2)):
    """The normal form (30) after the feedback (23): eta' = xi2 xi3, xi1'=xi2, xi2'=u1, ..."""
    xd = sec2_model.xdot().subs(dict(zip(TAU, linearizing_feedback())))
    zdot = diffeomorphism().jacobian(STATE) * xd
    back = dict(zip(STATE, inverse_T()))
    return zdot.subs(back).applyfunc(lambda e: sp.factor(sp.trigsimp(sp.expand(e))))


def zero_dynamics():
    """eta-dot on the zero-output manifold xi = 0 (Proposition 3)."""
    rhs = normal_form_closed()
    return sp.simplify(rhs[0].subs({xi1: 0, xi2: 0, xi3: 0, xi4: 0}))


__all__ = ["outputs", "lie_derivative", "lie_derivatives", "relative_degrees", "psi", "varphi",
           "alpha_beta", "gammas", "linearizing_feedback", "diffeomorphism", "jacobian_T",
           "inverse_T", "jacobian_determinant", "normal_form_rhs", "normal_form_closed",
           "zero_dynamics", "NORMAL", "I_", "L", "d", "m", "r"]
