"""Metrics on hand-made data, and the structure of summary.json from a short make-sim."""
import json

import numpy as np
import pytest

from harness import csim, metrics, sim
from harness.scenarios import BASELINE, SCENARIOS


def _data(ex, ey, eth, tau_win=None, tau_int=None):
    n = len(ex)
    t = np.arange(n) * 0.01
    return {"t": t, "x_e": np.asarray(ex, float), "y_e": np.asarray(ey, float),
            "theta_e": np.asarray(eth, float),
            "tau_abs_max_win": np.asarray(tau_win if tau_win is not None else np.zeros(n)),
            "tau_sq_int": np.asarray(tau_int if tau_int is not None else np.zeros(n))}


META = {"diverged": False, "worst_status": 0, "status_counts": [5, 0, 0, 0, 0, 0],
        "t_end": 0.04, "t_stop": 0.04, "forced": False}


def test_rmse_and_errors():
    m = metrics.compute(_data([3, 0, 0, 0, 4], [4, 0, 0, 0, 0], [1, -1, 1, -1, 1]), META)
    assert m["rmse_x"] == pytest.approx(np.sqrt(25 / 5))
    assert m["rmse_y"] == pytest.approx(np.sqrt(16 / 5))
    assert m["rmse_theta"] == pytest.approx(1.0)
    assert m["max_position_error"] == pytest.approx(5.0)
    assert m["final_position_error"] == pytest.approx(4.0)
    assert m["settling_time_2cm"] is None          # outside the band at the end
    assert m["first_time_2cm"] == pytest.approx(0.01)


def test_settling_time():
    ex = [0.5, 0.01, 0.03, 0.015, 0.0, 0.0]
    m = metrics.compute(_data(ex, [0] * 6, [0] * 6), {**META, "status_counts": [6, 0, 0, 0, 0, 0]})
    assert m["settling_time_2cm"] == pytest.approx(0.03)    # after the 0.03 excursion at t=0.02
    m = metrics.compute(_data(ex, [0] * 6, [0] * 6), {**META, "diverged": True})
    assert m["settling_time_2cm"] is None and m["diverged"] is True


def test_torque_metrics_use_the_windows():
    m = metrics.compute(_data([0] * 3, [0] * 3, [0] * 3, tau_win=[1, 7, 2], tau_int=[0, 3, 5]),
                        {**META, "worst_status": 2, "status_counts": [1, 0, 2, 0, 0, 0]})
    assert m["peak_abs_tau"] == 7 and m["tau_sq_integral"] == 5 and m["worst_status"] == 2
    assert m["singular_fraction"] == pytest.approx(2 / 3)


def test_summary_structure(tmp_path):
    summary = sim.main(out=tmp_path, horizon=0.5)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    assert list(on_disk) == list(SCENARIOS)
    for name in SCENARIOS:
        assert list(on_disk[name]) == sim.labels(name)
        assert {"paper", "exact", BASELINE[name]} <= set(on_disk[name])
        for ctrl, m in on_disk[name].items():
            for k in metrics.METRICS:
                assert k in m, (name, ctrl, k)
            assert isinstance(m["diverged"], bool) and isinstance(m["worst_status"], int)
            assert m["peak_abs_tau"] > 0
    fc = json.loads((tmp_path / "float_check.json").read_text())
    assert set(fc) == set(SCENARIOS)


def test_load_csv_reads_what_numpy_loadtxt_reads(tmp_path):
    """The simulator's CSV loader gives the values numpy.loadtxt gives, bit for bit:
    17-digit numbers, subnormals, signed zeros, infinities and NaN."""
    rng = np.random.default_rng(3)
    vals = np.concatenate([rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, 200),
                           [0.0, -0.0, 5e-324, -2.2250738585072014e-308, np.inf, -np.inf,
                            np.nan, 1.0, 0.1, 1 / 3]])
    rows = vals[: len(vals) // 3 * 3].reshape(-1, 3)
    path = tmp_path / "run.csv"
    with open(path, "w") as fh:
        fh.write("t,a,b\n")
        for r in rows:
            fh.write(",".join(f"{v:.17g}" for v in r) + "\n")
    got = csim.load_csv(path)
    want = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert list(got) == ["t", "a", "b"]
    for i, name in enumerate(got):
        np.testing.assert_array_equal(got[name], want[:, i])
        assert (np.signbit(got[name]) == np.signbit(want[:, i])).all()
        assert got[name].dtype == np.float64
