"""Bad input is refused before anything runs; --force runs it and marks the run; a run
never ends in NaN-filled output."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from harness import csim
from harness.__main__ import main as cli
from harness.scenarios import InvalidScenario, check, problems, read_scenario_file, scenario


def test_standard_scenarios_are_valid():
    from harness.scenarios import BASELINE, SCENARIOS
    for name in SCENARIOS:
        for ctrl in ("paper", "exact", BASELINE[name]):
            assert problems(scenario(name, ctrl)) == []


def test_unknown_scenario():
    with pytest.raises(InvalidScenario, match="unknown scenario 'circel'"):
        scenario("circel", "exact")


def test_wrong_baseline_for_task():
    with pytest.raises(InvalidScenario, match="does not apply"):
        scenario("circle", "aicardi")


@pytest.mark.parametrize("field,value,msg", [
    ("dt", -1e-3, "dt=-0.001 must be"),
    ("dt_ctrl", 1.5e-3, "integer multiple"),
    ("t_end", float("nan"), "t_end=nan"),
    ("noise_power", (-0.1, 0.0), "noise powers"),
    ("p", (0.05, 0.135, -4.0, 2.5, 0.05), "parameter m=-4.0"),
])
def test_bad_numerics(field, value, msg):
    errs = problems(scenario("circle", "exact", **{field: value}))
    assert any(msg in e for e in errs), errs


def test_theorem3_c1_violation():
    sc = scenario("forward_parking", "exact", k=(1.0, 1.0, 6.0, 20.0, 10.0))
    with pytest.raises(InvalidScenario, match="C1 of Theorem 3"):
        check(sc)
    assert check(sc, force=True).forced


def test_prop5_c1_violation():
    sc = scenario("circle", "exact", x0=(0.3, -0.7, math.radians(150.0), 0.0, 0.0))
    with pytest.raises(InvalidScenario, match="C1 of Prop. 5"):
        check(sc)


def test_posture_theta0_zero():
    sc = scenario("forward_parking", "paper", x0=(-5.0, -5.0, 0.0, 0.0, 0.0))
    with pytest.raises(InvalidScenario, match=r"theta\(0\) = theta_g"):
        check(sc)
    sc = scenario("forward_parking", "exact", x0=(-5.0, -5.0, 1.0, 0.0, 0.0), goal=(1, 2, 1.0))
    with pytest.raises(InvalidScenario, match=r"theta\(0\) = theta_g"):
        check(sc)


def test_cli_refuses_before_running(tmp_path, capsys):
    out = tmp_path / "x.csv"
    rc = cli(["run", "--scenario", "forward_parking", "--controller", "exact", "--out", str(out),
              "theta0_deg=0"])
    assert rc == 2
    assert "theta(0) = theta_g" in capsys.readouterr().err
    assert not out.exists()
    rc = cli(["run", "--scenario", "nope", "--out", str(out)])
    assert rc == 2 and not out.exists()
    rc = cli(["run", "--scenario", "circle", "--out", str(out), "dt=-1"])
    assert rc == 2 and not out.exists()
    rc = cli(["run", "--scenario", "circle", "--out", str(out), "bogus_key=1"])
    assert rc == 2 and "unknown key 'bogus_key'" in capsys.readouterr().err


def test_cli_force_marks_the_run(tmp_path, capsys):
    out = tmp_path / "forced.csv"
    rc = cli(["run", "--scenario", "circle", "--controller", "exact", "--out", str(out),
              "--force", "t_end=0.2", "k=1,1,6.5,60,9"])
    assert rc == 0
    assert "marked forced" in capsys.readouterr().err
    meta = json.loads((tmp_path / "forced.csv.meta.json").read_text())
    assert meta["forced"] is True
    assert "forced=1" in (tmp_path / "forced.scn").read_text()


def test_scenario_file(tmp_path):
    f = tmp_path / "s.scn"
    f.write_text("# my run\nscenario=parallel_parking\ncontroller=exact\nt_end=0.5\n"
                 "noise_power_r=0\n")
    sc = read_scenario_file(f)
    assert sc.controller == "exact" and sc.t_end == 0.5 and sc.noise_power[0] == 0.0
    f.write_text("scenario=circle\ndt=abc\n")
    with pytest.raises(InvalidScenario, match="bad value for dt"):
        read_scenario_file(f)
    f.write_text("scenario=lemniscate\ncontroller=exact\ntheta0_deg=179\n")
    with pytest.raises(InvalidScenario, match="C1 of Prop. 5"):
        check(read_scenario_file(f))


def _raw(tmp_path, text, *extra):
    exe = csim.build()
    (tmp_path / "raw.scn").write_text(text)
    return subprocess.run([str(exe), "raw.scn", *extra], cwd=tmp_path, capture_output=True,
                          text=True)


BASE = ("controller=exact\nreference=circle\nrp=1,0.05,0,5\np=0.05,0.135,4,2.5,0.05\n"
        "k=2.5,8,6.5,60,9\nx0=0.3,-0.7,0.6,0,0\nt_end=0.05\nout=o.csv\n")


@pytest.mark.parametrize("extra,msg", [
    ("dt=-0.001", "dt must be > 0"), ("frobnicate=1", "unknown key"),
    ("controller=pid", "unknown controller"), ("x0=1,2", "x0 needs 5 numbers"),
    ("dt_ctrl=0.0015", "integer multiple"), ("k=1,2,3,4,nan", "not a finite number"),
    ("reference=posture controller=kanayama", "kanayama is a tracking controller"),
])
def test_c_simulator_rejects_bad_files(tmp_path, extra, msg):
    res = _raw(tmp_path, BASE, *extra.split())
    assert res.returncode == 2
    assert msg in res.stderr
    assert not (tmp_path / "o.csv").exists()


def test_divergence_is_marked_not_nan(tmp_path):
    """The paper variant diverges in forward parking; the output stops at a finite state."""
    sc = scenario("forward_parking", "paper", t_end=30.0, out_every=50)
    meta = csim.run(sc, tmp_path / "div.csv")
    assert meta["diverged"] is True and "bound" in meta["reason"]
    assert meta["t_stop"] < 30.0
    d = csim.load_csv(meta["csv"])
    for k, v in d.items():
        assert np.all(np.isfinite(v)), k
    assert d["t"][-1] == pytest.approx(meta["t_stop"])


def test_old_absolute_threshold_is_reproduced_by_d_min(tmp_path):
    """d_min=1e-6 emulates the former |D| < 1e-6 guard: status 2 with zero torque there."""
    meta = csim.run(scenario("forward_parking", "exact", t_end=8.0, posture_mode="raw",
                             speed_estimate="measured", d_min=1e-6), tmp_path / "s.csv")
    assert meta["worst_status"] == 2 and meta["status_counts"][2] > 0
    d = csim.load_csv(meta["csv"])
    sing = d["status"] == 2
    assert sing.any()
    assert np.all(d["tau_r"][sing] == 0) and np.all(d["tau_l"][sing] == 0)
    assert np.all(np.abs(d["D"][sing]) < 1e-6)


def test_raw_law_with_the_singularity_test_is_never_refused_on_the_way_in(tmp_path):
    """Without the absolute threshold the raw law runs at WMR_OK while |D| falls below 1e-6."""
    meta = csim.run(scenario("forward_parking", "exact", t_end=12.0, posture_mode="raw",
                             speed_estimate="measured"), tmp_path / "r.csv")
    assert meta["status_counts"][0] == meta["control_samples"]
    d = csim.load_csv(meta["csv"])
    assert np.abs(d["D"]).min() < 1e-9
    assert math.hypot(d["x_e"][-1], d["y_e"][-1]) < 1e-8


@pytest.mark.parametrize("extra,msg", [
    ("posture_mode=park", "posture_mode=park needs"),
    ("posture_mode=sideways", "unknown posture_mode"),
    ("park=0.1,0.05,0.01,0.02,1,1,1,1,20,0.8", "pos_in < pos_out"),
    ("park=0.01,0.05,-0.01,0.02,1,1,1,1,20,0.8", "th_in < th_out"),
    ("park=0.01,0.05,0.01,0.02,1,0,1,1,20,0.8", "k_d > 0"),
    ("park=0.01,0.05,0.01,0.02,-1,1,1,1,20,0.8", "w_in >= 0"),
    ("park=0.01,0.05,0.01,0.02,1,1,-1,1,20,0.8", "k_p >= 0"),
    ("park=0.01,0.05,0.01,0.02,1,1,1,0,20,0.8", "phi2_park > 0"),
    ("park=0.01,0.05,0.01,0.02,1,1,1,1,0,0.8", "phi2_turn > 0"),
    ("park=0.01,0.05,0.01,0.02,1,1,1,1,20,-0.8", "0 < th_turn <= pi"),
    ("park=0.01,0.05,0.01,0.02,1,1,1,1,20,3.2", "0 < th_turn <= pi"),
    ("park=0.01,0.05,0.01", "needs 10 numbers"),
    ("goal=1,2", "needs 3 numbers"),
    ("d_min=-1", "d_min"),
    ("speed_estimate=pose", "speed_estimate=pose needs"),
])
def test_posture_keys_are_validated_before_running(tmp_path, capsys, extra, msg):
    out = tmp_path / "x.csv"
    ctrl = "exact" if "park=" in extra else "paper"
    rc = cli(["run", "--scenario", "parallel_parking", "--controller", ctrl, "--out", str(out),
              extra])
    assert rc == 2 and not out.exists()
    assert msg in capsys.readouterr().err


def test_module_entry_point_help():
    res = subprocess.run([sys.executable, "-m", "harness", "--help"], capture_output=True,
                         text=True, cwd=csim.ROOT)
    assert res.returncode == 0 and "sim" in res.stdout and "figures" in res.stdout


def test_signed_offset_runs_and_an_unphysical_inertia_is_refused(tmp_path):
    """A centre of mass ahead of the axle (d < 0) is a valid robot; I < m d^2 (a negative
    central inertia) is refused by the scenario check and by the C loop itself."""
    r, L, m, I, d = scenario("circle", "exact").p
    ahead = scenario("circle", "exact", p=(r, L, m, I, -d), t_end=20.0, out_every=100)
    assert problems(ahead) == []
    meta = csim.run(ahead, tmp_path / "ahead.csv")
    assert not meta["diverged"] and meta["worst_status"] == 0
    dat = csim.load_csv(tmp_path / "ahead.csv")
    assert math.hypot(dat["x_e"][-1], dat["y_e"][-1]) < 0.02
    bad_d = -1.01 * math.sqrt(I / m)
    bad = scenario("circle", "exact", p=(r, L, m, I, bad_d))
    assert any("I < m d^2" in e or "I=" in e for e in problems(bad))
    with pytest.raises(InvalidScenario):
        check(bad)
    # the C loop refuses it on its own (no Python check): exit 2 with the reason
    with pytest.raises(csim.SimulationError, match="I < m d\\^2"):
        csim.run(bad, tmp_path / "bad.csv", validate=False)
