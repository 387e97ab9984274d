"""The controller as a lean CasADi SX graph: the recursion of Sec. 4 run on SX symbols.

:func:`derive.sec4_tracking.backstepping` (the one statement of the law) is evaluated on a
:class:`~derive.sec4_tracking.Signals` bundle of CasADi SX symbols: the normal coordinates
z = (eta, xi1, xi2, xi3, xi4) and the reference jet are SX symbols, and the total time
derivatives of the virtual controls (phi1dot, phi2dot, phi3dot) are CasADi forward-mode
directional derivatives (``jtimes``) along the closed-loop vector field (30) and the jet,
instead of SymPy's symbolic expansion.  The pieces that are not part of the recursion come
from the derivation unchanged, converted by :func:`codegen.sx.to_sx`: z = T(x) (27), the
reference normal coordinates of :func:`~derive.sec4_tracking.reference_normal_coordinates`
and the linearizing feedback tau = beta(x)^-1 (u - alpha(x)) (23).

The result is the same function as the SymPy-derived ``ctrl_<variant>`` of
:func:`derive.model.build_model` (tests/test_codegen_lean.py checks both at 1000 random
points to 1e-12), with a graph that shares the sub-expressions the chain rule produces.

Kernels of one variant (all with inputs ``x, ref, p, k``):

``full``
    outputs ``tau[2]`` and ``diag[WMR_NDIAG]`` (the order of
    :data:`derive.sec4_tracking.DIAGNOSTICS`);
``tau``
    outputs ``tau[2]`` and ``guard[2] = (D, eta_e)``, the two quantities of the singularity
    rule, for calls that do not want the diagnostics.
"""
from __future__ import annotations

import functools

import casadi as ca
import sympy as sp

from derive import sec3_normal_form as nf
from derive import sec4_tracking as trk
from derive import symbols as S

from .sx import to_sx

#: Outputs of the ``tau`` kernel after the torques: the entries of the singularity rule.
GUARD = ("D", "eta_e")
#: Model functions emitted from the lean graph, and their variant.
VARIANT_OF = {f"ctrl_{v}": v for v in trk.VARIANTS}


def _partial(f, at):
    e = ca.SX.sym("e")
    return ca.substitute(ca.jacobian(f(e), e), e, at)


def _algebra(k, u):
    return trk.Algebra(gains=tuple(k[i] for i in range(5)), u=(u[0], u[1]), partial=_partial,
                       depends=lambda e, s: bool(ca.depends_on(e, s)),
                       subs=lambda e, s, v: ca.substitute(e, s, v))


def sx_signals(z, jet, k, u):
    """The :class:`~derive.sec4_tracking.Signals` of the concrete setting in CasADi SX.

    Parameters
    ----------
    z : casadi.SX (5x1)
        Normal coordinates (eta, xi1, xi2, xi3, xi4) as symbols.
    jet : casadi.SX (10x1)
        Reference jet in the order of :data:`derive.symbols.REF`.
    k, u : casadi.SX (5x1), (2x1)
        Gains and the normal-form inputs (u1, u2) as symbols.

    Notes
    -----
    :math:`\\dot e = \\frac{\\partial e}{\\partial v} \\dot v` with v = (z, jet) and
    :math:`\\dot v` = (xi2 xi3, xi2, u1, xi4, u2, jet rates) of (30) and
    :data:`derive.symbols.REF_RATE`, computed by ``casadi.jtimes``.  A derivative that
    needs a jet entry beyond the jet raises :class:`derive.symbols.ReferenceJetTooShort`.
    """
    table = {s: jet[i] for i, s in enumerate(S.REF)}
    ref = {key: to_sx(v, table) for key, v in trk.reference_normal_coordinates().items()}
    eta_, xi1_, xi2_, xi3_, xi4_ = (z[i] for i in range(5))
    zrate = {S.eta: S.xi2 * S.xi3, S.xi1: S.xi2, S.xi2: S.u1, S.xi3: S.xi4, S.xi4: S.u2}
    if {s: zrate[s] for s in S.NORMAL} != {s: trk.CONCRETE_RATES[s] for s in S.NORMAL}:
        raise AssertionError("normal-form rates differ from derive.sec4_tracking")
    ztab = {**dict(zip(S.NORMAL, (z[i] for i in range(5)))), S.u1: u[0], S.u2: u[1]}
    rates = [to_sx(trk.CONCRETE_RATES[s], ztab) for s in S.NORMAL]
    missing = []
    for i, s in enumerate(S.REF):
        nxt = S.REF_RATE[s]
        rates.append(ca.SX(0) if nxt is None else jet[S.REF.index(nxt)])
        if nxt is None:
            missing.append((s, jet[i]))
    v = ca.vertcat(z, jet)
    vdot = ca.vertcat(*rates)

    def dt(e):
        for s, sym in missing:
            if ca.depends_on(e, sym):
                raise S.ReferenceJetTooShort(
                    f"d/dt needs the derivative of {s}, which is not in the jet")
        return ca.jtimes(e, v, vdot)

    e_eta = eta_ - ref["eta_r"]
    return trk.Signals(eta_e=e_eta, xi1e=xi1_ - ref["xi1r"], xi2e=xi2_ - ref["xi2r"],
                       xi3e=xi3_ - ref["xi3r"], xi4e=xi4_ - ref["xi4r"], xi2r=ref["xi2r"],
                       xi3r=ref["xi3r"], u1r=ref["u1r"], u2r=ref["u2r"],
                       eta_e_dot_actual=dt(e_eta), dt=dt, alg=_algebra(k, u))


@functools.lru_cache(maxsize=None)
def controller_sx(variant):
    """Torques, diagnostics and guard of ``variant`` as SX expressions of (x, ref, p, k).

    Returns
    -------
    dict
        ``inputs`` (x, ref, p, k as SX), ``tau`` (2x1), ``diag`` (7x1, order of
        :data:`derive.sec4_tracking.DIAGNOSTICS`), ``guard`` (2x1, :data:`GUARD`).

    Notes
    -----
    :math:`\\tau = \\beta(x)^{-1}(u - \\alpha(x))` (23), u = (u1, u2) of (39), (54) from
    :func:`derive.sec4_tracking.backstepping` on :func:`sx_signals`, z = T(x) (27).
    """
    x, ref, p, k = (ca.SX.sym(n, m) for n, m in (("x", 5), ("ref", 10), ("p", 5), ("k", 5)))
    z, u = ca.SX.sym("z", 5), ca.SX.sym("u", 2)
    s = sx_signals(z, ref, k, u)
    law = trk.backstepping(s, variant)
    diag = {"D": law["D"], "xi1e": s.xi1e, "z1": law["z1"], "z2": law["z2"], "z3": law["z3"],
            "eta_e": s.eta_e, "V": law["V"]}
    if tuple(diag) != trk.DIAGNOSTICS:
        raise AssertionError("diagnostics order differs from derive.sec4_tracking")
    xtab = {**dict(zip(S.STATE, (x[i] for i in range(5)))),
            **dict(zip(S.PARAMS, (p[i] for i in range(5))))}
    Tx = ca.vertcat(*[to_sx(e, dict(xtab)) for e in nf.diffeomorphism()])
    uvec = ca.vertcat(law["u1"], law["u2"])
    dvec = ca.vertcat(*diag.values())
    uvec, dvec = ca.substitute([uvec, dvec], [z], [Tx])
    alpha, beta = nf.alpha_beta()
    fb = beta.inv() * (sp.Matrix([S.u1, S.u2]) - alpha)
    ftab = {**xtab, S.u1: uvec[0], S.u2: uvec[1]}
    tau = ca.vertcat(*[to_sx(e, ftab) for e in fb])
    guard = ca.vertcat(*[dvec[trk.DIAGNOSTICS.index(n)] for n in GUARD])
    return {"inputs": (x, ref, p, k), "tau": tau, "diag": dvec, "guard": guard}


def _shorter(f):
    ins = f.sx_in()
    g = ca.Function(f.name(), ins, [ca.cse(o) for o in f.call(ins)], f.name_in(), f.name_out())
    return g if g.n_instructions() < f.n_instructions() else f


@functools.lru_cache(maxsize=None)
def kernels(variant):
    """The ``full`` and ``tau`` :class:`casadi.Function` of ``variant`` (see module doc)."""
    c = controller_sx(variant)
    names = ["x", "ref", "p", "k"]
    full = _shorter(ca.Function(f"lean_{variant}_full", list(c["inputs"]),
                                [c["tau"], c["diag"]], names, ["tau", "diag"]))
    tau = _shorter(ca.Function(f"lean_{variant}_tau", list(c["inputs"]),
                               [c["tau"], c["guard"]], names, ["tau", "guard"]))
    return {"full": full, "tau": tau}


def kernels_for(spec):
    """:func:`kernels` of the model function ``spec`` (``ctrl_<variant>``), with its port names.

    Raises
    ------
    ValueError
        If the ports of ``spec`` do not match the lean graph (names, sizes, diagnostics).
    """
    variant = VARIANT_OF[spec.name]
    ks = kernels(variant)
    full = ks["full"]
    if ([p.name for p in spec.inputs] != full.name_in()
            or [p.size for p in spec.inputs] != [full.size1_in(i) for i in range(full.n_in())]
            or [p.size for p in spec.outputs] != [full.size1_out(i) for i in range(full.n_out())]
            or tuple(spec.outputs[1].names) != trk.DIAGNOSTICS):
        raise ValueError(f"{spec.name}: ports differ from the lean graph")
    names_out = [p.name for p in spec.outputs]
    f = ca.Function(spec.name, full.sx_in(), full.call(full.sx_in()), full.name_in(), names_out)
    t = ks["tau"]
    g = ca.Function(f"{spec.name}_tau", t.sx_in(), t.call(t.sx_in()), t.name_in(),
                    [names_out[0], "guard"])
    return {"full": f, "tau": g}


__all__ = ["GUARD", "VARIANT_OF", "sx_signals", "controller_sx", "kernels", "kernels_for"]
