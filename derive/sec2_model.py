"""Section 2: kinematic and dynamic model of the differential-drive WMR, eqs. (1)-(13).

Everything here is built from definitions: the no-slip constraint, the rolling
wheels, the kinetic energy of a rigid body, the virtual work of the wheel torques.
The printed matrices are only compared against in :mod:`derive.paper`.
"""
from __future__ import annotations


import sympy as sp

from . import memo
from .symbols import (Q, QDOT, STATE, TAU, I_, I_c, I_m, L, d, m, m_c, m_w, omega_l,
                      omega_r, r, theta, theta_d, x0_d, y0_d)

#: Position of the centre of mass: p_c = p0 + SIGMA * d * (cos theta, sin theta).
#: SIGMA = -1 (p_c a distance d *behind* p0 along the heading) is the convention
#: under which the printed M(q) of eq. (9) follows from the kinetic energy; see the
#: record "M(9)" of the derivation report, which also shows that SIGMA = +1 does not.
#: d itself is signed: d > 0 puts the centre of mass behind p0, d < 0 ahead of it (every
#: expression of the model is rational in d, checked by the tests, so nothing depends on
#: its sign).
SIGMA = -1


def constraint_matrix():
    """A(q) of eq. (2): no lateral slip at p0.

    Notes
    -----
    :math:`A(q)\\dot q = \\dot x_0\\sin\\theta - \\dot y_0\\cos\\theta = 0` (2).
    """
    return sp.Matrix([[sp.sin(theta), -sp.cos(theta), 0]])


def nullspace_basis():
    """S(q) of eq. (4), a basis of the null space of A(q), eq. (3)."""
    return sp.Matrix([[sp.cos(theta), 0], [sp.sin(theta), 0], [0, 1]])


@memo.step
def wheel_to_body():
    """The map (omega_r, omega_l) -> (v, omega) of eq. (7), from rolling without slip.

    Notes
    -----
    Wheel centres move at :math:`v \\pm L\\omega`; rolling gives :math:`r\\omega_{r,l}`, so
    :math:`v = r(\\omega_r+\\omega_l)/2`, :math:`\\omega = r(\\omega_r-\\omega_l)/(2L)`.
    """
    v_, w_ = sp.symbols("v w")
    sol = sp.solve([v_ + L * w_ - r * omega_r, v_ - L * w_ - r * omega_l], [v_, w_], dict=True)[0]
    return sp.Matrix([[sp.diff(sol[v_], omega_r), sp.diff(sol[v_], omega_l)],
                      [sp.diff(sol[w_], omega_r), sp.diff(sol[w_], omega_l)]])


@memo.step
def a_b():
    """The constants a = r/2 and b = r/(2L) of eq. (8), read off eq. (7)."""
    W = wheel_to_body()
    return sp.simplify(W[0, 0]), sp.simplify(W[1, 0])


@memo.step
def kinematic_matrix():
    """S_k(q) = S(q) W of eq. (8), so that qdot = S_k(q) omega."""
    return sp.simplify(nullspace_basis() * wheel_to_body())


def multibody_inertia_about_p0():
    """Moment of inertia about p0 of a platform and two wheels (text below eq. (9)).

    Notes
    -----
    Platform: mass :math:`m_c`, inertia :math:`I_c` about its centre of mass at distance d
    from p0; each wheel: mass :math:`m_w` centred on the axle at :math:`\\pm L` from p0,
    inertia :math:`I_m` about the vertical (parallel-axis theorem):
    :math:`I_{p_0} = I_c + m_c d^2 + 2(I_m + m_w L^2)`.
    """
    return I_c + m_c * d**2 + 2 * (I_m + m_w * L**2)


def kinetic_energy(sigma=SIGMA):
    """Kinetic energy of the rigid platform, centre of mass at p0 + sigma d (cos, sin).

    Notes
    -----
    :math:`T = \\tfrac12 m|\\dot p_c|^2 + \\tfrac12 I_c\\dot\\theta^2` with
    :math:`I_c = I - m d^2`, so that ``I`` is the moment of inertia about p0
    (the paper's :math:`I = I_c + 2I_m + m_c d^2 + 2m_w(L^2+d^2)` is of this kind).
    """
    xc_d = x0_d - sigma * d * sp.sin(theta) * theta_d
    yc_d = y0_d + sigma * d * sp.cos(theta) * theta_d
    I_c = I_ - m * d**2
    return sp.Rational(1, 2) * m * (xc_d**2 + yc_d**2) + sp.Rational(1, 2) * I_c * theta_d**2


@memo.step
def mass_matrix(sigma=SIGMA):
    """M(q) of eq. (9) as the Hessian of the kinetic energy in qdot."""
    T = kinetic_energy(sigma)
    return sp.simplify(sp.hessian(sp.expand(T), QDOT))


@memo.step
def coriolis_matrix(sigma=SIGMA):
    """C(q, qdot) of eq. (9) from the Christoffel symbols of M(q).

    Notes
    -----
    :math:`C_{kj} = \\sum_i \\tfrac12(\\partial_{q_i}M_{kj} + \\partial_{q_j}M_{ki}
    - \\partial_{q_k}M_{ij})\\,\\dot q_i`.
    """
    M = mass_matrix(sigma)
    n = len(Q)
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sp.simplify(sum(sp.Rational(1, 2) * (sp.diff(M[k, j], Q[i]) + sp.diff(M[k, i], Q[j])
                                                           - sp.diff(M[i, j], Q[k])) * QDOT[i]
                                      for i in range(n)))
    return C


def input_matrix():
    """B(q) of eq. (9), from the virtual work of the wheel torques.

    Notes
    -----
    A torque :math:`\\tau_{r,l}` pushes the ground at the wheel contact with force
    :math:`\\tau/r` along the heading; the contact points move by
    :math:`\\delta x_0\\cos\\theta + \\delta y_0\\sin\\theta \\pm L\\,\\delta\\theta`.
    """
    dq = sp.symbols("dx0 dy0 dth")
    work = sum((tau / r) * (dq[0] * sp.cos(theta) + dq[1] * sp.sin(theta) + s * L * dq[2])
               for tau, s in zip(TAU, (1, -1)))
    return sp.Matrix([[sp.diff(work, dq[i]).diff(t) for t in TAU] for i in range(3)])


def euler_lagrange_residual(sigma=SIGMA):
    """d/dt dT/dqdot - dT/dq - (M qddot + C qdot), which must vanish identically."""
    T = kinetic_energy(sigma)
    qdd = sp.symbols("x0_dd y0_dd theta_dd")
    resid = []
    for i in range(3):
        p = sp.diff(T, QDOT[i])
        dp = sum(sp.diff(p, Q[j]) * QDOT[j] + sp.diff(p, QDOT[j]) * qdd[j] for j in range(3))
        resid.append(dp - sp.diff(T, Q[i]))
    lhs = mass_matrix(sigma) * sp.Matrix(qdd) + coriolis_matrix(sigma) * sp.Matrix(QDOT)
    return sp.simplify(sp.Matrix(resid) - lhs)


def _qdot_of_omega():
    return dict(zip(QDOT, kinematic_matrix() * sp.Matrix([omega_r, omega_l])))


@memo.step
def reduced_matrices():
    """M-bar, C-bar, B-bar below eq. (13), eq. (11)-(12).

    Notes
    -----
    :math:`\\bar M = S_k^T M S_k`, :math:`\\bar C = S_k^T M \\dot S_k + S_k^T C S_k`,
    :math:`\\bar B = S_k^T B`, with :math:`\\dot S_k` along :math:`\\dot q = S_k\\omega`.
    """
    Sk = kinematic_matrix()
    M = mass_matrix()
    sub = _qdot_of_omega()
    Sk_dot = Sk.diff(theta) * sub[theta_d]
    C = coriolis_matrix().subs(sub)
    Mbar = sp.simplify(Sk.T * M * Sk)
    Cbar = sp.simplify(Sk.T * M * Sk_dot + Sk.T * C * Sk)
    Bbar = sp.simplify(Sk.T * input_matrix())
    return Mbar, Cbar, Bbar


@memo.step
def state_space():
    """f(x), g(x) of eq. (13): xdot = f(x) + g(x) tau.

    Notes
    -----
    :math:`f = [S_k\\omega;\\ -\\bar M^{-1}\\bar C\\omega]`, :math:`g = [0;\\ \\bar M^{-1}\\bar B]`.
    """
    Mbar, Cbar, Bbar = reduced_matrices()
    w = sp.Matrix([omega_r, omega_l])
    Minv = sp.simplify(Mbar.inv())
    f = sp.Matrix.vstack(kinematic_matrix() * w, sp.simplify(-Minv * Cbar * w))
    g = sp.Matrix.vstack(sp.zeros(3, 2), sp.simplify(Minv * Bbar))
    return sp.simplify(f), sp.simplify(g)


def xdot():
    """Right-hand side of the plant (13) with the torques as symbols."""
    f, g = state_space()
    return f + g * sp.Matrix(TAU)


def body_velocities():
    """(v, omega) of eq. (7) as functions of the state, for plots (Figs. 4, 6, 8, 10)."""
    return wheel_to_body() * sp.Matrix([omega_r, omega_l])


__all__ = ["SIGMA", "constraint_matrix", "nullspace_basis", "wheel_to_body", "a_b",
           "kinematic_matrix", "kinetic_energy", "mass_matrix", "coriolis_matrix",
           "input_matrix", "euler_lagrange_residual", "reduced_matrices", "state_space",
           "xdot", "body_velocities", "STATE"]
