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
    res = sweep.posture_map(nxy=3, nth=2, controllers=("exact", "aicardi"))
    for c, r in res["controllers"].items():
        assert sum(r["counts"].values()) == 18
        assert set(r["outcome"]) <= set(sweep.OUTCOMES)
    # the paper's posture law is singular at the goal heading: somewhere the exact
    # controller trips WMR_E_SINGULAR, the baseline never reports a status
    assert res["controllers"]["exact"]["counts"]["status"] > 0
    assert res["controllers"]["aicardi"]["counts"]["status"] == 0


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
