"""The batch driver (harness/c/wmr_batch.c) against the CSV harness: same loop, same metrics."""
import math
import subprocess
import sys

import numpy as np
import pytest

from harness import batch, csim, metrics
from harness.scenarios import scenario

T_END = 3.0


def _cases():
    """50 scenarios: posture from many starts (park, raw, paper, aicardi), tracking with the
    baselines, saturation, noise, a coarser controller period, float, divergence."""
    rng = np.random.default_rng(11)
    out = []
    for i in range(20):
        x, y = rng.uniform(-3, 3, 2)
        th = rng.uniform(-3, 3)
        ctrl, mode = [("exact", "park"), ("exact", "raw"), ("paper", "raw"), ("aicardi", "raw")][i % 4]
        out.append(scenario("forward_parking", ctrl, x0=(x, y, th, 0.0, 0.0), t_end=T_END,
                            posture_mode=mode,
                            speed_estimate=("pose", "measured")[i % 8 == 4 or mode == "raw"]))
    for i in range(10):
        name = ("circle", "lemniscate")[i % 2]
        ctrl = ("exact", "paper", "kanayama")[i % 3]
        out.append(scenario(name, ctrl, t_end=T_END, tau_max=(0.0, 1.5)[i % 2]))
    for i in range(10):
        out.append(scenario("lemniscate", "exact", t_end=T_END, seed=100 + i,
                            noise_power=(0.01 * (1 + i), 0.002), dt_ctrl=(1e-3, 5e-3)[i % 2]))
    for i in range(5):
        out.append(scenario("circle", "exact", "float", t_end=T_END, x0=(2.0, 0.1 * i, 0.0, 0.0, 0.0)))
    for i in range(5):
        out.append(scenario("parallel_parking", ("exact", "paper")[i % 2], t_end=T_END,
                            goal=(0.1 * i, -0.2, 0.3), bound_pos=(100.0, 0.5)[i % 2]))
    assert len(out) == 50
    return out


def _none_nan(v):
    return math.nan if v is None else float(v)


def test_layout_mirror_is_checked(monkeypatch):
    lib = batch.load()
    bad = np.dtype([(n, batch.CASE.fields[n][0]) for n in batch.CASE.names if n != "seed"], align=True)
    monkeypatch.setattr(batch, "CASE", bad)
    with pytest.raises(csim.BuildError, match="wmr_case"):
        batch._layout_ok(lib)


def test_batch_metrics_equal_the_harness(tmp_path):
    scs = _cases()
    arr = np.concatenate([batch.cases(sc) for sc in scs])
    res = batch.run(arr)
    n_div = 0
    for i, sc in enumerate(scs):
        meta = csim.run(sc, tmp_path / f"c{i}.csv")
        d = csim.load_csv(meta["csv"])
        m = metrics.compute(d, meta)
        r = res[i]
        n_div += m["diverged"]
        assert bool(r["diverged"]) == m["diverged"], i
        assert r["worst_status"] == m["worst_status"], i
        assert r["t_stop"] == m["t_stop"], i
        assert r["rows"] == meta["rows"] and r["control_samples"] == meta["control_samples"]
        assert list(r["status_count"]) == meta["status_counts"], i
        assert r["parked_samples"] == meta["parked_samples"], i
        for a, b in (("rmse_x", "rmse_x"), ("rmse_y", "rmse_y"), ("rmse_theta", "rmse_theta"),
                     ("max_position_error", "max_position_error"),
                     ("final_position_error", "final_position_error"),
                     ("peak_abs_tau", "peak_abs_tau"), ("tau_sq_integral", "tau_sq_integral"),
                     ("settling_time", "settling_time_2cm"), ("first_time_band", "first_time_2cm")):
            np.testing.assert_allclose(r[a], _none_nan(m[b]), rtol=1e-12, atol=0, err_msg=f"{i} {a}")
        # reached / held from the CSV rows with the batch's tolerances
        ep = np.hypot(d["x_e"], d["y_e"])
        inside = (ep <= batch.POS_TOL) & (np.abs(d["theta_e"]) <= batch.TH_TOL)
        assert bool(r["ever_reached"]) == bool(inside.any()), i
        np.testing.assert_equal(r["reached_at"], d["t"][np.argmax(inside)] if inside.any() else np.nan)
        held = bool(inside[-1]) and not m["diverged"]
        assert bool(r["held_to_end"]) == held, i
        want = ep[np.argmax(inside):].max() if inside.any() else np.nan
        np.testing.assert_equal(r["max_error_after_reach"], want, err_msg=f"{i}")
        assert r["final_theta_error"] == abs(d["theta_e"][-1])
        np.testing.assert_array_equal(r["x_final"], [d[k][-1] for k in ("x0", "y0", "theta", "omega_r", "omega_l")])
    assert n_div >= 2          # the set reaches the divergence path


def test_batch_equals_the_cli(tmp_path):
    """Two cases through `python -m harness run` itself (the printed metrics)."""
    for ctrl in ("exact", "aicardi"):
        out = tmp_path / f"{ctrl}.csv"
        res = subprocess.run([sys.executable, "-m", "harness", "run", "--scenario", "forward_parking",
                              "--controller", ctrl, "--out", str(out), f"t_end={T_END}"],
                             capture_output=True, text=True, cwd=csim.ROOT)
        assert res.returncode == 0, res.stderr
        printed = dict(line.split(None, 1) for line in res.stdout.splitlines()
                       if line and not line.startswith("wrote"))
        r = batch.run(batch.cases(scenario("forward_parking", ctrl, t_end=T_END)))[0]
        assert repr(float(r["final_position_error"])) == printed["final_position_error"].strip()
        assert repr(float(r["rmse_x"])) == printed["rmse_x"].strip() or \
            math.isclose(r["rmse_x"], float(printed["rmse_x"]), rel_tol=1e-12)


def test_bad_case_is_refused_before_running():
    sc = scenario("circle", "exact", t_end=1.0)
    arr = batch.cases(sc, 3)
    arr["k"][2, 1] = -1.0
    with pytest.raises(batch.BatchError, match="case 2: gains k1..k5 must be > 0"):
        batch.run(arr)
    arr = batch.cases(sc, 2, p_ctrl=np.array([sc.p, [0.0, *sc.p[1:]]]))
    with pytest.raises(batch.BatchError, match="case 1: controller parameters"):
        batch.run(arr)


def test_controller_parameters_are_the_controllers_own():
    """p_ctrl reaches the controller and only it: 20 % off changes the run, the plant keeps p."""
    sc = scenario("circle", "exact", noise_power=(0.0, 0.0), t_end=T_END)
    a, b = batch.run(np.concatenate([batch.cases(sc), batch.cases(sc, p_ctrl=np.array(sc.p) * 1.2)]))
    assert abs(a["rmse_x"] - b["rmse_x"]) > 1e-6
    c = batch.run(batch.cases(sc, p=np.array(sc.p) * 1.2))[0]     # both: a different plant
    assert c["rmse_x"] != a["rmse_x"] and c["rmse_x"] != b["rmse_x"]


def test_hostile_fields_are_refused_or_run_safely():
    """One field of a valid case set to NaN, +-Inf, 0, -1 or 1e300: the loop's check refuses
    it with a message, or the run ends with a status, a divergence or finite metrics."""
    sc = scenario("forward_parking", "exact", t_end=0.2)
    base = batch.cases(sc)
    bad_values = (np.nan, np.inf, -np.inf, 0.0, -1.0, 1e300)
    fields = [n for n in batch.CASE.names if batch.CASE.fields[n][0].kind == "f"
              and n not in ("t_end", "dt", "dt_ctrl", "noise_dt")]
    refused = ran = 0
    for name in fields:
        width = batch.CASE.fields[name][0].shape[0] if batch.CASE.fields[name][0].shape else 1
        for j in range(width):
            for v in bad_values:
                c = base.copy()
                if width > 1:
                    c[name][0, j] = v
                else:
                    c[name][0] = v
                try:
                    batch.check(c)
                except batch.BatchError as exc:
                    assert "case 0: " in str(exc) and len(str(exc)) > 10
                    refused += 1
                    continue
                r = batch.run(c)[0]
                ran += 1
                assert r["diverged"] or r["worst_status"] != 0 or np.isfinite(r["rmse_x"]), (name, j, v)
    assert refused > 20 and ran > 10


def test_results_do_not_depend_on_the_group():
    """Cases run in lockstep groups; each case's results are the same bit for bit whatever
    its neighbours and its place in a group (and alone, as the CSV harness runs it)."""
    scs = _cases()
    arr = np.concatenate([batch.cases(sc) for sc in scs])
    a = batch.run(arr)
    perm = np.random.default_rng(3).permutation(len(arr))
    b = batch.run(arr[perm])
    alone = [batch.run(arr[i:i + 1])[0] for i in (0, 21, 33, 47)]
    for name in batch.RESULT.names:
        if name == "reason":
            continue
        np.testing.assert_array_equal(a[name][perm], b[name], err_msg=name)
        for i, r in zip((0, 21, 33, 47), alone):
            np.testing.assert_array_equal(a[name][i], r[name], err_msg=f"{name} {i}")


def test_threads_building_at_once_share_one_build(tmp_path, monkeypatch):
    """The simulator and the batch library asked for by several threads of one process at
    once (the sim runs the traction table and the targets beside its runs): each thread gets
    the built file, none fails on another's temporary file."""
    import concurrent.futures as cf
    monkeypatch.setattr(csim, "BUILD", tmp_path)
    with cf.ThreadPoolExecutor(max_workers=4) as pool:
        libs = list(pool.map(lambda _: batch.build(), range(4)))
        exes = list(pool.map(lambda _: csim.build(), range(4)))
    assert len(set(libs)) == 1 and libs[0].is_file()
    assert len(set(exes)) == 1 and exes[0].is_file()
    assert sorted(p.name for p in tmp_path.iterdir() if ".tmp" in p.name) == []



def _rewriting_cc(tmp_path, header):
    """A compiler that appends a comment to ``header`` on its first run (as codegen
    rewriting generated_c/ beside a build) and fails once ``forbid`` exists."""
    cc = tmp_path / "cc"
    cc.write_text("#!/bin/sh\n"
                  f"if [ -e {tmp_path / 'forbid'} ]; then echo 'compiler called' >&2; exit 1; fi\n"
                  f"if [ ! -e {tmp_path / 'changed'} ]; then touch {tmp_path / 'changed'}; "
                  f"echo '/* rewritten */' >> {header}; fi\n"
                  'exec cc "$@"\n')
    cc.chmod(0o755)
    return str(cc)


def test_a_source_changed_while_compiling_is_not_kept_as_the_old(tmp_path, monkeypatch):
    """codegen may rewrite generated_c/ while `make all` builds the simulator beside it: an
    object or a binary made while its header changed is not kept under the old content's
    hash; the build ends with those of the content on disk (asked again, nothing is
    compiled)."""
    gdir = tmp_path / "gen"
    gdir.mkdir()
    (gdir / "wmr.h").write_text("#define WMR_TEST_VALUE 3\n")
    (gdir / "a.c").write_text('#include "wmr.h"\nint main(void) { return WMR_TEST_VALUE - 3; }\n')
    monkeypatch.setattr(csim, "BUILD", tmp_path / "build")
    cc = _rewriting_cc(tmp_path, gdir / "wmr.h")
    obj, = csim.objects([gdir / "a.c"], cc, gdir)
    assert (tmp_path / "changed").exists()
    assert [p.name for p in (tmp_path / "build" / "obj").glob("*.o")] == [obj.name]
    (tmp_path / "forbid").touch()
    assert csim.objects([gdir / "a.c"], cc, gdir) == [obj]
    # the same for a linked binary
    (tmp_path / "forbid").unlink()
    (tmp_path / "changed").unlink()
    exe = csim.link_cached("t", "", (), (), cc, gdir, "the test program")
    assert (tmp_path / "changed").exists()
    assert [p.name for p in (tmp_path / "build").glob("t-*")] == [exe.name]
    (tmp_path / "forbid").touch()
    assert csim.link_cached("t", "", (), (), cc, gdir, "the test program") == exe
