"""Every check of the derivation report, section by section.

Each function returns a list of :class:`derive.checks.Record`; the printed forms come
from :mod:`derive.paper`, the derived ones from the section modules.
"""
from __future__ import annotations

import functools
import math
import os

import numpy as np
import sympy as sp

from . import paper as P
from . import checks, memo, params, sec2_model as s2, sec3_normal_form as s3, sec4_tracking as s4
from . import sec5_posture as s5, sec6_simulation as s6
from .checks import claim, compare, dim_str, dimension
from .symbols import (lambdify, substitute, I_, L, STATE, TAU, d, eta, eta_e, k1, k2, k3, k4,
                      k5, m, omega_l, omega_r, r, theta, theta_d, time_derivative, u1, u1r, u2,
                      u2r, x0, x0_d, xi1, xi1e, xi2, xi2e, xi2r, xi3, xi3e, xi3r, xi4,
                      xi4e, xi4r, xr_d, y0, y0_d, yr_d, thr, z1, z2, z3, eta_r)

pr = P.get


def _ab():
    a_, b_ = s2.a_b()
    return {P.a: a_, P.b: b_}


def _thetadot():
    """theta-dot as a function of the state, for the printed forms that write it."""
    return s2.kinematic_matrix()[2, :] * sp.Matrix([omega_r, omega_l])


def _on_state(e):
    """Printed a, b, thetadot -> their definitions in the state."""
    return sp.sympify(e).subs(_ab()).subs(P.thdot, _thetadot()[0]) if not isinstance(
        e, sp.MatrixBase) else e.subs(_ab()).subs(P.thdot, _thetadot()[0])


# ============================================================================ Sec. 2
def section2():
    sec = "2"
    out = []
    A = s2.constraint_matrix()
    S = s2.nullspace_basis()
    Sk = s2.kinematic_matrix()
    w = sp.Matrix([omega_r, omega_l])
    out.append(compare("2", "constraint A(q) (no lateral slip at p0)", pr("A").expr, A, section=sec))
    out.append(compare("1", "A(q) qdot = 0 holds along the kinematics (8) for all omega",
                       sp.zeros(1, 1), A * Sk * w, section=sec, identity=True))
    out.append(compare("3", "A(q) S(q) = 0", sp.zeros(1, 2), A * S, section=sec, identity=True))
    out.append(compare("4", "null-space basis S(q)", pr("S").expr, S, section=sec,
                       note="Derived as a basis of ker A(q); rank S = "
                            f"{S.rank()} = n - m."))
    v_, om_ = sp.symbols("v omega", real=True)
    out.append(compare("5", "qdot = S(q) vartheta satisfies (2) for any vartheta",
                       sp.zeros(1, 1), A * S * sp.Matrix([v_, om_]), section=sec, identity=True))
    out.append(compare("6", "kinematic model qdot = S(q) (v, omega)",
                       pr("S").expr * sp.Matrix([v_, om_]), S * sp.Matrix([v_, om_]), section=sec,
                       note="Unicycle kinematics of p0, consistent with (2)."))
    out.append(compare("7", "wheel speeds to (v, omega) from rolling without slip",
                       pr("W").expr, s2.wheel_to_body(), section=sec))
    out.append(compare("8", "S_k(q) = S(q) W", _on_state(pr("Sk").expr), Sk, section=sec))
    out.append(compare("8", "a = r/2, b = r/(2L)", pr("ab").expr, s2.a_b(), section=sec))
    # --- M(q): sign convention
    M_minus, M_plus = s2.mass_matrix(-1), s2.mass_matrix(+1)
    Mp = pr("M").expr
    rec = compare("9", "inertia matrix M(q) from the kinetic energy", Mp, M_minus, section=sec,
                  corrected=sp.Matrix(M_minus), corrected_text=(
                      "M[2,3] = -m d cos(theta) (M must be symmetric; M[3,2] is printed so)"))
    asym = sp.simplify(Mp - Mp.T) != sp.zeros(3, 3)
    rec.detail += (" The printed M is not symmetric" if asym else "") + (
        ". Sign convention: with p_c = p0 + sigma d (cos theta, sin theta), the printed "
        "M[1,3], M[3,1], M[3,2] match only sigma = -1 (centre of mass behind p0); sigma = +1 "
        f"gives M[1,3] = ${sp.latex(M_plus[0, 2])}$. We adopt sigma = -1 throughout, with I "
        "the moment of inertia about p0 (I = I_c + m d^2). The offset d is signed (d > 0: "
        "centre of mass behind p0, the paper's case; d < 0: ahead of it): M, C, alpha, beta, "
        "T and both controllers are rational in d, so none of them depends on its sign, and "
        "the code refuses only I < m d^2 (a negative central inertia).")
    out.append(rec)
    out.append(compare("9", "Coriolis matrix C(q, qdot) from the Christoffel symbols of M",
                       pr("C").expr, s2.coriolis_matrix(), section=sec, restored=pr("C").restored))
    out.append(compare("9", "Euler-Lagrange equations reproduce M qddot + C qdot",
                       sp.zeros(3, 1), s2.euler_lagrange_residual(), section=sec, identity=True))
    out.append(compare("9", "input matrix B(q) from the virtual work of the wheel torques",
                       pr("B").expr, s2.input_matrix(), section=sec))
    # I formula of the text below (9)
    rec = compare("9", "total inertia I about p0 (text below (9))", pr("I_def").expr,
                  s2.multibody_inertia_about_p0(), section=sec)
    rec.detail += (" Derived with the wheels centred on the axle through p0 (Fig. 1): "
                   "I_p0 = I_c + m_c d^2 + 2(I_m + m_w L^2). The printed 2 m_w (L^2 + d^2) "
                   "puts the wheel masses a distance d off the axle. Also, with wheels on the "
                   "axle the combined centre of mass is at m_c d / m, not d, from p0. The paper "
                   "never uses this formula numerically (Table 1 gives I directly), so it does "
                   "not affect any result below.")
    out.append(rec)
    # Table 1 plausibility
    t1 = params.table1()
    rg = math.sqrt(t1.I / t1.m)
    out.append(claim("Table1", "plausibility of I = 2.5 kg m^2 for m = 4 kg, 2L = 0.27 m",
                     "unverifiable",
                     f"The radius of gyration sqrt(I/m) = {rg:.3f} m is {rg / t1.L:.1f} times the "
                     f"half-track L = {t1.L} m; a compact 4 kg robot has I of order 0.01-0.05 "
                     "kg m^2. The value may be a typo (e.g. 0.025) but cannot be checked from "
                     "the paper; we use the printed 2.5 everywhere.",
                     printed=r"I = 2.5\ \mathrm{kg\,m^2}", section=sec))
    # (10)-(12)
    tt = sp.Symbol("t")
    thf, wr, wl = sp.Function("theta")(tt), sp.Function("omega_r")(tt), sp.Function("omega_l")(tt)
    Skt = Sk.subs(theta, thf)
    wt = sp.Matrix([wr, wl])
    qdd = (Skt * wt).diff(tt)
    rhs10 = Skt.diff(tt) * wt + Skt * wt.diff(tt)
    out.append(compare("10", "qddot = Sk_dot omega + Sk omega_dot (chain rule)",
                       sp.zeros(3, 1), qdd - rhs10, section=sec, identity=True))
    Mbar, Cbar, Bbar = s2.reduced_matrices()
    f, g = s2.state_space()
    wd = sp.Matrix(sp.symbols("omega_r_d omega_l_d"))
    sub_qd = dict(zip((x0_d, y0_d, theta_d), Sk * w))
    qddot_sym = (Sk.diff(theta) * _thetadot()[0]) * w + Sk * wd
    res11 = Sk.T * (s2.mass_matrix() * qddot_sym + s2.coriolis_matrix().subs(sub_qd) * (Sk * w)
                    - s2.input_matrix() * sp.Matrix(TAU))
    res12 = Mbar * wd + Cbar * w - Bbar * sp.Matrix(TAU)
    out.append(compare("11", "S_k^T (M qddot + C qdot - B tau) = Mbar omega_dot + Cbar omega - Bbar tau",
                       res11, res12, section=sec, identity=True,
                       note="The constraint force drops out since S_k^T A^T = 0 by (3)."))
    out.append(compare("12", "omega_dot = -Mbar^-1 Cbar omega + Mbar^-1 Bbar tau solves (11)",
                       sp.zeros(2, 1), res12.subs(dict(zip(wd, f[3:, 0] + g[3:, :] * sp.Matrix(TAU)))),
                       section=sec, identity=True))
    out.append(compare("12", "definition Cbar = Sk^T M Sk_dot + Sk^T C Sk",
                       sp.Matrix(Sk.T * s2.mass_matrix() * Sk.diff(theta) * _thetadot()[0]
                                 + Sk.T * s2.coriolis_matrix().subs(sub_qd) * Sk), Cbar,
                       section=sec, restored=pr("Cbar_def").restored,
                       note="As extracted the definition reads Sk^T M Sk + Sk^T C Sk, which would "
                            "add an inertia term to Cbar; with the dot it reproduces the printed "
                            "Cbar below."))
    out.append(compare("Mbar", "reduced inertia Mbar = Sk^T M Sk", _on_state(pr("Mbar").expr), Mbar,
                       section=sec))
    out.append(compare("Cbar", "reduced Coriolis matrix Cbar",
                       _on_state(pr("Cbar").expr).subs(theta_d, _thetadot()[0]), Cbar, section=sec))
    out.append(compare("Bbar", "claim Bbar = I", pr("Bbar").expr, Bbar, section=sec))
    out.append(compare("13", "state-space form xdot = f(x) + g(x) tau",
                       sp.Matrix.vstack(Sk * w, -Mbar.inv() * Cbar * w + Mbar.inv() * Bbar * sp.Matrix(TAU)),
                       s2.xdot(), section=sec, identity=True))
    detM = sp.factor(sp.simplify(Mbar.det()))
    out.append(claim("Assumption1", "Mbar^-1 Bbar has full rank n - m = 2", "verified",
                     f"det Mbar = {detM} > 0 for positive parameters and Bbar = I, so "
                     "Mbar^-1 Bbar is invertible.", derived=detM, section=sec))
    # Remark 1.2: p0 as output gives a singular decoupling matrix
    h_p0 = sp.Matrix([x0, y0])
    LgLf = s3.lie_derivative(s3.lie_derivative(h_p0, f), g)
    detp0 = sp.simplify(LgLf.det())
    out.append(claim("Remark1", "output p0 = (x0, y0) cannot be input-output linearized", "verified"
                     if detp0 == 0 else "erratum",
                     f"With h = (x0, y0): det(L_g L_f h) = {detp0} for all x.",
                     derived=detp0, section=sec))
    return out


# ============================================================================ Sec. 3
def section3():
    sec = "3"
    out = []
    f, g = s2.state_space()
    ld = s3.lie_derivatives()
    out.append(compare("14", "outputs h1 = theta, h2 = x0 cos theta + y0 sin theta (definition)",
                       pr("h").expr, s3.outputs(), section=sec))
    out.append(compare("15", "L_g h = 0 (tau does not appear in ydot)", sp.zeros(2, 2), ld["Lgh"],
                       section=sec))
    hdot_free = s3.outputs().jacobian([x0, y0, theta]) * sp.Matrix([x0_d, y0_d, theta_d])
    out.append(compare("16", "ydot in terms of (x0_d, y0_d, theta_d)", pr("ydot").expr, hdot_free,
                       section=sec, restored=pr("ydot").restored))
    out.append(compare("17", "ydot = varphi(x) omega", _on_state(pr("varphi").expr), s3.varphi(),
                       section=sec))
    out.append(compare("17", "L_f h = varphi(x) omega", s3.varphi() * sp.Matrix([omega_r, omega_l]),
                       ld["Lfh"], section=sec, identity=True))
    alpha, beta = s3.alpha_beta()
    # (18)-(19): yddot = varphi_dot omega + varphi omega_dot
    xd = s2.xdot()
    vphi = s3.varphi()
    vphi_dot = sp.Matrix(2, 2, lambda i, j: (sp.Matrix([vphi[i, j]]).jacobian(STATE) * xd)[0])
    Mbar, Cbar, Bbar = s2.reduced_matrices()
    w = sp.Matrix([omega_r, omega_l])
    yddot = vphi_dot * w + vphi * (-Mbar.inv() * Cbar * w + Mbar.inv() * Bbar * sp.Matrix(TAU))
    out.append(compare("18", "yddot = L_f^2 h + L_g L_f h tau = varphi_dot omega + varphi omega_dot",
                       yddot, alpha + beta * sp.Matrix(TAU), section=sec, identity=True))
    out.append(compare("19", "alpha = varphi_dot omega - varphi Mbar^-1 Cbar omega",
                       sp.simplify(vphi_dot.subs(dict(zip(TAU, (0, 0)))) * w - vphi * Mbar.inv() * Cbar * w),
                       alpha, section=sec, identity=True))
    out.append(compare("19", "beta = varphi Mbar^-1 Bbar", vphi * Mbar.inv() * Bbar, beta,
                       section=sec, identity=True))
    gam = s3.gammas()
    gp = pr("gammas").expr
    gsub_printed = dict(zip((P.g1, P.g2, P.g3), [sp.sympify(x).subs(_ab()) for x in gp]))
    gsub_derived = dict(zip((P.g1, P.g2, P.g3), gam))
    alpha_p = _on_state(pr("alpha").expr)
    out.append(compare("20", "alpha(x) with the printed gamma1 = abdm/L", alpha_p.subs(gsub_printed),
                       alpha, section=sec, corrected=alpha_p.subs(gsub_derived),
                       corrected_text="the same alpha with gamma1 = abdm/I"))
    out.append(compare("20", "alpha(x) structure (with the derived gammas)",
                       alpha_p.subs(gsub_derived), alpha, section=sec))
    out.append(compare("20", "beta(x)", _on_state(pr("beta").expr).subs(gsub_printed), beta,
                       section=sec))
    # gammas one by one, with dimensional analysis for gamma1
    dims = {r: (0, 1, 0), L: (0, 1, 0), d: (0, 1, 0), m: (1, 0, 0), I_: (1, 2, 0),
            P.a: (0, 1, 0), P.b: (0, 0, 0)}
    need = "1 (yddot1 [1/s^2] = gamma1 (omega_r^2 - omega_l^2) [1/s^2])"
    d_pr = dim_str(dimension(gp[0], dims))
    d_de = dim_str(dimension(sp.sympify(gam[0]), dims))
    rec = compare("20", "gamma1", gp[0].subs(_ab()), gam[0], section=sec,
                  corrected=_ab()[P.a] * _ab()[P.b] * d * m / I_,
                  corrected_text="gamma1 = a b d m / I = d m r^2 / (4 I L)")
    rec.detail += (f" Dimensional analysis: gamma1 must have dimension {need}; the printed abdm/L "
                   f"has dimension {d_pr}, the derived abdm/I has {d_de}. The printed (21) inherits "
                   "this error.")
    out.append(rec)
    out.append(compare("20", "gamma2", gp[1], gam[1], section=sec))
    out.append(compare("20", "gamma3", gp[2], gam[2], section=sec))
    yddot_p = _on_state(pr("yddot").expr)
    out.append(compare("21", "yddot drift term (printed gamma1)", yddot_p.subs(gsub_printed), alpha,
                       section=sec, corrected=yddot_p.subs(gsub_derived),
                       corrected_text="(21) with gamma1 = abdm/I"))
    degs = s3.relative_degrees()
    out.append(claim("21", "relative degrees (2, 2), total 4 < n = 5", "verified" if degs == (2, 2)
                     else "erratum", f"Computed relative degrees {degs}: L_g h = 0 and L_g L_f h "
                     "nonsingular.", derived=str(degs), section=sec))
    out.append(compare("22", "det beta(x) = det(varphi Mbar^-1 Bbar)", pr("detbeta").expr,
                       beta.det(), section=sec))
    tau_fb = s3.linearizing_feedback()
    out.append(compare("23", "tau = beta^-1 (u - alpha) gives yddot = u",
                       sp.Matrix([u1, u2]), alpha + beta * tau_fb, section=sec, identity=True))
    T = s3.diffeomorphism()
    out.append(compare("24", "T(x) = (psi, h1, L_f h1, h2, L_f h2) (definition)",
                       sp.Matrix([s3.psi(), s3.outputs()[0], ld["Lfh"][0], s3.outputs()[1], ld["Lfh"][1]]),
                       T, section=sec))
    psi = s3.psi()
    out.append(compare("25", "eta_dot = dpsi/dx f(x) = f0(xi2, xi3) = xi2 xi3 (no tau)",
                       sp.Matrix([psi]).jacobian(STATE) * s2.xdot(),
                       sp.Matrix([xi2 * xi3]).subs(dict(zip((xi2, xi3), (T[2], T[3])))),
                       section=sec, identity=True))
    out.append(compare("26", "psi(0) = 0 and dpsi/dx g = 0",
                       [psi.subs({x0: 0, y0: 0, theta: 0}), *(sp.Matrix([psi]).jacobian(STATE) * g)],
                       [0, 0, 0], section=sec))
    out.append(compare("27", "psi(x)", pr("psi").expr, psi, section=sec))
    out.append(compare("27", "T(x)", _on_state(pr("T").expr), T, section=sec,
                       note="The printed thetadot in xi4 is b(omega_r - omega_l)."))
    J = s3.jacobian_T()
    out.append(compare("Jacobian(27)", "Jacobian dT/dx (printed matrix)", _on_state(pr("J").expr), J,
                       section=sec))
    detJ = s3.jacobian_determinant()
    out.append(claim("Jacobian(27)", "claim: dT/dx has full rank for all x in R^5",
                     "verified" if (sp.simplify(detJ).free_symbols <= {r, L} and detJ != 0) else "erratum",
                     f"det(dT/dx) = ${sp.latex(detJ)}$ = 2ab, independent of x and nonzero for r, L > 0; "
                     "with the global inverse (28) T is a global diffeomorphism of R^5.",
                     derived=detJ, section=sec))
    Tinv = s3.inverse_T()
    zsym = (eta, xi1, xi2, xi3, xi4)
    rt1 = substitute(Tinv, dict(zip(zsym, T)))
    out.append(compare("28", "round trip T^-1(T(x)) = x", rt1, sp.Matrix(STATE), section=sec,
                       identity=True))
    rt2 = substitute(T, dict(zip(STATE, Tinv)))
    out.append(compare("28", "round trip T(T^-1(z)) = z", rt2, sp.Matrix(zsym), section=sec,
                       identity=True))
    out.append(compare("28", "printed inverse T^-1(z)", _on_state(pr("Tinv").expr), Tinv, section=sec,
                       special={xi1: sp.pi / 2}, special_text="xi1 = theta = pi/2 (cos xi1 = 0)",
                       note="The derived global form is y0 = xi3 sin xi1 - eta cos xi1; the printed "
                            "y0 divides by cos xi1, so it fails at theta = +-pi/2 although T is a "
                            "global diffeomorphism. The forward-parking start of Sec. 6 "
                            "(theta = 90 deg) is such a point."))
    rhs = s3.normal_form_rhs()
    Ac, Bc = pr("Ac").expr, pr("Bc").expr
    xi = sp.Matrix([xi1, xi2, xi3, xi4])
    back = dict(zip(STATE, Tinv))
    ab_z = (alpha + beta * sp.Matrix(TAU)).subs(back)
    out.append(compare("29", "eta_dot = xi2 xi3", pr("etadot").expr, rhs[0], section=sec))
    out.append(compare("29", "xi_dot = A_c xi + B_c (alpha + beta tau)", Ac * xi + Bc * ab_z,
                       rhs[1:, 0], section=sec))
    out.append(compare("29", "y = C_c xi", pr("Cc").expr * xi, sp.Matrix([xi1, xi3]), section=sec))
    out.append(compare("30", "normal form after (23)", pr("nf30").expr, s3.normal_form_closed(),
                       section=sec))
    zd = s3.zero_dynamics()
    out.append(compare("Prop3", "zero dynamics eta_dot = f0(0, 0) = 0", pr("zero_dyn").expr, zd,
                       section=sec, note="eta_dot = 0 is stable but not asymptotically stable, so "
                                         "the system is not (strictly) minimum phase: the claim of "
                                         "Proposition 3 holds."))
    return out


# ============================================================================ Sec. 4
def _abstract(variant):
    return s4.abstract_laws(variant)


def section4():
    sec = "4"
    out = []
    ex, pa = _abstract("exact"), _abstract("paper")
    R = s4.ABSTRACT_RATES
    # (31)-(34)
    out.append(claim("31", "reference model (definition)", "verified",
                     "The reference is assumed to obey the same normal form (30): eta_r' = "
                     "xi2r xi3r, xi1r' = xi2r, xi2r' = u1r, xi3r' = xi4r, xi4r' = u2r. The printed "
                     "indices xi_{21r}, xi_{22r} are typesetting slips for xi_{1r}, xi_{2r}. In "
                     "state terms eta_r' = xi2r xi3r requires x_r' sin theta_r - y_r' cos theta_r = 0 "
                     "(see the Sec. 6 record).", printed=r"\dot\eta_r = \xi_{2r}\xi_{3r}, \dots",
                     section=sec))
    out.append(claim("32", "errors eta_e = eta - eta_r, xi_ie = xi_i - xi_ir (definition)", "verified",
                     "Definition.", printed=r"\eta_e = \eta - \eta_r,\ \xi_{ie} = \xi_i - \xi_{ir}",
                     section=sec))
    out.append(compare("33", "error dynamics Delta_1", pr("err33").expr, sp.Matrix([R[xi1e], R[xi2e]]),
                       section=sec))
    out.append(compare("34", "error dynamics Delta_2", pr("err34").expr,
                       sp.Matrix([R[eta_e], R[xi3e], R[xi4e]]), section=sec))
    out.append(compare("35", "phi1 = -k1 xi1e", pr("phi1").expr, ex["phi1"], section=sec))
    V1 = xi1e**2 / 2
    out.append(compare("36", "V1_dot with xi2e = phi1", pr("V1dot").expr,
                       sp.diff(V1, xi1e) * ex["phi1"], section=sec))
    z1_sub = {xi2e: z1 - k1 * xi1e}
    out.append(compare("37", "transformed Delta_1",
                       pr("sys37").expr.subs(P.phi1_dot, ex["phi1_dot"]).subs(z1, ex["z1"]),
                       sp.Matrix([R[xi1e], ex["z1"].diff(xi2e) * R[xi2e] + ex["z1"].diff(xi1e) * R[xi1e]]),
                       section=sec, restored=pr("sys37").restored))
    out.append(compare("phi1dot(37)", "phi1_dot = dphi1/dxi1e xi1e_dot", pr("phi1dot").expr,
                       ex["phi1_dot"].subs(z1_sub), section=sec,
                       note="phi1 depends on xi1e only, so this printed derivative is exact; both "
                            "controller variants use it."))
    out.append(compare("38", "eta_e_dot in (xi1e, z1) coordinates", pr("sys38").expr,
                       R[eta_e].subs(z1_sub), section=sec))
    u1_der = ex["u1"]
    V2x = xi1e**2 / 2 + ex["z1"]**2 / 2
    literal = (-xi1e + ex["phi1_dot"] + xi2r - k2 * ex["z1"])   # (39) as extracted
    if checks.is_zero(s4.to_z(s4.abstract_signals().dt(V2x).subs(u1, literal), "exact")
                      - pr("V2dot42").expr):  # pragma: no cover - would contradict the note
        raise checks.DerivationFailure("(39): the literal reading unexpectedly satisfies (42)")
    out.append(compare("39", "u1 (Theorem 1)",
                       pr("u1_39").expr.subs(P.phi1_dot, ex["phi1_dot"]).subs(z1, ex["z1"]),
                       u1_der, section=sec, restored=pr("u1_39").restored,
                       note="Read literally (xi2r for xi2r_dot), V2_dot keeps the term "
                            "z1 (xi2r - xi2r_dot) and (42) fails (computed)."))
    V2 = pr("V2").expr
    out.append(compare("40", "V2 = V1 + z1^2/2 (definition)", V2, V1 + z1**2 / 2, section=sec))
    out.append(compare("41", "V2_dot before the control", pr("V2dot41").expr.subs(P.phi1_dot, ex["phi1_dot"]).subs(z1_sub),
                       s4.abstract_signals().dt(V2x).subs(z1_sub), section=sec))
    out.append(compare("42", "V2_dot under u1 (39)", pr("V2dot42").expr,
                       s4.lyapunov_derivative(V2x, "exact", close_u2=False), section=sec))
    out.append(compare("43", "phi2 = -k3 eta_e / (xi2r - k1 xi1e)", pr("phi2").expr, ex["phi2"],
                       section=sec))
    out.append(claim("43", "singularity condition printed as |xi2r - k1 xi1e| = 0", "erratum",
                     "phi2 is defined only where D = xi2r - k1 xi1e != 0; the printed '= 0' must read "
                     "'!= 0' (as the proof below (47) states); a typo, or a slash of '\\neq' lost in the "
                     "PDF extraction.", printed=pr("cond43").expr,
                     derived=sp.Ne(sp.Abs(ex["D"]), 0), section=sec))
    out.append(claim("C1(Prop5)", "C1 |xi2r| > k1 |xi1e| keeps D away from zero", "verified",
                     "|D| = |xi2r - k1 xi1e| >= |xi2r| - k1 |xi1e| > 0 (triangle inequality), so C1 "
                     "is sufficient for D != 0 at each t; it is not necessary (D != 0 also when "
                     "xi2r and xi1e have opposite signs).", printed=pr("C1_prop5").expr, section=sec))
    phi2 = ex["phi2"]
    F1 = R[eta_e].subs(z1_sub).subs(xi3e, phi2)
    out.append(compare("44", "F1 = eta_e_dot with xi3e = phi2", pr("F1").expr.subs(P.phi2, phi2), F1,
                       section=sec))
    out.append(compare("45", "V3_dot along (38)", pr("V3dot45").expr.subs(P.phi2, phi2), eta_e * F1,
                       section=sec))
    out.append(compare("46", "V3_dot after substituting (43)", pr("V3dot46").expr.subs(P.phi2, phi2),
                       eta_e * F1, section=sec))
    out.append(compare("47", "V3_dot = -k3 eta_e^2", pr("V3dot47").expr, eta_e * F1, section=sec,
                       condition={xi1e: 0, z1: 0}, condition_text="xi1e = z1 = 0"))
    out.append(_check48())
    z2_sub = {xi3e: z2 + phi2}
    sys49_derived = sp.Matrix([R[eta_e].subs(z1_sub).subs(z2_sub),
                               s4.abstract_signals().dt(ex["z2"]),
                               R[xi4e]])
    sys49_printed = pr("sys49").expr.subs({P.phi2: phi2, P.phi2_dot: ex["phi2_dot"]})
    out.append(compare("49", "transformed Delta_2 with z2 = xi3e - phi2 (exact phi2_dot)",
                       sys49_printed.subs(z1_sub), sys49_derived.subs(z1_sub), section=sec))
    out.append(compare("50", "phi3 = -eta_e xi2r + phi2_dot - k4 z2 (definition)",
                       pr("phi3").expr.subs(P.phi2_dot, ex["phi2_dot"]).subs(z2, ex["z2"]), ex["phi3"],
                       section=sec))
    V4 = eta_e**2 / 2 + ex["z2"]**2 / 2
    V4dot_free = s4.to_z(s4.abstract_signals().dt(V4), "exact")  # xi4e -> z3 + phi3 inside
    phi3_z = s4.to_z(ex["phi3"], "exact")
    out.append(compare("51", "V4_dot before choosing xi4e",
                       pr("V4dot51").expr.subs({P.phi2_dot: s4.to_z(ex["phi2_dot"], "exact"),
                                                 xi4e: z3 + phi3_z}),
                       V4dot_free, section=sec, condition={xi1e: 0, z1: 0},
                       condition_text="xi1e = z1 = 0 (the paper's F2(eta_e, z2, 0, 0))"))
    out.append(compare("52", "V4_dot with xi4e = phi3 (exact phi2_dot)", pr("V4dot52").expr,
                       V4dot_free.subs(z3, 0), section=sec, condition={xi1e: 0, z1: 0},
                       condition_text="xi1e = z1 = 0"))
    V4p = eta_e**2 / 2 + pa["z2"]**2 / 2
    out.append(compare("52", "V4_dot with xi4e = phi3 built from the printed phi2_dot (paper variant)",
                       pr("V4dot52").expr, s4.to_z(s4.abstract_signals().dt(V4p), "paper").subs(z3, 0),
                       section=sec, condition={xi1e: 0, z1: 0, u1r: 0},
                       condition_text="xi1e = z1 = 0 and xi2r_dot = theta_r'' = 0"))
    sys53_printed = pr("sys53").expr.subs({P.phi2: phi2, P.phi3_dot: ex["phi3_dot"]})
    sys53_derived = sp.Matrix([R[eta_e], s4.abstract_signals().dt(ex["z2"]),
                               s4.abstract_signals().dt(ex["z3"])])
    out.append(compare("53", "transformed Delta_2 with z3 = xi4e - phi3 (exact phi_dot)",
                       s4.to_z(sys53_printed, "exact"),
                       s4.to_z(sys53_derived.subs(u1, ex["u1"]), "exact"), section=sec))
    out.append(compare("54", "u2 (Theorem 2), exact variant", pr("u2_54").expr.subs(P.phi3_dot, ex["phi3_dot"])
                       .subs({z2: ex["z2"], z3: ex["z3"]}), ex["u2"], section=sec))
    V5 = eta_e**2 / 2 + ex["z2"]**2 / 2 + ex["z3"]**2 / 2
    V5dot_free = s4.lyapunov_derivative(V5, "exact", close_u2=False)
    out.append(compare("55", "V5_dot before the control",
                       pr("V5dot55").expr.subs(P.phi3_dot, s4.to_z(ex["phi3_dot"], "exact")),
                       V5dot_free, section=sec, condition={xi1e: 0, z1: 0},
                       condition_text="xi1e = z1 = 0"))
    V5dot = s4.lyapunov_derivative(V5, "exact")
    rec = compare("56", "V5_dot under u2 (54), exact variant", pr("V5dot56").expr, V5dot, section=sec,
                  condition={xi1e: 0, z1: 0}, condition_text="xi1e = z1 = 0")
    cross = sp.factor(sp.simplify(V5dot - pr("V5dot56").expr))
    rec.detail += f" Exact V5_dot = -k3 eta_e^2 - k4 z2^2 - k5 z3^2 + (${sp.latex(cross)}$)."
    rec.derived = sp.latex(V5dot)
    out.append(rec)
    V5p = eta_e**2 / 2 + pa["z2"]**2 / 2 + pa["z3"]**2 / 2
    V5dot_p = s4.lyapunov_derivative(V5p, "paper")
    rec = compare("56", "V5_dot under the printed law (57)-(58) (paper variant)", pr("V5dot56").expr,
                  V5dot_p, section=sec, condition={xi1e: 0, z1: 0, u1r: 0},
                  condition_text="xi1e = z1 = 0 and theta_r'' = 0")
    resid = sp.factor(sp.simplify((V5dot_p - pr("V5dot56").expr).subs({xi1e: 0, z1: 0, u1r: 0})))
    rec.detail += (f" On xi1e = z1 = 0, theta_r'' = 0 the residual is ${sp.latex(resid)}$; it contains "
                   "+k3 z3^2, so V5_dot is not negative definite for the printed law: the claimed (56) "
                   "needs the exact derivatives.")
    out.append(rec)
    out.extend(_closed_forms(ex, pa))
    return out


def _xi1_of_t(gains):
    """Numeric xi1(t; xi1(0), xi2(0)) of (71) (from sec5_posture) and the decay rates."""
    xi1_t, _, _, (x10, x20) = s5.xi1_zero_crossing_condition()
    lam = sorted(float(sp.N(v.subs({k1: gains.k1, k2: gains.k2}))) for v in s5.eigenvalues_70())
    l1, l2, tt = sp.symbols("lambda1 lambda2 t", real=True)
    f = lambdify((tt, x10, x20), xi1_t.subs({l1: lam[1], l2: lam[0]}), "numpy")
    return f, lam[1], lam[0]


def _check48():
    """(48): the condition at t = 0 does not imply C1 for all t; Sec. 6 start checked."""
    trk = params.table2("tracking")
    extra = params.table2_extra("tracking")
    xi1e_t, l_fast, l_slow = _xi1_of_t(trk)    # Delta_1 error dynamics are (70) in xi1e
    xi2r0 = extra["theta_r_d"]["value"]
    th0 = math.radians(extra["initial_posture"]["theta_deg"])
    ref0 = params.load_tables()["references"]["circle"]["theta_r0"]
    tgrid = np.linspace(0, 10, 20001)
    worst = float(trk.k1 * np.abs(xi1e_t(tgrid, th0 - ref0, 0.0 - xi2r0)).max())  # wheels at rest
    # counterexample: xi1e(0) = 0 satisfies (48); a large xi2e(0) violates C1 later
    peak = float(np.abs(xi1e_t(tgrid, 0.0, -1.0)).max())
    e20c = -math.ceil(1.5 * xi2r0 / (trk.k1 * peak))
    worst_c = float(trk.k1 * np.abs(xi1e_t(tgrid, 0.0, e20c)).max())
    e10c = 0.0
    return claim("48", "the initial condition (48) protects against the singularity for all t",
                 "erratum" if worst_c > xi2r0 else "unverifiable",
                 f"(48) constrains t = 0 only. The closed-loop xi1e(t) of (70) with the Table 2 "
                 f"tracking gains (decay rates {l_fast:.3f}, {l_slow:.3f}) from xi1e(0) = {e10c}, "
                 f"xi2e(0) = {e20c} satisfies (48) (k1|xi1e(0)| = 0 < {xi2r0}) yet reaches "
                 f"k1|xi1e| = {worst_c:.2f} > |xi2r| = {xi2r0}, violating C1. For the Sec. 6 start "
                 f"(theta(0) = 37 deg, theta_r(0) = {ref0}, wheels at rest, theta_r' = {xi2r0}) the "
                 f"maximum of k1|xi1e(t)| is {worst:.3f} < {xi2r0}, so C1 does hold there for all t.",
                 printed=pr("cond48").expr, section="4")


def _closed_forms(ex, pa):
    sec = "4"
    out = []
    hmap = {P.h1: xi1e + sp.Symbol("xi1r", real=True), P.h1r: sp.Symbol("xi1r", real=True),
            P.h1_d: xi2e + xi2r, P.h1r_d: xi2r, P.h1r_dd: u1r,
            P.h2: xi3e + xi3r, P.h2r: xi3r, P.h2_d: xi4e + xi4r, P.h2r_d: xi4r, P.h2r_dd: u2r}
    out.append(compare("57", "u1 in original coordinates", pr("u1_57").expr.subs(hmap), ex["u1"],
                       section=sec, show_printed=pr("u1_57").expr))
    out.append(compare("D(58)", "D = h1r_dot - k1 (h1 - h1r)", pr("D58").expr.subs(hmap), ex["D"],
                       section=sec, show_printed=pr("D58").expr))
    # phi2_dot, phi3_dot as printed vs the paper variant (by construction) and vs exact
    eed = s4.eta_e_dot_model(s4.abstract_signals())
    p2 = pr("phi2dot58").expr.subs(P.eta_e_dot, eed)
    out.append(compare("phi2dot(58)", "printed phi2_dot vs the exact total derivative", p2,
                       ex["phi2_dot"], section=sec, show_printed=pr("phi2dot58").expr, condition={xi2e: 0, u1r: 0},
                       condition_text="xi2e = 0 and theta_r'' = 0 (phi2 also depends on xi1e and xi2r)",
                       note="Printed form = partial derivative w.r.t. eta_e only; it is the paper "
                            "variant's phi2_dot."))
    z2dot_p = xi4e - pa["phi2_dot"]
    p3 = pr("phi3dot58").expr.subs({P.eta_e_dot: eed, P.z2_dot: z2dot_p})
    out.append(compare("phi3dot(58)", "printed phi3_dot vs the exact total derivative (along u1)",
                       p3, ex["phi3_dot"], section=sec, show_printed=pr("phi3dot58").expr, condition={xi1e: 0, xi2e: 0, u1r: 0,
                                                                    sp.Symbol("u1r_d", real=True): 0},
                       condition_text="xi1e = xi2e = 0 and theta_r'' = theta_r''' = 0",
                       note="The printed coefficient of eta_e_dot, -(xi2r + k3 k4 / D), is dphi3/deta_e "
                            "at fixed xi3e through the -k4 z2 term, while -k4 z2_dot counts the z2 "
                            "dependence a second time and the dependence through phi2_dot (which "
                            "contains eta_e_dot, i.e. the second derivative of eta_e) is dropped. It is "
                            "the paper variant's phi3_dot."))
    u2_raw = pr("u2_58").expr.subs(hmap).subs({P.eta: eta_e + eta_r, P.eta_r: eta_r})
    u2_fix = pr("u2_58_bracket_product").expr.subs(hmap).subs({P.eta: eta_e + eta_r, P.eta_r: eta_r})
    out.append(compare("58", "u2 closed form as printed vs (54) with the printed phi_dots",
                       u2_raw, pa["u2"], section=sec, corrected=u2_fix, show_printed=pr("u2_58").expr,
                       corrected_text=("(58) with the bracket [h1_dot (h2 - h2r) + (h1_dot - h1r_dot) h2r], "
                                       "i.e. eta_e_dot of (34)"),
                       note="As extracted the bracket adds h2r instead of multiplying by it; a typo "
                            "or an extraction artefact, the derivation fixes which reading is right."))
    out.append(compare("58", "u2 closed form (bracket corrected) vs the exact law", u2_fix, ex["u2"],
                       section=sec, show_printed=pr("u2_58_bracket_product").expr, condition={xi1e: 0, xi2e: 0, u1r: 0, sp.Symbol("u1r_d", real=True): 0},
                       condition_text="xi1e = xi2e = 0 and theta_r'' = theta_r''' = 0",
                       note="So the printed law is not the one whose Lyapunov derivative is (56); "
                            "the 'exact' controller variant implements (54) with total derivatives."))
    return out


# ============================================================================ Sec. 5
def section5():
    sec = "5"
    out = []
    ex = s5.posture_laws("exact")
    R = s5.POSTURE_RATES
    out.append(compare("59", "Delta_1 with zero reference", pr("sys59").expr,
                       sp.Matrix([R[xi1], R[xi2]]), section=sec))
    out.append(compare("60", "Delta_2 with zero reference", pr("sys60").expr,
                       sp.Matrix([R[eta], R[xi3], R[xi4]]), section=sec))
    out.append(compare("61", "phi1", pr("phi1_61").expr, ex["phi1"], section=sec))
    out.append(compare("62", "phi2 = k3 eta / (k1 xi1)", pr("phi2_62").expr, ex["phi2"], section=sec,
                       note="D = -k1 xi1: the law is undefined at theta = 0, the goal heading; Theorem 3 "
                            "needs xi1(t) != 0 for all t (C2). Along the closed loop from rest xi1 "
                            "decays exponentially without crossing 0 (record of Thm 3 below) and "
                            "phi2 = k3 eta/(k1 xi1) stays bounded in our runs, so the law is usable "
                            "all the way in; only the limit itself (and float underflow of xi1) needs "
                            "the terminal mode of the posture mode (extension section)."))
    out.append(compare("63", "phi3 = phi2_dot - k4 z2 (exact phi2_dot)",
                       pr("phi3_63").expr.subs(P.phi2_dot, ex["phi2_dot"]).subs(z2, ex["z2"]),
                       ex["phi3"], section=sec))
    out.append(compare("64", "z1 = xi2 - phi1", pr("z64").expr, ex["z1"], section=sec))
    out.append(compare("65", "z2 = xi3 - phi2", pr("z65").expr, ex["z2"], section=sec))
    out.append(compare("66", "z3 = xi4 - phi3", pr("z66").expr.subs(P.phi3, ex["phi3"]), ex["z3"],
                       section=sec))
    sub_z1 = {xi2: z1 - k1 * xi1}
    out.append(compare("67", "transformed Delta_1",
                       pr("sys67").expr.subs(P.phi1_dot, ex["phi1_dot"]).subs(sub_z1),
                       sp.Matrix([R[xi1], R[xi2] - sp.diff(ex["phi1"], xi1) * R[xi1]]).subs(sub_z1),
                       section=sec))
    sys68_d = sp.Matrix([R[eta], time_derivative(ex["z2"], R), time_derivative(ex["z3"], R)])
    sys68_p = pr("sys68").expr.subs({P.phi2: ex["phi2"], P.phi3_dot: ex["phi3_dot"]})
    out.append(compare("68", "transformed Delta_2 (exact phi_dots)",
                       s5.to_z_coordinates(sys68_p.subs(u1, ex["u1"])),
                       s5.to_z_coordinates(sys68_d.subs(u1, ex["u1"])), section=sec))
    out.append(compare("69", "u1 (Theorem 3)",
                       pr("u1_69").expr.subs(P.phi1_dot, ex["phi1_dot"]).subs(z1, ex["z1"]),
                       ex["u1"], section=sec))
    u2_69 = pr("u2_69").expr.subs(P.phi3_dot, ex["phi3_dot"]).subs({z2: ex["z2"], z3: ex["z3"]})
    u2_fix = (-k5 * z3 - z2 + P.phi3_dot).subs(P.phi3_dot, ex["phi3_dot"]).subs({z2: ex["z2"], z3: ex["z3"]})
    rec = compare("69", "u2 (Theorem 3) against (54) with zero reference", u2_69, ex["u2"],
                  section=sec, corrected=u2_fix, corrected_text="u2 = -k5 z3 - z2 + phi3_dot")
    z3dot_printed = s5.to_z_coordinates(time_derivative(ex["z3"], R).subs(u1, ex["u1"]).subs(u2, u2_69))
    z3dot_claim = s5.to_z_coordinates((-k5 * z3 - z2 - 2 * ex["phi3_dot"]).subs(u1, ex["u1"]))
    if not checks.is_zero(z3dot_printed - z3dot_claim):  # pragma: no cover - would be a bug
        raise checks.DerivationFailure("(69): z3_dot under the printed u2 is not as described")
    rec.detail += (" With the printed sign, z3_dot = -k5 z3 - z2 - 2 phi3_dot (computed), so the "
                   "phi3_dot term is not cancelled and V_dot of (73) gains -2 z3 phi3_dot. Setting the "
                   "reference to zero in (54), as the theorem says it does, gives +phi3_dot.")
    out.append(rec)
    # Theorem 3, C1 and (70)-(71)
    disc = s5.c1_theorem3()
    out.append(compare("C1(Thm3)", "C1 is the discriminant of the characteristic polynomial of (70)",
                       pr("C1_thm3").expr, disc, section=sec,
                       note=f"C1 simplifies to (k1 - k2)^2 > 4, i.e. |k1 - k2| > 2. Table 2: tracking "
                            f"C1 = {params.table2('tracking').theorem3_c1():g}, posture "
                            f"C1 = {params.table2('posture').theorem3_c1():g}: both satisfy it."))
    out.append(compare("C1(Thm3)", "C1 = (k1 - k2)^2 - 4", pr("C1_thm3").expr, (k1 - k2)**2 - 4,
                       section=sec))
    out.append(compare("70", "closed-loop Delta_1 matrix under u1 (69)", pr("sys70").expr,
                       s5.closed_loop_xi_matrix(), section=sec, restored=pr("sys70").restored))
    E, (l1, l2, tt) = s5.expAt()
    Ep = pr("expAt71").expr.subs({P.lam1: l1, P.lam2: l2, P.t: tt})
    lam_sum = {k2: l1 + l2 - k1}  # lambda1 + lambda2 = k1 + k2 and lambda1 lambda2 = 1 + k1 k2
    out.append(compare("71", "e^{At} (Sylvester's formula with decay rates lambda1, lambda2)",
                       Ep.subs(lam_sum), E.subs(lam_sum), section=sec,
                       condition={k1: sp.solve(sp.Eq(l1 * l2, 1 + k1 * (l1 + l2 - k1)), k1)[0]},
                       condition_text="lambda1 lambda2 = 1 + k1 k2 (the lambdas are the roots)",
                       note="Checked with k2 eliminated through lambda1 + lambda2 = k1 + k2; the entries "
                            "agree once the lambdas are the roots of (70)."))
    lam_p = pr("lambda71").expr
    lam_d = s5.eigenvalues_70()
    out.append(compare("71", "lambda_{1,2}", tuple(sorted(lam_p, key=sp.default_sort_key)),
                       lam_d, section=sec))
    out.append(_zero_crossing())
    out.append(compare("72", "eta_dot = -k3 eta", pr("etadot72").expr,
                       s5.to_z_coordinates(R[eta]), section=sec, condition={z1: 0, z2: 0},
                       condition_text="z1 = z2 = 0 (the virtual controls are exact)"))
    out.append(compare("73", "V = V_c1 + V_c2 (definition)", pr("V73").expr,
                       s5.to_z_coordinates(ex["V"]), section=sec))
    out.append(_lyapunov73())
    return out


def _zero_crossing():
    xi1_t, (c1, c2), tstar, (x10, x20) = s5.xi1_zero_crossing_condition()
    _, l_fast, l_slow = _xi1_of_t(params.table2("posture"))
    l1, l2, tt = sp.symbols("lambda1 lambda2 t", real=True)
    num = {l1: l_fast, l2: l_slow}
    # counterexample: xi1(0) = 1, xi2(0) = -(l_fast + 1)
    sub = {**num, x10: 1.0, x20: -(l_fast + 1.0)}
    ts = float(sp.N(tstar.subs(sub)))
    val = float(sp.N(xi1_t.subs(sub).subs(tt, ts)))
    # Sec. 6 posture starts: wheels at rest -> xi2(0) = 0: no crossing
    sub0 = {**num, x10: 1.0, x20: 0.0}
    ratio0 = float(sp.N((-c1 / c2).subs(sub0)))
    return claim("Thm3", "claim: real eigenvalues imply xi1(t), xi2(t) never cross zero", "erratum",
                 f"xi1(t) = c1 e^(-lambda1 t) + c2 e^(-lambda2 t) with c1 = ${sp.latex(c1)}$, c2 = "
                 f"${sp.latex(c2)}$; it vanishes at t* = ln(-c1/c2)/(lambda1 - lambda2), which exists and is "
                 f"positive iff -c1/c2 > 1, i.e. iff xi2(0)/xi1(0) < -lambda1. Posture gains (lambda1, lambda2) = ({l_fast:.4f}, "
                 f"{l_slow:.4f}): from xi1(0) = 1, xi2(0) = {-(l_fast + 1):.4f} the angle crosses zero at "
                 f"t* = {ts:.4f} s (|xi1(t*)| {'< 1e-12' if abs(val) < 1e-12 else '= %.3g' % abs(val)}), where phi2 = k3 eta/(k1 xi1) is singular. Real "
                 "eigenvalues allow at most one crossing, not none. With the wheels at rest (xi2(0) = 0, "
                 f"all Sec. 6 starts) -c1/c2 = lambda2/lambda1 = {ratio0:.3f} < 1: no crossing, so C2 "
                 "holds there.", derived=xi1_t, section="5")


def _lyapunov73():
    Vdot = sp.simplify(s5.on_zero_reference(
        s4.lyapunov_derivative(s4.abstract_laws("exact")["V"], "exact")))
    base = -k1 * xi1**2 - k2 * z1**2 - k3 * eta**2 - k4 * z2**2 - k5 * z3**2
    cross = sp.factor(sp.simplify(Vdot - base))
    # counterexample point (posture gains)
    pst = params.table2("posture")
    gains = dict(zip((k1, k2, k3, k4, k5), pst.as_tuple()))
    pt = {xi1: 0.01, z1: 1.0, eta: 1.0, z2: 0.0, z3: 0.0}
    val = float(sp.N(Vdot.subs(gains).subs(pt)))
    Vval = float(sp.N(s5.to_z_coordinates(s5.posture_laws("exact")["V"]).subs(gains).subs(pt)))
    return claim("73", "claim: V_dot is negative definite along (67)-(68)",
                 "erratum" if val > 0 else "unverifiable",
                 f"Computed along the closed loop with the exact phi_dots: V_dot = ${sp.latex(base)}$ + "
                 f"(${sp.latex(cross)}$). The cross terms (from eta_dot's dependence on xi1, z1) are "
                 f"sign-indefinite and grow like 1/xi1: at xi1 = 0.01, z1 = 1, eta = 1, z2 = z3 = 0 with "
                 f"the posture gains, V = {Vval:.4g} and V_dot = {val:.4g} > 0. Convergence can still "
                 "follow from the cascade (xi1, z1 decay exponentially and independently), but not "
                 "from (73) as stated. With the printed u2 of (69) (sign erratum) V_dot also gains "
                 "-2 z3 phi3_dot.", derived=Vdot, section="5")


# ============================================================================ Sec. 6
def section6():
    sec = "6"
    out = []
    refs = params.load_tables()["references"]
    for key, shape, eqn in (("circle74", "circle", "74"), ("lemniscate75", "lemniscate", "75")):
        xs, ys = s6.SHAPES[shape]
        prm = refs[shape]
        derived = tuple(sp.sympify(e).subs({s6.A: prm["A"], s6.w: prm["w"]}).subs(s6.t, P.t)
                        for e in (xs, ys))
        out.append(compare(eqn, f"{shape} reference (data in tables.toml)", pr(key).expr, derived,
                           section=sec))
    rho = s4.reference_feasibility_residual()
    trk = params.table2_extra("tracking")["theta_r_d"]["value"]
    lines = []
    for shape in ("circle", "lemniscate"):
        jet = s6.reference_jet(shape)
        prm = refs[shape]
        sub = {s6.A: prm["A"], s6.w: prm["w"], s6.th0: prm["theta_r0"], s6.thd: trk}
        rho_t = rho.subs({xr_d: jet[1], yr_d: jet[4], thr: jet[6]}).subs(sub)
        f = lambdify(s6.t, rho_t, "numpy")
        tgrid = np.linspace(0, 200, 4001)
        amp = float(np.max(np.abs(f(tgrid))))
        lines.append(f"{shape}: max |rho| = {amp:.4f} m/s over 0-200 s")
    out.append(claim("31", "the Sec. 6 references obey the reference model (31)", "erratum",
                     f"(31) needs rho = eta_r' - xi2r xi3r = ${sp.latex(rho)}$ = 0, i.e. a heading tangent "
                     f"to the path. With theta_r(t) = theta_r0 + {trk} t (Table 2) and (74)/(75): "
                     + "; ".join(lines) + ". The references are not trajectories of the robot, so eta_e "
                     "cannot be driven to zero exactly; a residual lateral error of order "
                     "|v_r| / theta_r' remains. Also xi1r = theta_r grows without bound, contrary to "
                     "Assumption 2.", derived=rho, section=sec))
    return out


# ============================================================================ extensions
#: what the step functions make of the heading form (P4, P5)
HEADING_USE = ("The step functions therefore take theta_r in the representation nearest theta "
               "(heading error in (-pi, pi]): the torques are the same for a heading wrapped "
               "as a sensor gives it and for a continuous one, and a continuous heading more "
               "than half a turn off its reference turns the short way.")


def _heading_record(eq, what, expr, sec, seed, points=200, use=HEADING_USE):
    """The heading representation of ``expr`` (see
    :func:`derive.sec4_tracking.heading_form`): proven by the structure of F (theta only
    inside sin and cos at fixed theta - theta_r), confirmed numerically at random points and
    random shifts of 2 pi n."""
    from .symbols import PARAMS, REF, thr
    F, (S, C, e) = s4.heading_form(expr)
    expr = sp.Matrix(expr)
    others = sorted((expr.free_symbols | {theta, thr}) - set(), key=str)
    rest = [q for q in others if q not in (theta, thr)]
    signed = {*STATE, *REF}
    rng = np.random.default_rng([4, seed])

    def ev(exprs, at):              # entries (constants included) as rows, points as columns
        return checks.evaluate(list(exprs), at, points).real
    # all points at once: one column per point
    vals = {q: (rng.uniform(-2, 2, points) if q in signed else rng.uniform(0.05, 3.0, points))
            for q in others}
    vals[PARAMS[3]] = vals[PARAMS[2]] * vals[PARAMS[4]] ** 2 + rng.uniform(0.1, 3.0, points)
    n, k = rng.integers(-5, 6, (2, points))
    base = ev(expr, vals)
    shifted = {**vals, theta: vals[theta] + 2 * np.pi * n, thr: vals[thr] + 2 * np.pi * n}
    a = ev(expr, shifted)
    th, tr = vals[theta], vals[thr]
    b = ev(F, {S: np.sin(th + 2 * np.pi * k), C: np.cos(th + 2 * np.pi * k), e: th - tr,
               **{q: vals[q] for q in rest}})
    scale = np.maximum(1.0, np.max(np.abs(base), axis=0))
    worst = float(max(np.max(np.max(np.abs(a - base), axis=0) / scale),
                      np.max(np.max(np.abs(b - base), axis=0) / scale)))
    if not worst < 1e-8:
        raise checks.DerivationFailure(f"({eq}) {what} changes under a 2 pi shift of the "
                                       f"heading: {worst:.3g}")
    return claim(eq, f"extension: {what} depends on the heading only through theta - theta_r "
                 "and sin, cos of theta (any representation theta + 2 pi n, theta_r + 2 pi n)",
                 "verified",
                 "Symbolic: with theta_r = theta - e and every sin/cos expanded, theta appears "
                 "only inside sin(theta) and cos(theta) (F has no other theta, no theta_r), so "
                 "it is F(sin theta, cos theta, theta - theta_r, ...) and shifting theta and "
                 "theta_r together by 2 pi n changes nothing. Numeric: at "
                 f"{points} random points (shifts n in [-5, 5]) it and F agree with the "
                 "unshifted value within 1e-8 (relative). " + use,
                 derived=sp.Symbol("F(S_theta, C_theta, e_theta)"),
                 section=sec)


def section_parking():
    """Our additions around the posture law (not claims of the paper)."""
    sec = "P"
    out = []
    resid, _ = s5.plant_goal_frame_residual()
    out.append(compare("P1", "extension: the plant (13) is invariant under the goal-frame map "
                       "(x0, y0) -> R(-theta_g)(x0 - x_g, y0 - y_g), theta -> theta - theta_g",
                       sp.zeros(5, 1), resid, section=sec, identity=True,
                       note="So the posture law with the zero reference, applied to the state in "
                            "the goal frame, parks at (x_g, y_g, theta_g); the normal coordinates "
                            "(27) are not invariant, hence the state is moved, not the reference."))
    Vdot, claimed = s5.hold_energy_rate()
    out.append(compare("P2", "extension: parked hold tau = -k_p phi - k_d omega, phi = W^-1 "
                       "(x0', theta'): dV/dt = -k_d |omega|^2 + k_p (phi_r + phi_l) v "
                       "(cos theta' - 1) / r for V = omega^T M omega / 2 + k_p |phi|^2 / 2",
                       claimed, Vdot, section=sec, identity=True,
                       note="Computed along the plant (12) and the kinematics (8) in the goal "
                            "frame. The second term is of second order in theta' near the goal, "
                            "so the hold acts as a passive spring-damper there: it pulls the "
                            "longitudinal and heading errors to zero and leaves the lateral error "
                            "the mode was entered with (the nonholonomic constraint); with k_p = 0 "
                            "it is pure damping, dV/dt = -k_d |omega|^2 <= 0."))
    est, exact = s5.arc_estimate()
    out.append(compare("P3", "extension: wheel speeds from two successive poses; on a circular "
                       "arc the estimate is (v sin(u)/u, omega), u = omega dt/2",
                       exact, est, section=sec, identity=True,
                       note="So omega is exact and v is low by (omega dt)^2/24 (4e-8 at 1 rad/s, "
                            "1 ms); the estimate carries none of the wheel-speed noise, at the "
                            "price of half a period of lag for a changing speed."))
    for j, variant in enumerate(("exact", "paper")):
        out.append(_heading_record(f"P{4 + j}", f"the {variant} tracking law",
                                   s4.controller(variant)["tau"], sec, j))
    from . import ext_robust
    rc = ext_robust.controller()
    # its limited torques are sigma tau with sigma a function of abs(tau_r), abs(tau_l) and
    # tau_max; its state update sees the heading through xi1e (the integrator, given the same
    # theta_r) and atan2(sin(theta - theta_hat), cos(theta - theta_hat)) (the estimator):
    # all follow from the torques' form or are 2 pi-periodic by construction
    out.append(_heading_record("P6", "the robust tracking law (its unlimited torques; the "
                               "limited ones are sigma tau, sigma a function of abs(tau))",
                               rc["tau"], sec, 2,
                               use="Its step does not use this: its integrator chi1 of xi1e "
                                   "must see the continuous error while the robot lags the "
                                   "Sec. 6 heading reference by more than half a turn under a "
                                   "torque limit (wrapping the error there makes chi1 jump and "
                                   "the Sec. 6 start under 1.5 N m diverge), so the robust "
                                   "variant needs a continuous heading; a stateful tracking "
                                   "mode can unwrap the measured heading itself."))
    return out


SECTIONS = (("2", "Sec. 2 - kinematic and dynamic model", section2),
            ("3", "Sec. 3 - feedback linearization and normal form", section3),
            ("4", "Sec. 4 - trajectory tracking", section4),
            ("5", "Sec. 5 - posture stabilization", section5),
            ("6", "Sec. 6 - simulation references", section6),
            ("P", "Extension (ours, not the paper's) - parking at any goal, terminal mode, "
                  "heading representation",
             section_parking),
            ("X", "Extensions (our design, not the paper's)", lambda: __import__(
                "derive.ext_robust", fromlist=["records"]).records()),
            ("T", "Extension (ours, not the paper's) - the tracking mode wmr_track_step "
                  "(derive/ext_track.py)", lambda: _ext_track("records")))


def _ext_track(part):
    return getattr(__import__("derive.ext_track", fromlist=[part]), part)()


#: Sections whose records come in parts that the parallel run hands out separately (the
#: records in the order of the parts, as the section's own function gives them).
PARTS = {"T": (functools.partial(_ext_track, "records_kernel"),
               functools.partial(_ext_track, "records_closed_loop"))}


def _warm():
    """The derivation steps several sections build on (cached in the process), computed
    before the fork so that every section process inherits them instead of redoing them.
    The model's cache is loaded when it exists (with the steps saved in it) and extended
    with the steps computed here; the model is not built for the records."""
    from .model import load_cached, save_cache
    model = load_cached()
    before = memo.size()
    s2.state_space()
    s3.normal_form_rhs()
    s3.inverse_T()
    s3.jacobian_determinant()
    s3.normal_form_closed()
    for variant in ("paper", "exact"):
        s4.controller(variant)
        s5.posture_laws(variant)
    if model is not None and memo.size() > before:  # steps the cache did not hold yet
        save_cache(model)


def _section(i):
    return SECTIONS[i][2]()


def _task(key, j):
    """Part ``j`` of section ``key`` (:data:`PARTS`), or the whole section (j None)."""
    if j is None:
        return _section([k for k, _, _ in SECTIONS].index(key))
    return PARTS[key][j]()


#: The tasks of the parallel run, (section, part or None), in the order of their cost
#: (measured, longest first): how it hands them out.
_COST_ORDER = (("3", None), ("P", None), ("T", 0), ("T", 1), ("4", None), ("2", None),
               ("X", None), ("5", None), ("6", None))

#: Tasks that need none of :func:`_warm`'s steps (the error-coordinate laws, the
#: references, the extensions' own steps, the closed-loop simulations): one process runs
#: them from the start, beside the steps the others share.
_WITHOUT_WARM = (("4", None), ("X", None), ("T", 1), ("6", None))


def all_records(jobs=None):
    """Every record, in the order of :data:`SECTIONS`.

    The sections (and the parts of :data:`PARTS`) are independent: with ``jobs`` > 1
    (default: the CPUs this process may use, at most the number of sections) they run in
    forked processes, the records the same as in one process.  One process runs the tasks
    of :data:`_WITHOUT_WARM` from the start while this one computes :func:`_warm`'s steps;
    then ``jobs`` processes, which inherit those steps, run the others, longest first.
    """
    if jobs is None:
        jobs = min(len(SECTIONS), len(os.sched_getaffinity(0)))
    if jobs <= 1:
        return [r for i in range(len(SECTIONS)) for r in _section(i)]
    import concurrent.futures as cf
    import multiprocessing as mp
    from .model import load_cached
    tasks = [(k, j) for k, _, _ in SECTIONS
             for j in (range(len(PARTS[k])) if k in PARTS else (None,))]
    if sorted(tasks, key=str) != sorted(_COST_ORDER, key=str):
        raise RuntimeError(f"derive.records._COST_ORDER lists {_COST_ORDER}, the tasks are {tasks}")
    early = [t for t in _COST_ORDER if t in _WITHOUT_WARM]
    late = [t for t in _COST_ORDER if t not in _WITHOUT_WARM]
    load_cached()                       # the cached steps, before any fork
    fork = mp.get_context("fork")
    with cf.ProcessPoolExecutor(max_workers=1, mp_context=fork) as first:
        futs = {t: first.submit(_task, *t) for t in early}
        _warm()
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=fork) as ex:
            futs.update({t: ex.submit(_task, *t) for t in late})
            return [r for t in tasks for r in futs[t].result()]
