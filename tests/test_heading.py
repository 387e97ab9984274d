"""A heading in any representation: the paper and exact entry points give the same torques
for theta + 2 pi n and theta_r + 2 pi m (records P4, P5 of the derivation: the laws depend on
the heading only through theta - theta_r and sin, cos of theta; the steps take theta_r
nearest theta), and a closed loop whose heading sensor wraps to (-pi, pi] runs as a
continuous one.  The robust variant (record P6) is invariant under a shift of both."""
import math

import numpy as np
import pytest

from codegen import clib, sampling
from codegen.mcu import FLOAT_TOL
from derive.symbols import REF, STATE, theta, thr
from harness import csim
from harness.scenarios import parse_assignments

from _codegen_common import model

TH, THR = STATE.index(theta), REF.index(thr)
SHIFTS = [(n, m) for n in (-3, -1, 0, 2) for m in (-2, 0, 1, 5)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return clib.WMRLib(clib.build_shared(tmp_path_factory.mktemp("hlib")), model().functions)


@pytest.mark.parametrize("name", ["ctrl_exact", "ctrl_paper", "ctrl_robust"])
@pytest.mark.parametrize("real", ["double", "float"])
def test_torques_do_not_depend_on_the_heading_representation(lib, name, real):
    """paper, exact: any n, m; robust: n = m (it needs a continuous heading)."""
    spec = model().function(name)
    ports = [p.name for p in spec.inputs]
    ins = sampling.sample_inputs(spec, 200, seed=31)
    if real == "float":
        ins = [a.astype(np.float32).astype(np.float64) for a in ins]
    st0, out0 = lib.call(name, ins, real)
    assert (st0 == 0).all()
    worst = 0.0
    for n, m in SHIFTS:
        if name == "ctrl_robust":
            m = n
        sh = [a.copy() for a in ins]
        sh[ports.index("x")][:, TH] += 2 * math.pi * n
        sh[ports.index("ref")][:, THR] += 2 * math.pi * m
        st, out = lib.call(name, sh, real)
        assert (st == 0).all(), (n, m)
        worst = max(worst, sampling.rel_error(out[0], out0[0]).max())
    # double: round-off of the shifted angles; float: theta + 2 pi n rounded to float
    assert worst <= (1e-9 if real == "double" else 10 * FLOAT_TOL), worst


@pytest.mark.parametrize("controller", ["exact", "paper"])
def test_a_wrapped_heading_sensor_tracks_like_a_continuous_one(tmp_path, controller):
    """The Sec. 6 circle for 60 s (theta_r = 5 t reaches 300 rad): the controller seeing
    theta wrapped to (-pi, pi] follows the same trajectory as with the continuous heading."""
    runs = {}
    for h in ("continuous", "wrapped"):
        sc = parse_assignments(["scenario=circle", f"controller={controller}", "t_end=60",
                                f"heading={h}"])
        meta = csim.run(sc, tmp_path / f"{h}.csv")
        assert not meta["diverged"] and meta["worst_status"] == 0
        runs[h] = csim.load_csv(tmp_path / f"{h}.csv")
    a, b = runs["continuous"], runs["wrapped"]
    assert np.abs(b["theta_meas"]).max() <= math.pi < a["theta"].max()
    dev = np.hypot(a["x0"] - b["x0"], a["y0"] - b["y0"]).max()
    assert dev < 1e-8, dev
    assert np.hypot(b["x_e"][-1], b["y_e"][-1]) < 0.02
