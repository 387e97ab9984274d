"""The double build's sine and cosine routine (codegen/c/sincos.c.in, codegen/trig.py).

The routine as shipped (the generated controller files, built with ``-Dstatic=`` to reach
it) against 50-digit values: within ``MAX_ULP['wrapped']`` ulp for |x| <= 4, within
``MAX_ULP['range']`` ulp on the whole fast range, the C library's values beyond it, NaN for
NaN and +-Inf without touching errno.
"""
import ctypes
import math

import mpmath
import numpy as np
import pytest

from codegen import trig

from _codegen_common import sincos_of

RANGE = float(trig.FAST_RANGE)


@pytest.fixture(scope="module", params=["ctrl_exact", "ctrl_paper"])
def sincos(request, tmp_path_factory):
    return sincos_of(request.param, tmp_path_factory.mktemp("trig"))


def _ulps(got, x, f):
    """|got - f(x)| in ulps of the exact value (50 digits)."""
    with mpmath.workdps(50):
        exact = f(mpmath.mpf(float(x)))
        return float(abs(mpmath.mpf(got) - exact)) / float(np.spacing(abs(float(exact))))


def _worst(sincos, xs):
    worst = 0.0
    for a, b in zip(xs[0::2], xs[1::2]):
        s = sincos(a, b)
        for j, (x, f) in enumerate(((a, mpmath.sin), (a, mpmath.cos), (b, mpmath.sin),
                                    (b, mpmath.cos))):
            worst = max(worst, _ulps(s[j], x, f))
    return worst


def test_constants_make_the_reduction_exact_and_the_polynomials_close():
    k = trig.constants()
    with mpmath.workdps(60):
        # P1 and P2 have SPLIT_BITS significant bits: n P1, n P2 exact for |n| < 2^20
        nmax = math.floor(RANGE * 2 / math.pi) + 1
        for key in ("P1", "P2"):
            m, e = mpmath.frexp(k[key])
            mant = int(m * 2 ** trig.SPLIT_BITS)
            assert mant == m * 2 ** trig.SPLIT_BITS, key
            assert nmax * abs(mant) < 2 ** 53
        assert abs(k["P1"] + k["P2"] + k["P3"] - mpmath.pi / 2) < mpmath.mpf(2) ** -118
        assert abs(k["TWO_OVER_PI"] - 2 / mpmath.pi) < mpmath.mpf(2) ** -54
        # the polynomials in exact arithmetic: a quarter ulp at most on |r| <= pi/4
        for i in range(1, 401):
            r = mpmath.mpf(i) / 400 * mpmath.pi / 4
            z = r * r
            s = r + r * z * sum(c * z ** j for j, c in enumerate(k["S"]))
            c = 1 - z / 2 + z * z * sum(cc * z ** j for j, cc in enumerate(k["C"]))
            assert abs(s / mpmath.sin(r) - 1) < mpmath.mpf(2) ** -55
            assert abs(c / mpmath.cos(r) - 1) < mpmath.mpf(2) ** -55
    for v in (*k["S"], *k["C"], k["P1"], k["P2"], k["P3"], k["TWO_OVER_PI"]):
        assert float(v) == v and float(trig.literal(v)) == float(v)


def test_wrapped_headings_within_the_bound(sincos):
    rng = np.random.default_rng(11)
    xs = np.concatenate([rng.uniform(-4, 4, 4000), np.arange(-5, 6) * np.pi / 4,
                         np.nextafter(np.arange(-5, 6) * np.pi / 4, 10),
                         [0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8]])
    if len(xs) % 2:
        xs = np.append(xs, 0.5)
    assert _worst(sincos, xs) <= trig.MAX_ULP["wrapped"]


def test_whole_fast_range_within_the_bound(sincos):
    rng = np.random.default_rng(12)
    xs = np.concatenate([rng.uniform(-RANGE, RANGE, 1500), 10 ** rng.uniform(0, 6, 500),
                         [RANGE, -RANGE, np.nextafter(RANGE, 0), 12345.678, -987654.321,
                          355.0, -710.0]])
    if len(xs) % 2:
        xs = np.append(xs, 1.0)
    assert _worst(sincos, xs) <= trig.MAX_ULP["range"]


def test_beyond_the_range_the_c_library(sincos):
    big = np.nextafter(RANGE, np.inf)
    for a, b in ((big, 0.3), (0.3, -big), (1e10, 1e300), (-3e7, 2.0)):
        s = sincos(a, b)
        assert s == [math.sin(a), math.cos(a), math.sin(b), math.cos(b)]


def test_nonfinite_angles_give_nan_without_errno(sincos):
    for a, b in ((math.nan, 0.1), (math.inf, 0.1), (0.1, -math.inf), (math.nan, math.inf)):
        ctypes.set_errno(0)
        s = sincos(a, b)
        assert ctypes.get_errno() == 0
        for j, v in enumerate((a, b)):
            if math.isfinite(v):
                assert s[2 * j:2 * j + 2] == [math.sin(v), math.cos(v)]
            else:
                assert math.isnan(s[2 * j]) and math.isnan(s[2 * j + 1])
