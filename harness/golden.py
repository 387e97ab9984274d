"""Golden trajectories: the first seconds of every scenario x controller, checked in tests.

``tests/golden/<scenario>_<controller>.csv`` hold t, the state, the torques and the status
every 25 ms over :data:`HORIZON` s (double precision), and ``tests/golden/tolerance.json``
the tolerance they are checked with.  They change only through
``python -m harness golden --regenerate`` (after a deliberate change of the model, the
generated C or the simulator); ``make test`` checks them.
"""
from __future__ import annotations

import json
import tempfile
import pathlib

import numpy as np

from . import csim
from .scenarios import BASELINE, SCENARIOS, scenario

GOLDEN_DIR = csim.ROOT / "tests" / "golden"
HORIZON = 2.5          # s
OUT_EVERY = 25         # control samples per row (25 ms)
COLUMNS = ("t", "x0", "y0", "theta", "omega_r", "omega_l", "tau_r", "tau_l", "status")
STATE_COLS = ("x0", "y0", "theta", "omega_r", "omega_l")
TOLERANCE = {
    "horizon_s": HORIZON,
    "out_every": OUT_EVERY,
    "state_atol": 1e-8, "state_rtol": 1e-8,
    "tau_atol": 1e-6, "tau_rtol": 1e-8,
    "status": "exact",
    "note": ("|actual - golden| <= atol + rtol |golden| per entry; states in m, rad, rad/s; "
             "torques in N m. The C is built with -ffp-contract=off, so the runs are "
             "reproducible to rounding across compilers; the tolerance leaves room for libm "
             "differences amplified over the horizon."),
}


def runs():
    """(scenario, controller) pairs with a golden file."""
    return [(n, c) for n in SCENARIOS for c in ("paper", "exact", BASELINE[n])]


def _simulate(name, ctrl, tmp):
    sc = scenario(name, ctrl, t_end=HORIZON, out_every=OUT_EVERY)
    meta = csim.run(sc, pathlib.Path(tmp) / f"{name}_{ctrl}.csv")
    data = csim.load_csv(meta["csv"])
    return np.column_stack([data[c] for c in COLUMNS])


def regenerate():
    """Rewrite every golden CSV and the tolerance file."""
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, ctrl in runs():
            arr = _simulate(name, ctrl, tmp)
            lines = [",".join(COLUMNS)]
            for row in arr:
                lines.append(",".join(repr(float(v)) if c != "status" else str(int(v))
                                      for c, v in zip(COLUMNS, row)))
            (GOLDEN_DIR / f"{name}_{ctrl}.csv").write_text("\n".join(lines) + "\n")
    (GOLDEN_DIR / "tolerance.json").write_text(json.dumps(TOLERANCE, indent=2) + "\n")


def load(name, ctrl):
    """A golden file as an array with :data:`COLUMNS`."""
    return np.loadtxt(GOLDEN_DIR / f"{name}_{ctrl}.csv", delimiter=",", skiprows=1, ndmin=2)


def check():
    """Compare fresh runs with the goldens; return a list of mismatch descriptions."""
    tol = json.loads((GOLDEN_DIR / "tolerance.json").read_text())
    bad = []
    idx = {c: i for i, c in enumerate(COLUMNS)}
    with tempfile.TemporaryDirectory() as tmp:
        for name, ctrl in runs():
            path = GOLDEN_DIR / f"{name}_{ctrl}.csv"
            if not path.is_file():
                bad.append(f"{path.name}: missing (python -m harness golden --regenerate)")
                continue
            gold = load(name, ctrl)
            new = _simulate(name, ctrl, tmp)
            if new.shape != gold.shape:
                bad.append(f"{path.name}: shape {new.shape} != golden {gold.shape}")
                continue
            for cols, a, r in ((STATE_COLS, tol["state_atol"], tol["state_rtol"]),
                               (("tau_r", "tau_l"), tol["tau_atol"], tol["tau_rtol"])):
                for c in cols:
                    g, v = gold[:, idx[c]], new[:, idx[c]]
                    err = np.abs(v - g) - (a + r * np.abs(g))
                    if not np.all(err <= 0):
                        i = int(np.argmax(err))
                        bad.append(f"{path.name}: {c} at t={gold[i, 0]:.3f} s: {v[i]!r} vs golden "
                                   f"{g[i]!r}")
            if not np.array_equal(gold[:, idx["status"]], new[:, idx["status"]]):
                bad.append(f"{path.name}: status sequence differs")
            if not np.array_equal(gold[:, 0], new[:, 0]):
                bad.append(f"{path.name}: time grid differs")
    return bad
