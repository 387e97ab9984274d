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


# ----------------------------------------------------------------------------- posture under limits
def _approach(api, pose, goal, lim, d):
    plan, T = (api.ct * 9)(), (api.ct * 1)()
    st = api.fn("approach_plan")(api.arr(pose), api.arr(goal), api.arr(lim), api.arr([d]), plan,
                                 T)
    return st, np.array(plan[:], float), float(T[0])


def _ref_at(api, plan, t):
    ref = (api.ct * 10)()
    assert api.fn("approach_ref")(api.arr([t]), api.arr(plan), ref) == OK
    return np.array(ref[:], float)


def test_a_planned_approach_ends_at_the_goal_within_its_limits(lib):
    """wmr_approach_plan / wmr_approach_ref (double): forward and backward plans end at the
    goal pose; the jet's rates are the derivatives of its values (central differences);
    speeds and accelerations stay within PLAN_SHARE of the limits."""
    api = API(lib, "double")
    rng = np.random.default_rng(8)
    lim = [0.4, 1.5, 0.8, 0.3]
    share = X.PLAN_SHARE
    for _ in range(40):
        pose = [rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi)]
        goal = [rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi)]
        for d in (1.0, -1.0):
            st, plan, T = _approach(api, pose, goal, lim, d)
            assert st == OK and T > 0
            end = _ref_at(api, plan, T + 1.0)
            assert math.hypot(end[0] - goal[0], end[3] - goal[1]) < 1e-9
            assert abs(math.remainder(end[6] - goal[2], 2 * math.pi)) < 1e-9
            assert np.abs(end[[1, 2, 4, 5, 7, 8]]).max() < 1e-12     # at rest after the plan
            h = 1e-5
            for t in rng.uniform(0, T, 20):
                a, b, c = (_ref_at(api, plan, t + s) for s in (-h, 0.0, h))
                for j in (0, 1, 3, 4, 6, 7):
                    assert (c[j] - a[j]) / (2 * h) == pytest.approx(b[j + 1], abs=1e-4)
                assert math.hypot(b[1], b[4]) <= share * lim[0] * (1 + 1e-9)
                assert abs(b[7]) <= share * lim[1] * (1 + 1e-9)
                assert math.hypot(b[2], b[5]) <= share * lim[2] * (1 + 1e-6)
                assert abs(b[8]) <= share * lim[3] * (1 + 1e-6)


def test_track_limits_follow_the_context(api):
    """wmr_track_limits: finite where the context limits, +inf where it does not; a tighter
    torque limit gives smaller accelerations; the motor line bounds the speed."""
    lim = (api.ct * 4)()
    c = api.ctx()
    assert api.fn("track_limits")(c, lim) == OK
    assert all(math.isinf(v) for v in lim[:])
    c1, c2 = api.ctx(tau_max=0.5), api.ctx(tau_max=0.15, motor=(1.4, 20.0))
    l1, l2 = (api.ct * 4)(), (api.ct * 4)()
    assert api.fn("track_limits")(c1, l1) == OK and api.fn("track_limits")(c2, l2) == OK
    assert math.isinf(l1[0]) and all(math.isfinite(v) for v in l1[1:])
    assert all(math.isfinite(v) for v in l2[:])
    assert l2[2] < l1[2] and l2[3] < l1[3] and l2[1] < l1[1]
    assert api.fn("track_limits")(None, lim) == E_CTX and list(lim) == [0, 0, 0, 0]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_posture_under_a_limit_parks_from_random_starts_on_the_derived_plant(precision):
    """wmr_posture_step with 0.5 N m: the Sec. 6 parking starts and random start/goal pairs
    (within 2 m, any headings) are reached within 1 cm / 1 deg and held, every torque within
    the limit; without the limit the same starts ask tens of N m (the law (62))."""
    rng = np.random.default_rng(21)
    n = 8
    rows = []
    for name in ("forward_parking", "parallel_parking"):
        keys = [f"scenario={name}", "controller=exact", "t_end=90", "tau_max=0.5",
                "heading=wrapped", f"precision={precision}"]
        goal = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n),
                                rng.uniform(-math.pi, math.pi, n)])
        r, a = 2 * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(-math.pi, math.pi, n)
        x0 = np.column_stack([goal[:, 0] + r * np.cos(a), goal[:, 1] + r * np.sin(a),
                              rng.uniform(-math.pi, math.pi, n), np.zeros(n), np.zeros(n)])
        goal[0], x0[0] = 0.0, _cases(keys)["x0"][0]        # the Sec. 6 start itself
        rows.append(batch.run(batch.cases(parse_assignments(keys), n, goal=goal, x0=x0)))
    for res in rows:
        assert not res["diverged"].any()
        assert (res["peak_abs_tau"] <= 0.5 * (1 + 1e-6)).all()
        assert (res["reached_at"] <= 90).all()
        assert (res["max_error_after_reach"] <= 0.02).all() and res["held_to_end"].all()
    free = batch.run(_cases(["scenario=forward_parking", "controller=exact", "t_end=1"]))
    assert free["peak_abs_tau"][0] > 10       # the check can fail: the law unlimited


def _closed_loop(api, c, x0, ref_of_t, t_end, dt=1e-3):
    """The derived plant (one classical Runge-Kutta step of wmr_plant, double, per period)
    under wmr_track_step of ``api``'s build, the torque held over the period, the heading
    wrapped as a sensor gives it; returns the final state and the largest torque."""
    plant = getattr(api.lib, "wmr_plant")
    plant.restype = ctypes.c_int
    D = ctypes.c_double
    p = (D * 5)(*P.table1().as_tuple())
    s = api.state(c)
    x = np.array(x0, float)
    peak = 0.0
    td, xd, out = (D * 2)(), (D * 5)(), (D * 5)()

    def f(xv):
        xd[:] = xv.tolist()
        assert plant(xd, td, p, out) == OK
        return np.array(out[:])
    for i in range(int(round(t_end / dt))):
        xm = x.copy()
        xm[2] = math.atan2(math.sin(x[2]), math.cos(x[2]))
        st, tau, _ = api.track(c, s, xm, ref_of_t(i * dt))
        assert st == OK
        peak = max(peak, float(np.max(np.abs(tau))))
        td[:] = [float(v) for v in tau]
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x, peak


@pytest.mark.parametrize("real", ["double", "float"])
def test_a_straight_line_from_any_start(lib, real):
    """A straight path with its tangent heading (theta_r' = 0: where the paper's law is
    singular, T0) at 0.15 m/s under 0.5 N m and a motor line, from starts beside, behind
    and facing away: reached within 1 cm in 40 s, every torque within the limit.  (The
    Table 1 robot's heading-acceleration budget, 0.32 rad/s^2 from its I = 2.5 kg m^2, bounds
    how fast a path it joins from any start: at 0.29 m/s a start facing away ends in a
    heading limit cycle; measured, not claimed.)"""
    api = API(lib, real)
    c = api.ctx(tau_max=0.5, motor=(1.4, 20.0))
    v = 0.15

    def line(t):
        return [v * t, v, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    for x0 in ([0.0, 0.0, 0.0, 0, 0], [-0.5, 1.2, 2.5, 0, 0], [0.3, -0.4, -3.0, 0, 0]):
        x, peak = _closed_loop(api, c, x0, line, 40.0)
        assert peak <= 0.5 + 1e-6
        assert math.hypot(x[0] - v * 40.0, x[1] - 0.5) < 0.01


def test_a_state_from_a_limited_approach_is_not_resumed_without_a_limit(api):
    """The posture mode's approach belongs to a limited context: a state left in
    WMR_MODE_APPROACH, stepped on a context whose limits were removed, runs the paper's law
    (a mode 0, 1 or 2), never reports the approach (a regression the fuzzer found)."""
    c = api.ctx(tau_max=0.5)
    s = api.state(c)
    st, tau = api.posture(c, s, [1.0, -1.0, 0.5, 0.0, 0.0])
    assert st == OK
    # wmr_state: two check words (each as wide as the build's real), then the mode
    off = 2 * ctypes.sizeof(api.ct)
    mode = ctypes.c_int.from_buffer(s, off).value
    assert mode == 3                                  # WMR_MODE_APPROACH
    assert api.fn("set_torque_limit")(c, api.ct(math.inf)) == OK
    st, tau = api.posture(c, s, [1.0, -1.0, 0.5, 0.0, 0.0])
    assert st == OK and ctypes.c_int.from_buffer(s, off).value in (0, 1, 2)
