"""Studies: validation before anything runs, deterministic cases, the cache, the CLI."""
import json
import os
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

from harness import batch, csim
from studies import engine, shipped, spec, table
from studies.spec import InvalidStudy, Study

GRID = {"kind": "posture_grid", "nxy": 4, "nth": 2, "half_width": 2.0}


def _posture(**kw):
    d = dict(name="p", scenario="forward_parking", controllers=("exact:park", "aicardi"),
             samples=GRID, horizon=1.0, chunk=7)
    d.update(kw)
    return Study(**d)


@pytest.mark.parametrize("kw,msg", [
    ({"scenario": "nope"}, "unknown scenario 'nope'"),
    ({"controllers": ("exact", "pid")}, "unknown controller 'pid'"),
    ({"controllers": ()}, "controllers: empty list"),
    ({"controllers": ("exact:fly",)}, "unknown or repeated tag 'fly'"),
    ({"controllers": ("exact:park:park",)}, "unknown or repeated tag 'park'"),
    ({"controllers": ("exact:raw:d_min=tiny",)}, "d_min='tiny' is not a number"),
    ({"controllers": ("exact:raw:d_min=-1",)}, "d_min=-1.0 must be >= 0"),
    ({"controllers": ("aicardi:float",)}, "double only"),
    ({"controllers": ("aicardi", "aicardi")}, "a variant is listed twice"),
    ({"controllers": ("kanayama",)}, "kanayama is a tracking controller"),
    ({"samples": {**GRID, "nxy": 0}}, "nxy must be an integer >= 1"),
    ({"samples": {**GRID, "half_width": -1.0}}, "half_width must be > 0"),
    ({"samples": {"kind": "lattice"}}, "samples: kind must be one of"),
    ({"samples": {**GRID, "nth": 3}, "controllers": ("exact:raw",)}, "odd nth"),
    ({"levels": {"tau_max": []}}, "level tau_max: empty list"),
    ({"levels": {"tau_max": [-1.0]}}, "level tau_max: -1.0 out of range"),
    ({"levels": {"wind": [1.0]}}, "unknown level 'wind'"),
    ({"horizon": 0.0}, "horizon 0.0 must be > 0"),
    ({"chunk": 0}, "chunk 0 must be an integer >= 1"),
    ({"overrides": {"k": [1.0, -2.0, 1.0, 1.0, 1.0]}}, "gain k2=-2.0 must be a finite number > 0"),
])
def test_invalid_study_is_refused(kw, msg):
    with pytest.raises(InvalidStudy, match=msg.replace("(", r"\(").replace(")", r"\)")):
        spec.validate(_posture(**kw))


def test_mismatch_ranges_are_checked():
    st = shipped.mismatch(cases=10, rel=1.5)
    with pytest.raises(InvalidStudy, match="rel must be > 0 and < 1.0"):
        spec.validate(st)
    with pytest.raises(InvalidStudy, match="aicardi is a posture regulator"):
        spec.validate(shipped.mismatch(cases=10, controllers=("aicardi",)))


def test_cases_depend_on_the_index_only():
    st = shipped.mismatch(cases=40, rel=0.3, controllers=("exact", "paper"))
    n = spec.n_cases(st)
    assert n == 2 * 2 * 40
    a_in, a = spec.case_block(st, range(n))
    b_in, b = spec.case_block(st, list(range(77, n)) + list(range(77)))
    order = np.argsort(b_in["case"])
    for name in batch.CASE.names:
        np.testing.assert_array_equal(a[name], b[order][name], err_msg=name)
    f = np.column_stack([a_in[f"factor_{p}"] for p in spec.PARAM_NAMES])
    assert f.min() >= 0.7 and f.max() <= 1.3 and np.unique(f[:40], axis=0).shape[0] == 40
    # the controller believes p * factor, the plant keeps p
    np.testing.assert_array_equal(a["p_ctrl"], a["p"] * f)
    # variants and levels: the same draws for every (controller, tau_max)
    np.testing.assert_array_equal(f[:40], f[120:160])


def test_mismatch_families_on_other_references():
    """The lemniscate family keeps the paper's noise and runs one period; the tangent family
    runs the circle with its tangent heading from theta(0) = pi/2 - 0.01, no noise."""
    from harness.scenarios import scenario, with_heading
    lem = shipped.mismatch_lemniscate(cases=5, controllers=("robust",))
    tan = shipped.mismatch_tangent(cases=5, controllers=("robust",))
    for st in (lem, tan):
        spec.validate(st)
    _, a = spec.case_block(lem, range(spec.n_cases(lem)))
    sc = scenario("lemniscate", "robust")
    assert (a["reference"] == a["reference"][0]).all()
    np.testing.assert_array_equal(a["noise_power"], np.tile(sc.noise_power, (len(a), 1)))
    assert sc.noise_power[0] > 0 and (a["t_end"] == sc.t_end).all()
    _, b = spec.case_block(tan, range(spec.n_cases(tan)))
    circ = with_heading(scenario("circle", "robust"), "tangent")
    np.testing.assert_array_equal(b["rp"], np.tile(circ.rp, (len(b), 1)))
    assert circ.rp[2] == pytest.approx(np.pi / 2) and circ.rp[3] == circ.rp[1]
    assert (b["x0"][:, 2] == np.pi / 2 - 0.01).all() and (b["noise_power"] == 0).all()
    assert set(b["tau_max"]) == {0.0, shipped.TAU_MAX_SAT}


def test_posture_grid_layout():
    st = shipped.posture(cases=1000, controllers=("exact:park",))
    inp, arr = spec.case_block(st, range(spec.n_cases(st)))
    assert spec.n_cases(st) == 1000
    assert sorted(set(inp["x0"])) == pytest.approx(np.linspace(-5, 5, 10).tolist())
    th = sorted(set(inp["theta0"]))
    assert len(th) == 10 and 0.0 not in th and -np.pi < th[0] and th[-1] < np.pi
    assert (arr["park_mode"] == 1).all() and (arr["t_end"] == 30.0).all()


def test_chunked_run_equals_one_batch_and_resumes(tmp_path):
    st = _posture()
    n = spec.n_cases(st)
    with pytest.raises(engine.StudyError, match="resumable"):
        engine.run(st, workers=1, out=tmp_path, stop_after=2)
    cached = list(tmp_path.rglob("chunk-*.parquet"))
    assert len(cached) >= 2
    stamps = {p: p.stat().st_mtime_ns for p in cached}
    logs = []
    path = engine.run(st, workers=1, out=tmp_path, log=logs.append)
    assert f"{len(cached)} cached, {-(-n // st.chunk) - len(cached)} to run" in logs[0]
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())     # not recomputed
    tab, prov = table.read(path)
    assert tab.column("case").to_pylist() == list(range(n))
    _, arr = spec.case_block(st, range(n))
    ref = batch.run(arr)
    for m in ("final_position_error", "rmse_x", "peak_abs_tau"):
        np.testing.assert_array_equal(tab.column(m).to_numpy(), ref[m])
    reached = tab.column("reached_at").to_numpy(zero_copy_only=False)    # null -> NaN
    np.testing.assert_array_equal(reached.astype(float), ref["reached_at"])
    assert tab.column("reached_at").null_count == int(np.isnan(ref["reached_at"]).sum())
    assert prov["study"] == json.loads(st.to_json())
    assert prov["generated_c_sha256"] == batch.generated_hash()
    assert len(prov["git_commit"]) in (40, 7) or prov["git_commit"] == "unknown"
    assert prov["code_identity"]["generated_c"] and prov["code_identity"]["python"]
    # a partitioned dataset: a file per chunk, one pyarrow.dataset; provenance per chunk
    import pyarrow.dataset as ds
    assert path.is_dir() and len(list(path.glob("chunk-*.parquet"))) == -(-n // st.chunk)
    assert ds.dataset(path, format="parquet").count_rows() == n
    for rec in table.chunk_records(path):
        assert rec["worker"] and rec["cpu"] and rec["compiler"] and rec["start"] <= rec["end"]
        assert rec["packages"].startswith("python ") and "numpy" in rec["packages"]
    # every run is appended to the run log, a rerun from the cache does not hide it
    runs = [json.loads(x) for x in (path.parent / f"{path.name}.runs.jsonl").read_text().splitlines()]
    assert [r["chunks_run"] for r in runs] == [-(-n // st.chunk) - len(cached)]
    engine.run(st, workers=1, out=tmp_path, log=lambda m: None)
    runs = (path.parent / f"{path.name}.runs.jsonl").read_text().splitlines()
    assert len(runs) == 2 and json.loads(runs[-1])["chunks_run"] == 0
    last = json.loads((path.parent / f"{path.name}.run.json").read_text())
    assert last["chunks_run"] == -(-n // st.chunk) - len(cached)
    # its throughput counts the cases it ran, not the whole table
    assert last["cases_run"] == n - sum(pq.read_metadata(f).num_rows for f in cached)


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "studies", *args], capture_output=True,
                          text=True, cwd=csim.ROOT, timeout=timeout)


def test_cli_refuses_bad_input_before_running(tmp_path, capsys):
    """Exit status 2 and the message, nothing run: the process once, then its main() in this
    process for each case (the same parser and checks, without a Python start-up each)."""
    from studies.__main__ import main
    res = _cli("run", "nope", "--out", str(tmp_path))
    assert res.returncode == 2 and "unknown study 'nope'" in res.stderr, res.stderr
    for args, msg in ((["run", "nope"], "unknown study 'nope'"),
                      (["run", "posture", "--cases", "0"], "--cases 0"),
                      (["run", "posture", "--rel", "0.2"], "--rel applies to the mismatch studies only"),
                      (["run", "posture", "--controllers", "exact,kanayama"], "kanayama is a tracking"),
                      (["run", "mismatch", "--rel", "0"], "rel must be > 0"),
                      (["run", "posture", "--tls-ca", "x.pem"], "TLS needs all of"),
                      (["run", "posture", "--scheduler", "tpc://127.0.0.1:8786"],
                       "expected tcp://HOST:PORT or tls://HOST:PORT"),
                      (["run", "posture", "--scheduler", "tcp://127.0.0.1"], "expected tcp://HOST:PORT"),
                      (["run", "posture", "--scheduler", "tls://127.0.0.1:8786"],
                       "a tls:// scheduler needs --tls-ca"),
                      (["run", "posture", "--shared-out"], "--shared-out applies to --scheduler")):
        try:
            code = main([*args, "--out", str(tmp_path)])
        except SystemExit as exc:      # argparse's own refusals
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, (args, err)
        assert msg in err, (args, err)
    assert not list(tmp_path.rglob("*.parquet"))


def test_cli_runs_and_prints_the_table_last(tmp_path):
    res = _cli("run", "mismatch", "--cases", "3", "--rel", "0.3", "--horizon", "0.5",
               "--controllers", "exact", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    path = res.stdout.strip().splitlines()[-1]
    tab = pq.read_table(path)
    assert tab.num_rows == 6 and set(tab.column("tau_max").to_pylist()) == {0.0, shipped.TAU_MAX_SAT}


def test_random_goals_layout():
    """Goals in the square, starts within the radius of their goal, never at the goal's
    heading, wheels at rest; the same pair for the same (seed, case) wherever it runs."""
    st = shipped.posture_goals(cases=200)
    spec.validate(st)
    inp, arr = spec.case_block(st, range(spec.n_cases(st)))
    g = arr["goal"]
    assert np.abs(g[:, :2]).max() <= 20.0 and np.abs(g[:, 2]).max() <= np.pi
    assert np.abs(arr["x0"][:, :2] - g[:, :2]).max() <= 5.0
    dth = np.arctan2(np.sin(arr["x0"][:, 2] - g[:, 2]), np.cos(arr["x0"][:, 2] - g[:, 2]))
    assert (dth != 0).all() and (arr["x0"][:, 3:] == 0).all()
    assert np.unique(g, axis=0).shape[0] == 200
    np.testing.assert_array_equal(inp["goal_x"], g[:, 0])
    _, again = spec.case_block(st, [150, 7])
    np.testing.assert_array_equal(again["goal"], g[[150, 7]])
    np.testing.assert_array_equal(again["x0"], arr["x0"][[150, 7]])
    with pytest.raises(spec.InvalidStudy, match="needs a posture scenario"):
        spec.validate(spec.Study("g", "circle", ("exact",), st.samples, horizon=10.0))
    bad = dict(st.samples, start_radius=0.0)
    with pytest.raises(spec.InvalidStudy, match="start_radius"):
        spec.validate(spec.Study("g", "forward_parking", ("exact:park",), bad, horizon=10.0))


def test_variant_tags_reach_the_cases():
    """``float`` selects the float build and ``d_min=`` the emulated absolute threshold; the
    samples are the same for every variant."""
    st = _posture(controllers=("exact:raw", "exact:raw:float", "exact:park:float",
                               "exact:raw:d_min=1e-6"))
    spec.validate(st)
    _, arr = spec.case_block(st, range(spec.n_cases(st)))
    n = spec.n_samples(st)
    v = np.repeat(np.arange(4), n)
    assert (arr["precision_float"] == np.isin(v, (1, 2))).all()
    assert (arr["park_mode"] == (v == 2)).all()
    assert (arr["d_min"] == np.where(v == 3, 1e-6, 0.0)).all()
    for j in range(1, 4):
        np.testing.assert_array_equal(arr["x0"][j * n:(j + 1) * n], arr["x0"][:n])


def test_absolute_threshold_loses_the_goal_the_posture_mode_holds_it():
    """On a small grid over 30 s the raw law behind abs(D) < 1e-6 trips the singular status
    near the goal and loses it; the posture mode, double and float, holds every start within
    2 cm after the first reach; the baseline reports no status."""
    st = spec.Study("p", "forward_parking", ("exact:park", "exact:park:float",
                                             "exact:raw:d_min=1e-6", "aicardi"),
                    {"kind": "posture_grid", "nxy": 3, "nth": 2, "half_width": 5.0},
                    horizon=30.0, chunk=18)
    spec.validate(st)
    inp, arr = spec.case_block(st, range(spec.n_cases(st)))
    res = batch.run(arr)
    var = np.asarray(inp["variant"])
    after = np.nan_to_num(res["max_error_after_reach"], nan=np.inf)
    held = res["held_to_end"].astype(bool) & (after <= batch.HOLD_TOL)
    for v in ("exact:park", "exact:park:float"):
        assert held[var == v].all(), v
    old = var == "exact:raw:d_min=1e-6"
    assert (res["status_count"][old, 2] > 0).any() and not held[old].all()
    assert (res["worst_status"][var == "aicardi"] == 0).all()


def test_unknown_keys_are_refused_with_exit_2(tmp_path, capsys):
    """A typo changes nothing silently: an unknown key in samples (e.g. "param" for
    "params") or at the top level of a study file exits 2 naming the key (the process for
    the first, its main() in this process for the second)."""
    from studies.__main__ import main
    base = {"name": "typo", "scenario": "circle", "controllers": ["exact"],
            "samples": {"kind": "mismatch", "draws": 3, "rel": 0.2, "seed": 1, "params": ["r"]},
            "horizon": 0.5}
    for n, (change, key) in enumerate(((
            {"samples": dict(base["samples"], param=["r"])}, "'param'"),
            ({"horizn": 2.0}, "'horizn'"))):
        f = tmp_path / f"study{n}.json"
        f.write_text(json.dumps({**base, **change}))
        argv = ["run", str(f), "--out", str(tmp_path / "out")]
        if n == 0:
            res = _cli(*argv)
            code, err = res.returncode, res.stderr
        else:
            code, err = main(argv), capsys.readouterr().err
        assert code == 2, err
        assert f"unknown key {key}" in err, err
    assert not list(tmp_path.rglob("*.parquet"))
    with pytest.raises(spec.InvalidStudy, match="unknown key 'nn'"):
        spec.validate(spec.Study("s", "circle", ("exact",), {"kind": "seeds", "n": 2, "seed": 0, "nn": 3}))


def test_a_worker_process_does_not_import_sympy():
    """What a Dask worker imports to run a chunk (the engine, the batch driver, the CLIs'
    modules) leaves SymPy out: 2.5 s less per worker or command start-up."""
    code = ("import sys, studies.engine, studies.__main__, harness.batch, harness.__main__; "
            "print(sorted(m for m in sys.modules if m == 'sympy' or m.startswith('sympy.')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=csim.ROOT, env={**os.environ, "PYTHONPATH": str(csim.ROOT)})
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]", res.stdout
