"""Random valid inputs for the generated functions and the error metric of the round trips.

Used by the tests (SymPy vs CasADi vs C) and by :mod:`codegen.mcu` (golden vectors), so
both draw from the same documented domain.

Domain (uniform unless noted; every entry is drawn by its port and entry name):

* state: x0, y0 in [-2, 2] m; theta in [-pi, pi]; omega_r, omega_l in [-10, 10] rad/s;
* reference jet: x_r, y_r in [-2, 2] m, their derivatives in [-1, 1]; theta_r in [-pi, pi],
  (with a state: theta_r = theta + a heading error uniform in (-pi, pi)),
  theta_r' in [-5, 5] rad/s, theta_r'', theta_r''' in [-1, 1];
* parameters: r in [0.02, 0.1] m, L in [0.1, 0.3] m, m in [1, 10] kg, I in [0.5, 5] kg m^2,
  d in [-0.1, 0.1] m (both signs: centre of mass behind and ahead of the axle);
* gains: k1..k5 log-uniform in [0.5, 60] (Table 2 spans 2.5 .. 60);
* torques in [-5, 5] N m; normal coordinates eta, xi3 in [-2, 2], xi1 in [-pi, pi],
  xi2 in [-5, 5], xi4 in [-2, 2];
* robust variant (extension): c1, c2, gamma_b in [0, 2], l_o in [1, 20]; chi1, chi2 in
  [-1, 1], theta_hat in [-pi, pi], b_hat in [0.1, 1]; tau_max in [0.5, 200] N m, h in
  [1e-4, 1e-2] s, chi bounds in [0.5, 5], b_lo in [0.05, 0.3], b_hi in [0.6, 1.5];
* reference generators: t in [0, 200] s, A in [0.5, 2] m, w in [0.01, 0.2] rad/s,
  theta_r0 in [-pi, pi], theta_r_rate in [-5, 5] rad/s;
* goal pose: x_g, y_g in [-5, 5] m, theta_g in [-pi, pi]; terminal mode: pos_in, th_in in
  [0, 0.01], pos_out, th_out in [0.02, 0.05], w_in in [0, 1] rad/s, k_d in [0.1, 2],
  k_p in [0, 3], phi2_park in [0.01, 1], phi2_turn in [1, 100], th_turn in [0.1, 1.5];
* previous pose: x_p, y_p in [-2, 2] m, theta_p in [-pi, pi]; period dt in [1e-4, 1e-2] s.

For a function with a singular denominator (the controllers) points with
``|D| < d_floor`` (:data:`D_FLOOR` by default) or ``|phi2| > PHI2_CEIL`` are redrawn.
"""
from __future__ import annotations

import functools
import math

import numpy as np

#: Default lower bound of |D| for "valid" controller samples [rad/s].
D_FLOOR = 0.05
#: Upper bound of |phi2| = |N / D| for "valid" controller samples [m] (well inside the
#: controllers' WMR_PHI2_MAX = 1e3 m).
PHI2_CEIL = 100.0

_RANGES = {
    ("x", "x0"): (-2, 2), ("x", "y0"): (-2, 2), ("x", "theta"): (-math.pi, math.pi),
    ("x", "omega_r"): (-10, 10), ("x", "omega_l"): (-10, 10),
    ("ref", "x_r"): (-2, 2), ("ref", "x_r_d"): (-1, 1), ("ref", "x_r_dd"): (-1, 1),
    ("ref", "y_r"): (-2, 2), ("ref", "y_r_d"): (-1, 1), ("ref", "y_r_dd"): (-1, 1),
    ("ref", "theta_r"): (-math.pi, math.pi), ("ref", "theta_r_d"): (-5, 5),
    ("ref", "theta_r_dd"): (-1, 1), ("ref", "theta_r_ddd"): (-1, 1),
    ("p", "r"): (0.02, 0.1), ("p", "L"): (0.1, 0.3), ("p", "m"): (1, 10),
    ("p", "I"): (0.5, 5), ("p", "d"): (-0.1, 0.1),
    ("tau", "tau_r"): (-5, 5), ("tau", "tau_l"): (-5, 5),
    ("z", "eta"): (-2, 2), ("z", "xi1"): (-math.pi, math.pi), ("z", "xi2"): (-5, 5),
    ("z", "xi3"): (-2, 2), ("z", "xi4"): (-2, 2),
    ("t", "t"): (0, 200),
    ("rp", "A"): (0.5, 2), ("rp", "w"): (0.01, 0.2), ("rp", "theta_r0"): (-math.pi, math.pi),
    ("rp", "theta_r_rate"): (-5, 5),
    ("goal", "x_g"): (-5, 5), ("goal", "y_g"): (-5, 5), ("goal", "theta_g"): (-math.pi, math.pi),
    ("park", "pos_in"): (0, 0.01), ("park", "pos_out"): (0.02, 0.05),
    ("park", "th_in"): (0, 0.01), ("park", "th_out"): (0.02, 0.05),
    ("park", "w_in"): (0, 1), ("park", "k_d"): (0.1, 2), ("park", "k_p"): (0, 3),
    ("park", "phi2_park"): (0.01, 1),
    ("park", "phi2_turn"): (1, 100), ("park", "th_turn"): (0.1, 1.5),
    ("pose_prev", "x_p"): (-2, 2), ("pose_prev", "y_p"): (-2, 2),
    ("pose_prev", "theta_p"): (-math.pi, math.pi), ("dt", "dt"): (1e-4, 1e-2),
    # robust variant (extension): integral/adaptation gains, controller state, limits
    ("g", "c1"): (0, 2), ("g", "c2"): (0, 2), ("g", "l_o"): (1, 20), ("g", "gamma_b"): (0, 2),
    ("cs", "chi1"): (-1, 1), ("cs", "chi2"): (-1, 1), ("cs", "theta_hat"): (-math.pi, math.pi),
    ("cs", "b_hat"): (0.1, 1.0),
    ("lim", "tau_max"): (0.5, 200), ("lim", "h"): (1e-4, 1e-2), ("lim", "chi1_max"): (0.5, 5),
    ("lim", "chi2_max"): (0.5, 5), ("lim", "b_lo"): (0.05, 0.3), ("lim", "b_hi"): (0.6, 1.5),
    # tracking mode (extension): its gains and the lateral integral
    ("kt", "k_x"): (0.5, 10), ("kt", "k_theta"): (0.2, 8), ("kt", "k_y"): (1, 60),
    ("kt", "l_y"): (0.02, 1), ("kt", "k_iy"): (0, 5), ("kt", "k_v"): (2, 50),
    ("kt", "k_i"): (0, 100), ("kt", "l_f"): (5, 100), ("kt", "l_w"): (1, 100),
    ("chi", "chi_y"): (-0.2, 0.2),
    # the posture mode's planned approach (extension)
    ("pose", "x_s"): (-2, 2), ("pose", "y_s"): (-2, 2), ("pose", "theta_s"): (-math.pi, math.pi),
    ("lim", "v_max"): (0.1, 2), ("lim", "omega_max"): (0.5, 6), ("lim", "a_max"): (0.1, 3),
    ("lim", "alpha_max"): (0.05, 5), ("dir", "dir"): (-1, 1),
    ("plan", "x_s"): (-2, 2), ("plan", "y_s"): (-2, 2), ("plan", "theta_s"): (-math.pi, math.pi),
    ("plan", "dtheta1"): (-math.pi, math.pi), ("plan", "dist"): (-3, 3),
    ("plan", "dtheta2"): (-math.pi, math.pi), ("plan", "T1"): (1, 10), ("plan", "T2"): (1, 10),
    ("plan", "T3"): (1, 10),
}
_RANGES.update({("xg", n): _RANGES[("x", n)]
                for n in ("x0", "y0", "theta", "omega_r", "omega_l")})   # state in the goal frame
_LOG_RANGES = {("k", f"k{i}"): (0.5, 60) for i in range(1, 6)}


def _draw(rng, port, n):
    cols = []
    for name in port.names:
        key = (port.name, name)
        if key in _LOG_RANGES:
            lo, hi = _LOG_RANGES[key]
            cols.append(np.exp(rng.uniform(math.log(lo), math.log(hi), n)))
        elif key in _RANGES:
            lo, hi = _RANGES[key]
            cols.append(rng.uniform(lo, hi, n))
        else:
            raise KeyError(f"no sampling range for {key}")
    return np.column_stack(cols)


@functools.lru_cache(maxsize=None)
def _den_function(spec):
    from .registry import cfunction
    return cfunction(spec).den


def denominator(spec, inputs, numerator=False):
    """D = theta_r' - k1 (theta - theta_r) for each row of the controller's inputs.

    Evaluated from the model's own expressions (the first two entries of the denominator
    kernel: the ``singular_denominator`` output and the ``singular_numerator``), via
    CasADi, so nothing is retyped here.  With ``numerator``, returns ``(D, N)`` where
    phi2 = -N / D (43).
    """
    fm = _den_function(spec).map(inputs[0].shape[0])
    out = np.asarray(fm(*[a.T for a in inputs]))
    return (out[0].ravel(), out[1].ravel()) if numerator else out[0].ravel()


def _draw_all(rng, spec, n):
    """One draw of every input port; with a state x and a reference jet ref (the tracking
    laws), theta_r = theta + a heading error uniform in (-pi, pi): the representation the
    step functions use (records P4, P5 of the derivation), so the draws cover every heading
    and every heading error."""
    ins = [_draw(rng, p, n) for p in spec.inputs]
    names = [p.name for p in spec.inputs]
    if "x" in names and "ref" in names:
        from derive.symbols import REF, STATE, theta, thr
        x, ref = ins[names.index("x")], ins[names.index("ref")]
        ref[:, REF.index(thr)] = x[:, STATE.index(theta)] + rng.uniform(-math.pi, math.pi, n)
    return ins


def sample_inputs(spec, n, seed, d_floor=D_FLOOR):
    """``n`` random valid input rows for ``spec``, one ``(n, size)`` array per input port.

    Parameters
    ----------
    spec : derive.model.FunctionSpec
    n : int
    seed : int
        Seed of :func:`numpy.random.default_rng` (deterministic).
    d_floor : float
        For guarded functions, the lower bound of ``|D|`` (rows below are redrawn).
    """
    rng = np.random.default_rng(seed)
    ins = _draw_all(rng, spec, n)
    if spec.singular_denominator is None:
        return ins
    for _ in range(100):
        D, N = denominator(spec, ins, numerator=True)
        bad = (np.abs(D) < d_floor) | (np.abs(N) > PHI2_CEIL * np.abs(D))
        if not bad.any():
            return ins
        fresh = _draw_all(rng, spec, int(bad.sum()))
        for a, b in zip(ins, fresh):
            a[bad] = b
    raise RuntimeError("could not draw points away from the singular denominator")


def rel_error(got, want):
    """Norm-wise relative error per row: max_i |got_i - want_i| / max(max_i |want_i|, 1e-300).

    Parameters
    ----------
    got, want : ndarray, shape (n, size)

    Returns
    -------
    ndarray, shape (n,)
    """
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    scale = np.maximum(np.max(np.abs(want), axis=1), 1e-300)
    return np.max(np.abs(got - want), axis=1) / scale


def casadi_eval(fun, inputs):
    """Evaluate a :class:`casadi.Function` on rows; returns one ``(n, size)`` array per output."""
    n = inputs[0].shape[0]
    out = fun.map(n)(*[a.T for a in inputs])
    if not isinstance(out, (list, tuple)):
        out = [out]
    return [np.asarray(o).T for o in out]


@functools.lru_cache(maxsize=None)
def _sympy_functions(spec):
    """One :func:`derive.symbols.lambdify` callable per output port of ``spec`` (built once)."""
    from derive.symbols import lambdify
    syms = [s for p in spec.inputs for s in p.entries]
    return tuple(lambdify(syms, list(port.entries), modules="numpy", dummify=True, cse=True)
                 for port in spec.outputs)


def sympy_eval(spec, inputs):
    """Evaluate the SymPy outputs of ``spec`` on rows (the reference for the round trips).

    Uses :func:`sympy.lambdify` with ``modules="numpy"``, ``dummify=True`` (the inertia is
    the SymPy symbol named ``I``, which must not become the imaginary unit) and ``cse=True``:
    SymPy's own common-subexpression elimination (:func:`sympy.cse`, independent of the
    CasADi CSE the C is generated from) keeps the printed code linear in the size of the
    expression graph.  Without it, the tree of the robust variant's torque prints and
    compiles for minutes.  The callables are cached per function.

    Notes
    -----
    For each output port, ``y_j = f_j(u)`` with ``f_j`` the SymPy expression of the model,
    evaluated in IEEE double; the CSE'd and the plain evaluation agree to a few ulp
    (max relative difference below 1e-14 on 1000 random points of every other function).

    Returns
    -------
    list of ndarray, shape (n, size)
        One array per output port.
    """
    cols = [a[:, i] for a in inputs for i in range(a.shape[1])]
    n = inputs[0].shape[0]
    out = []
    for f in _sympy_functions(spec):
        vals = f(*cols)
        out.append(np.column_stack([np.broadcast_to(np.asarray(v, dtype=float), (n,))
                                    for v in vals]))
    return out
