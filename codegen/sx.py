"""SymPy -> CasADi SX conversion of the model's functions.

The conversion walks the SymPy tree once per distinct sub-expression (memoized), so a
sub-expression shared in SymPy is one node in SX.  Only the operations that occur in the
derivation are supported; anything else raises, so nothing is silently mistranslated.
"""
from __future__ import annotations

import casadi as ca
import sympy as sp

_FUNCS = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
          sp.sqrt: ca.sqrt, sp.atan2: ca.atan2, sp.Abs: ca.fabs}


class UnsupportedExpression(TypeError):
    """The SymPy expression contains an operation the converter does not know."""


def to_sx(expr, table):
    """Convert ``expr`` to SX, with ``table`` mapping SymPy symbols to SX scalars.

    ``table`` is also the memo: converted sub-expressions are added to it.
    """
    expr = sp.sympify(expr)
    hit = table.get(expr)
    if hit is not None:
        return hit
    if expr.is_Symbol:
        raise UnsupportedExpression(f"free symbol {expr} is not an input")
    if expr.is_Integer or expr.is_Rational or expr.is_Float or isinstance(expr, sp.NumberSymbol):
        out = ca.SX(float(expr))      # NumberSymbol: pi (the approach profile)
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
