"""What the paper prints, equation by equation: the one module where printed forms live.

Each entry is transcribed from ``shared/paper/000_c70ed87b9c1c9b7d.txt`` as SymPy, with
the paper's typos kept.  The text was extracted from a PDF and loses some dots (time
derivatives) and the occasional symbol; where the extraction visibly lost a dot and the
paper itself confirms the dotted reading elsewhere, the entry is transcribed with the
dot and says so in ``restored``; ``raw`` keeps the extracted LaTeX.  Nothing here is
used to build the model: these forms are only compared against (``derive/checks.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .symbols import (I_, I_c, I_m, L, m_c, m_w, d, eta, eta_e, eta_r, k1, k2, k3, k4, k5, m, omega_l, omega_r,
                      r, theta, theta_d, u1, u1r, u2, u2r, x0, x0_d, xi1, xi1e, xi2, xi2e,
                      xi2r, xi3, xi3e, xi3r, xi4, xi4e, y0, y0_d, z1, z2, z3)

sin, cos = sp.sin, sp.cos
a, b = sp.symbols("a b", positive=True)           # a = r/2, b = r/(2L), below eq. (8)
g1, g2, g3 = sp.symbols("gamma1 gamma2 gamma3", positive=True)
thdot = sp.Symbol("thetadot", real=True)         # the printed theta-dot inside T, J, alpha
# h-notation of eqs. (57)-(58): h1 = theta, h2 = x0 cos + y0 sin and the reference's.
h1, h1_d, h2, h2_d = sp.symbols("h1 h1_d h2 h2_d", real=True)
h1r, h1r_d, h1r_dd, h2r, h2r_d, h2r_dd = sp.symbols("h1r h1r_d h1r_dd h2r h2r_d h2r_dd", real=True)
phi1_dot, phi2_dot, phi3_dot = sp.symbols("phi1_dot phi2_dot phi3_dot", real=True)
phi2, phi3 = sp.symbols("phi2 phi3", real=True)   # the printed virtual controls as names
eta_e_dot, z2_dot = sp.symbols("eta_e_dot z2_dot", real=True)
lam1, lam2, t = sp.symbols("lambda1 lambda2 t", real=True)


@dataclass(frozen=True)
class Printed:
    """One printed form: ``expr`` as transcribed, the extracted ``raw`` text, and notes."""

    eq: str
    expr: object
    raw: str
    restored: str = ""


def _P(eq, expr, raw, restored=""):
    return Printed(eq, expr, raw, restored)


PRINTED = {}


def _add(key, eq, expr, raw, restored=""):
    PRINTED[key] = _P(eq, expr, raw, restored)


# ------------------------------------------------------------------ Sec. 2
_add("A", "2", sp.Matrix([[sin(theta), -cos(theta), 0]]),
     r"A(q)\dot{q} = \dot{x}_0 \sin\theta - \dot{y}_0 \cos\theta = 0")
_add("S", "4", sp.Matrix([[cos(theta), 0], [sin(theta), 0], [0, 1]]),
     r"S(q) = [cos 0; sin 0; 0 1]")
_add("W", "7", sp.Rational(1, 2) * sp.Matrix([[r, r], [r / L, -r / L]]),
     r"[v; w] = 1/2 [r r; r/L -r/L] [w_r; w_l]")
_add("Sk", "8", sp.Matrix([[a * cos(theta), a * cos(theta)], [a * sin(theta), a * sin(theta)],
                           [b, -b]]), r"S_k(q) = [a cos a cos; a sin a sin; b -b]")
_add("ab", "8", (r / 2, r / (2 * L)), r"a = r/2, b = r/(2L)")
_add("M", "9", sp.Matrix([[m, 0, m * d * sin(theta)], [0, m, -m * d * sin(theta)],
                          [m * d * sin(theta), -m * d * cos(theta), I_]]),
     r"M(q) = [m 0 md\sin\theta; 0 m -md\sin\theta; md\sin\theta -md\cos\theta I]")
_add("C", "9", sp.Matrix([[0, 0, m * d * theta_d * cos(theta)], [0, 0, m * d * theta_d * sin(theta)],
                          [0, 0, 0]]),
     r"C = [0 0 md\theta\cos\theta; 0 0 md\dot{\theta}\sin\theta; 0 0 0]",
     restored="C[1,3]: the dot on theta was lost in extraction (C[2,3] has it)")
_add("B", "9", (1 / r) * sp.Matrix([[cos(theta), cos(theta)], [sin(theta), sin(theta)], [L, -L]]),
     r"B(q) = 1/r [cos cos; sin sin; L -L]")
_add("I_def", "9", I_c + 2 * I_m + m_c * d**2 + 2 * m_w * (L**2 + d**2),
     r"I = I_c + 2I_m + m_c d^2 + 2m_w(L^2+d^2)")
_add("Cbar_def", "12", "Sk^T M Sk_dot + Sk^T C Sk",
     r"\bar{C} = S_k^T M S_k + S_k^T C S_k",
     restored="the dot on the first S_k was lost (the printed C-bar matrix needs it)")
_add("Mbar", "Mbar", sp.Matrix([[a**2 * m + b**2 * I_, a**2 * m - b**2 * I_],
                                [a**2 * m - b**2 * I_, a**2 * m + b**2 * I_]]),
     r"\bar{M} = [a^2m+b^2I  a^2m-b^2I; a^2m-b^2I  a^2m+b^2I]")
_add("Cbar", "Cbar", sp.Matrix([[0, -2 * a * b * d * m * theta_d], [2 * a * b * d * m * theta_d, 0]]),
     r"\bar{C} = [0 -2abdm\dot\theta; 2abdm\dot\theta 0]")
_add("Bbar", "Bbar", sp.eye(2), r"\bar{B} = [1 0; 0 1]")

# ------------------------------------------------------------------ Sec. 3
_psi_p = x0 * sin(theta) - y0 * cos(theta)
_h2_p = x0 * cos(theta) + y0 * sin(theta)
_add("h", "14", sp.Matrix([theta, _h2_p]), r"[h1; h2] = [\theta; x_0\cos\theta + y_0\sin\theta]")
_add("ydot", "16", sp.Matrix([theta_d, x0_d * cos(theta) + y0_d * sin(theta)
                              + (y0 * cos(theta) - x0 * sin(theta)) * theta_d]),
     r"\dot y_1 = \theta; \dot y_2 = \dot x_0\cos\theta + \dot y_0\sin\theta + (y_0\cos\theta - x_0\sin\theta)\dot\theta",
     restored="ydot1 = theta-dot: the dot was lost in extraction")
_add("varphi", "17", sp.Matrix([[b, -b], [a - b * _psi_p, a + b * _psi_p]]),
     r"\varphi(x) = [b -b; a - b(x_0\sin\theta - y_0\cos\theta)  a + b(...)]")
_add("alpha", "20", sp.Matrix([0, -thdot**2 * _h2_p])
     - sp.Matrix([-g1 * (omega_r**2 - omega_l**2),
                  d * thdot**2 + g1 * _psi_p * (omega_r**2 - omega_l**2)]),
     r"\alpha(x) = [0; -\dot\theta^2(x_0\cos+y_0\sin)] - [-\gamma_1(\omega_r^2-\omega_l^2); d\dot\theta^2 + \gamma_1(x_0\sin-y_0\cos)(\omega_r^2-\omega_l^2)]")
_add("beta", "20", sp.Matrix([[g2, -g2], [g3 - g2 * _psi_p, g3 + g2 * _psi_p]]),
     r"\beta(x) = [\gamma_2 -\gamma_2; \gamma_3-\gamma_2(x_0\sin-y_0\cos)  \gamma_3+\gamma_2(...)]")
_add("gammas", "20", (a * b * d * m / L, L / (r * I_), 1 / (r * m)),
     r"\gamma_1 = abdm/L, \gamma_2 = L/(rI), \gamma_3 = 1/(rm)")
_add("yddot", "21", sp.Matrix([g1 * (omega_r**2 - omega_l**2),
                               -thdot**2 * _h2_p - d * thdot**2 - g1 * _psi_p * (omega_r**2 - omega_l**2)]),
     r"\ddot y = [\gamma_1(\omega_r^2-\omega_l^2); -\dot\theta^2(x_0\cos+y_0\sin) - d\dot\theta^2 - \gamma_1(...)(\omega_r^2-\omega_l^2)] + \beta\tau")
_add("detbeta", "22", 2 * L / (r**2 * m * I_), r"det(\varphi \bar M^{-1}\bar B) = 2L/(r^2 m I)")
_add("psi", "27", _psi_p, r"\eta = \psi(x) = x_0\sin\theta - y_0\cos\theta")
_add("T", "27", sp.Matrix([_psi_p, theta, b * omega_r - b * omega_l, _h2_p,
                           a * omega_r + a * omega_l - _psi_p * thdot]),
     r"T(x) = [x_0\sin\theta - y_0\cos\theta; \theta; b\omega_r - b\omega_l; x_0\cos\theta+y_0\sin\theta; a\omega_r + a\omega_l - (x_0\sin\theta - y_0\cos\theta)\dot\theta]")
_add("J", "Jacobian(27)", sp.Matrix([
    [sin(theta), -cos(theta), _h2_p, 0, 0],
    [0, 0, 1, 0, 0],
    [0, 0, 0, b, -b],
    [cos(theta), sin(theta), -x0 * sin(theta) + y0 * cos(theta), 0, 0],
    [-thdot * sin(theta), thdot * cos(theta), -_h2_p * thdot, a - b * _psi_p, a + b * _psi_p]]),
    r"\partial T/\partial x = [...] (matrix below eq. (27))")
_add("Tinv", "28", sp.Matrix([xi3 * cos(xi1) + eta * sin(xi1),
                              ((xi3 * cos(xi1) + eta * sin(xi1)) * sin(xi1) - eta) / cos(xi1),
                              xi1,
                              *(sp.Matrix([[b, -b], [a - b * eta, a + b * eta]]).inv()
                                * sp.Matrix([xi2, xi4]))]),
     r"x = \xi_3\cos\xi_1 + \eta\sin\xi_1; y = ((\xi_3\cos\xi_1 + \eta\sin\xi_1)\sin\xi_1 - \eta)/\cos\xi_1; \theta = \xi_1; \omega = [b -b; a-b\eta a+b\eta]^{-1}[\xi_2; \xi_4]")
_add("etadot", "29", xi2 * xi3, r"\dot\eta = \dot\theta(x_0\cos\theta + y_0\sin\theta) = \xi_2\xi_3")
_add("Ac", "29", sp.Matrix([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]), r"A_c")
_add("Bc", "29", sp.Matrix([[0, 0], [1, 0], [0, 0], [0, 1]]), r"B_c")
_add("Cc", "29", sp.Matrix([[1, 0, 0, 0], [0, 0, 1, 0]]), r"C_c")
_add("nf30", "30", sp.Matrix([xi2 * xi3, xi2, u1, xi4, u2]),
     r"\dot\eta = \xi_2\xi_3, \dot\xi_1 = \xi_2, \dot\xi_2 = u_1, \dot\xi_3 = \xi_4, \dot\xi_4 = u_2")
_add("zero_dyn", "Prop3", sp.Integer(0), r"\dot\eta = f_0(0,0) = 0")

# ------------------------------------------------------------------ Sec. 4 (error coordinates)
_add("err33", "33", sp.Matrix([xi2e, u1 - u1r]),
     r"\dot\xi_{1e} = \xi_{2e}; \dot\xi_{2e} = u_1 - \dot\xi_{2r}")
_add("err34", "34", sp.Matrix([(xi2e + xi2r) * xi3e + xi2e * xi3r, xi4e, u2 - u2r]),
     r"\dot\eta_e = (\xi_{2e}+\xi_{2r})\xi_{3e} + \xi_{2e}\xi_{3r}; \dot\xi_{3e} = \xi_{4e}; \dot\xi_{4e} = u_2 - \dot\xi_{4r}")
_add("phi1", "35", -k1 * xi1e, r"\phi_1(\xi_{1e}) = -k_1\xi_{1e}")
_add("V1dot", "36", -k1 * xi1e**2, r"\dot V_1 = -k_1\xi_{1e}^2")
_add("sys37", "37", sp.Matrix([-k1 * xi1e + z1, u1 - u1r - phi1_dot]),
     r"\dot\xi_{1e} = -k_1\xi_{1e} + z_1; \dot z_1 = u_1 - \dot\xi_{2r} - \dot\phi_1",
     restored="the first line reads \\tilde{\\xi}_{1e} in the extraction: a dot rendered as tilde")
_add("phi1dot", "phi1dot(37)", k1**2 * xi1e - k1 * z1, r"\dot\phi_1 = k_1^2\xi_{1e} - k_1 z_1")
_add("sys38", "38", (xi2r - k1 * xi1e) * xi3e - k1 * xi3r * xi1e + (xi3e + xi3r) * z1,
     r"\dot\eta_e = (\xi_{2r}-k_1\xi_{1e})\xi_{3e} - k_1\xi_{3r}\xi_{1e} + (\xi_{3e}+\xi_{3r})z_1")
_add("u1_39", "39", -xi1e + phi1_dot + u1r - k2 * z1,
     r"u_1 = -\xi_{1e} + \dot\phi_1 + \xi_{2r} - k_2 z_1",
     restored="read as \\dot\\xi_{2r}: the extraction shows \\xi_{2r}; (41) and the closed form "
              "(57) (its \\ddot\\theta_r) require the dot")
_add("V2", "40", xi1e**2 / 2 + z1**2 / 2, r"V_2 = V_1 + z_1^2/2")
_add("V2dot41", "41", -k1 * xi1e**2 + z1 * (xi1e - phi1_dot - u1r + u1),
     r"\dot V_2 = -k_1\xi_{1e}^2 + z_1(\xi_{1e} - \dot\phi_1 - \dot\xi_{2r} + u_1)")
_add("V2dot42", "42", -k1 * xi1e**2 - k2 * z1**2, r"\dot V_2 = -k_1\xi_{1e}^2 - k_2 z_1^2")
_add("phi2", "43", -k3 * eta_e / (xi2r - k1 * xi1e), r"\phi_2 = -k_3\eta_e/(\xi_{2r} - k_1\xi_{1e})")
_add("cond43", "43", sp.Eq(sp.Abs(xi2r - k1 * xi1e), 0),
     r"|\xi_{2r} - k_1\xi_{1e}| = 0, for all t >= 0")
_add("F1", "44", (xi2r - k1 * xi1e) * phi2 - k1 * xi3r * xi1e + (phi2 + xi3r) * z1, r"\dot\eta_e = (\xi_{2r}-k_1\xi_{1e})\phi_2 - (k_1\xi_{3r})\xi_{1e} + (\phi_2+\xi_{3r})z_1")
_add("C1_prop5", "C1(Prop5)", sp.Abs(xi2r) > k1 * sp.Abs(xi1e), r"\|\xi_{2r}\| > k_1\|\xi_{1e}\|")
_add("V3dot45", "45", eta_e * ((xi2r - k1 * xi1e) * phi2 - k1 * xi3r * xi1e + (phi2 + xi3r) * z1), r"\dot V_3 = \eta_e[(\xi_{2r}-k_1\xi_{1e})\phi_2 - (k_1\xi_{3r})\xi_{1e} + (\phi_2+\xi_{3r})z_1]")
_add("V3dot46", "46", eta_e * (-k3 * eta_e - k1 * xi3r * xi1e + (phi2 + xi3r) * z1), r"\dot V_3 = \eta_e[-k_3\eta_e - (k_1\xi_{3r})\xi_{1e} + (\phi_2+\xi_{3r})z_1]")
_add("V3dot47", "47", -k3 * eta_e**2, r"\dot V_3 = -k_3\eta_e^2")
_add("cond48", "48", sp.Abs(xi2r) > k1 * sp.Abs(xi1e), r"\|\xi_{2r}(0)\| > k_1\|\xi_{1e}(0)\|")
_add("sys49", "49", sp.Matrix([-k3 * eta_e - k1 * (z2 + xi3r) * xi1e + (z2 + phi2 + xi3r) * z1 + xi2r * z2, xi4e - phi2_dot, u2 - u2r]), r"\dot\eta_e = -k_3\eta_e - k_1(z_2+\xi_{3r})\xi_{1e} + (z_2+\phi_2+\xi_{3r})z_1 + \xi_{2r}z_2; \dot z_2 = \xi_{4e} - \dot\phi_2")
_add("phi3", "50", -eta_e * xi2r + phi2_dot - k4 * z2, r"\phi_3 = -\eta_e\xi_{2r} + \dot\phi_2 - k_4 z_2")
_add("V4dot51", "51", -k3 * eta_e**2 + z2 * (eta_e * xi2r - phi2_dot + xi4e), r"\dot V_4 = -k_3\eta_e^2 + z_2(\eta_e\xi_{2r} - \dot\phi_2 + \xi_{4e})")
_add("V4dot52", "52", -k3 * eta_e**2 - k4 * z2**2, r"\dot V_4 = -k_3\eta_e^2 - k_4 z_2^2")
_add("sys53", "53", sp.Matrix([-k3 * eta_e - k1 * (z2 + xi3r) * xi1e + (z2 + phi2 + xi3r) * z1 + xi2r * z2, -k4 * z2 - eta_e * xi2r + z3, u2 - u2r - phi3_dot]), r"\dot z_2 = -k_4 z_2 - \eta_e\xi_{2r} + z_3; \dot z_3 = u_2 - \dot\xi_{4r} - \dot\phi_3")
_add("u2_54", "54", -k5 * z3 - z2 + u2r + phi3_dot, r"u_2 = -k_5 z_3 - z_2 + \dot\xi_{4r} + \dot\phi_3")
_add("V5dot55", "55", -k3 * eta_e**2 - k4 * z2**2 + (z2 - u2r - phi3_dot + u2) * z3, r"\dot V_5 = -k_3\eta_e^2 - k_4 z_2^2 + (z_2 - \dot\xi_{4r} - \dot\phi_3 + u_2)z_3")
_add("V5dot56", "56", -k3 * eta_e**2 - k4 * z2**2 - k5 * z3**2, r"\dot V_5 = -k_3\eta_e^2 - k_4z_2^2 - k_5z_3^2")
_add("u1_57", "57", -(1 + k1 * k2) * (h1 - h1r) - (k1 + k2) * (h1_d - h1r_d) + h1r_dd,
     r"u_1 = -(1+k_1k_2)(\theta-\theta_r) - (k_1+k_2)(\dot\theta-\dot\theta_r) + \ddot\theta_r")
_D58 = h1r_d - k1 * (h1 - h1r)
_add("D58", "D(58)", _D58, r"D = \dot h_{1r} - k_1(h_1 - h_{1r})")
_add("phi2dot58", "phi2dot(58)", -k3 / (xi2r - k1 * xi1e) * eta_e_dot,
     r"\dot\phi_2 = \frac{\partial\phi_2}{\partial\eta_e}\dot\eta_e = -\frac{k_3}{\xi_{2r}-k_1\xi_{1e}}\dot\eta_e")
_add("phi3dot58", "phi3dot(58)", -(xi2r + k3 * k4 / (xi2r - k1 * xi1e)) * eta_e_dot - k4 * z2_dot,
     r"\dot\phi_3 = \frac{\partial\phi_3}{\partial\eta_e}\dot\eta_e + \frac{\partial\phi_3}{\partial z_2}\dot z_2 = -(\xi_{2r} + \frac{k_3k_4}{\xi_{2r}-k_1\xi_{1e}})\dot\eta_e - k_4\dot z_2")
_u2_58 = lambda bracket: (-(k5 * h1r_d + k3 * k4 * k5 / _D58 + k3 / _D58) * (eta - eta_r)
                          - (k4 * k5 + 1) * (h2 - h2r) - (k4 + k5) * (h2_d - h2r_d)
                          - (k3 * k5 / _D58 + h1r_d + 2 * k3 * k4 / _D58) * bracket + h2r_dd)
_add("u2_58", "58", _u2_58(h1_d * (h2 - h2r) + (h1_d - h1r_d) + h2r),
     r"u_2 = -(k_5\dot h_{1r} + \frac{k_3k_4k_5}{D} + \frac{k_3}{D})(\eta-\eta_r) - (k_4k_5+1)(h_2-h_{2r}) - (k_4+k_5)(\dot h_2 - \dot h_{2r}) - (\frac{k_3k_5}{D} + \dot h_{1r} + \frac{2k_3k_4}{D})[\dot h_1(h_2-h_{2r}) + (\dot h_1 - \dot h_{1r}) + h_{2r}] + \ddot h_{2r}")
_add("u2_58_bracket_product", "58", _u2_58(h1_d * (h2 - h2r) + (h1_d - h1r_d) * h2r),
     r"(58) with the bracket read as \dot h_1(h_2-h_{2r}) + (\dot h_1 - \dot h_{1r}) h_{2r}")

# ------------------------------------------------------------------ Sec. 5 (posture)
_add("sys59", "59", sp.Matrix([xi2, u1]), r"\dot\xi_1 = \xi_2; \dot\xi_2 = u_1")
_add("sys60", "60", sp.Matrix([xi2 * xi3, xi4, u2]), r"\dot\eta = \xi_2\xi_3; \dot\xi_3 = \xi_4; \dot\xi_4 = u_2")
_add("phi1_61", "61", -k1 * xi1, r"\phi_1 = -k_1\xi_1")
_add("phi2_62", "62", k3 * eta / (k1 * xi1), r"\phi_2 = \frac{k_3\eta}{k_1\xi_1}")
_add("phi3_63", "63", phi2_dot - k4 * z2, r"\phi_3 = \dot\phi_2 - k_4 z_2")
_add("z64", "64", xi2 + k1 * xi1, r"z_1 = \xi_2 - \phi_1(\xi_1)")
_add("z65", "65", xi3 - k3 * eta / (k1 * xi1), r"z_2 = \xi_3 - \phi_2(\eta)")
_add("z66", "66", xi4 - phi3, r"z_3 = \xi_4 - \phi_3(\eta, z_2)")
_add("sys67", "67", sp.Matrix([-k1 * xi1 + z1, u1 - phi1_dot]),
     r"\dot\xi_1 = -k_1\xi_1 + z_1; \dot z_1 = u_1 - \dot\phi_1")
_add("sys68", "68", sp.Matrix([-k3 * eta - k1 * z2 * xi1 + (z2 + phi2) * z1, -k4 * z2 + z3, u2 - phi3_dot]), r"\dot\eta = -k_3\eta - (k_1z_2)\xi_1 + (z_2+\phi_2)z_1; \dot z_2 = -k_4z_2 + z_3; \dot z_3 = u_2 - \dot\phi_3")
_add("u1_69", "69", -xi1 + phi1_dot - k2 * z1, r"u_1 = -\xi_1 + \dot\phi_1 - k_2 z_1")
_add("u2_69", "69", -k5 * z3 - z2 - phi3_dot, r"u_2 = -k_5 z_3 - z_2 - \dot\phi_3")
_add("C1_thm3", "C1(Thm3)", (k1 + k2)**2 - 4 * (1 + k1 * k2), r"(k_1+k_2)^2 - 4(1+k_1k_2) > 0")
_add("sys70", "70", sp.Matrix([[0, 1], [-(1 + k1 * k2), -(k1 + k2)]]),
     r"\dot\xi_1 = \xi_2; \dot\xi_2 = -(1+k_1k_2)\xi_1 - (k_1+k_2)\xi_2",
     restored="the first line reads '\\xi_1 = \\xi_2': the dot was lost")
_add("expAt71", "71", sp.Matrix([
    [-(k1 + k2 - lam1) / (lam1 - lam2) * sp.exp(-lam1 * t) + (k1 + k2 - lam2) / (lam1 - lam2) * sp.exp(-lam2 * t),
     -1 / (lam1 - lam2) * sp.exp(-lam1 * t) + 1 / (lam1 - lam2) * sp.exp(-lam2 * t)],
    [(1 + k1 * k2) / (lam1 - lam2) * sp.exp(-lam1 * t) - (1 + k1 * k2) / (lam1 - lam2) * sp.exp(-lam2 * t),
     lam1 / (lam1 - lam2) * sp.exp(-lam1 * t) - lam2 / (lam1 - lam2) * sp.exp(-lam2 * t)]]),
    r"e^{At} = [...] (below eq. (71))")
_add("lambda71", "71", ((k1 + k2 + sp.sqrt((k1 + k2)**2 - 4 * (1 + k1 * k2))) / 2,
                        (k1 + k2 - sp.sqrt((k1 + k2)**2 - 4 * (1 + k1 * k2))) / 2),
     r"\lambda_{1,2} = \frac{(k_1+k_2) \pm \sqrt{(k_1+k_2)^2 - 4(1+k_1k_2)}}{2}")
_add("etadot72", "72", -k3 * eta, r"\dot\eta = (-k_1\xi_1)\frac{k_3\eta}{k_1\xi_1} = -k_3\eta")
_add("V73", "73", (xi1**2 + z1**2 + eta**2 + z2**2 + z3**2) / 2,
     r"V = V_{c1} + V_{c2} = \tfrac12\xi_1^2 + \tfrac12 z_1^2 + \tfrac12\eta^2 + \tfrac12 z_2^2 + \tfrac12 z_3^2")

# ------------------------------------------------------------------ Sec. 6
_add("circle74", "74", (sp.cos(sp.Float("0.05") * t), sp.sin(sp.Float("0.05") * t)), r"x_r(t) = \cos(0.05t), y_r(t) = \sin(0.05t)")
_add("lemniscate75", "75", (sp.sin(sp.Float("0.04") * t), sp.sin(sp.Float("0.08") * t)), r"x_r(t) = \sin(0.04t), y_r(t) = \sin(0.08t)")


def get(key) -> Printed:
    """The printed form registered under ``key``."""
    return PRINTED[key]
