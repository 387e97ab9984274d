"""Reference (c) of the benchmark: the controller built DIRECTLY in CasADi, by hand.

A DELIBERATE HAND-TYPED BASELINE (like ``bench/c/ref_hand.c``): the law as a person would
build it straight in CasADi SX from the paper, with no SymPy and none of the project's
derivation, and its C from CasADi's plain code generator (default options, its own
exported entry point ``ref_direct_<variant>(arg, res, iw, w, mem)``, no checks).  It is
the yardstick of the speed target of the generated step functions; it is used by
nothing but ``bench/`` and its test (tests/test_bench_reference.py keeps it equal to the
generated controller).

Construction (symbols are the paper's):

* normal coordinates (27): eta = x0 sin(theta) - y0 cos(theta), xi1 = theta,
  xi2 = b (omega_r - omega_l), xi3 = x0 cos(theta) + y0 sin(theta),
  xi4 = a (omega_r + omega_l) - eta xi2, with a = r/2, b = r/(2L);
* reference: eta_r, xi3r as above on (x_r, y_r, theta_r), xi2r = theta_r', and their time
  derivatives by ``jtimes`` along the jet;
* the recursion (35), (39), (43), (50), (54), virtual-control derivatives either total
  (``exact``: ``jtimes`` along (30) with the symbolic u1, then u1 substituted) or as printed
  below (58) (``paper``);
* tau = beta^-1 (u - alpha) (23) with alpha = (g1 (w_r^2 - w_l^2), -xi2^2 xi3 - d xi2^2
  - g1 eta (w_r^2 - w_l^2)), beta = [[g2, -g2], [g3 - g2 eta, g3 + g2 eta]],
  g1 = a b d m / I, g2 = L / (r I), g3 = 1 / (r m).

Outputs: tau (2) and D (1).
"""
from __future__ import annotations

import pathlib
import tempfile

import casadi as ca

VARIANTS = ("paper", "exact")


def function(variant):
    """The direct construction of ``variant`` as a :class:`casadi.Function` (x, ref, p, k) -> (tau, D)."""
    x, ref, p, k = (ca.SX.sym(n, m) for n, m in (("x", 5), ("ref", 10), ("p", 5), ("k", 5)))
    x0, y0, th, wr, wl = (x[i] for i in range(5))
    r, L, m, I, d = (p[i] for i in range(5))
    k1, k2, k3, k4, k5 = (k[i] for i in range(5))
    a, b = r / 2, r / (2 * L)
    # normal coordinates as symbols, rates of (30) with symbolic u
    z = ca.SX.sym("z", 5)
    u = ca.SX.sym("u", 2)
    eta, xi1, xi2, xi3, xi4 = (z[i] for i in range(5))
    # reference jet and its rates (beyond the jet: 0, never needed)
    jr = ca.vertcat(ref[1], ref[2], 0, ref[4], ref[5], 0, ref[7], ref[8], ref[9], 0)
    xr, yr, thr = ref[0], ref[3], ref[6]
    eta_r = xr * ca.sin(thr) - yr * ca.cos(thr)
    xi3r = xr * ca.cos(thr) + yr * ca.sin(thr)
    xi4r = ca.jtimes(xi3r, ref, jr)
    u2r = ca.jtimes(xi4r, ref, jr)
    xi2r, u1r = ref[7], ref[8]
    v = ca.vertcat(z, ref)
    vdot = ca.vertcat(xi2 * xi3, xi2, u[0], xi4, u[1], jr)

    def dt(e):
        return ca.jtimes(e, v, vdot)

    eta_e, xi1e, xi2e = eta - eta_r, xi1 - thr, xi2 - xi2r
    xi3e, xi4e = xi3 - xi3r, xi4 - xi4r
    phi1 = -k1 * xi1e
    z1 = xi2e - phi1
    u1 = -xi1e + dt(phi1) + u1r - k2 * z1
    D = xi2r - k1 * xi1e
    phi2 = -k3 * eta_e / D
    z2 = xi3e - phi2
    eta_e_dot = (xi2e + xi2r) * (xi3e + xi3r) - xi2r * xi3r
    if variant == "exact":
        phi2_dot = dt(phi2)
    else:
        phi2_dot = -k3 / D * eta_e_dot
    phi3 = -eta_e * xi2r + phi2_dot - k4 * z2
    z3 = xi4e - phi3
    if variant == "exact":
        phi3_dot = ca.substitute(dt(phi3), u[0], u1)
    else:
        phi3_dot = -(xi2r + k3 * k4 / D) * eta_e_dot - k4 * (xi4e - phi2_dot)
    u2 = -k5 * z3 - z2 + u2r + phi3_dot
    # back to the state
    Eta = x0 * ca.sin(th) - y0 * ca.cos(th)
    Xi2 = b * (wr - wl)
    Xi3 = x0 * ca.cos(th) + y0 * ca.sin(th)
    Tx = ca.vertcat(Eta, th, Xi2, Xi3, a * (wr + wl) - Eta * Xi2)
    u1x, u2x, Dx = ca.substitute([u1, u2, D], [z], [Tx])
    g1, g2, g3 = a * b * d * m / I, L / (r * I), 1 / (r * m)
    w2 = wr * wr - wl * wl
    v1 = u1x - g1 * w2
    v2 = u2x - (-Xi2 * Xi2 * Xi3 - d * Xi2 * Xi2 - g1 * Eta * w2)
    det = 2 * g2 * g3
    tau = ca.vertcat(((g3 + g2 * Eta) * v1 + g2 * v2) / det,
                     (-(g3 - g2 * Eta) * v1 + g2 * v2) / det)
    return ca.Function(f"ref_direct_{variant}", [x, ref, p, k], [tau, Dx],
                       ["x", "ref", "p", "k"], ["tau", "D"])


def generate(outdir):
    """Write ``ref_direct.c`` (CasADi's plain code generator) into ``outdir``.

    Returns
    -------
    path : pathlib.Path
    info : dict
        CasADi instruction count per variant.
    """
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator("ref_direct.c", {"with_header": True})
    info = {}
    for v in VARIANTS:
        f = function(v)
        gen.add(f)
        info[v] = {"n_instructions": f.n_instructions()}
    with tempfile.TemporaryDirectory() as tmp:
        gen.generate(tmp + "/")
        for name in ("ref_direct.c", "ref_direct.h"):
            (outdir / name).write_text((pathlib.Path(tmp) / name).read_text())
    return outdir / "ref_direct.c", info
