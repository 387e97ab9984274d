"""Sine and cosine of the controllers' two angles in the double build: the constants.

The controllers need sin and cos of theta and theta_r on every call (the carry of
:mod:`codegen.lean`).  glibc's ``sin``/``cos`` are accurate to within an ulp for any
argument and cost about 130 instructions per angle on the host.  The double build's entry
points use instead a fixed hand-written routine (template ``codegen/c/sincos.c.in``, about
45 instructions per angle, both angles in one call as stages a host compiler vectorises);
this module computes its constants:

* reduction x = n pi/2 + r, |r| <= pi/4, n the nearest integer of x 2/pi (a truncating
  conversion of x 2/pi + :data:`FAST_RANGE` + 1/2, so that the rounding mode does not
  matter), pi/2 split in three parts (Cody and Waite) P1 + P2 + P3 with P1, P2 of
  :data:`SPLIT_BITS` significant bits: n P1 and n P2 are exact for |n| < 2^(53 -
  SPLIT_BITS); the routine takes this path for |x| <= :data:`FAST_RANGE` and calls the C
  library beyond it; NaN and +-Inf give NaN without a call (no errno);
* sin r = r + r^3 S(r^2), cos r = 1 - r^2/2 + r^4 C(r^2), S and C of :data:`DEGREE`
  interpolating the exact remainders at the Chebyshev nodes of [0, (pi/4)^2]
  (near-minimax), computed in 60-digit arithmetic (mpmath, the package SymPy computes
  with) and rounded to double;
* the quadrant n mod 4 picks (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).

The float build (microcontrollers) calls ``sinf``/``cosf``: there the routine would add
about 400 B of text and 24 B of stack to a step, against libm code the linked program keeps
for arguments beyond the range anyway.  tests/test_trig.py measures the routine against
50-digit values (bounds :data:`MAX_ULP`).
"""
from __future__ import annotations

import functools

import mpmath

#: Degree of S and C in r^2: the smallest whose rounded evaluation stays within about one
#: ulp on |r| <= pi/4.
DEGREE = 5
#: Significant bits of P1 and P2.
SPLIT_BITS = 33
#: |x| up to which the reduction is the routine's own (a power of two): n P1 and n P2 are
#: exact there (|n| <= FAST_RANGE 2/pi + 1 < 2^(53 - SPLIT_BITS)).
FAST_RANGE = 2 ** 20
#: Error bounds of the routine, in ulps of the exact value: for |x| <= 4 (a heading as
#: sensors give it) and on the whole fast range (tests/test_trig.py).
MAX_ULP = {"wrapped": 1.6, "range": 2.5}
_DIGITS = 60


def _double(v):
    """``v`` rounded to the nearest double, as an mpf."""
    with mpmath.workprec(53):
        return +mpmath.mpf(v)


def _split(v, bits):
    e = mpmath.floor(mpmath.log(abs(v), 2))
    q = mpmath.mpf(2) ** (e - bits + 1)
    return mpmath.nint(v / q) * q


@functools.lru_cache(maxsize=None)
def constants():
    """The constants of the routine.

    Returns
    -------
    dict
        ``S``, ``C`` (coefficients, lowest degree first), ``P1``, ``P2``, ``P3``,
        ``TWO_OVER_PI``, all mpmath numbers that are doubles.

    Notes
    -----
    S interpolates (sin(sqrt t) - sqrt t) / t^(3/2) and C interpolates
    (cos(sqrt t) - 1 + t/2) / t^2 at the DEGREE + 1 Chebyshev nodes of t in [0, (pi/4)^2].
    """
    with mpmath.workdps(_DIGITS):
        top = (mpmath.pi / 4) ** 2
        n = DEGREE + 1
        nodes = [top / 2 * (1 - mpmath.cos(mpmath.pi * (2 * i + 1) / (2 * n))) for i in range(n)]
        vand = mpmath.matrix([[t ** j for j in range(n)] for t in nodes])

        def fit(g):
            rhs = mpmath.matrix([g(t) for t in nodes])
            return [_double(c) for c in mpmath.lu_solve(vand, rhs)]
        s = fit(lambda t: (mpmath.sin(mpmath.sqrt(t)) - mpmath.sqrt(t)) / t ** mpmath.mpf(1.5))
        c = fit(lambda t: (mpmath.cos(mpmath.sqrt(t)) - 1 + t / 2) / t ** 2)
        half = mpmath.pi / 2
        p1 = _split(half, SPLIT_BITS)
        p2 = _split(half - p1, SPLIT_BITS)
        out = {"S": s, "C": c, "P1": p1, "P2": p2, "P3": _double(half - p1 - p2),
               "TWO_OVER_PI": _double(2 / mpmath.pi)}
    if int(FAST_RANGE * 2 / 3.14159) + 1 >= 2 ** (53 - SPLIT_BITS):
        raise AssertionError("n P1 would not be exact on the fast range")
    return out


def literal(v):
    """C literal of the double ``v`` (17 significant digits: the same double back)."""
    return mpmath.nstr(v, 17, min_fixed=0, max_fixed=0, strip_zeros=False)


def _estrin(name, n):
    """sum_j name[j] z^j (j < n) in Estrin's scheme: pairs (a + b z) times z2^i."""
    pairs = [f"({name}[{j}] + {name}[{j + 1}] * z[i])" if j + 1 < n else f"{name}[{j}]"
             for j in range(0, n, 2)]
    if len(pairs) > 3:
        raise ValueError("Estrin form written for at most 6 coefficients")
    return " + ".join(p if i == 0 else f"{('z2[i]', 'z4')[i - 1]} * {p}"
                      for i, p in enumerate(pairs))


def fields():
    """Template fields of ``codegen/c/sincos.c.in``."""
    k = constants()

    def lit(v):
        text = literal(v)
        return f"({text})" if text.startswith("-") else text
    n = len(k["S"])
    poly = [f"    double z4 = z2[i] * z2[i];"] if n > 4 else []
    poly += [f"    v[i][0] = r[i] + r[i] * z[i] * ({_estrin('S', n)});",
             f"    v[i][1] = (1 - z[i] / 2) + z2[i] * ({_estrin('C', len(k['C']))});"]
    return {"NS": str(n), "NC": str(len(k["C"])),
            "S_LIST": ", ".join(literal(v) for v in k["S"]),
            "C_LIST": ", ".join(literal(v) for v in k["C"]),
            "P1": lit(k["P1"]), "P2": lit(k["P2"]), "P3": lit(k["P3"]),
            "TWO_OVER_PI": lit(k["TWO_OVER_PI"]), "RANGE": literal(mpmath.mpf(FAST_RANGE)),
            "OFFSET": str(FAST_RANGE), "OFFSET_HALF": literal(mpmath.mpf(FAST_RANGE) + 0.5),
            "ulp_doc": f"{MAX_ULP['wrapped']} ulp for |x| <= 4, {MAX_ULP['range']} ulp up to "
                       f"2^{FAST_RANGE.bit_length() - 1}",
            "poly": "\n".join(poly)}


__all__ = ["DEGREE", "SPLIT_BITS", "FAST_RANGE", "MAX_ULP", "constants", "literal", "fields"]
