"""The robust variant (an extension beyond the paper): the torque limit, the status codes of
its entry point, and the closed loop under parameter mismatch (C harness)."""
import math
import pathlib

import numpy as np
import pytest

from codegen import clib, sampling
from codegen.sx import function_to_casadi
from derive import ext_robust as R
from derive.model import FunctionSpec, Port, build_model
from harness import csim, metrics
from harness.scenarios import InvalidScenario, parse_assignments, problems, scenario

WMR_OK, E_NONFINITE_IN, E_SINGULAR, E_NONFINITE_OUT, E_BAD_PARAM = 0, 1, 2, 3, 4
N = 300


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    path = clib.build_shared(tmp_path_factory.mktemp("lib"))
    return clib.WMRLib(path, build_model().functions)


@pytest.fixture(scope="module")
def spec():
    return build_model().function("ctrl_robust")


def _inputs(spec, n=N, seed=11):
    return sampling.sample_inputs(spec, n, seed)


def _names(spec):
    return [p.name for p in spec.inputs]


def _unlimited_tau(spec, ins, bounded=True):
    """The law's torque beta^-1 (u - alpha) without the limit, from the SymPy model
    (``bounded=False``: the recursion without the bounded virtual controls)."""
    c = R.controller(bounded)
    sp_ = FunctionSpec("tau_unlimited", spec.inputs,
                       (Port("tau", tuple(c["tau"]), ("tau_r", "tau_l"), ("N*m",) * 2, ""),),
                       "", "")
    return sampling.casadi_eval(function_to_casadi(sp_), ins)[0]


def test_infinite_limit_gives_the_unlimited_law_exactly(lib, spec):
    ins = _inputs(spec)
    ins[_names(spec).index("lim")][:, 0] = np.inf
    st, (tau, diag, _) = lib.call("ctrl_robust", ins)
    ok = st == WMR_OK
    assert ok.mean() > 0.9
    want = _unlimited_tau(spec, ins, bounded=False)
    assert np.all(diag[ok, R.DIAGNOSTICS.index("sigma")] == 1.0)
    assert np.max(sampling.rel_error(tau[ok], want[ok])) < 1e-12


def test_finite_limit_bounds_the_damping_terms(lib, spec):
    """With a finite limit the law is not the unbounded one: its damping terms are bounded
    (eps = EPS_PER_NM tau_max), so far from the reference it asks for less torque."""
    ins = _inputs(spec, seed=13)
    ins[_names(spec).index("lim")][:, 0] = 1.5
    free = _unlimited_tau(spec, ins, bounded=False)
    bnd = _unlimited_tau(spec, ins, bounded=True)
    ok = np.all(np.isfinite(free) & np.isfinite(bnd), axis=1)
    assert ok.mean() > 0.9
    differ = np.max(np.abs(bnd[ok] - free[ok]) / (1 + np.abs(free[ok])), axis=1) > 1e-6
    assert differ.mean() > 0.5


def test_finite_limit_bounds_and_keeps_direction(lib, spec):
    ins = _inputs(spec, seed=12)
    lim = ins[_names(spec).index("lim")]
    lim[:, 0] = 1.5
    st, (tau, diag, _) = lib.call("ctrl_robust", ins)
    ok = st == WMR_OK
    assert np.all(np.abs(tau[ok]) <= 1.5 * (1 + 1e-12))
    want = _unlimited_tau(spec, ins)[ok]
    limited = np.max(np.abs(want), axis=1) > 1.5
    assert limited.sum() > 10
    sig = diag[ok, R.DIAGNOSTICS.index("sigma")]
    assert np.all(sig[limited] < 1.0)
    assert np.max(sampling.rel_error(tau[ok], want * sig[:, None])) < 1e-12


@pytest.mark.parametrize("real", ("double", "float"))
@pytest.mark.parametrize("port,entry,value,status", [
    ("lim", "tau_max", 0.0, E_BAD_PARAM), ("lim", "tau_max", -1.0, E_BAD_PARAM),
    ("lim", "tau_max", -np.inf, E_BAD_PARAM), ("lim", "tau_max", np.nan, E_NONFINITE_IN),
    ("lim", "b_lo", 1.5, E_BAD_PARAM), ("lim", "b_lo", 2.0, E_BAD_PARAM),  # b_lo >= b_hi = 1.5
    ("lim", "b_hi", 0.05, E_BAD_PARAM), ("lim", "h", 0.0, E_BAD_PARAM),
    ("lim", "chi1_max", 0.0, E_BAD_PARAM), ("cs", "chi1", np.nan, E_NONFINITE_IN),
    ("cs", "b_hat", np.inf, E_NONFINITE_IN), ("cs", "b_hat", 0.0, E_BAD_PARAM),
    ("g", "l_o", 0.0, E_BAD_PARAM), ("g", "c1", -1.0, E_BAD_PARAM)])
def test_bad_input_gives_status_zero_torque_and_keeps_state(lib, spec, real, port, entry, value,
                                                            status):
    ins = [a[:1].copy() for a in _inputs(spec, 1, seed=5)]
    ins[_names(spec).index("lim")][0, 5] = 1.5
    ins[_names(spec).index("lim")][0, 4] = 0.05
    pi = _names(spec).index(port)
    ins[pi][0, spec.inputs[pi].names.index(entry)] = value
    st, (tau, diag, cs_next) = lib.call("ctrl_robust", ins, real)
    assert st[0] == status
    assert np.all(tau == 0.0)
    cs = ins[_names(spec).index("cs")][0]
    if np.all(np.isfinite(cs)):
        np.testing.assert_array_equal(cs_next[0], cs.astype(np.float32 if real == "float"
                                                           else np.float64))
    else:
        assert np.all(cs_next[0] == 0.0)


def test_valid_point_is_accepted_and_state_advances(lib, spec):
    ins = [a[:1].copy() for a in _inputs(spec, 1, seed=5)]
    st, (tau, _, cs_next) = lib.call("ctrl_robust", ins)
    assert st[0] == WMR_OK and np.all(np.isfinite(tau))
    assert not np.array_equal(cs_next[0], ins[_names(spec).index("cs")][0])


# ---------------------------------------------------------------- closed loop (C harness)
def _run(tmp_path, sc, name):
    out = tmp_path / f"{name}.csv"
    meta = csim.run(sc, out)
    return meta, csim.read_csv(out) if hasattr(csim, "read_csv") else None


def _final_error(csv):
    with open(csv) as fh:
        head = fh.readline().strip().split(",")
        last = None
        for line in fh:
            if line.strip():
                last = line
    row = dict(zip(head, map(float, last.split(","))))
    return math.hypot(row["x_e"], row["y_e"]), row


P_CTRL = (0.06, 0.135, 4.4, 2.2, 0.055)   # r +20 %, m +10 %, I -12 %, d +10 %


def test_mismatch_run_robust_removes_the_offset(tmp_path):
    base = dict(t_end=40.0, out_every=100, p_ctrl=P_CTRL)
    for ctrl in ("exact", "robust"):
        csim.run(scenario("circle", ctrl, **base), tmp_path / f"{ctrl}.csv")
    e_exact, _ = _final_error(tmp_path / "exact.csv")
    e_rob, _ = _final_error(tmp_path / "robust.csv")
    assert e_exact > 0.1          # the exact law keeps a rotated-position offset
    assert e_rob < 0.02           # the robust variant is at the 1 cm floor of theta_r = 5 t


@pytest.mark.parametrize("p_ctrl", (None, P_CTRL))
def test_sec6_start_under_a_1p5_Nm_limit_recovers(tmp_path, p_ctrl):
    """From the Sec. 6 start the law asks ~95 N m; with 1.5 N m per wheel the scaled torque
    alone (no bounded virtual controls) diverges within 40 s. The bounded law recovers:
    torque within the limit, at the 1 cm floor of theta_r = 5 t after 40 s."""
    over = dict(t_end=40.0, out_every=10, tau_max=1.5)
    if p_ctrl:
        over["p_ctrl"] = p_ctrl
    meta = csim.run(scenario("circle", "robust", **over), tmp_path / "s.csv")
    assert not meta["diverged"]
    assert meta["worst_status"] == 0
    e, _ = _final_error(tmp_path / "s.csv")
    assert e < 0.02
    d = csim.load_csv(tmp_path / "s.csv")
    assert np.max(d["tau_abs_max_win"]) <= 1.5 * (1 + 1e-12)


def test_tangent_heading_with_mismatch_reaches_1mm(tmp_path):
    sc = parse_assignments(["scenario=circle", "controller=robust", "heading=tangent",
                            f"p_ctrl={','.join(map(str, P_CTRL))}", "out_every=1000"])
    sc = sc.with_(x0=(0.3, -0.7, math.pi / 2 - 0.01, 0.0, 0.0))
    assert sc.rp[2] == pytest.approx(math.pi / 2) and sc.rp[3] == sc.rp[1]
    csim.run(sc, tmp_path / "t.csv")
    e, _ = _final_error(tmp_path / "t.csv")
    assert e < 1e-3


def test_cli_keys_are_validated():
    sc = scenario("circle", "robust")
    assert problems(sc) == []
    assert any("p_ctrl" in m for m in problems(sc.with_(p_ctrl=(0.05, -1, 4, 2.5, 0.05))))
    assert any("robust_g" in m for m in problems(sc.with_(robust_g=(1, 1, 0, 1))))
    assert any("b_range" in m for m in problems(sc.with_(b_range=(1.5, 0.5))))
    assert parse_assignments(["scenario=lemniscate", "heading=tangent"]).ref_code == \
        "lemniscate_tangent"
    with pytest.raises(InvalidScenario):
        parse_assignments(["scenario=forward_parking", "heading=tangent"])
    with pytest.raises(InvalidScenario):
        parse_assignments(["scenario=circle", "heading=sideways"])
    with pytest.raises(InvalidScenario):
        scenario("forward_parking", "robust")


def test_batch_driver_runs_robust_as_the_harness(tmp_path):
    """The shared loop (wmr_loop.c) runs the robust variant the same way from the CSV
    harness and from the batch driver: mismatch, torque limit, float, tangent heading."""
    from harness import batch
    scs = [scenario("circle", "robust", t_end=5.0, p_ctrl=P_CTRL),
           scenario("circle", "robust", t_end=5.0, p_ctrl=P_CTRL, tau_max=1.5),
           scenario("circle", "robust", "float", t_end=5.0),
           scenario("lemniscate", "robust", t_end=5.0, robust_g=(2.0, 0.5, 5.0, 0.5)),
           parse_assignments(["scenario=circle", "controller=robust", "heading=tangent",
                              f"p_ctrl={','.join(map(str, P_CTRL))}", "t_end=5"]).with_(
                                  x0=(0.3, -0.7, math.pi / 2 - 0.01, 0.0, 0.0))]
    res = batch.run(np.concatenate([batch.cases(sc) for sc in scs]))
    for i, sc in enumerate(scs):
        meta = csim.run(sc, tmp_path / f"r{i}.csv")
        m = metrics.compute(csim.load_csv(meta["csv"]), meta)
        r = res[i]
        assert bool(r["diverged"]) == m["diverged"] and r["worst_status"] == m["worst_status"]
        assert list(r["status_count"]) == meta["status_counts"], i
        for a in ("rmse_x", "rmse_y", "rmse_theta", "final_position_error", "peak_abs_tau"):
            np.testing.assert_allclose(r[a], m[a], rtol=1e-12, atol=0, err_msg=f"{i} {a}")
    # the mismatch run differs from the matched one: p_ctrl reaches the controller
    assert res[0]["rmse_x"] != batch.run(batch.cases(scs[0], p_ctrl=scs[0].p))[0]["rmse_x"]
    # the limit acts inside the law: no sample above tau_max
    assert res[1]["peak_abs_tau"] <= 1.5


def test_batch_check_refuses_bad_robust_fields():
    from harness import batch
    sc = scenario("circle", "robust", t_end=1.0)
    for col, msg in ((dict(robust_g=(1.0, 1.0, 0.0, 1.0)), "robust_g"),
                     (dict(chi_max=(0.0, 1.0)), "chi_max"),
                     (dict(b_range=(1.5, 0.5)), "b_range"),
                     (dict(reference="posture"), "tracking controller"),
                     (dict(k=(1.0, 1.0, 0.0, 1.0, 1.0)), "gains")):
        with pytest.raises(batch.BatchError, match=msg):
            batch.check(batch.cases(sc, **col))


def test_python_loop_refuses_what_it_cannot_run():
    from harness import pysim
    with pytest.raises(ValueError, match="robust"):
        pysim.simulate(scenario("circle", "robust", t_end=0.1))
    with pytest.raises(ValueError, match="p_ctrl"):
        pysim.simulate(scenario("circle", "exact", t_end=0.1, p_ctrl=P_CTRL))


@pytest.mark.parametrize("real", ["double", "float"])
def test_state_update_in_place(lib, spec, real):
    """cs_next may be cs: a refused call leaves it as it was (it used to zero it, and the next
    call then refused b_hat = 0 for ever), an accepted one equals the separate-buffer result."""
    import ctypes
    ct = ctypes.c_double if real == "double" else ctypes.c_float
    fn = getattr(lib.lib, "wmr_ctrl_robust" + ("" if real == "double" else "_f"))
    fn.restype = ctypes.c_int
    names = _names(spec)
    ins = [a[:1].copy() for a in _inputs(spec, 1, seed=5)]
    ins[names.index("lim")][0, 5] = 1.5
    ins[names.index("lim")][0, 4] = 0.05
    arr = lambda v: (ct * len(v))(*[ct(float(a)) for a in v])   # noqa: E731
    _, (_, _, cs_sep) = lib.call("ctrl_robust", ins, real)
    for bad in (False, True):
        args = [arr(a[0]) for a in ins]
        if bad:
            args[names.index("lim")][0] = 0.0                          # tau_max = 0: refused
        cs = args[names.index("cs")]
        before = list(cs[:])
        tau, diag = (ct * 2)(), (ct * 8)()
        st = fn(*args, tau, diag, cs)
        if bad:
            assert st == E_BAD_PARAM and list(cs[:]) == before
        else:
            assert st == WMR_OK
            np.testing.assert_array_equal(np.array(cs[:]), cs_sep[0])
