"""The init-once context, the caller-owned state and the per-period steps of the generated C
(host shared library through ctypes; the structs are treated as opaque buffers).

* ``wmr_init`` validates once; a failed init leaves a context that every step refuses;
  zeroed or garbage contexts and states give WMR_E_BAD_CTX and zero torque.
* ``wmr_ctrl_*_step`` equals the pure ``wmr_ctrl_*`` at random points (diag may be NULL).
* ``wmr_posture_step``: the law on the state in the goal frame while running, the damping
  torque while parked, the hysteresis of the terminal mode, validated setters that lose
  nothing on bad input, the early park when the law would ask for a large phi2 near the
  goal, the turn in place first when the law would ask for a large phi2 far from the goal,
  and the wheel speeds from successive poses.
"""
import ctypes
import math

import numpy as np
import pytest

from codegen import clib, sampling
from derive import params as P

from _codegen_common import model

OK, E_IN, E_SING, E_OUT, E_PARAM, E_CTX = 0, 1, 2, 3, 4, 5
LAW, PARKED, TURN = 0, 1, 2
NO_TURN = (1e30, 0.785)  # phi2_turn, th_turn: the turn in place never triggers
NBUF = 4096            # bytes; larger than wmr_ctx / wmr_state of either build
PRECISIONS = ("double", "float")


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return ctypes.CDLL(str(clib.build_shared(tmp_path_factory.mktemp("ctxlib"))))


class API:
    """Typed access to one build (double or float) of the context API."""

    def __init__(self, lib, real):
        self.real = real
        self.ct = ctypes.c_double if real == "double" else ctypes.c_float
        self.dt = np.float64 if real == "double" else np.float32
        self.sfx = "" if real == "double" else "_f"
        self.lib = lib

    def fn(self, name):
        f = getattr(self.lib, f"wmr_{name}{self.sfx}")
        f.restype = ctypes.c_int
        return f

    def arr(self, v):
        return (self.ct * len(v))(*[self.ct(float(a)) for a in v])

    @staticmethod
    def buf(fill=0):
        return ctypes.create_string_buffer(bytes([fill]) * NBUF, NBUF)

    def init(self, p, k):
        ctx = self.buf()
        return self.fn("init")(ctx, self.arr(p), self.arr(k)), ctx

    def step(self, name, ctx, x, ref, want_diag=True):
        tau = (self.ct * 2)(7.0, 7.0)
        diag = (self.ct * 8)(*([9.0] * 8)) if want_diag else None
        st = self.fn(f"ctrl_{name}_step")(ctx, self.arr(x), self.arr(ref), tau, diag)
        return st, np.array(tau[:]), (np.array(diag[:7]) if want_diag else None)

    def pure(self, name, x, ref, p, k):
        tau, diag = (self.ct * 2)(), (self.ct * 7)()
        st = self.fn(f"ctrl_{name}")(self.arr(x), self.arr(ref), self.arr(p), self.arr(k),
                                     tau, diag)
        return st, np.array(tau[:]), np.array(diag[:])

    def posture(self, ctx, state, x):
        tau = (self.ct * 2)(7.0, 7.0)
        diag = (self.ct * 8)(*([9.0] * 8))
        st = self.fn("posture_step")(ctx, state, self.arr(x), tau, diag)
        return st, np.array(tau[:]), np.array(diag[:])

    def state(self, ctx):
        s = self.buf(0xA5)
        return self.fn("state_init")(ctx, s), s


def _pk():
    return P.table1().as_tuple(), P.table2("posture").as_tuple()


@pytest.fixture(params=PRECISIONS)
def api(lib, request):
    return API(lib, request.param)


# ----------------------------------------------------------------------------- init
def test_init_validates_once_and_a_failed_init_is_refused_by_every_step(api):
    p, k = _pk()
    x, ref = [0.3, -0.2, 0.5, 1.0, -1.0], [0.0] * 10
    assert api.init(p, k)[0] == OK
    cases = []
    for i in range(5):
        for bad in (0.0, -1.0, math.nan, math.inf):
            if i == 4 and bad == 0.0:
                continue            # d = 0 is allowed
            pb = list(p)
            pb[i] = bad
            cases.append((pb, k))
    for i in range(5):
        for bad in (0.0, -2.0, math.nan, -math.inf):
            kb = list(k)
            kb[i] = bad
            cases.append((p, kb))
    for pb, kb in cases:
        st, ctx = api.init(pb, kb)
        assert st == E_PARAM, (pb, kb)
        for name in ("exact", "paper"):
            s, tau, diag = api.step(name, ctx, x, ref)
            assert s == E_CTX and (tau == 0).all() and (diag == 0).all()
        assert api.fn("state_init")(ctx, api.buf()) == E_CTX
    assert api.fn("init")(None, api.arr(p), api.arr(k)) == E_CTX
    assert api.fn("init")(api.buf(), None, api.arr(k)) == E_PARAM


def test_zeroed_or_garbage_contexts_and_states_are_refused(api):
    x, ref = [0.3, -0.2, 0.5, 1.0, -1.0], [0.0] * 10
    rng = np.random.default_rng(5)
    bufs = [api.buf(0), api.buf(0xFF)]
    for _ in range(50):
        b = api.buf()
        b.raw = rng.integers(0, 256, NBUF, dtype=np.uint8).tobytes()
        bufs.append(b)
    for ctx in bufs:
        for name in ("exact", "paper"):
            s, tau, _ = api.step(name, ctx, x, ref)
            assert s == E_CTX and (tau == 0).all()
        assert api.posture(ctx, api.buf(), x)[0] == E_CTX
        for setter, arg in (("set_goal", api.arr([1, 2, 3])), ("set_park", api.arr([0.1] * 10))):
            assert api.fn(setter)(ctx, arg) == E_CTX
    p, k = _pk()
    _, good = api.init(p, k)
    for state in bufs:
        s, tau, diag = api.posture(good, state, x)
        assert s == E_CTX and (tau == 0).all() and (diag[:7] == 0).all()
    assert api.posture(good, None, x)[0] == E_CTX
    s, tau, _ = api.step("exact", None, x, ref)
    assert s == E_CTX


def test_step_equals_the_pure_function_and_diag_may_be_null(api):
    for name in ("exact", "paper"):
        spec = model().function(f"ctrl_{name}")
        xs, refs, ps, ks = sampling.sample_inputs(spec, 300, seed=31)
        for x, ref, p, k in zip(xs, refs, ps, ks):
            st0, tau0, diag0 = api.pure(name, x, ref, p, k)
            st, ctx = api.init(p, k)
            assert st == OK
            st1, tau1, diag1 = api.step(name, ctx, x, ref)
            st2, tau2, _ = api.step(name, ctx, x, ref, want_diag=False)
            assert st0 == st1 == st2 == OK
            np.testing.assert_array_equal(tau1, tau0)
            np.testing.assert_array_equal(diag1, diag0)
            np.testing.assert_array_equal(tau2, tau0)


def test_step_outputs_may_alias_x_and_ref(api):
    """tau and diag may overlap x or ref (wmr.h): the same status and outputs as with
    separate arrays, on success and when the evaluation fails (a non-finite entry, the
    singular denominator), whichever entries they overlap.  diag is written by the law
    kernel in place, which codegen allows only for a kernel that reads every input before
    its first write to diag (codegen.lean.reads_before_writes)."""
    p, k = _pk()
    _, ctx = api.init(p, k)
    x0 = [0.3, -0.2, 0.5, 1.0, -1.0]
    ref0 = [0.1, 0.3, -0.2, 0.2, 0.1, 0.4, 0.4, 1.0, 0.2, -0.3]
    singular = list(ref0)
    singular[7] = 0.0          # D = theta_r' - k1 (theta - theta_r) = 0 at theta = theta_r
    singular[6] = x0[2]
    nan_x = list(x0)
    nan_x[4] = math.nan
    cases = [(x0, ref0), (x0, singular), (nan_x, ref0)]
    nt, nd = 2, 7
    for name in ("exact", "paper"):
        fn = api.fn(f"ctrl_{name}_step")
        assert [api.step(name, ctx, x, ref)[0] for x, ref in cases] == [OK, E_SING, E_IN]
        for x, ref in cases:
            want = api.step(name, ctx, x, ref)
            for into, n in (("x", 5), ("ref", 10)):
                for off in range(0, n):
                    for what in ("tau", "diag"):
                        size = nt if what == "tau" else nd
                        buf = api.arr((x if into == "x" else ref) + [5.0] * size)
                        base = ctypes.addressof(buf)
                        view = (api.ct * size).from_address(base + off * ctypes.sizeof(api.ct))
                        other = (api.ct * (nd if what == "tau" else nt))()
                        args = ((buf, api.arr(ref)) if into == "x" else (api.arr(x), buf))
                        tau, diag = (view, other) if what == "tau" else (other, view)
                        st = fn(ctx, *args, tau, diag)
                        got_tau, got_diag = np.array(tau[:]), np.array(diag[:nd])
                        assert st == want[0], (name, into, off, what)
                        np.testing.assert_array_equal(got_tau, want[1])
                        np.testing.assert_array_equal(got_diag, want[2])


def test_step_checks_what_changes_per_call(api):
    """A NaN or an infinity in any one entry of x or ref: WMR_E_NONFINITE_INPUT, zero
    outputs, D reported as 0 (not computed), with or without diagnostics -- the steps test
    x and ref only after a failed evaluation, so this holds only if every non-finite entry
    makes the evaluation fail (or is tested first)."""
    p, k = _pk()
    _, ctx = api.init(p, k)
    x, ref = [0.3, -0.2, 0.5, 1.0, -1.0], [0.1, 0.3, -0.2, 0.2, 0.1, 0.4, 0.4, 1.0, 0.2, -0.3]
    for name in ("exact", "paper"):
        assert api.step(name, ctx, x, ref)[0] == OK
        for bad in (math.nan, math.inf, -math.inf):
            for port, i in [("x", i) for i in range(5)] + [("ref", i) for i in range(10)]:
                xb, rb = list(x), list(ref)
                (xb if port == "x" else rb)[i] = bad
                s, tau, diag = api.step(name, ctx, xb, rb)
                assert s == E_IN, (name, bad, port, i)
                assert (tau == 0).all() and (diag == 0).all(), (name, bad, port, i)
                s, tau, _ = api.step(name, ctx, xb, rb, want_diag=False)
                assert s == E_IN and (tau == 0).all(), (name, bad, port, i)


# ----------------------------------------------------------------------------- posture
def _defaults():
    """The library's default terminal-mode parameters (WMR_PARK_DEFAULT_* of wmr.h)."""
    from harness import pysim
    return tuple(pysim.header_constant(f"WMR_PARK_DEFAULT_{k}") for k in pysim.PARK_KEYS)


def _ctx_with(api, goal=(0.0, 0.0, 0.0), park=None, period=None):
    p, k = _pk()
    st, ctx = api.init(p, k)
    assert st == OK
    assert api.fn("set_goal")(ctx, api.arr(goal)) == OK
    if park is not None:
        assert api.fn("set_park")(ctx, api.arr(park)) == OK
    if period is not None:
        f = api.fn("set_period")
        f.argtypes = [ctypes.c_void_p, api.ct]
        assert f(ctx, period) == OK
    st, state = api.state(ctx)
    assert st == OK
    return ctx, state


def _goal_frame(api, x, goal):
    out = (api.ct * 5)()
    assert api.fn("goal_frame")(api.arr(x), api.arr(goal), out) == OK
    return list(out[:])


def test_posture_law_is_the_exact_law_in_the_goal_frame(api):
    rng = np.random.default_rng(3)
    p, k = _pk()
    for _ in range(200):
        goal = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi))
        x = [goal[0] + rng.uniform(-3, 3), goal[1] + rng.uniform(-3, 3),
             goal[2] + rng.uniform(0.3, 2.5) * rng.choice([-1, 1]),
             rng.uniform(-2, 2), rng.uniform(-2, 2)]
        ctx, state = _ctx_with(api, goal, _defaults()[:8] + NO_TURN)
        s, tau, diag = api.posture(ctx, state, x)
        s0, tau0, diag0 = api.pure("exact", _goal_frame(api, x, goal), [0.0] * 10, p, k)
        assert s == s0
        if s == OK:
            np.testing.assert_array_equal(tau, tau0)
            np.testing.assert_array_equal(diag[:7], diag0)
            assert diag[7] == LAW


def _hold(api, x, goal, park):
    """The hold torque of the derivation (SymPy) at the goal-frame state of the C."""
    spec = model().function("posture")
    p, k = _pk()
    xg = np.array([_goal_frame(api, x, goal)])
    ins = [xg, np.array([park]), np.array([p]), np.array([k])]
    return sampling.sympy_eval(spec, ins)[1][0]


def test_terminal_mode_hysteresis_and_hold_torque(api):
    park = (0.01, 0.05, 0.02, 0.1, 0.5, 0.7, 1.3, 1e3) + NO_TURN
    goal = (3.0, -2.0, math.pi / 2)
    ctx, state = _ctx_with(api, goal, park)
    c, s_ = math.cos(goal[2]), math.sin(goal[2])

    def at(dist, dth, w=(0.1, -0.2)):
        # a pose dist metres from the goal along the goal's heading, heading error dth
        return [goal[0] + dist * c, goal[1] + dist * s_, goal[2] + dth, *w]

    seq = [  # (state, expected mode after the step)
        (at(0.03, 0.3), LAW),         # outside both: the law
        (at(0.03, 0.05), LAW),        # between inner and outer: still the law
        (at(0.005, 0.01, (0.9, 0.0)), LAW),   # inside, but a wheel too fast (w_in = 0.5)
        (at(0.005, 0.01), PARKED),    # inside the inner tolerances: park
        (at(0.04, 0.08), PARKED),     # back between inner and outer: stay parked
        (at(0.04, -0.09), PARKED),
        (at(0.06, 0.0), LAW),         # beyond pos_out: resume the law
        (at(0.005, 0.01), PARKED),
        (at(0.0, 0.11), LAW),         # beyond th_out
    ]
    for x, want in seq:
        s, tau, diag = api.posture(ctx, state, x)
        assert diag[7] == want, (x, want, s)
        if want == PARKED:
            assert s == OK
            np.testing.assert_allclose(tau, _hold(api, x, goal, park),
                                       rtol=1e-5 if api.real == "float" else 1e-12)
            assert (diag[:7] == 0).all()


def test_law_refusal_near_the_goal_parks_and_far_from_it_turns_or_is_reported(api):
    """At theta = theta_g the law is undefined (D = 0): parked within the outer tolerances;
    beyond them (a pure lateral offset) the turn in place, and once the turn of this approach
    is done, WMR_E_SINGULAR with zero torque."""
    ctx, state = _ctx_with(api, (1.0, 1.0, 0.0))
    s, tau, diag = api.posture(ctx, state, [1.0, 1.005, 0.0, 0.0, 0.0])
    assert s == OK and diag[7] == PARKED
    ctx, state = _ctx_with(api, (1.0, 1.0, 0.0))
    th_turn = _defaults()[9]
    s, tau, diag = api.posture(ctx, state, [1.0, 1.3, 0.0, 0.0, 0.0])
    assert s == OK and diag[7] == TURN and (tau != 0).any()
    s, tau, diag = api.posture(ctx, state, [1.0, 1.3, th_turn, 0.0, 0.0])   # turned
    assert s == OK and diag[7] == LAW
    s, tau, diag = api.posture(ctx, state, [1.0, 1.3, 0.0, 0.0, 0.0])       # back: no 2nd turn
    assert s == E_SING and (tau == 0).all() and diag[7] == LAW


def test_setters_refuse_bad_values_and_lose_nothing(api):
    good = (1.0, 2.0, 1.0, 2.0, 10.0, 0.5, 0.0, 1e3, 20.0, 0.8)
    ctx, state = _ctx_with(api, park=good)
    ok = (0.1, 0.2, 0.1, 0.2, 1, 1, 1, 1, 1, 1)
    assert api.fn("set_park")(_ctx_with(api)[0], api.arr(ok)) == OK
    bad_parks = [(-0.1, 0.2, 0.1, 0.2, 1, 1, 1, 1), (0.2, 0.2, 0.1, 0.2, 1, 1, 1, 1),
                 (0.3, 0.2, 0.1, 0.2, 1, 1, 1, 1), (0.1, 0.2, 0.2, 0.1, 1, 1, 1, 1),
                 (0.1, 0.2, 0.1, 0.2, -1, 1, 1, 1), (0.1, 0.2, 0.1, 0.2, 1, 0, 1, 1),
                 (0.1, 0.2, 0.1, 0.2, 1, 1, -1, 1), (0.1, 0.2, 0.1, 0.2, 1, 1, 1, 0),
                 (math.nan, 0.2, 0.1, 0.2, 1, 1, 1, 1), (0.1, math.inf, 0.1, 0.2, 1, 1, 1, 1)]
    bad_parks = [bp + (1, 1) for bp in bad_parks] + [ok[:8] + (0, 1), ok[:8] + (-1, 1),
                                                     ok[:8] + (1, 0), ok[:8] + (1, math.nan),
                                                     ok[:8] + (1, 3.2)]
    for bp in bad_parks:
        assert api.fn("set_park")(ctx, api.arr(bp)) == E_PARAM, bp
    assert api.fn("set_goal")(ctx, api.arr([0.0, math.nan, 0.0])) == E_IN
    f = api.fn("set_period")
    f.argtypes = [ctypes.c_void_p, api.ct]
    for bad in (-1e-3, math.nan, math.inf):
        assert f(ctx, bad) == E_PARAM
    # the generous tolerances, k_p = 0 and the origin goal are still in force: parks at once,
    # pure damping
    s, tau, diag = api.posture(ctx, state, [0.5, 0.5, 0.5, 1.0, 1.0])
    assert s == OK and diag[7] == PARKED
    np.testing.assert_allclose(tau, [-0.5, -0.5])


def test_nonfinite_state_keeps_the_mode(api):
    ctx, state = _ctx_with(api, park=(1.0, 2.0, 1.0, 2.0, 10.0, 0.5, 1.0, 1e3, 20.0, 0.8))
    assert api.posture(ctx, state, [0.1, 0.1, 0.1, 0, 0])[2][7] == PARKED
    s, tau, diag = api.posture(ctx, state, [math.nan, 0.1, 0.1, 0, 0])
    assert s == E_IN and (tau == 0).all() and diag[7] == PARKED
    assert api.posture(ctx, state, [0.1, 0.1, 0.1, 0, 0])[2][7] == PARKED


def test_wheel_speeds_from_successive_poses_replace_the_measured_ones(api):
    """With a period set, the second step uses the speeds from the pose increment."""
    p, k = _pk()
    dt = 1e-3
    ctx, state = _ctx_with(api, period=dt)
    x1 = [-1.0, -2.0, 1.2, 5.0, 3.0]
    x2 = [-1.0005, -2.0003, 1.2012, 99.0, -99.0]     # measured speeds: garbage
    s1, tau1, _ = api.posture(ctx, state, x1)
    s2, tau2, _ = api.posture(ctx, state, x2)
    w = (api.ct * 2)()
    st = api.fn("wheel_speeds")(api.arr(x2), api.arr(x1[:3]), api.arr([dt]), api.arr(p), w)
    assert st == OK
    xw = x2[:3] + list(w[:])
    _, tau_ref, _ = api.pure("exact", _goal_frame(api, xw, (0, 0, 0)), [0.0] * 10, p, k)
    _, tau1_ref, _ = api.pure("exact", _goal_frame(api, x1, (0, 0, 0)), [0.0] * 10, p, k)
    assert s1 == s2 == OK
    np.testing.assert_array_equal(tau1, tau1_ref)     # first step: no previous pose
    np.testing.assert_array_equal(tau2, tau_ref)


def test_parks_early_when_the_law_asks_for_a_large_phi2_near_the_goal(api):
    """Inside the outer tolerances, |phi2| = |N/D| > phi2_park parks; outside it does not."""
    park = (0.001, 0.05, 0.001, 0.1, 0.1, 0.5, 1.0, 0.02) + NO_TURN
    spec = model().function("posture")
    p, k = _pk()
    # a lateral offset of 1 cm with a small heading error: phi2 = k3 eta / (k1 theta) large
    x = [0.0, 0.01, 0.01, 0.0, 0.0]
    D, N = sampling.sympy_eval(spec, [np.array([x]), np.array([park]), np.array([p]),
                                      np.array([k])])[2][0]
    assert abs(N) > park[7] * abs(D)
    ctx, state = _ctx_with(api, park=park)
    assert api.posture(ctx, state, x)[2][7] == PARKED
    # the same law request outside the outer tolerances: the law runs
    ctx, state = _ctx_with(api, park=park)
    far = [0.0, 0.06, 0.06, 0.0, 0.0]
    s, tau, diag = api.posture(ctx, state, far)
    assert diag[7] == LAW and s == OK


def test_turns_in_place_first_when_the_law_asks_for_a_large_phi2_far_from_the_goal(api):
    """Nearly aligned with the goal heading and 2 m to its side, (62) asks for |phi2| of
    hundreds of metres: the mode first rotates in place (the hold about the turned pose, on
    the side of the heading error), then runs the law, and turns again only after a park."""
    park = _defaults()
    phi2_turn, th_turn = park[8], park[9]
    goal = (3.0, -2.0, math.pi / 2)
    c, s_ = math.cos(goal[2]), math.sin(goal[2])
    side = (goal[0] + 2.0 * s_, goal[1] - 2.0 * c)       # 2 m to the goal's right
    x = [*side, goal[2] + 0.01, 0.0, 0.0]
    spec = model().function("posture")
    p, k = _pk()
    xg = _goal_frame(api, x, goal)
    D, N = sampling.sympy_eval(spec, [np.array([xg]), np.array([park]), np.array([p]),
                                      np.array([k])])[2][0]
    assert abs(N) >= phi2_turn * abs(D)
    ctx, state = _ctx_with(api, goal)
    s, tau, diag = api.posture(ctx, state, x)
    turned = (side[0], side[1], goal[2] + th_turn)     # heading error > 0: turn to +th_turn
    assert s == OK and diag[7] == TURN and (diag[:7] == 0).all()
    np.testing.assert_allclose(tau, _hold(api, x, turned, park),
                               rtol=1e-5 if api.real == "float" else 1e-12)
    # the hold about the turned pose rotates in place: equal and opposite wheel torques
    assert tau[0] == pytest.approx(-tau[1], rel=1e-4)
    # still turning (heading not yet within th_in, or wheels too fast): the same pose target
    s, tau, diag = api.posture(ctx, state, [side[0], side[1], goal[2] + 0.5 * th_turn, 0, 0])
    assert diag[7] == TURN
    s, tau, diag = api.posture(ctx, state, [side[0], side[1], goal[2] + th_turn, 0.9, -0.9])
    assert diag[7] == TURN
    # at the turned heading with the wheels at rest: the law from there
    s, tau, diag = api.posture(ctx, state, [side[0], side[1], goal[2] + th_turn, 0.0, 0.0])
    assert s == OK and diag[7] == LAW
    s0, tau0, _ = api.pure("exact", _goal_frame(api, [side[0], side[1], goal[2] + th_turn,
                                                      0.0, 0.0], goal), [0.0] * 10, p, k)
    np.testing.assert_array_equal(tau, tau0)
    # back at the aligned pose: no second turn in this approach
    assert api.posture(ctx, state, x)[2][7] == LAW
    # a park ends the approach; pushed out to the side again, it turns again
    assert api.posture(ctx, state, [goal[0], goal[1], goal[2], 0, 0])[2][7] == PARKED
    assert api.posture(ctx, state, x)[2][7] == LAW          # leaves PARKED first
    assert api.posture(ctx, state, x)[2][7] == TURN
    # turning and then (pushed) within the outer tolerances of the goal: the turn is dropped
    # and the rules of the goal apply in the same step (here: park)
    ctx, state = _ctx_with(api, goal)
    assert api.posture(ctx, state, x)[2][7] == TURN
    assert api.posture(ctx, state, [goal[0], goal[1], goal[2], 0, 0])[2][7] == PARKED
    # a negative heading error turns to -th_turn
    ctx, state = _ctx_with(api, goal)
    xm = [*side, goal[2] - 0.01, 0.0, 0.0]
    s, tau, diag = api.posture(ctx, state, xm)
    assert diag[7] == TURN
    np.testing.assert_allclose(tau, _hold(api, xm, (side[0], side[1], goal[2] - th_turn), park),
                               rtol=1e-5 if api.real == "float" else 1e-12)


def test_a_huge_goal_heading_with_the_largest_turn_is_not_a_nonfinite_input(api):
    """The turned heading theta_g +- th_turn stays finite for any finite goal (th_turn <= pi
    is enforced), so a finite state is never reported as a non-finite input."""
    big = 3e38 if api.real == "float" else 1e308
    park = _defaults()[:9] + (math.pi,)
    ctx, state = _ctx_with(api, (1.0, 2.0, big), park)
    for x in ([1.0, 5.0, big, 0.0, 0.0], [1.0, 5.0, -big, 0.0, 0.0], [1.0, 5.0, 0.0, 0.0, 0.0]):
        s, tau, diag = api.posture(ctx, state, x)
        assert s != E_IN, (x, s)
        assert np.isfinite(tau).all()
        assert s != OK or diag[7] in (LAW, PARKED, TURN)
