"""The C closed loop equals an independent Python closed loop (same RK4, same step)."""
import numpy as np
import pytest

from harness import csim, pysim
from harness.scenarios import BASELINE, SCENARIOS, scenario

TOL = 1e-9
CASES = [(n, c) for n in SCENARIOS for c in ("paper", "exact", BASELINE[n])]


def _compare(sc, tmp_path):
    meta = csim.run(sc, tmp_path / "run.csv")
    d = csim.load_csv(meta["csv"])
    py = pysim.simulate(sc)
    xc = np.column_stack([d[k] for k in ("x0", "y0", "theta", "omega_r", "omega_l")])
    tc = np.column_stack([d["tau_r"], d["tau_l"]])
    assert xc.shape == py["x"].shape, "C and Python wrote different rows"
    np.testing.assert_array_equal(d["t"], py["t"])
    np.testing.assert_array_equal(d["status"].astype(int), py["status"])
    assert np.abs(xc - py["x"]).max() <= TOL
    # torques scale with the state (up to ~1e2 N m at t = 0): relative part as for the goldens
    assert np.all(np.abs(tc - py["tau"]) <= TOL * (1.0 + np.abs(py["tau"])))
    return d


@pytest.mark.parametrize("name,ctrl", CASES)
def test_c_equals_python(name, ctrl, tmp_path):
    d = _compare(scenario(name, ctrl, t_end=2.0), tmp_path)
    assert np.all(np.isfinite(d["x0"]))


def test_c_equals_python_multirate_saturated(tmp_path):
    """dt != dt_ctrl, saturation on, noise on: ZOH, clipping and the noise stream agree."""
    sc = scenario("lemniscate", "exact", t_end=1.0, dt=5e-4, dt_ctrl=2e-3, tau_max=20.0,
                  noise_dt=4e-3, out_every=3)
    d = _compare(sc, tmp_path)
    assert np.abs(np.concatenate([d["tau_r"], d["tau_l"]])).max() <= 20.0
    assert d["tau_abs_max_win"].max() == pytest.approx(20.0)   # the saturation was active


def test_noise_changes_the_run(tmp_path):
    """The noise actually reaches the controller (guards against a silently disabled noise)."""
    a = csim.load_csv(csim.run(scenario("lemniscate", "exact", t_end=0.5), tmp_path / "a.csv")["csv"])
    b = csim.load_csv(csim.run(scenario("lemniscate", "exact", t_end=0.5, noise_power=(0.0, 0.0)),
                               tmp_path / "b.csv")["csv"])
    assert np.abs(a["omega_r_meas"] - a["omega_r"]).max() > 1.0
    np.testing.assert_array_equal(b["omega_r_meas"], b["omega_r"])
    assert np.abs(a["x0"] - b["x0"]).max() > 0
