"""The sweep drivers: grid layout, outcome classification, the batch driver's protocol."""
import math

import numpy as np
import pytest

from bench import sweep


def test_default_posture_grid_size_and_no_zero_heading():
    starts = sweep.posture_grid(13, 12)
    assert len(starts) >= 2000
    ths = sorted({s[2] for s in starts})
    assert all(-math.pi < t <= math.pi and t != 0.0 for t in ths)
    xs = sorted({s[0] for s in starts})
    assert xs[0] == -5.0 and xs[-1] == 5.0


def test_posture_map_small_grid():
    res = sweep.posture_map(nxy=3, nth=2, horizon=30.0,
                            variants=("exact, posture mode", "exact raw, |D| < 1e-6", "aicardi"))
    for c, r in res["controllers"].items():
        assert sum(r["counts"].values()) == 18
        assert set(r["outcome"]) <= set(sweep.OUTCOMES)
        assert r["t_end"] == 30.0
    # the former absolute threshold trips WMR_E_SINGULAR near the goal and loses it; the
    # shipped posture mode holds every start of the small grid; the baseline reports no status
    old = res["controllers"]["exact raw, |D| < 1e-6"]
    assert old["runs_with_status"] > 0 and old["status_samples"][2] > 0
    assert old["counts"]["held"] < 18
    assert res["controllers"]["exact, posture mode"]["counts"]["held"] == 18
    assert res["controllers"]["aicardi"]["runs_with_status"] == 0


def test_random_goals_are_seeded_and_never_start_at_the_goal_heading():
    a = sweep.random_starts_and_goals(40, 3)
    assert a == sweep.random_starts_and_goals(40, 3)
    for (x, y, th), (xg, yg, thg) in a:
        assert abs(x - xg) <= 5 and abs(y - yg) <= 5 and abs(xg) <= 20
        assert math.atan2(math.sin(th - thg), math.cos(th - thg)) != 0.0


def test_classify_held_lost_and_diverged():
    def rows(errs):
        return [{"x_e": e, "y_e": 0.0, "theta_e": 0.0} for e in errs]
    ok = {"diverged": False, "worst_status": 0}
    assert sweep.classify(rows([1.0, 0.5, 0.005, 0.012, 0.004]), ok) == ("held", True)
    assert sweep.classify(rows([1.0, 0.005, 0.03, 0.004]), ok) == ("lost", True)
    assert sweep.classify(rows([1.0, 0.005, 0.015]), ok) == ("lost", True)   # ends outside
    assert sweep.classify(rows([1.0, 0.5]), ok) == ("not_reached", False)
    assert sweep.classify(rows([1.0, 0.5]), {"diverged": False, "worst_status": 2}) == \
        ("status", False)
    assert sweep.classify(rows([1.0, 0.005]), {"diverged": True, "worst_status": 0}) == \
        ("diverged", True)


def test_mismatch_factors_are_seeded_and_bounded():
    a = sweep.mismatch_cases(50, 0.2, 7)
    b = sweep.mismatch_cases(50, 0.2, 7)
    assert np.array_equal(a, b) and a.shape == (50, 5)
    assert a.min() >= 0.8 and a.max() <= 1.2


def test_batch_driver_rejects_malformed_case(tmp_path):
    from bench import common
    exe = sweep._build_mismatch_driver(tmp_path)
    with pytest.raises(common.BenchError, match="malformed"):
        sweep.run_batch(exe, ["1 0 1.0 0.001 0 0 nan"], jobs=1)


def test_mismatch_section_renders_every_bound_and_the_robust_rows():
    """Short runs of the driver at two bounds: the report has one row per controller and
    saturation of each, and the robust variant's counts against its projection range."""
    from bench import report
    mm = sweep.mismatch(draws=3, rel=0.2, jobs=1, t_end=2.0, controllers=("exact", "robust"))
    mx = sweep.mismatch(draws=4, rel=0.3, jobs=1, t_end=2.0, controllers=("robust",))
    text = "\n".join(report._mismatch_section({"mismatch": sweep.mismatch_summary(mm),
                                               "mismatch_extra": [sweep.mismatch_summary(mx)]}))
    assert len([ln for ln in text.split("\n") if ln.startswith("| robust |")]) == 4
    assert len([ln for ln in text.split("\n") if ln.startswith("| exact |")]) == 2
    assert "[0.7, 1.3] (+-30 %, 4 draws" in text
    r = mx["configs"]["robust_nosat"]
    fac = np.array(mx["factors"])
    rb = fac[:, 1] / fac[:, 0]          # plant b relative to the controller's
    assert r["b_outside_range"] == int(((rb < 0.5) | (rb > 1.5)).sum())
    assert r["failed_b_outside_range"] + r["failed_b_inside_range"] == 4 - sum(r["success"])
    assert f"of the {r['b_outside_range']} draws whose plant b lies outside" in text
