"""The tracking mode ``wmr_track_step`` and the limits of the context (generated C, both
builds, through ctypes): the limit contract at every call (tracking and posture mode), the
setters, the status rules, a heading in any representation, a refused call that loses
nothing, and the closed loop on the derived plant under torque limits (no divergence)."""
import ctypes
import math

import numpy as np
import pytest

from codegen import clib
from derive import ext_track as X
from derive import params as P
from harness import batch
from harness.scenarios import parse_assignments

OK, E_IN, E_SING, E_OUT, E_PARAM, E_CTX = 0, 1, 2, 3, 4, 5
NBUF = 4096
NKT = len(X.TGAINS)
NDIAG = 10


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return ctypes.CDLL(str(clib.build_shared(tmp_path_factory.mktemp("tracklib"))))


class API:
    def __init__(self, lib, real):
        self.real = real
        self.ct = ctypes.c_double if real == "double" else ctypes.c_float
        self.np = np.float64 if real == "double" else np.float32
        self.sfx = "" if real == "double" else "_f"
        self.lib = lib

    def fn(self, name):
        f = getattr(self.lib, f"wmr_{name}{self.sfx}")
        f.restype = ctypes.c_int
        return f

    def arr(self, v):
        return (self.ct * len(v))(*[self.ct(float(a)) for a in v])

    def ctx(self, tau_max=None, motor=None, h=1e-3, gains=None):
        c = ctypes.create_string_buffer(NBUF)
        p = P.table1().as_tuple()
        k = P.table2("tracking").as_tuple()
        assert self.fn("init")(c, self.arr(p), self.arr(k)) == OK
        if tau_max is not None:
            assert self.fn("set_torque_limit")(c, self.ct(tau_max)) == OK
        if motor is not None:
            assert self.fn("set_motor")(c, self.ct(motor[0]), self.ct(motor[1])) == OK
        if h is not None:
            assert self.fn("set_track_period")(c, self.ct(h)) == OK
        if gains is not None:
            assert self.fn("set_track_gains")(c, self.arr(gains)) == OK
        return c

    def state(self, c):
        s = ctypes.create_string_buffer(NBUF)
        assert self.fn("state_init")(c, s) == OK
        return s

    def track(self, c, s, x, ref):
        tau = (self.ct * 2)(7.0, 7.0)
        diag = (self.ct * NDIAG)(*([9.0] * NDIAG))
        st = self.fn("track_step")(c, s, self.arr(x), self.arr(ref), tau, diag)
        return st, np.array(tau[:], float), np.array(diag[:], float)

    def posture(self, c, s, x):
        tau = (self.ct * 2)(7.0, 7.0)
        st = self.fn("posture_step")(c, s, self.arr(x), tau, None)
        return st, np.array(tau[:], float)


@pytest.fixture(params=("double", "float"))
def api(lib, request):
    return API(lib, request.param)


def _available(api, lim, om):
    """The contract's per-wheel limit in the build's precision."""
    f = api.np
    tmax, ts, of = (f(v) for v in lim)
    out = tmax
    if ts > 0:
        line = ts * (f(1) - abs(f(om)) / of)
        line = line if line > 0 else f(0)
        out = min(out, line)
    return float(out)


def _random_sample(rng):
    x = [rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-40, 40),
         rng.uniform(-30, 30), rng.uniform(-30, 30)]
    ref = [rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3),
           rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-40, 40), rng.uniform(-8, 8),
           rng.uniform(-5, 5), rng.uniform(-5, 5)]
    return x, ref


def test_every_call_is_within_the_torque_limit_and_the_motor_line(api):
    """Random limits, random states and references, sequences of steps: abs(tau_i) never
    exceeds tau_max or tau_stall (1 - abs(omega_i)/omega_free), for the tracking mode and
    for the posture mode on the same context (the limit is active in most calls)."""
    rng = np.random.default_rng(11)
    active = 0
    for trial in range(60):
        tmax = float(rng.choice([rng.uniform(0.01, 2.0), math.inf]))
        motor = (rng.uniform(0.1, 3.0), rng.uniform(2.0, 40.0)) if rng.random() < 0.6 else None
        if math.isinf(tmax) and motor is None:
            tmax = 0.3
        c = api.ctx(tau_max=tmax, motor=motor)
        lim = (tmax, *(motor or (0.0, 0.0)))
        s, ps = api.state(c), api.state(c)
        for _ in range(25):
            x, ref = _random_sample(rng)
            st, tau, diag = api.track(c, s, x, ref)
            assert st == OK
            for j in range(2):
                assert abs(tau[j]) <= _available(api, lim, x[3 + j])
            active += diag[7] < 1
            pst, ptau = api.posture(c, ps, x)
            if pst == OK:
                for j in range(2):
                    assert abs(ptau[j]) <= _available(api, lim, x[3 + j])
    assert active > 500        # the contract was tested where it binds


def test_apply_limits_keeps_the_direction_and_reports_sigma(api):
    c = api.ctx(tau_max=0.5, motor=(1.0, 10.0))
    x = api.arr([0, 0, 0, 6.0, -2.0])          # available: 0.4 (right), 0.5 (left)
    tau = api.arr([2.0, -1.0])
    sig = api.ct(0)
    assert api.fn("apply_limits")(c, x, tau, ctypes.byref(sig)) == OK
    assert tau[0] == pytest.approx(0.4, rel=1e-6) and tau[1] == pytest.approx(-0.2, rel=1e-6)
    assert sig.value == pytest.approx(0.2, rel=1e-6)
    inside = api.arr([0.1, -0.1])
    assert api.fn("apply_limits")(c, x, inside, None) == OK
    assert list(inside) == pytest.approx([0.1, -0.1])
    nan = api.arr([math.nan, 0.0])
    assert api.fn("apply_limits")(c, x, nan, ctypes.byref(sig)) == E_IN
    assert list(nan) == [0.0, 0.0] and sig.value == 0.0


def test_setters_refuse_bad_values_and_leave_the_context_unchanged(api):
    c = api.ctx(tau_max=0.5, motor=(1.0, 10.0))
    before = bytes(c.raw)
    for v in (0.0, -1.0, math.nan, -math.inf):
        assert api.fn("set_torque_limit")(c, api.ct(v)) == E_PARAM
    for a, b in ((1.0, 0.0), (0.0, 1.0), (-1.0, 5.0), (math.inf, 5.0), (1.0, math.nan)):
        assert api.fn("set_motor")(c, api.ct(a), api.ct(b)) == E_PARAM
    for h in (0.0, -1e-3, math.inf, math.nan):
        assert api.fn("set_track_period")(c, api.ct(h)) == E_PARAM
    good = list(X.DEFAULT_TGAINS)
    for j in range(NKT):
        bad = list(good)
        bad[j] = -1.0
        assert api.fn("set_track_gains")(c, api.arr(bad)) == E_PARAM
    bad = list(good)
    bad[0] = math.nan
    assert api.fn("set_track_gains")(c, api.arr(bad)) == E_PARAM
    assert bytes(c.raw) == before
    assert api.fn("set_torque_limit")(c, api.ct(math.inf)) == OK      # +inf: no limit
    assert api.fn("set_motor")(c, api.ct(0.0), api.ct(0.0)) == OK       # off
    assert api.fn("set_torque_limit")(None, api.ct(1.0)) == E_CTX


def test_status_rules_and_a_refused_call_loses_nothing(api):
    x, ref = [0.3, -0.7, 0.6, 0.0, 0.0], [1, 0, -0.0025, 0, 0.05, 0, 1.57, 0.05, 0, 0]
    c = api.ctx(h=None)
    s = api.state(c)
    st, tau, diag = api.track(c, s, x, ref)
    assert st == E_CTX and list(tau) == [0, 0] and not diag.any()     # no period set
    c = api.ctx(tau_max=0.5)
    s1, s2 = api.state(c), api.state(c)
    for _ in range(5):
        assert api.track(c, s1, x, ref)[0] == OK
        assert api.track(c, s2, x, ref)[0] == OK
    bad = list(x)
    bad[2] = math.nan
    st, tau, diag = api.track(c, s2, bad, ref)
    assert st == E_IN and list(tau) == [0, 0] and not diag.any()
    st, tau, diag = api.track(c, s2, x, [math.inf] + ref[1:])
    assert st == E_IN and list(tau) == [0, 0]
    assert bytes(s1.raw) == bytes(s2.raw)            # the refused calls changed nothing
    a, b = api.track(c, s1, x, ref), api.track(c, s2, x, ref)
    assert np.array_equal(a[1], b[1])
    tau = (api.ct * 2)(7, 7)
    assert api.fn("track_step")(c, s1, api.arr(x), None, tau, None) == E_CTX
    assert list(tau) == [0, 0]
    assert api.fn("track_step")(None, s1, api.arr(x), api.arr(ref), tau, None) == E_CTX
    assert api.fn("track_step")(c, None, api.arr(x), api.arr(ref), None, None) == E_CTX
    garbage = ctypes.create_string_buffer(b"\xa5" * NBUF, NBUF)
    assert api.fn("track_step")(c, garbage, api.arr(x), api.arr(ref), tau, None) == E_CTX


def test_heading_in_any_representation_gives_the_same_torques(api):
    """theta + 2 pi n and theta_r + 2 pi m (independently, every call): the same torques
    to round-off along a sequence of steps (the state does not hold the heading)."""
    rng = np.random.default_rng(5)
    c = api.ctx(tau_max=0.5)
    base, shifted = api.state(c), api.state(c)
    tol = 1e-9 if api.real == "double" else 2e-3
    worst = 0.0
    for i in range(200):
        x, ref = _random_sample(rng)
        x[2] = rng.uniform(-math.pi, math.pi)
        ref[6] = rng.uniform(-math.pi, math.pi)
        xs, rs = list(x), list(ref)
        xs[2] += 2 * math.pi * int(rng.integers(-3, 4))
        rs[6] += 2 * math.pi * int(rng.integers(-3, 4))
        st1, t1, _ = api.track(c, base, x, ref)
        st2, t2, _ = api.track(c, shifted, xs, rs)
        assert st1 == st2 == OK
        worst = max(worst, float(np.max(np.abs(t1 - t2))) / max(1.0, float(np.max(np.abs(t1)))))
    assert worst < tol


def _cases(keys, n=1):
    sc = parse_assignments(keys)
    return batch.cases(sc, n)


@pytest.mark.parametrize("scenario", ["circle", "lemniscate"])
def test_no_divergence_on_the_derived_plant_under_torque_limits(scenario):
    """Own plant, limits 0.15-1.5 N m, the Sec. 6 start and perturbed starts, a wrapped
    heading: no divergence, every torque within the limit; where the limit lets the robot
    turn at the reference's 5 rad/s (0.5, 1.5 N m) the error ends within 5 cm (the
    lemniscate with the paper's wheel-speed noise); at 0.15 N m (heading-rate limit 3 rad/s,
    below the reference's, and the noise alone asks more than the budgets) it only stays
    finite and within the limit."""
    rng = np.random.default_rng(3)
    keys = [f"scenario={scenario}", "controller=track", "t_end=60", "heading=wrapped"]
    rows = []
    for tmax in (0.15, 0.5, 1.5):
        cs = _cases(keys + [f"tau_max={tmax}"], 8)
        cs["x0"][1:, 0] += rng.uniform(-1, 1, 7)
        cs["x0"][1:, 1] += rng.uniform(-1, 1, 7)
        cs["x0"][1:, 2] = rng.uniform(-math.pi, math.pi, 7)
        rows.append((tmax, batch.run(cs)))
    for tmax, res in rows:
        assert not res["diverged"].any()
        assert (res["peak_abs_tau"] <= tmax * (1 + 1e-12)).all()
        if tmax >= 0.5:
            assert (res["final_position_error"] < 0.05).all()


def test_the_paper_laws_clipped_diverge_where_the_tracking_mode_does_not():
    """The check can fail: the exact law clipped to 0.5 N m on the same start diverges or
    ends far off, the tracking mode holds (both on the derived plant, 60 s)."""
    base = ["scenario=circle", "t_end=60", "tau_max=0.5", "heading=wrapped"]
    ex = batch.run(_cases(base + ["controller=exact"]))
    tr = batch.run(_cases(base + ["controller=track"]))
    assert ex["diverged"][0] or ex["final_position_error"][0] > 0.1
    assert not tr["diverged"][0] and tr["final_position_error"][0] < 0.03
