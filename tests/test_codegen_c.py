"""Round trips of the generated C (host shared library through ctypes) against CasADi and
SymPy, and the status codes of the entry points."""
import math

import numpy as np
import pytest

from codegen import clib, sampling
from codegen.mcu import FLOAT_TOL
from codegen.registry import cfunction


from _codegen_common import (N_POINTS, REL_DOUBLE, c_carry_reference, model,  # noqa: F401
                             spec_names, sympy_eval)

WMR_OK, E_NONFINITE_IN, E_SINGULAR, E_NONFINITE_OUT, E_BAD_PARAM = 0, 1, 2, 3, 4
PHI2_MAX = 1e3   # WMR_PHI2_MAX of wmr.h (checked against the header below)
CTRLS = ("ctrl_paper", "ctrl_exact")
PRECISIONS = ("double", "float")


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    path = clib.build_shared(tmp_path_factory.mktemp("lib"))
    return clib.WMRLib(path, model().functions)


def _one(spec, seed=3):
    return [a[:1].copy() for a in sampling.sample_inputs(spec, 1, seed)]


def _port(spec, name):
    return [p.name for p in spec.inputs].index(name)


@pytest.mark.parametrize("name", spec_names())
def test_double_round_trip(lib, name):
    spec = model().function(name)
    ins = sampling.sample_inputs(spec, N_POINTS, seed=21)
    status, got = lib.call(name, ins)
    assert (status == WMR_OK).all()
    ref_ca = sampling.casadi_eval(cfunction(spec).fun, ins)
    ref_sp = sympy_eval(name, ins)
    for port, g, c, s in zip(spec.outputs, got, ref_ca, ref_sp):
        assert sampling.rel_error(g, c).max() <= REL_DOUBLE, (name, port.name)
        assert sampling.rel_error(g, s).max() <= REL_DOUBLE, (name, port.name)


@pytest.mark.parametrize("name", spec_names())
def test_float_build_within_tolerance(lib, name):
    """Float C vs the double evaluation at the float-rounded inputs: norm-wise FLOAT_TOL."""
    spec = model().function(name)
    ins = sampling.sample_inputs(spec, N_POINTS, seed=22)
    ins = [a.astype(np.float32).astype(np.float64) for a in ins]
    status, got = lib.call(name, ins, "float")
    assert (status == WMR_OK).all()
    want = sampling.casadi_eval(cfunction(spec).fun, ins)
    for port, g, w in zip(spec.outputs, got, want):
        err = sampling.rel_error(g, w).max()
        print(f"{name}.{port.name}: max float error {err:.3g}")
        assert err <= FLOAT_TOL, (name, port.name, err)
        assert err > 0, "the float build should differ from double somewhere"


def _zero_outputs_expected(spec, outs, ins, den=0.0, real="double"):
    """The safe output of a refused call: zeros, D where it was computed, and for a function
    with a state update (``spec.state_io``) the state as it came in (zeros if non-finite)."""
    src, dst = spec.state_io if spec.state_io else (None, None)
    for j, (port, o) in enumerate(zip(spec.outputs, outs)):
        want = np.zeros(port.size)
        if spec.singular_denominator and j == 1:
            want[port.names.index(spec.singular_denominator)] = den
        if port.name == dst:
            state = ins[_port(spec, src)][0]
            if np.isfinite(state).all():
                want = state.astype(np.float32 if real == "float" else np.float64)
        np.testing.assert_array_equal(o[0], want)


@pytest.mark.parametrize("real", PRECISIONS)
@pytest.mark.parametrize("name", spec_names())
def test_nonfinite_inputs_give_status_and_zero_output(lib, name, real):
    spec = model().function(name)
    base = _one(spec)
    inf_ok = {(q, e) for q, e, rule in spec.rules if rule == "pos_or_inf"}
    for j, port in enumerate(spec.inputs):
        for i in range(port.size):
            for bad in (math.nan, math.inf, -math.inf):
                ins = [a.copy() for a in base]
                ins[j][0, i] = bad
                status, outs = lib.call(name, ins, real)
                if bad == math.inf and (port.name, port.names[i]) in inf_ok:
                    # a limit whose +inf means "none" is a valid input
                    assert status[0] == WMR_OK, (port.names[i], bad)
                    assert all(np.isfinite(o).all() for o in outs)
                    continue
                # -inf for such a limit is a value out of its range, not a non-finite input
                want = (E_BAD_PARAM if bad == -math.inf and (port.name, port.names[i]) in inf_ok
                        else E_NONFINITE_IN)
                assert status[0] == want, (port.names[i], bad)
                _zero_outputs_expected(spec, outs, ins, real=real)


@pytest.mark.parametrize("real", PRECISIONS)
@pytest.mark.parametrize("name", [n for n in spec_names()
                                  if any(p.name in ("p", "k") for p in
                                         model().function(n).inputs)])
def test_bad_parameters(lib, name, real):
    spec = model().function(name)
    base = _one(spec)
    for j, port in enumerate(spec.inputs):
        if port.name not in ("p", "k"):
            continue
        for i, entry in enumerate(port.names):
            cases = ((0.0, False), (-1e-3, False), (-5.0, False))
            if entry == "d":
                # signed offset: any sign, as long as I >= m d^2 (I is about p0)
                m_, I_ = (base[j][0, port.names.index(n)] for n in ("m", "I"))
                edge = math.sqrt(I_ / m_)
                cases = ((0.0, True), (-1e-3, True), (1e-3, True), (0.99 * edge, True),
                         (-0.99 * edge, True), (1.01 * edge, False), (-1.01 * edge, False),
                         (-5.0, False))
            for val, ok in cases:
                ins = [a.copy() for a in base]
                ins[j][0, i] = val
                status, outs = lib.call(name, ins, real)
                if ok:
                    assert status[0] == WMR_OK, (entry, val)
                else:
                    assert status[0] == E_BAD_PARAM, (entry, val)
                    _zero_outputs_expected(spec, outs, ins, real=real)


def _with_denominator(spec, base, D):
    """Inputs with theta = theta_r so that D = theta_r' exactly.

    For the robust variant the integrator states chi1, chi2 are set to zero as well
    (D = theta_r' - chi1 - c1 xi1e - k1 (xi1e + c1 chi1) and N = chi2 + (c2 + k3) eta_e).
    """
    ins = [a.copy() for a in base]
    ix, ir = _port(spec, "x"), _port(spec, "ref")
    ref = spec.inputs[ir]
    ins[ir][0, ref.names.index("theta_r")] = ins[ix][0, spec.inputs[ix].names.index("theta")]
    ins[ir][0, ref.names.index("theta_r_d")] = D
    if spec.state_io:
        ic = _port(spec, spec.state_io[0])
        for name in ("chi1", "chi2"):
            ins[ic][0, spec.inputs[ic].names.index(name)] = 0.0
    return ins


def _with_eta_e(spec, ins, eta_e):
    """Set the reference position so that eta_e = psi(x) - psi(x_r) = eta_e exactly.

    With theta = theta_r, eta_e = (x0 - x_r) sin(theta) - (y0 - y_r) cos(theta); moving the
    reference along (sin theta, -cos theta) by -eta_e sets it (up to rounding).
    """
    import math as _m
    ix, ir = _port(spec, "x"), _port(spec, "ref")
    xs, rs = spec.inputs[ix], spec.inputs[ir]
    th = ins[ix][0, xs.names.index("theta")]
    x0, y0 = ins[ix][0, xs.names.index("x0")], ins[ix][0, xs.names.index("y0")]
    ins[ir][0, rs.names.index("x_r")] = x0 - eta_e * _m.sin(th)
    ins[ir][0, rs.names.index("y_r")] = y0 + eta_e * _m.cos(th)
    return ins


def _D_and_N(spec, ins):
    den = cfunction(spec).den
    out = np.asarray(den(*[a[0] for a in ins])).ravel()
    return float(out[0]), float(out[1])


@pytest.mark.parametrize("real", PRECISIONS)
@pytest.mark.parametrize("name", CTRLS)
def test_singular_only_where_phi2_is_undefined_or_beyond_the_bound(lib, name, real):
    """WMR_E_SINGULAR iff |N| > WMR_PHI2_MAX |D| or D = N = 0 (N = k3 eta_e)."""
    spec = model().function(name)
    base = _one(spec)
    iD = spec.outputs[1].names.index("D")
    k3 = base[_port(spec, "k")][0, 2]
    # D = 0: singular whether or not eta_e = 0
    for eta_e in (0.0, 0.3, -1e-3):
        ins = _with_eta_e(spec, _with_denominator(spec, base, 0.0), eta_e)
        status, outs = lib.call(name, ins, real)
        assert status[0] == E_SINGULAR, eta_e
        _zero_outputs_expected(spec, outs, ins, den=0.0, real=real)
    # both sides of the boundary |phi2| = |N/D| = WMR_PHI2_MAX, at tiny and ordinary D
    for D in (1e-9, -1e-9, 1e-6, 0.5, -3.0):
        for factor, want in ((0.5, "ok"), (2.0, "singular")):
            eta_e = factor * PHI2_MAX * abs(D) / k3
            ins = _with_eta_e(spec, _with_denominator(spec, base, D), eta_e)
            Dv, N = _D_and_N(spec, ins)
            assert abs(abs(N) / (PHI2_MAX * abs(Dv)) / factor - 1) < 1e-3
            status, outs = lib.call(name, ins, real)
            if want == "singular":
                assert status[0] == E_SINGULAR, (D, factor)
                want_D = float(np.float32(D)) if real == "float" else D
                assert outs[1][0, iD] == want_D
                np.testing.assert_array_equal(outs[0][0], 0.0)
            else:
                assert status[0] in (WMR_OK, E_NONFINITE_OUT), (D, factor)
                if status[0] == WMR_OK:
                    assert np.isfinite(outs[0]).all() and np.isfinite(outs[1]).all()


@pytest.mark.parametrize("name", CTRLS)
def test_tiny_denominator_with_proportional_numerator_is_evaluated(lib, name, tmp_path):
    """The posture law near its goal: |D| ~ 1e-12 with eta_e ~ D is evaluated, and is the
    model's law to 1e-9 on the sines and cosines the C code computes.

    The old absolute threshold |D| < 1e-6 refused these points although the law is finite.
    Here an ulp of sin(theta) moves tau by up to 1e-3 relative (tau ~ 1e20), so the
    reference is the law on the C code's own carry (c_carry_reference); the routine's
    accuracy is tests/test_trig.py's.
    """
    spec = model().function(name)
    cf = cfunction(spec)
    ins = sampling.sample_inputs(spec, 200, seed=8)
    rng = np.random.default_rng(9)
    for r in range(200):
        D = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -2))
        row = _with_denominator(spec, [a[r:r + 1].copy() for a in ins], D)
        row = _with_eta_e(spec, row, D * rng.uniform(-3, 3))
        for a, b in zip(ins, row):
            a[r] = b[0]
    status, got = lib.call(name, ins)
    ok = status == WMR_OK
    assert ok.sum() > 100
    assert set(status[~ok]) <= {E_NONFINITE_OUT}
    want = c_carry_reference(name, [a[ok] for a in ins], tmp_path)
    for g, w in zip(got, want):
        assert sampling.rel_error(g[ok], w).max() <= 1e-9
    # the same points on the C library's sines and cosines: equal to the conditioning only
    libm = sampling.casadi_eval(cf.fun, [a[ok] for a in ins])
    assert sampling.rel_error(got[0][ok], libm[0]).max() <= 1e-2


@pytest.mark.parametrize("real", PRECISIONS)
@pytest.mark.parametrize("name", spec_names())
def test_overflow_gives_nonfinite_output(lib, name, real):
    spec = model().function(name)
    huge = 1e300 if real == "double" else 1e30
    base = _one(spec)
    pattern = np.array([1.0, -0.7, 0.3, 0.9, -0.2, 0.6, -0.4, 0.8, -0.1, 0.5])
    ins = [a.copy() for a in base]
    if spec.singular_denominator:
        # D = 1 and eta_e = 0 (the singularity test passes), huge k4, k5 and wheel speeds
        ik, ix = _port(spec, "k"), _port(spec, "x")
        ins[ik][0, 3:] = huge
        ins[ix][0, 3:] = (0.9 * huge, -0.2 * huge)
        ins = _with_eta_e(spec, _with_denominator(spec, ins, 1.0), 0.0)
    else:
        huge = 1e308 if real == "double" else 3e38   # so that x - goal overflows too
        for j, port in enumerate(spec.inputs):
            if port.name in ("t", "dt"):      # time enters through sin/cos; keep the period
                continue
            v = huge * pattern[:port.size]
            if port.name in ("goal", "pose_prev"):   # opposite to x: the differences overflow
                v = -v
            # ports that must be positive (parameters, gains, the approach's limits) stay so
            positive = port.name in ("p", "k") or any(r[0] == port.name and r[2] == "pos"
                                                     for r in spec.rules)
            ins[j][0, :] = np.abs(v) if positive else v
            if port.name == "p":       # a huge d would be refused (I < m d^2)
                ins[j][0, port.names.index("d")] = 0.0
    status, outs = lib.call(name, ins, real)
    assert status[0] in (E_NONFINITE_OUT,), status
    _zero_outputs_expected(spec, outs, ins, den=1.0 if spec.singular_denominator else 0.0,
                           real=real)


def test_phi2_bound_is_overridable(tmp_path):
    path = clib.build_shared(tmp_path, extra=("-DWMR_PHI2_MAX=0.5",))
    lib2 = clib.WMRLib(path, model().functions)
    spec = model().function("ctrl_exact")
    k3 = _one(spec)[_port(spec, "k")][0, 2]
    for eta_e, want in ((0.7 / k3, E_SINGULAR), (0.3 / k3, WMR_OK)):
        ins = _with_eta_e(spec, _with_denominator(spec, _one(spec), 1.0), eta_e)
        for real in PRECISIONS:
            assert lib2.call("ctrl_exact", ins, real)[0][0] == want, (eta_e, real)


def test_outputs_may_alias_inputs(lib):
    """Outputs are written from temporaries at the end, so xdot may overwrite x."""
    import ctypes
    spec = model().function("plant")
    x, tau, p = _one(spec)
    _, want = lib.call("plant", [x, tau, p])
    buf = np.ascontiguousarray(x[0].copy())
    fn = lib.lib.wmr_plant
    dp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dp] * 4
    t, pp = np.ascontiguousarray(tau[0]), np.ascontiguousarray(p[0])
    st = fn(buf.ctypes.data_as(dp), t.ctypes.data_as(dp), pp.ctypes.data_as(dp),
            buf.ctypes.data_as(dp))
    assert st == WMR_OK
    np.testing.assert_array_equal(buf, want[0][0])


def test_phi2_max_matches_the_header():
    import re
    text = (clib.GENERATED / "wmr.h").read_text()
    assert float(re.search(r"#define WMR_PHI2_MAX (\S+)", text).group(1)) == PHI2_MAX
    assert "WMR_D_MIN" not in text
