"""Golden trajectories (tests/golden, tolerance in tests/golden/tolerance.json)."""
import json

from harness import golden


def test_golden_files_present():
    tol = json.loads((golden.GOLDEN_DIR / "tolerance.json").read_text())
    assert tol["horizon_s"] == golden.HORIZON
    for name, ctrl in golden.runs():
        g = golden.load(name, ctrl)
        assert g.shape[0] == int(round(golden.HORIZON / 1e-3 / golden.OUT_EVERY)) + 1
        assert g[-1, 0] == golden.HORIZON


def test_golden_trajectories_match():
    bad = golden.check()
    assert not bad, "\n".join(bad)
