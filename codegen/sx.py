"""SymPy -> CasADi SX conversion of the model's functions.

The conversion walks the SymPy tree once per distinct sub-expression (memoized), so a
sub-expression shared in SymPy is one node in SX.  Only the operations that occur in the
derivation are supported; anything else raises, so nothing is silently mistranslated.
"""
from __future__ import annotations

import functools
from collections import Counter

import casadi as ca
import sympy as sp

_FUNCS = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
          sp.sqrt: ca.sqrt, sp.atan2: ca.atan2, sp.Abs: ca.fabs}


class UnsupportedExpression(TypeError):
    """The SymPy expression contains an operation the converter does not know."""


def to_sx(expr, table):
    """Convert ``expr`` to SX, with ``table`` mapping SymPy symbols to SX scalars.

    ``table`` is also the memo: converted sub-expressions are added to it, and a sum or
    product whose negation is in it is converted as that negation's node, negated.
    """
    expr = sp.sympify(expr)
    hit = table.get(expr)
    if hit is not None:
        return hit
    if expr.is_Symbol:
        raise UnsupportedExpression(f"free symbol {expr} is not an input")
    if expr.is_Integer or expr.is_Rational or expr.is_Float or isinstance(expr, sp.NumberSymbol):
        out = ca.SX(float(expr))      # NumberSymbol: pi (the approach profile)
    elif (expr.is_Add or expr.is_Mul) and table.get(-expr) is not None:
        out = -table[-expr]           # the negation of a converted sub-expression: shared
    elif expr.is_Add:
        args = [to_sx(a, table) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = out + a
    elif expr.is_Mul:
        args = [to_sx(a, table) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = out * a
    elif expr.is_Pow:
        base, ex = expr.args
        b = to_sx(base, table)
        if ex.is_Integer:
            n = int(ex)
            out = ca.constpow(b, abs(n)) if abs(n) > 1 else b
            if n < 0:
                out = 1 / out
            if n == 0:
                out = ca.SX(1.0)
        elif ex == sp.Rational(1, 2):
            out = ca.sqrt(b)
        elif ex.is_Rational and ex.q == 4:
            # b^(n/4) = sqrt(sqrt(b))^n (the approach's segment times): no pow()
            n = int(ex.p)
            out = ca.sqrt(ca.sqrt(b))
            out = ca.constpow(out, abs(n)) if abs(n) > 1 else out
            if n < 0:
                out = 1 / out
        elif ex.is_Rational and ex.q == 2:
            # b^(n/2) = sqrt(b)^n: one sqrt (shared by the CSE) and products, no pow()
            n = int(ex.p)
            out = ca.sqrt(b)
            out = ca.constpow(out, abs(n)) if abs(n) > 1 else out
            if n < 0:
                out = 1 / out
        else:
            out = ca.power(b, to_sx(ex, table))
    elif expr.func in (sp.Max, sp.Min):
        args = [to_sx(a, table) for a in expr.args]
        op = ca.fmax if expr.func is sp.Max else ca.fmin
        out = args[0]
        for a in args[1:]:
            out = op(out, a)
    elif expr.func in _FUNCS:
        out = _FUNCS[expr.func](*[to_sx(a, table) for a in expr.args])
    else:
        raise UnsupportedExpression(f"cannot convert {expr.func.__name__}: {expr}")
    table[expr] = out
    return out


def _size(e):
    return (sp.count_ops(e), sp.default_sort_key(e))


def _factors(term):
    """The factors of a product term, a positive integer power counted as its base."""
    out = set()
    for f in term.as_coeff_mul()[1]:
        b, ex = f.as_base_exp()
        out.add(b if ex.is_Integer and ex > 0 else f)
    return out


#: Factors tried per sum by :func:`compact` (the most frequent ones).
COMPACT_WIDTH = 3


@functools.lru_cache(maxsize=None)
def _pull(e):
    """``e`` (a sum) with a common factor of several of its terms pulled out, the best of
    the :data:`COMPACT_WIDTH` most frequent factors (recursively), or ``e``."""
    count = Counter(f for t in e.args for f in _factors(t))
    tried = sorted((f for f, n in count.items() if n >= 2),
                   key=lambda f: (-count[f], _size(f)))[:COMPACT_WIDTH]
    best = e
    for f in tried:
        inside = [t for t in e.args if f in _factors(t)]
        rest = [t for t in e.args if f not in _factors(t)]
        c = f * _compact(sp.Add(*[t / f for t in inside])) + _compact(sp.Add(*rest))
        if _size(c) < _size(best):
            best = c
    return best


@functools.lru_cache(maxsize=None)
def _oriented(e):
    """``e`` with, bottom up, every sum factor of a product that could give out a minus sign
    negated and the sign moved to the product's coefficient: a - b and b - a then meet as
    one sum and its negation (which :func:`to_sx` converts once)."""
    if e.is_Atom:
        return e
    e = e.func(*[_oriented(a) for a in e.args])
    if not e.is_Mul:
        return e
    flip, args = False, []
    for a in e.args:
        if a.is_Add and a.could_extract_minus_sign():
            flip, a = not flip, -a
        args.append(a)
    out = sp.Mul(*args)
    out = -out if flip else out
    return out if out.is_Mul else e


def compact(expr):
    """An expression equal to ``expr`` with fewer operations, for conversion to SX.

    Bottom up, every sum is replaced by the smallest (SymPy ``count_ops``, ties broken by
    SymPy's canonical order, so the result is deterministic) of: itself, itself or its
    expansion with common factors pulled out of groups of terms (greedy, recursively) and
    its ``sympy.factor`` form; then the sums inside products are oriented (:func:`_oriented`).
    Only rewrites of polynomial algebra are used, so the result equals ``expr``
    identically (tests/test_codegen_sx.py proves it by expansion); the floating-point
    rounding differs.

    Notes
    -----
    For instance L m w_l x0 sin(theta) - L m w_l y0 cos(theta) + L m w_r x0 sin(theta)
    - L m w_r y0 cos(theta) (of alpha(x), eq. (23)) becomes
    L m (w_l + w_r)(x0 sin(theta) - y0 cos(theta)): 23 operations to 9 (``count_ops``).
    """
    return _oriented(_compact(sp.sympify(expr)))


@functools.lru_cache(maxsize=None)
def _compact(expr):
    """:func:`compact` before the orientation of its sums."""
    expr = sp.sympify(expr)
    if expr.is_Atom:
        return expr
    e = expr.func(*[_compact(a) for a in expr.args])
    if not e.is_Add:
        return e
    cands = [e, _pull(e), sp.factor(e)]
    ex = sp.expand(e)
    if ex.is_Add and ex != e:
        cands.append(_pull(ex))
    return min(cands, key=_size)


def function_to_casadi(spec):
    """A :class:`casadi.Function` for one :class:`derive.model.FunctionSpec`."""
    table = {}
    ins = []
    for port in spec.inputs:
        v = ca.SX.sym(port.name, port.size)
        for i, s in enumerate(port.entries):
            table[s] = v[i]
        ins.append(v)
    outs = [ca.vertcat(*[to_sx(e, table) for e in port.entries]) for port in spec.outputs]
    return ca.Function(spec.name, ins, outs, [p.name for p in spec.inputs],
                       [p.name for p in spec.outputs])


def casadi_functions(model):
    """All functions of the model as CasADi Functions, keyed by name."""
    return {spec.name: function_to_casadi(spec) for spec in model.functions}
