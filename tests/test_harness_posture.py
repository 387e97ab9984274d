"""The shipped posture mode in closed loop: it parks and stays parked (double and float, for
minutes), at any goal pose, and with the paper's wheel-speed noise under every reading.

Each run goes through the C harness exactly as ``python -m harness run`` does, with the
library's defaults (``wmr_init`` tolerances; the period given for the wheel-speed
estimate, as the harness's posture scenarios do).
"""
import math

import numpy as np
import pytest

from harness import csim
from harness.scenarios import NOISE_POWER, scenario

POS, TH = 0.01, math.radians(1.0)           # reached: 1 cm / 1 deg
HOLD = 0.02                                 # never beyond 2 cm once reached


def _run(tmp_path, name="forward_parking", **kw):
    kw.setdefault("out_every", 100)
    meta = csim.run(scenario(name, "exact", **kw), tmp_path / "run.csv")
    return meta, csim.load_csv(meta["csv"])


def _errors(d):
    return np.hypot(d["x_e"], d["y_e"]), np.abs(d["theta_e"])


def _parked_and_held(meta, d):
    ep, eth = _errors(d)
    assert not meta["diverged"], meta["reason"]
    inside = (ep <= POS) & (eth <= TH)
    assert inside.any(), "never reached 1 cm / 1 deg"
    first = int(np.argmax(inside))
    assert ep[first:].max() <= HOLD, ep[first:].max()
    assert inside[-1] and d["mode"][-1] == 1
    return ep, eth


@pytest.mark.parametrize("precision", ["double", "float"])
def test_forward_parking_parks_and_stays_parked_120s(tmp_path, precision):
    """The float build used to drive the robot 100 m away after parking (42.6 s)."""
    meta, d = _run(tmp_path, precision=precision, t_end=120.0,
                   x0=(1.3, -2.1, 0.9, 0.0, 0.0))
    ep, _ = _parked_and_held(meta, d)
    assert meta["worst_status"] == 0
    assert meta["parked_samples"] > 0.5 * meta["control_samples"]
    assert ep[-1] < 0.01


def test_forward_parking_float_ten_minutes(tmp_path):
    meta, d = _run(tmp_path, precision="float", t_end=600.0, out_every=1000)
    ep, _ = _parked_and_held(meta, d)
    assert ep[-1] < 0.01
    assert np.abs(d["omega_r"][-1]) < 1e-3 and np.abs(d["omega_l"][-1]) < 1e-3   # at rest


@pytest.mark.parametrize("goal", [(0.0, 0.0, math.pi / 2), (2.0, -3.0, math.pi / 2),
                                  (25.0, -30.0, 2.5), (-40.0, 15.0, -1.0), (5.0, 5.0, math.pi)])
@pytest.mark.parametrize("precision", ["double", "float"])
def test_park_at_any_goal(tmp_path, goal, precision):
    """Goals far from the origin and at 90 deg: the state is moved into the goal frame."""
    xg, yg, thg = goal
    x0 = (xg - 4.0 * math.cos(thg) + 1.5 * math.sin(thg),
          yg - 4.0 * math.sin(thg) - 1.5 * math.cos(thg), thg + 0.8, 0.0, 0.0)
    meta, d = _run(tmp_path, goal=goal, x0=x0, t_end=60.0, precision=precision)
    _parked_and_held(meta, d)
    assert d["x_r"][0] == pytest.approx(xg) and d["theta_r"][0] == pytest.approx(thg)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_nearly_aligned_start_beside_the_goal_turns_first_then_parks(tmp_path, precision):
    """A start within 1.2 deg of the goal heading and 2.4 m to its side, where (62) asks
    for |phi2| of about 200 m: with the turn in place (default) it parks and holds for
    300 s; with the turn switched off it is driven off at once."""
    start = (8.706244625139075, 4.048984540413046, -0.9861524032071265, 0.0, 0.0)
    goal = (11.129911422473029, 3.439819762498743, -1.006871685808143)
    meta, d = _run(tmp_path, x0=start, goal=goal, t_end=300.0, precision=precision)
    _parked_and_held(meta, d)
    assert d["mode"][1] == 2                       # the turn in place ran first
    assert np.hypot(d["x_e"], d["y_e"]).max() < 10.0
    from harness import pysim
    park = [pysim.header_constant(f"WMR_PARK_DEFAULT_{k}") for k in pysim.PARK_KEYS]
    park[8] = 1e30                                  # phi2_turn: never turn
    meta, d = _run(tmp_path, x0=start, goal=goal, t_end=300.0, precision=precision,
                   park=tuple(park))
    assert meta["diverged"]


# the five readings of the paper's noise "signal power" (docs/results.md)
READINGS = {"power/1ms": {}, "power/10ms": {"noise_dt": 0.01},
            "power/100ms": {"noise_dt": 0.1},
            "variance=power": {"noise_power": tuple(p * 1e-3 for p in
                                                    NOISE_POWER["parallel_parking"])},
            "none": {"noise_power": (0.0, 0.0)}}


@pytest.mark.parametrize("reading", list(READINGS))
@pytest.mark.parametrize("precision", ["double", "float"])
def test_parallel_parking_with_noise_every_reading(tmp_path, reading, precision):
    meta, d = _run(tmp_path, "parallel_parking", t_end=60.0, precision=precision,
                   **READINGS[reading])
    assert not meta["diverged"], (reading, meta["reason"])
    ep, eth = _errors(d)
    assert ep[-1] <= 0.02 and eth[-1] <= math.radians(2.0), (ep[-1], eth[-1])
    if reading != "none":
        assert np.abs(d["omega_r_meas"] - d["omega_r"]).max() > 0.05   # the noise was on


def test_raw_law_with_measured_noisy_speeds_still_diverges(tmp_path):
    """What the posture mode's speed estimate fixes: the raw law on the noisy readings."""
    meta, _ = _run(tmp_path, "parallel_parking", t_end=10.0, posture_mode="raw",
                   speed_estimate="measured")
    assert meta["diverged"]
