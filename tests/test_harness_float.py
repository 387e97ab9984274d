"""The float controller in the loop stays within the documented tolerance of the double one.

Tolerance (docs/results.md): position 1e-4 m and heading 1e-4 rad, for tracking over the
run and for the exact posture controller while it is at WMR_OK.
"""
import math

import numpy as np
import pytest

from harness import csim
from harness.scenarios import scenario
from harness.sim import float_deviation

POS_TOL = 1e-4
THETA_TOL = 1e-4


def _pair(name, ctrl, t_end, tmp_path, **kw):
    d = csim.load_csv(csim.run(scenario(name, ctrl, t_end=t_end, **kw), tmp_path / "d.csv")["csv"])
    f = csim.load_csv(csim.run(scenario(name, ctrl, t_end=t_end, precision="float", **kw),
                               tmp_path / "f.csv")["csv"])
    return d, f


@pytest.mark.parametrize("name", ["circle", "lemniscate"])
@pytest.mark.parametrize("ctrl,kw", [("paper", {}), ("exact", {}), ("robust", {}),
                                     ("robust", {"tau_max": 1.5})])
def test_float_tracking(name, ctrl, kw, tmp_path):
    d, f = _pair(name, ctrl, 10.0, tmp_path, **kw)
    dev = float_deviation(d, f)
    assert dev["compared_until"] == pytest.approx(10.0)
    assert dev["position"] <= POS_TOL
    assert dev["theta"] <= THETA_TOL
    assert dev["position"] > 0, "float run identical to double: float build not used?"


@pytest.mark.parametrize("name", ["forward_parking", "parallel_parking"])
def test_float_posture_exact(name, tmp_path):
    kw = {}
    if name == "parallel_parking":
        # theta(0) = 180 deg is a tie: (float)pi > pi, so the float build sees -pi in the
        # goal frame and turns the other way (a mirror image, equally parked); compare from
        # 179 deg instead
        x0 = list(scenario(name, "exact").x0)
        x0[2] = math.radians(179.0)
        kw["x0"] = tuple(x0)
    d, f = _pair(name, "exact", 3.0, tmp_path, **kw)
    dev = float_deviation(d, f)
    assert dev["compared_until"] > 2.0
    assert dev["position"] <= POS_TOL
    assert dev["theta"] <= THETA_TOL
