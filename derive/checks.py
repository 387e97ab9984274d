"""The checker: compares each printed form (:mod:`derive.paper`) with the derivation.

An equality is decided symbolically (the difference simplifies to zero) and confirmed
numerically at random points; the numeric test alone never proves one.  An inequality is
proven by a counterexample: when the forms differ at the random points, the point of the
largest difference is evaluated again in :data:`WITNESS_DPS`-digit arithmetic, and a
difference that survives there decides it without the (slow, and for a nonzero expression
always inconclusive) simplifications; a difference that does not survive falls back to them.

Verdicts
--------
``verified``       printed == derived (symbolic zero, numerically confirmed)
``erratum``        printed != derived; the record says what is right
``approximation``  printed == derived only under a stated condition (dropped terms)
``unverifiable``   cannot be decided here; the record says why
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .symbols import lambdify

N_POINTS = 200          # random points per numeric confirmation (>= 100)
SEED = 20211          # fixed: the report is deterministic
RTOL = 1e-9
DISPROOF_RTOL = 1e-6    # a witness point must differ by more than this (relative) ...
WITNESS_DPS = 50        # ... evaluated with this many digits

VERDICTS = ("verified", "erratum", "approximation", "unverifiable")


class DerivationFailure(AssertionError):
    """An identity of the model that must hold did not (a bug, not a paper erratum)."""


@dataclass
class Record:
    """One row of ``build/derive/checks.json``."""

    eq: str
    what: str
    verdict: str
    detail: str
    printed: str
    derived: str
    section: str = ""
    identity: bool = False

    def as_json(self):
        d = dataclasses.asdict(self)
        return {k: d[k] for k in ("eq", "what", "verdict", "detail", "printed", "derived")}


# ----------------------------------------------------------------------------- symbolic
def _as_list(e):
    if isinstance(e, (sp.MatrixBase,)):
        return list(e)
    if isinstance(e, (tuple, list)):
        out = []
        for x in e:
            out.extend(_as_list(x))
        return out
    return [sp.sympify(e)]


def pythagorean_normal_form(e):
    """The numerator of ``e`` with every sine and cosine of a sum or multiple expanded,
    then reduced modulo sin(a)^2 + cos(a)^2 - 1 for each angle a left: a polynomial of
    degree at most 1 in each sin(a) (as Dummy symbols), 0 when ``e`` is zero by these rules.

    Notes
    -----
    Every rewrite is an equality (:math:`\\sin^{2k+j}a = \\sin^j a\\,(1-\\cos^2 a)^k`), so a
    zero result proves :math:`e \\equiv 0`; a nonzero one proves nothing (the angles may be
    dependent).  It decides the trigonometric identities of the report in a tenth of the
    time of :func:`sympy.trigsimp`.
    """
    n = sp.expand(sp.numer(sp.together(sp.expand_trig(sp.expand(e)))))
    for a in sorted({f.args[0] for f in n.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key):
        if n == 0:
            break
        s, c = sp.Dummy("s"), sp.Dummy("c")
        n = n.xreplace({sp.sin(a): s, sp.cos(a): c})
        n = sp.expand(n.replace(
            lambda x: x.is_Pow and x.base == s and x.exp.is_Integer and x.exp >= 2,
            lambda x: s ** (x.exp % 2) * (1 - c**2) ** (x.exp // 2)))
    return n


def is_zero(e) -> bool:
    """Symbolic zero test with increasingly strong (and slow) simplifications."""
    e = sp.sympify(e)
    if e == 0:
        return True
    attempts = (
        lambda x: sp.expand(x),
        lambda x: sp.cancel(sp.together(sp.expand(x))),
        lambda x: sp.expand(sp.numer(sp.together(sp.expand(x)))),
        pythagorean_normal_form,
        lambda x: sp.trigsimp(sp.expand(sp.numer(sp.together(x)))),
        lambda x: sp.simplify(x),
    )
    for f in attempts:
        try:
            if f(e) == 0:
                return True
        except (TypeError, ValueError, ZeroDivisionError):  # pragma: no cover - defensive
            continue
    return False


def all_zero(exprs) -> bool:
    return all(is_zero(x) for x in _as_list(exprs))


# ----------------------------------------------------------------------------- numeric
def _sample(symbols, n, rng, overrides=None):
    overrides = overrides or {}
    vals = {}
    for s in symbols:
        if s in overrides:
            lo, hi = overrides[s]
        elif s.is_positive:
            lo, hi = 0.3, 3.0
        else:
            lo, hi = -2.0, 2.0
        vals[s] = rng.uniform(lo, hi, n)
    return vals


class _NotTabulated(Exception):
    """An expression node that :func:`_tree_value` does not evaluate."""


#: The functions :func:`_tree_value` evaluates, with their NumPy ufuncs (those of
#: SymPy's NumPy printer, as lambdify would call them).
_UFUNCS = {sp.sin: np.sin, sp.cos: np.cos, sp.tan: np.tan, sp.exp: np.exp, sp.log: np.log,
           sp.atan: np.arctan, sp.atan2: np.arctan2, sp.Abs: np.abs, sp.sign: np.sign,
           sp.tanh: np.tanh, sp.asin: np.arcsin, sp.acos: np.arccos}
_HALF = sp.Rational(1, 2)


def _tree_value(e, vals, seen):
    """The value of ``e`` at the sampled ``vals`` (float arrays), node by node; ``seen``
    holds the values of the subexpressions already evaluated (each is evaluated once)."""
    try:
        return seen[e]
    except KeyError:
        pass
    if e.is_Symbol:
        v = vals[e]
    elif e.is_Number or e.is_NumberSymbol or e is sp.I:
        if not e.is_finite:                 # oo, zoo, nan: as lambdify prints them
            raise _NotTabulated(e)
        v = float(e) if e.is_extended_real else complex(e)
    elif e.is_Add:
        args = [_tree_value(a, vals, seen) for a in e.args]
        v = args[0]
        for a in args[1:]:
            v = v + a
    elif e.is_Mul:
        args = [_tree_value(a, vals, seen) for a in e.args]
        v = args[0]
        for a in args[1:]:
            v = v * a
    elif e.is_Pow:
        b, x = _tree_value(e.base, vals, seen), e.exp
        if x == _HALF:
            v = np.sqrt(b)
        elif x == -_HALF:
            v = 1.0 / np.sqrt(b)
        elif x == -1:
            v = np.divide(1.0, b)
        elif x.is_Integer:
            v = np.power(b, int(x) if x > 0 else float(x))
        elif x.is_Number:
            v = np.power(b, float(x))
        else:
            v = np.power(b, _tree_value(x, vals, seen))
    elif e.func in _UFUNCS:
        v = _UFUNCS[e.func](*[_tree_value(a, vals, seen) for a in e.args])
    else:
        raise _NotTabulated(e)
    seen[e] = v
    return v


def evaluate(exprs, vals, n):
    """Evaluate a list of expressions at sampled values (vectorized), shape (len, n).

    Notes
    -----
    Arithmetic and the elementary functions are evaluated node by node in NumPy (float64,
    as :func:`sympy.lambdify` with NumPy would: NaN where that gives NaN, each repeated
    subexpression once); anything else (a relation, a piecewise function, ...) through
    :func:`derive.symbols.lambdify`.
    """
    exprs = _as_list(exprs)
    syms = sorted(set().union(*[e.free_symbols for e in exprs]) if exprs else set(),
                  key=sp.default_sort_key)
    missing = [s for s in syms if s not in vals]
    if missing:
        raise KeyError(f"no samples for {missing}")
    with np.errstate(all="ignore"):
        try:
            seen = {}
            out = [_tree_value(e, vals, seen) for e in exprs]
        except _NotTabulated:
            f = lambdify(syms, exprs, modules="numpy", dummify=True, cse=True)
            out = f(*[vals[s] for s in syms])
    return np.array([np.broadcast_to(np.asarray(o, dtype=complex), (n,)) for o in out])


def _discrepancy(P, D, n, seed, overrides, where):
    """Relative discrepancies (len, n) at the sampled points, the samples and the mask of
    points used (the derived form finite there and ``where`` true)."""
    syms = set()
    for e in P + D:
        syms |= sp.sympify(e).free_symbols
    rng = np.random.default_rng(seed)
    vals = _sample(sorted(syms, key=sp.default_sort_key), n, rng, overrides)
    pv, dv = evaluate(P, vals, n), evaluate(D, vals, n)
    ok = np.all(np.isfinite(dv), axis=0)
    if where is not None:
        ok &= np.asarray(evaluate([where], vals, n)[0].real, dtype=bool)
    with np.errstate(all="ignore"):
        err = np.abs(pv - dv) / (1.0 + np.abs(dv))
    err = np.where(np.isfinite(err), err, np.inf)
    return err, vals, ok


def numeric_agreement(printed, derived, *, n=N_POINTS, seed=SEED, overrides=None, where=None):
    """Max relative discrepancy between printed and derived at random points.

    Points where the derived form is not finite (or ``where`` is false) are skipped.
    Returns ``(max_rel_err, n_used)``.
    """
    P, D = _as_list(printed), _as_list(derived)
    if len(P) != len(D):
        return math.inf, 0
    return _agreement(*_discrepancy(P, D, n, seed, overrides, where))


def _agreement(err, vals, ok):
    """``(max_rel_err, n_used)`` of a :func:`_discrepancy` (inf, 0 without usable points)."""
    if not ok.any():
        return math.inf, 0
    return float(err[:, ok].max()), int(ok.sum())


def counterexample(printed, derived, *, n=N_POINTS, seed=SEED, overrides=None):
    """A point that proves ``printed != derived``, or None.

    The random point (as in :func:`numeric_agreement`) where the relative difference of
    some component is largest is taken as exact rationals and both forms are evaluated
    there with :data:`WITNESS_DPS` digits; it is a witness when that difference still
    exceeds :data:`DISPROOF_RTOL` and both values are finite.

    Returns
    -------
    None or (point, component, rel_diff)
        ``point`` maps each symbol to its (exact) value.

    Notes
    -----
    A single point where :math:`|p - d| / (1 + |d|) > 10^{-6}` at 50 digits proves that
    the expressions are not identical on the sampled domain; no simplification can then
    give zero, so the symbolic test is not run.
    """
    P, D = _as_list(printed), _as_list(derived)
    if len(P) != len(D):
        return None
    return _witness(P, D, *_discrepancy(P, D, n, seed, overrides, None))


def _witness(P, D, err, vals, ok):
    err = np.where(ok[None, :] & np.isfinite(err), err, -1.0)
    comp, j = np.unravel_index(int(np.argmax(err)), err.shape)
    if err[comp, j] <= DISPROOF_RTOL:
        return None
    point = {s: sp.Rational(float(v[j])) for s, v in vals.items()}
    p = sp.sympify(P[comp]).evalf(WITNESS_DPS, subs=point)
    d = sp.sympify(D[comp]).evalf(WITNESS_DPS, subs=point)
    if not (p.is_number and d.is_number) or p.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or \
            d.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        return None
    rel = abs(complex(p - d)) / (1.0 + abs(complex(d)))
    if not rel > DISPROOF_RTOL:
        return None
    return point, int(comp), rel


def _differ(P, D, overrides=None, sampled=None):
    """``(zero, witness)``: the symbolic zero test of ``P - D``, skipped (zero False)
    when :func:`counterexample` finds a witness (from ``sampled``, the
    :func:`_discrepancy` of P and D, when given)."""
    w = (_witness(P, D, *sampled) if sampled is not None else
         counterexample(P, D, overrides=overrides))
    if w is not None:
        return False, w
    return all_zero([sp.sympify(p) - sp.sympify(d) for p, d in zip(P, D)]), None


def _witness_text(w):
    point, comp, rel = w
    at = ", ".join(f"{s}={float(v):.4g}" for s, v in
                   sorted(point.items(), key=lambda kv: sp.default_sort_key(kv[0])))
    return (f"Not an identity: a witness point ({at}) gives a relative difference of "
            f"{rel:.3g} in component {comp + 1} at {WITNESS_DPS} digits.")


_ACCENT = {"_d": r"\dot", "_dd": r"\ddot", "_ddd": r"\dddot"}


def latex_name(name):
    """LaTeX for the symbol names of :mod:`derive.symbols` (xi2e -> \\xi_{2e}, ...)."""
    accent = ""
    for suf in ("_ddd", "_dd", "_d", "_dot"):
        if name.endswith(suf):
            accent = _ACCENT.get(suf, r"\dot")
            name = name[: -len(suf)]
            break
    m = re.fullmatch(r"(xi|u|z|k|h|phi|gamma|lambda)(\d)([er]?)", name)
    if m:
        head = {"xi": r"\xi", "phi": r"\phi", "gamma": r"\gamma", "lambda": r"\lambda"}.get(
            m.group(1), m.group(1))
        base = f"{head}_{{{m.group(2)}{m.group(3)}}}"
    else:
        m = re.fullmatch(r"(eta|theta|omega|x|y)_?([a-z0-9]*)", name)
        if m and m.group(2):
            head = {"eta": r"\eta", "theta": r"\theta", "omega": r"\omega"}.get(m.group(1), m.group(1))
            base = f"{head}_{{{m.group(2)}}}"
        elif m:
            base = {"eta": r"\eta", "theta": r"\theta", "omega": r"\omega"}.get(name, name)
        else:
            return None if not accent else f"{accent}{{{name}}}"
    return f"{accent}{{{base}}}" if accent else base


def _tex(e):
    if e is None:
        return ""
    if isinstance(e, str):
        return e
    if isinstance(e, (tuple, list)):
        return ",\\; ".join(_tex(x) for x in e)
    e = sp.sympify(e)
    names = {}
    for s in e.free_symbols:
        ln = latex_name(s.name)
        if ln:
            names[s] = ln
    return sp.latex(e, symbol_names=names)


# ----------------------------------------------------------------------------- comparison
def compare(eq, what, printed, derived, *, section="", condition=None, condition_text="",
            identity=False, note="", restored="", corrected=None, corrected_text="",
            overrides=None, special=None, special_text="", show_printed=None):
    """Compare a printed form with the derived one and return a :class:`Record`.

    Parameters
    ----------
    condition : dict, optional
        Substitution under which the printed form is claimed (or suspected) to hold.
    identity : bool
        A model identity (not a paper claim): failure raises :class:`DerivationFailure`.
    corrected : expr, optional
        What we believe is the right printed form; verified against ``derived`` when the
        verdict is ``erratum``.
    show_printed : expr, optional
        What to display as the printed form (the paper's own notation) when ``printed`` had
        to be rewritten in the derivation's coordinates.
    special : dict, optional
        A substitution (e.g. ``theta = pi/2``) at which the printed form must also be
        defined; if it is not while the derived one is, the verdict is ``erratum``.
    """
    P, D = _as_list(printed), _as_list(derived)
    if len(P) != len(D):
        raise DerivationFailure(f"({eq}) {what}: printed and derived have different sizes")
    diff = [p - d for p, d in zip(P, D)]
    sampled = _discrepancy(P, D, N_POINTS, SEED, overrides, None)   # as numeric_agreement
    sym_zero, witness = _differ(P, D, sampled=sampled)
    num_err, n_used = _agreement(*sampled)
    num_ok = num_err <= RTOL
    parts = []
    if restored:
        parts.append(f"Transcription: {restored}.")
    if sym_zero and not num_ok:
        raise DerivationFailure(f"({eq}) {what}: symbolic zero but numeric error {num_err:.3g}")
    if sym_zero:
        verdict = "verified"
        parts.append(f"Symbolic difference simplifies to 0; numerically equal within {RTOL:g} "
                     f"at {n_used} random points.")
        if special:
            Ps = [sp.sympify(p).subs(special) for p in P]
            Ds = [sp.sympify(d).subs(special) for d in D]
            p_bad = any(x.has(sp.zoo, sp.nan, sp.oo) or x.has(sp.S.ComplexInfinity) for x in Ps)
            d_bad = any(x.has(sp.zoo, sp.nan, sp.oo) for x in Ds)
            if p_bad and not d_bad:
                verdict = "erratum"
                parts.append(f"But the printed form is undefined at {special_text or special}, "
                             f"where the derived form is defined.")
    elif num_ok:
        verdict = "unverifiable"
        parts.append(f"Numerically equal (within {RTOL:g} at {n_used} points) but the "
                     "symbolic zero test was inconclusive, so no verdict is claimed.")
    else:
        verdict = "erratum"
        if witness is not None:
            parts.append(_witness_text(witness) +
                         f" Numeric max rel. error {num_err:.2g} at {n_used} random points.")
        else:
            parts.append(f"Symbolic difference is not zero; numeric max rel. error "
                         f"{num_err:.2g}.")
        if condition:
            dc = [sp.sympify(x).subs(condition) for x in diff]
            if _differ(dc, [0] * len(dc), overrides)[0]:
                verdict = "approximation"
                parts.append(f"It holds exactly when {condition_text or condition}: the printed "
                             "form drops the terms that vanish there.")
            else:
                parts.append(f"It does not hold even when {condition_text or condition}.")
        if identity:
            raise DerivationFailure(f"({eq}) {what}: model identity failed, error {num_err:.3g}")
    if verdict == "erratum" and corrected is not None:
        C = _as_list(corrected)
        if all_zero([c - d for c, d in zip(C, D)]):
            parts.append(f"Corrected form verified: {corrected_text or _tex(corrected)}.")
        else:  # pragma: no cover - would be a bug in our reading
            raise DerivationFailure(f"({eq}) {what}: our corrected form does not verify")
    if note:
        parts.append(note)
    return Record(eq=eq, what=what, verdict=verdict, detail=" ".join(parts),
                  printed=_tex(printed if show_printed is None else show_printed),
                  derived=_tex(derived), section=section, identity=identity)


def claim(eq, what, verdict, detail, *, printed="", derived="", section=""):
    """A record for a claim decided by a computation that is not a plain comparison."""
    if verdict not in VERDICTS:
        raise ValueError(verdict)
    return Record(eq=eq, what=what, verdict=verdict, detail=detail, printed=_tex(printed),
                  derived=_tex(derived), section=section)


# ----------------------------------------------------------------------------- dimensions
BASE = ("kg", "m", "s")


def dimension(expr, dims):
    """Dimension of a monomial-like expression as a dict of exponents of kg, m, s.

    ``dims`` maps symbols to exponent tuples.  Sums must be homogeneous (else ValueError).
    """
    expr = sp.sympify(expr)
    if expr.is_Number:
        return (0, 0, 0)
    if expr.is_Symbol:
        return tuple(dims[expr])
    if expr.is_Mul:
        tot = (0, 0, 0)
        for a in expr.args:
            da = dimension(a, dims)
            tot = tuple(x + y for x, y in zip(tot, da))
        return tot
    if expr.is_Pow:
        base, ex = expr.args
        if not ex.is_Rational:
            raise ValueError(f"non-rational exponent in {expr}")
        db = dimension(base, dims)
        return tuple(sp.Rational(ex) * x for x in db)
    if expr.is_Add:
        ds = {dimension(a, dims) for a in expr.args}
        if len(ds) != 1:
            raise ValueError(f"inhomogeneous sum {expr}: {ds}")
        return ds.pop()
    if expr.func in (sp.sin, sp.cos):
        if dimension(expr.args[0], dims) != (0, 0, 0):
            raise ValueError(f"dimensional argument in {expr}")
        return (0, 0, 0)
    raise ValueError(f"cannot take the dimension of {expr}")


def dim_str(dv):
    parts = [f"{b}^{e}" if e != 1 else b for b, e in zip(BASE, dv) if e != 0]
    return "*".join(parts) or "1"
