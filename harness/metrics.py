"""Metrics of one run, computed from its CSV (SI units: m, rad, s, N m).

Definitions
-----------
rmse_x, rmse_y, rmse_theta
    Root mean square over the CSV rows (uniform 10 ms grid, t = 0 included) of x_e, y_e,
    theta_e; theta_e is wrapped to (-pi, pi].  For posture the reference is the origin.
max_position_error, final_position_error
    max and last value of sqrt(x_e^2 + y_e^2).
settling_time_2cm
    The first row time after which the position error stays <= 0.02 m to the end of the
    run (``None`` if it is above 0.02 m at the end, or the run diverged).
first_time_2cm
    The first time the position error is <= 0.02 m (``None`` if never).
peak_abs_tau
    max |tau_r|, |tau_l| over *all* control samples (the CSV carries the max over the
    samples since the previous row).
tau_sq_integral
    integral over the run of tau_r^2 + tau_l^2 (exact for the zero-order hold; the CSV
    carries the running integral).
final_theta_error
    last value of |theta_e|.
tail_mean_error, tail_max_error
    mean and max of the position error over the rows with t >= t_end - TAIL_WINDOW (the
    last 10 s of the horizon; ``None`` if the run diverged).
worst_status
    the largest controller status code seen at any control sample (0 = WMR_OK,
    2 = WMR_E_SINGULAR, 3 = WMR_E_NONFINITE_OUTPUT; torque set to 0).
singular_fraction, nonzero_status_fraction
    share of the control samples with status 2, and with any non-zero status.
diverged
    the simulator stopped at a non-finite state or beyond the bounds of
    :mod:`harness.scenarios` (``|x0|, |y0|`` > 100 m, wheel speed > 1e4 rad/s).
"""
from __future__ import annotations

import math

import numpy as np

SETTLE_BAND = 0.02   # m
TAIL_WINDOW = 10.0   # s

METRICS = ("rmse_x", "rmse_y", "rmse_theta", "max_position_error", "final_position_error",
           "settling_time_2cm", "peak_abs_tau", "tau_sq_integral", "worst_status", "diverged")


def _f(v):
    v = float(v)
    return v if math.isfinite(v) else None


def compute(data, meta):
    """Metrics of one run.

    Parameters
    ----------
    data : dict of numpy arrays
        :func:`harness.csim.load_csv` output.
    meta : dict
        The simulator's meta data.

    Returns
    -------
    dict
        :data:`METRICS` plus ``first_time_2cm``, ``t_end``, ``t_stop``, ``singular_fraction``,
        ``nonzero_status_fraction``, ``final_theta_error``.
    """
    t = data["t"]
    ex, ey, eth = data["x_e"], data["y_e"], data["theta_e"]
    ep = np.hypot(ex, ey)
    diverged = bool(meta["diverged"])
    inside = ep <= SETTLE_BAND
    settle = None
    if not diverged and inside[-1]:
        out_idx = np.nonzero(~inside)[0]
        settle = 0.0 if out_idx.size == 0 else float(t[out_idx[-1] + 1])
    first = float(t[np.argmax(inside)]) if inside.any() else None
    tail = t >= float(meta["t_end"]) - TAIL_WINDOW - 1e-9
    counts = meta["status_counts"]
    return {
        "rmse_x": _f(np.sqrt(np.mean(ex**2))),
        "rmse_y": _f(np.sqrt(np.mean(ey**2))),
        "rmse_theta": _f(np.sqrt(np.mean(eth**2))),
        "max_position_error": _f(ep.max()),
        "final_position_error": _f(ep[-1]),
        "settling_time_2cm": settle,
        "peak_abs_tau": _f(data["tau_abs_max_win"].max()),
        "tau_sq_integral": _f(data["tau_sq_int"][-1]),
        "worst_status": int(meta["worst_status"]),
        "diverged": diverged,
        "first_time_2cm": first,
        "t_end": float(meta["t_end"]),
        "t_stop": float(meta["t_stop"]),
        "singular_fraction": float(counts[2]) / max(1, sum(counts)),
        "nonzero_status_fraction": float(sum(counts) - counts[0]) / max(1, sum(counts)),
        "final_theta_error": _f(abs(eth[-1])),
        "tail_mean_error": None if diverged or not tail.any() else _f(ep[tail].mean()),
        "tail_max_error": None if diverged or not tail.any() else _f(ep[tail].max()),
        "forced": bool(meta["forced"]),
    }
