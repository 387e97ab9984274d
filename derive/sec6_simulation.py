"""Section 6: the reference trajectories of the simulations, eqs. (74)-(75).

Each reference is a SymPy expression of time ``t``; the jet of
:data:`derive.symbols.REF` (position to the 2nd, heading to the 3rd derivative) is
obtained by differentiation, so the harness never types a derivative by hand.

Notes
-----
Circle (74): :math:`x_r = A\\cos(wt)`, :math:`y_r = A\\sin(wt)`, A = 1, w = 0.05.
Lemniscate (75): :math:`x_r = A\\sin(wt)`, :math:`y_r = A\\sin(2wt)`, A = 1, w = 0.04.
Heading: :math:`\\theta_r(t) = \\theta_{r0} + \\dot\\theta_r t` with
:math:`\\dot\\theta_r` = 5 rad/s from Table 2 (tracking).  The paper states only the rate;
this heading is not tangent to either path, so the reference violates the reference
model (31) (see :func:`derive.sec4_tracking.reference_feasibility_residual`).
"""
from __future__ import annotations

import sympy as sp

from . import memo

t = sp.Symbol("t", real=True)
A, w, th0, thd = sp.symbols("A w theta_r0 theta_r_rate", real=True)
REF_PARAMS = (A, w, th0, thd)
REF_PARAM_NAMES = ("A", "w", "theta_r0", "theta_r_rate")
REF_PARAM_UNITS = ("m", "rad/s", "rad", "rad/s")

SHAPES = {
    "circle": (A * sp.cos(w * t), A * sp.sin(w * t)),          # (74)
    "lemniscate": (A * sp.sin(w * t), A * sp.sin(2 * w * t)),  # (75)
}


def _tangent_heading(shape):
    """x_r, y_r, their rates and the tangent heading atan2(y_r', x_r') of ``shape``."""
    xs, ys = SHAPES[shape]
    dx, dy = sp.diff(xs, t), sp.diff(ys, t)
    return xs, ys, dx, dy, sp.atan2(dy, dx)


@memo.step
def tangent_jet(shape):
    r"""The jet of ``shape`` with its tangent heading theta_r = atan2(y_r', x_r') (extension:
    a reference that obeys (31), the path as a robot can follow it; rp's theta_r0 and
    theta_r_rate are not used).

    Notes
    -----
    :math:`\dot\theta_r = (\dot x_r\ddot y_r - \dot y_r\ddot x_r)/(\dot x_r^2 + \dot y_r^2)`
    and its derivatives, by differentiation; defined wherever the path's speed is not zero
    (the lemniscate (75): never zero, its speed is at least A w).
    """
    xs, ys, dx, dy, th = _tangent_heading(shape)
    thd1 = sp.simplify(sp.diff(th, t))
    thd2 = sp.simplify(sp.diff(thd1, t))
    thd3 = sp.simplify(sp.diff(thd2, t))
    jet = [xs, dx, sp.diff(xs, t, 2), ys, dy, sp.diff(ys, t, 2), th, thd1, thd2, thd3]
    return tuple(sp.simplify(e) if i != 6 else e for i, e in enumerate(jet))


def tangent_jet_raw(shape):
    """The jet of :func:`tangent_jet` by differentiation alone, not simplified: the same
    functions of t (a test proves it), obtained in milliseconds instead of seconds, for
    numeric use (the closed-loop simulations of the tracking mode's record T5)."""
    xs, ys, dx, dy, th = _tangent_heading(shape)
    return (xs, dx, sp.diff(dx, t), ys, dy, sp.diff(dy, t), th,
            *(sp.diff(th, t, k) for k in (1, 2, 3)))


@memo.step
def reference_jet(shape):
    """The 10-entry reference jet of ``shape`` as expressions of t and REF_PARAMS."""
    xs, ys = SHAPES[shape]
    th = th0 + thd * t
    jet = [xs, sp.diff(xs, t), sp.diff(xs, t, 2), ys, sp.diff(ys, t), sp.diff(ys, t, 2),
           th, sp.diff(th, t), sp.diff(th, t, 2), sp.diff(th, t, 3)]
    return tuple(sp.simplify(e) for e in jet)
