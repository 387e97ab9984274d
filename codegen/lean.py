"""The controller as a lean CasADi SX graph: the recursion of Sec. 4 run on SX symbols.

:func:`derive.sec4_tracking.backstepping` (the one statement of the law) is evaluated on a
:class:`~derive.sec4_tracking.Signals` bundle of CasADi SX symbols: the normal coordinates
z = (eta, xi1, xi2, xi3, xi4) and the reference jet are SX symbols, and the total time
derivatives of the virtual controls (phi1dot, phi2dot, phi3dot) are CasADi forward-mode
directional derivatives (``jtimes``) along the closed-loop vector field (30) and the jet,
instead of SymPy's symbolic expansion.  The reference normal coordinates of
:func:`~derive.sec4_tracking.reference_normal_coordinates` that are not jet entries (eta_r,
xi3r) enter as symbols chained with their derivatives (:func:`reference_chains`), so each
is computed once from the jet however often the recursion differentiates it.  The pieces
that are not part of the recursion come from the derivation unchanged, in the
:func:`codegen.sx.compact` form of each expression, converted by :func:`codegen.sx.to_sx`:
z = T(x) (27), the reference chains and the linearizing feedback
tau = beta(x)^-1 (u - alpha(x)) (23), as the sum and difference of the wheel torques.

The result is the same function as the SymPy-derived ``ctrl_<variant>`` of
:func:`derive.model.build_model` (tests/test_codegen_lean.py checks both at 1000 random
points to 1e-12), with a graph that shares the sub-expressions the chain rule produces.

Kernels of one variant, emitted into the controller's C file:

``den``
    inputs ``x, ref, p, k``; output ``den = (D, N, carry)``: the denominator D and the
    numerator N of phi2 = -N/D (43) from the model's SymPy expressions (what the entry
    point tests before anything divides by D), and the :data:`CARRY` values they need
    anyway (sin and cos of theta and theta_r);
``full``
    inputs ``x, ref, p, k, carry``; outputs ``tau[2]`` and ``diag[WMR_NDIAG]`` (the order
    of :data:`derive.sec4_tracking.DIAGNOSTICS`); the C entry points pass a NULL ``diag``
    when the caller does not want it, and the C compiler then drops what only the
    diagnostics need (CasADi's null test on that port is kept, :mod:`codegen.cpost`);
``tau``
    the same law with ``tau[2]`` only (the smallest graph; used to measure what the
    diagnostics cost, not emitted).

Passing the carry from ``den`` to the law means every sine and cosine is computed once
per call.  ``fun`` is the composition (full kernel with the carry substituted), a function
of ``x, ref, p, k`` with the outputs of the model's ``ctrl_<variant>``.
"""
from __future__ import annotations

import functools

import casadi as ca
import sympy as sp

from derive import sec3_normal_form as nf
from derive import sec4_tracking as trk
from derive import symbols as S

from .sx import compact, to_sx

#: Values computed once by the ``den`` kernel and passed to the law (sin, cos of the two
#: angles of the inputs).
CARRY = (sp.sin(S.theta), sp.cos(S.theta), sp.sin(S.thr), sp.cos(S.thr))
#: Model functions emitted from the lean graph, and their variant.
VARIANT_OF = {f"ctrl_{v}": v for v in trk.VARIANTS}


def _partial(f, at):
    e = ca.SX.sym("e")
    return ca.substitute(ca.jacobian(f(e), e), e, at)


def _algebra(k, u):
    return trk.Algebra(gains=tuple(k[i] for i in range(5)), u=(u[0], u[1]), partial=_partial,
                       depends=lambda e, s: bool(ca.depends_on(e, s)),
                       subs=lambda e, s, v: ca.substitute(e, s, v))


def reference_chains():
    """The reference normal coordinates that are not jet entries, with their time derivatives.

    Returns
    -------
    dict
        root name -> list of SymPy expressions of the jet: the root (``eta_r``, ``xi3r``)
        and its successive total time derivatives along :data:`derive.symbols.REF_RATE`,
        as far as the jet allows.
    dict
        name of every entry of :func:`~derive.sec4_tracking.reference_normal_coordinates`
        -> ``("jet", symbol)`` or ``(root, order)``.

    Raises
    ------
    AssertionError
        If an entry is neither a jet entry nor a derivative in a chain.
    """
    ref = trk.reference_normal_coordinates()
    chains = {key: [e] for key, e in ref.items() if e not in S.REF}
    for es in chains.values():
        while True:
            try:
                es.append(S.time_derivative(es[-1], S.REF_RATE))
            except S.ReferenceJetTooShort:
                break

    def found(e, first):
        return [(r, i) for r, es in chains.items() for i in range(first, len(es))
                if sp.expand(es[i] - e) == 0]
    # a root is no derivative of another entry
    chains = {r: es for r, es in chains.items() if not found(es[0], 1)}
    where = {}
    for key, e in ref.items():
        hits = [("jet", e)] if e in S.REF else found(e, 0)
        if not hits:
            raise AssertionError(f"{key} is neither a jet entry nor a derivative in a chain")
        where[key] = hits[0]
    return chains, where


def sx_signals(z, jet, k, u, seed=None):
    """The :class:`~derive.sec4_tracking.Signals` of the concrete setting in CasADi SX.

    Parameters
    ----------
    z : casadi.SX (5x1)
        Normal coordinates (eta, xi1, xi2, xi3, xi4) as symbols.
    jet : casadi.SX (10x1)
        Reference jet in the order of :data:`derive.symbols.REF`.
    k, u : casadi.SX (5x1), (2x1)
        Gains and the normal-form inputs (u1, u2) as symbols.
    seed : dict, optional
        SymPy sub-expression -> SX value to use for it (e.g. ``sin(theta_r)`` -> a carry
        input) when converting the reference quantities.

    Returns
    -------
    Signals
        The reference normal coordinates that are not jet entries (eta_r, xi3r and their
        derivatives, :func:`reference_chains`) are SX symbols in it.
    (casadi.SX, casadi.SX)
        Those symbols and their values from the jet (:func:`codegen.sx.compact` forms):
        ``casadi.substitute`` them into what the law gives.

    Notes
    -----
    :math:`\\dot e = \\frac{\\partial e}{\\partial v} \\dot v` with v = (z, jet, chain
    symbols) and :math:`\\dot v` = (xi2 xi3, xi2, u1, xi4, u2 of (30), the rates of
    :data:`derive.symbols.REF_RATE`, the next symbol of each chain), computed by
    ``casadi.jtimes``.  Each reference quantity is so computed once, in a compact form,
    however often the recursion differentiates it.  A derivative that needs a jet entry
    beyond the jet, or a chain beyond its end, raises
    :class:`derive.symbols.ReferenceJetTooShort`.
    """
    table = {**(seed or {}), **{s: jet[i] for i, s in enumerate(S.REF)}}
    chains, where = reference_chains()
    missing = [(f"the derivative of {s}, which is not in the jet", jet[i])
               for i, s in enumerate(S.REF) if S.REF_RATE[s] is None]
    jet_rate = [ca.SX(0) if S.REF_RATE[s] is None else jet[S.REF.index(S.REF_RATE[s])]
                for s in S.REF]
    csym, cval, v, vdot, sym_of = [], [], [z, jet], [], {}
    for root, es in chains.items():
        syms = [ca.SX.sym(f"{root}_d{i}") for i in range(len(es))]
        missing.append((f"derivative {len(es)} of {root}, beyond the jet", syms[-1]))
        for i, e in enumerate(es):
            sym_of[(root, i)] = syms[i]
        csym += syms
        cval += [to_sx(compact(e), table) for e in es]
        v += syms
        vdot += syms[1:] + [ca.SX(0)]
    ref = {key: jet[S.REF.index(w[1])] if w[0] == "jet" else sym_of[w]
           for key, w in where.items()}
    eta_, xi1_, xi2_, xi3_, xi4_ = (z[i] for i in range(5))
    zrate = {S.eta: S.xi2 * S.xi3, S.xi1: S.xi2, S.xi2: S.u1, S.xi3: S.xi4, S.xi4: S.u2}
    if {s: zrate[s] for s in S.NORMAL} != {s: trk.CONCRETE_RATES[s] for s in S.NORMAL}:
        raise AssertionError("normal-form rates differ from derive.sec4_tracking")
    ztab = {**dict(zip(S.NORMAL, (z[i] for i in range(5)))), S.u1: u[0], S.u2: u[1]}
    rates = [to_sx(trk.CONCRETE_RATES[s], ztab) for s in S.NORMAL]
    v, vdot = ca.vertcat(*v), ca.vertcat(*rates, *jet_rate, *vdot)

    def dt(e):
        for what, sym in missing:
            if ca.depends_on(e, sym):
                raise S.ReferenceJetTooShort(f"d/dt needs {what}")
        return ca.jtimes(e, v, vdot)

    e_eta = eta_ - ref["eta_r"]
    s = trk.Signals(eta_e=e_eta, xi1e=xi1_ - ref["xi1r"], xi2e=xi2_ - ref["xi2r"],
                    xi3e=xi3_ - ref["xi3r"], xi4e=xi4_ - ref["xi4r"], xi2r=ref["xi2r"],
                    xi3r=ref["xi3r"], u1r=ref["u1r"], u2r=ref["u2r"],
                    eta_e_dot_actual=dt(e_eta), dt=dt, alg=_algebra(k, u))
    return s, (ca.vertcat(*csym), ca.vertcat(*cval))


@functools.lru_cache(maxsize=None)
def controller_sx(variant):
    """Torques, diagnostics and guard of ``variant`` as SX expressions of (x, ref, p, k).

    Returns
    -------
    dict
        ``inputs`` (x, ref, p, k as SX), ``carry`` (SX symbols of :data:`CARRY`), ``tau``
        (2x1), ``diag`` (7x1, order of :data:`derive.sec4_tracking.DIAGNOSTICS`), both in
        the inputs and the carry symbols.

    Notes
    -----
    :math:`\\tau = \\beta(x)^{-1}(u - \\alpha(x))` (23), u = (u1, u2) of (39), (54) from
    :func:`derive.sec4_tracking.backstepping` on :func:`sx_signals`, z = T(x) (27).  The
    factors of (23) are converted as they are written, T(x) and alpha in their
    :func:`codegen.sx.compact` form: W = u - alpha, then the sum s and the difference d of
    the wheel torques beta^-1 W (force and moment, each compacted as one expression in W),
    tau = ((s + d) / 2, (s - d) / 2).
    """
    x, ref, p, k = (ca.SX.sym(n, m) for n, m in (("x", 5), ("ref", 10), ("p", 5), ("k", 5)))
    z, u = ca.SX.sym("z", 5), ca.SX.sym("u", 2)
    c = ca.SX.sym("carry", len(CARRY))
    seed = {e: c[i] for i, e in enumerate(CARRY)}
    s, (csym, cval) = sx_signals(z, ref, k, u, seed)
    law = trk.backstepping(s, variant)
    diag = {"D": law["D"], "xi1e": s.xi1e, "z1": law["z1"], "z2": law["z2"], "z3": law["z3"],
            "eta_e": s.eta_e, "V": law["V"]}
    if tuple(diag) != trk.DIAGNOSTICS:
        raise AssertionError("diagnostics order differs from derive.sec4_tracking")
    xtab = {**seed, **dict(zip(S.STATE, (x[i] for i in range(5)))),
            **dict(zip(S.PARAMS, (p[i] for i in range(5))))}
    Tx = ca.vertcat(*[to_sx(compact(e), xtab) for e in nf.diffeomorphism()])
    uvec = ca.vertcat(law["u1"], law["u2"])
    dvec = ca.vertcat(*diag.values())
    uvec, dvec = ca.substitute([uvec, dvec], [z, csym], [Tx, cval])
    alpha, beta = nf.alpha_beta()
    binv = beta.inv()
    # W = u - alpha as symbols of their own in the torques
    W = sp.symbols("W0:2", real=True)
    for j in range(2):
        xtab[W[j]] = uvec[j] - to_sx(compact(sp.factor(alpha[j])), xtab)
    row = [sum(binv[i, j] * W[j] for j in range(2)) for i in range(2)]
    sd = [to_sx(compact(row[0] + row[1]), xtab), to_sx(compact(row[0] - row[1]), xtab)]
    tau = ca.vertcat((sd[0] + sd[1]) / 2, (sd[0] - sd[1]) / 2)
    return {"inputs": (x, ref, p, k), "carry": c, "tau": tau, "diag": dvec}


def den_function(spec, carried=False):
    """The ``den`` kernel of the model function ``spec``: (x, ref, p, k) -> (D, N, carry).

    D is ``spec``'s diagnostic ``singular_denominator`` and N its ``singular_numerator``,
    converted from SymPy; the carry values share their sine and cosine nodes.  With
    ``carried``: the guard the C entry points evaluate, (x, ref, p, k, carry) -> (D, N),
    the sines and cosines read from the carry (computed by the entry point,
    ``codegen/c/sincos.c.in``).
    """
    ins = [ca.SX.sym(pt.name, pt.size) for pt in spec.inputs]
    table = {}
    for port, v in zip(spec.inputs, ins):
        for i, sym in enumerate(port.entries):
            table[sym] = v[i]
    if carried:
        c = ca.SX.sym("carry", len(CARRY))
        table.update({e: c[i] for i, e in enumerate(CARRY)})
        carry = []
    else:
        carry = [to_sx(e, table) for e in CARRY]
    diag = spec.outputs[1]
    d = to_sx(diag.entries[diag.names.index(spec.singular_denominator)], table)
    n = to_sx(spec.singular_numerator, table)
    names = [pt.name for pt in spec.inputs]
    if carried:
        f = ca.Function(f"{spec.name}_guard", ins + [c], [ca.vertcat(d, n)],
                        names + ["carry"], ["den"])
        if any(f.instruction_id(i) in (ca.OP_SIN, ca.OP_COS) for i in range(f.n_instructions())):
            raise AssertionError(f"{spec.name}: the guard computes a sine or cosine itself")
        return f
    return ca.Function(f"{spec.name}_den", ins, [ca.vertcat(d, n, *carry)], names, ["den"])


def _shorter(f):
    """``f`` after CasADi's common-subexpression elimination over all outputs jointly, if
    that shortens it (structural merging only, values unchanged)."""
    ins = f.sx_in()
    g = ca.Function(f.name(), ins, ca.cse(f.call(ins)), f.name_in(), f.name_out())
    return g if g.n_instructions() < f.n_instructions() else f


@functools.lru_cache(maxsize=None)
def kernels(variant):
    """The lean :class:`casadi.Function` objects of ``variant``.

    Returns
    -------
    dict
        ``full`` (x, ref, p, k, carry) -> (tau, diag); ``tau`` (x, ref, p, k, carry) -> tau;
        ``fun`` (x, ref, p, k) -> (tau, diag), the full kernel with the carry computed
        (:data:`CARRY` substituted).
    """
    c = controller_sx(variant)
    x, ref, p, k = c["inputs"]
    names = ["x", "ref", "p", "k", "carry"]
    full = _shorter(ca.Function(f"lean_{variant}_full", [x, ref, p, k, c["carry"]],
                                [c["tau"], c["diag"]], names, ["tau", "diag"]))
    tau = _shorter(ca.Function(f"lean_{variant}_tau", [x, ref, p, k, c["carry"]],
                               [c["tau"]], names, ["tau"]))
    table = {**dict(zip(S.STATE, (x[i] for i in range(5)))),
             **dict(zip(S.REF, (ref[i] for i in range(10))))}
    actual = ca.vertcat(*[to_sx(e, table) for e in CARRY])
    tau_x, diag_x = ca.substitute([c["tau"], c["diag"]], [c["carry"]], [actual])
    fun = _shorter(ca.Function(f"lean_{variant}", [x, ref, p, k], [tau_x, diag_x],
                               names[:4], ["tau", "diag"]))
    return {"full": full, "tau": tau, "fun": fun}


def kernels_for(spec):
    """The lean functions of the model function ``spec`` (``ctrl_<variant>``).

    Returns
    -------
    dict
        ``fun``, ``full``, ``tau`` of :func:`kernels` (renamed after ``spec``), ``den``
        (:func:`den_function`) and ``guard`` (the same with the carry as an input).

    Raises
    ------
    ValueError
        If the ports of ``spec`` do not match the lean graph (names, sizes, diagnostics).
    """
    variant = VARIANT_OF[spec.name]
    ks = kernels(variant)
    fun = ks["fun"]
    if ([p.name for p in spec.inputs] != fun.name_in()
            or [p.size for p in spec.inputs] != [fun.size1_in(i) for i in range(fun.n_in())]
            or [p.size for p in spec.outputs] != [fun.size1_out(i) for i in range(fun.n_out())]
            or tuple(spec.outputs[1].names) != trk.DIAGNOSTICS):
        raise ValueError(f"{spec.name}: ports differ from the lean graph")
    out_names = [p.name for p in spec.outputs]

    def renamed(f, name, outs):
        return ca.Function(name, f.sx_in(), f.call(f.sx_in()), f.name_in(), outs)
    return {"fun": renamed(fun, spec.name, out_names),
            "full": renamed(ks["full"], f"{spec.name}_full", out_names),
            "tau": renamed(ks["tau"], f"{spec.name}_tau", out_names[:1]),
            "den": den_function(spec), "guard": den_function(spec, carried=True)}


#: SX operations whose result is NaN or +-Inf whenever any operand is (IEEE 754: NaN
#: propagates; Inf gives Inf or, against 0 or Inf, NaN; sin and cos of Inf are NaN).
_PROPAGATING = frozenset({ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE,
                          ca.OP_SIN, ca.OP_COS, ca.OP_SQRT})


def propagating_inputs(f, outputs):
    """Input entries of ``f`` whose non-finite value makes one of ``outputs`` non-finite.

    Parameters
    ----------
    f : casadi.Function (SX)
    outputs : iterable of (int, int or None)
        (output port, entry) pairs; entry None for every entry of the port.

    Returns
    -------
    set of (str, int)
        (input name, entry) with a path to an entry of ``outputs`` through
        :data:`_PROPAGATING` operations and numerators of divisions only.

    Notes
    -----
    Along such a path a NaN or an infinity cannot vanish: a + b, a - b, a b, -a, a^2, 2a,
    sin a, cos a, sqrt a and a / b are NaN or +-Inf when a is.  Divisors (x / Inf = 0),
    comparisons, min/max and branches can absorb it, so a path through them does not count.
    """
    outputs = set(outputs)
    names = f.name_in()
    src = {}
    found = set()
    for i in range(f.n_instructions()):
        op, o, a = f.instruction_id(i), f.instruction_output(i), f.instruction_input(i)
        if op == ca.OP_INPUT:
            src[o[0]] = {(names[a[0]], a[1])}
        elif op == ca.OP_OUTPUT:
            if (o[0], None) in outputs or (o[0], o[1]) in outputs:
                found |= src[a[0]]
        elif op == ca.OP_CONST:
            src[o[0]] = set()
        elif op in _PROPAGATING:
            src[o[0]] = set().union(*(src[j] for j in a if j >= 0))
        elif op == ca.OP_DIV:
            src[o[0]] = set(src[a[0]])
        else:
            src[o[0]] = set()
    return found


def reads_before_writes(f, port):
    """True when ``f`` reads every input entry it uses before its first write to output
    ``port`` (CasADi's C follows the instruction order).

    The controllers' entry points let the law kernel write the diagnostics into the
    caller's array, which may alias x or ref; that is safe exactly when this holds for the
    diagnostics port.
    """
    reads = [i for i in range(f.n_instructions()) if f.instruction_id(i) == ca.OP_INPUT]
    writes = [i for i in range(f.n_instructions()) if f.instruction_id(i) == ca.OP_OUTPUT
              and f.instruction_output(i)[0] == port]
    return not writes or not reads or max(reads) < min(writes)


def unchecked_entries(spec):
    """Entries of x and ref of the controller ``spec`` that need a finiteness test of their own.

    The step functions test x and ref only after a failed evaluation (to report
    WMR_E_NONFINITE_INPUT rather than what the non-finite value caused); that is exact for
    every entry whose non-finite value is certain to make tau, D or N non-finite
    (:func:`propagating_inputs` on the law with the carry computed and on the guard).  The
    others (e.g. a jet entry the variant does not use) are returned, in port order, and
    tested first.

    Returns
    -------
    list of (str, int)

    Notes
    -----
    The C entry point feeds the law theta_r shifted by a multiple of 2 pi and the sines and
    cosines of its own routine; both are non-finite when theta or theta_r is (the shift
    of a NaN or an infinity is NaN or +-Inf, the routine gives NaN for both), so the paths
    through ``sin``/``cos`` of the composed graph hold for them too.
    """
    ks = kernels_for(spec)
    seen = (propagating_inputs(ks["fun"], [(0, None)])
            | propagating_inputs(ks["den"], [(0, 0), (0, 1)]))
    return [(port.name, i) for port in spec.inputs[:2] for i in range(port.size)
            if (port.name, i) not in seen]


__all__ = ["CARRY", "VARIANT_OF", "den_function", "propagating_inputs", "reads_before_writes",
           "unchecked_entries",
           "reference_chains", "sx_signals", "controller_sx", "kernels", "kernels_for"]
