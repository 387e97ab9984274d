"""MuJoCo in the one closed loop: with contact that cannot slip it agrees with the derived
plant (open loop and closed loop), a run that slips is reported as slipping, the actuators
and sensors act as a robot's do, and bad keys are refused before anything runs."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from harness import csim
from harness.scenarios import InvalidScenario, parse_assignments, scenario

OPEN = {"paper": "0.05,0.05,2,0.02,0.05,1.3", "burger": "0.002,0.002,2,0.0008,0.002,1.3"}


def _run(tmp_path, name, *keys, base="circle", controller="exact"):
    sc = parse_assignments([f"scenario={base}", f"controller={controller}", *keys])
    out = tmp_path / f"{name}.csv"
    meta = csim.run(sc, out)
    return csim.load_csv(out), meta


def _pos_err(a, b):
    n = min(len(a["t"]), len(b["t"]))
    assert np.array_equal(a["t"][:n], b["t"][:n])
    return float(np.max(np.hypot(a["x0"][:n] - b["x0"][:n], a["y0"][:n] - b["y0"][:n])))


@pytest.mark.parametrize("robot", ["paper", "burger"])
def test_open_loop_ideal_contact_agrees_with_the_derived_plant(tmp_path, robot):
    """Bounded torques (well inside traction) for 2 s: MuJoCo with contact that cannot slip
    and the derived plant with the wheels' and rotors' axle inertia stay within 1 mm."""
    common = ("t_end=2", "out_every=1", f"open_tau={OPEN[robot]}", f"robot={robot}", "motor=off")
    der, _ = _run(tmp_path, "der", "plant=derived", *common, controller="open")
    mj, meta = _run(tmp_path, "mj", "plant=mujoco", "contact=ideal", *common, controller="open")
    travelled = math.hypot(der["x0"][-1] - der["x0"][0], der["y0"][-1] - der["y0"][0])
    assert travelled > 0.05                      # it really moved
    assert _pos_err(der, mj) < 1e-3
    assert meta["peak_slip"] < 0.01 and not meta["diverged"]
    # without the axle inertia the derived plant is measurably off (the check can fail)
    bare, _ = _run(tmp_path, "bare", "plant=derived", *common, "wheel_J=0", "rotor_J=0",
                   controller="open")
    assert _pos_err(bare, mj) > 2e-3


@pytest.mark.parametrize("robot", ["paper", "burger"])
def test_closed_loop_from_a_low_demand_start_agrees(tmp_path, robot):
    """The exact tracking law on the circle with its tangent heading, started on the
    reference (demand well inside traction): both plants within 5 mm over 20 s."""
    keys = ("heading=tangent", "x0=1,0,1.5707963267948966,0,0", "t_end=20", f"robot={robot}",
            "motor=off", "encoder=0")
    der, m1 = _run(tmp_path, "der", "plant=derived", *keys)
    mj, m2 = _run(tmp_path, "mj", "plant=mujoco", *keys)
    assert not m1["diverged"] and not m2["diverged"]
    assert _pos_err(der, mj) < 5e-3
    assert m2["peak_slip"] < 0.01


def test_sec6_start_on_mujoco_slips_and_is_reported(tmp_path):
    """The Sec. 6 circle asks tens of N m at the start: the wheels spin out on MuJoCo and the
    meta data and the CSV say so; on the derived plant nothing slips."""
    mj, meta = _run(tmp_path, "mj", "plant=mujoco", "t_end=2", "out_every=1")
    assert meta["plant"] == "mujoco"
    assert meta["peak_slip"] > 0.1 and meta["slip_samples"] > 0
    assert meta["last_slip_t"] is not None
    assert np.max(np.maximum(mj["slip_r"], mj["slip_l"])) > 0.1
    assert np.max(np.maximum(mj["cone_r"], mj["cone_l"])) == pytest.approx(1.0, abs=0.02)
    der, m2 = _run(tmp_path, "der", "t_end=2", "out_every=1")
    assert m2["peak_slip"] == 0 and m2["last_slip_t"] is None and not np.any(der["slip_r"])


def test_encoder_speeds_are_count_differences(tmp_path):
    cpr, dt = 4096, 1e-3
    d, _ = _run(tmp_path, "enc", "robot=burger", f"encoder={cpr}", "t_end=1", "out_every=1",
                f"open_tau={OPEN['burger']}", controller="open")
    q = d["omega_r_meas"][1:] * dt * cpr / (2 * math.pi)
    assert np.allclose(q, np.round(q), atol=1e-6)          # whole counts per period
    assert len(np.unique(np.round(q))) >= 3       # 1.53 rad/s a count at 1 kHz
    assert np.max(np.abs(d["omega_r_meas"][1:] - d["omega_r"][1:])) > 0.5 * 2 * math.pi / cpr / dt * 0.5


def test_heading_wrapped_as_a_sensor_gives_it(tmp_path):
    turn = ("x0=0.3,-0.7,3.0,0,0", "t_end=2", "out_every=1", "open_tau=0.5,0,0,-0.5,0,0")
    d, _ = _run(tmp_path, "wrap", "heading=wrapped", *turn, controller="open")
    assert d["theta"].max() > math.pi + 0.5                 # the robot turned past pi ...
    assert np.all(np.abs(d["theta_meas"]) <= math.pi)       # ... the sensor wraps
    assert np.allclose(np.cos(d["theta_meas"]), np.cos(d["theta"]), atol=1e-12)
    c, _ = _run(tmp_path, "cont", *turn, controller="open")
    assert np.array_equal(c["theta_meas"], c["theta"])


def test_delay_and_motor_line(tmp_path):
    d, _ = _run(tmp_path, "delay", "delay=1", "t_end=0.01", "out_every=1", "open_tau=0.3,0.1,50,0.2,0,0",
                controller="open")
    assert d["tau_r"][0] == 0.0 and d["tau_r"][1] == pytest.approx(0.3)   # one period late
    assert d["tau_r"][2] == pytest.approx(0.3 + 0.1 * math.sin(50 * 1e-3))
    # the motor line: 1 N m asked, tau_stall = 0.5, omega_free = 20 rad/s
    m, meta = _run(tmp_path, "motor", "motor=0.5,20", "t_end=3", "open_tau=1,0,0,1,0,0",
                   "out_every=1", controller="open")
    assert np.max(np.abs(m["tau_r"])) == pytest.approx(1.0)     # asked
    assert meta["peak_abs_tau_applied"] == pytest.approx(0.5)   # reached the wheel
    assert m["omega_r"].max() < 20.0                        # never past the no-load speed
    assert m["omega_r"][-1] > 15.0


@pytest.mark.parametrize("keys,msg", [
    (["plant=bogus"], "plant='bogus'"),
    (["robot=roomba"], "bad value for robot"),
    (["plant=mujoco", "mu=-1"], "mu=-1.0"),
    (["contact=ideal"], "contact=ideal is a MuJoCo setting"),
    (["plant=mujoco", "cone=round"], "cone='round'"),
    (["motor=1"], "needs tau_stall,omega_free"),
    (["encoder=-5"], "encoder=-5"),
    (["heading=sideways"], "bad value for heading"),
    (["delay=2"], "delay=2"),
])
def test_bad_keys_are_refused(keys, msg):
    from harness.scenarios import check
    with pytest.raises(InvalidScenario, match=msg):
        check(parse_assignments(["scenario=circle", "controller=exact", *keys]))


def test_cli_refuses_bad_plant_keys_with_exit_2(tmp_path, capsys):
    """The process for the first key, its main() in this process for the others."""
    from harness.__main__ import main
    for n, key in enumerate(("plant=bogus", "robot=roomba", "wheel=square")):
        argv = ["run", "--scenario", "circle", "--controller", "exact", key,
                "--out", str(tmp_path / "x.csv")]
        if n == 0:
            res = subprocess.run([sys.executable, "-m", "harness", *argv],
                                 capture_output=True, text=True, cwd=csim.ROOT)
            code, err = res.returncode, res.stderr
        else:
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code
            err = capsys.readouterr().err
        assert code == 2, (key, err)
        assert key.split("=")[0] in err


def test_mujoco_runs_in_the_batch_driver_as_in_the_csv_harness(tmp_path):
    from harness import batch
    sc = parse_assignments(["scenario=circle", "controller=exact", "plant=mujoco", "t_end=1",
                            "heading=tangent", "x0=1,0,1.5707963267948966,0,0"])
    meta = csim.run(sc, tmp_path / "a.csv")
    res = batch.run(batch.cases(sc, 3))
    assert np.all(res["diverged"] == 0)
    assert np.all(res["final_position_error"] == res["final_position_error"][0])
    d = csim.load_csv(tmp_path / "a.csv")
    assert res["x_final"][0][0] == pytest.approx(d["x0"][-1], abs=1e-12)
    assert res["peak_slip"][0] == pytest.approx(meta["peak_slip"], rel=1e-12)
