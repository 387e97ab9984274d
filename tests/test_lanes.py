"""The closed loop's lane kernels (generated_c/sim/wmr_lanes.h) and its lane form of the exact
law (wmr_loop_exact_lanes) against the library's own entry points, case by case.

The lane kernels are the library's CasADi statements evaluated for WMR_LANES cases per call;
sin and cos come from glibc's vector library, so results agree to a few ulps, not bit for
bit.  Status codes, the zero outputs on error and the singularity rule must agree exactly.
"""
import ctypes
import subprocess

import numpy as np
import pytest

from harness import csim

SHIM = r"""
#include <string.h>
#include "wmr.h"
#include "wmr_lanes.h"
#include "wmr_loop.h"
#define W WMR_LANES

int shim_lanes(void) { return W; }

/* AoS (case-major) <-> SoA (entry-major) for one group */
static void soa(const double *aos, int n, double *out)
{ int l, j; for (l = 0; l < W; l++) for (j = 0; j < n; j++) out[j * W + l] = aos[l * n + j]; }
static void aos(const double *s, int n, double *out)
{ int l, j; for (l = 0; l < W; l++) for (j = 0; j < n; j++) out[l * n + j] = s[j * W + l]; }

void shim_plant(const double *x, const double *tau, const double *p, double *lane, double *lib)
{
    double xs[WMR_NX * W], ts[2 * W], ps[WMR_NP * W], os[WMR_NX * W];
    const double *arg[3];
    double *res[1];
    int l;
    soa(x, WMR_NX, xs); soa(tau, 2, ts); soa(p, WMR_NP, ps);
    arg[0] = xs; arg[1] = ts; arg[2] = ps; res[0] = os;
    wmr_plant_kernel_lanes(arg, res);
    aos(os, WMR_NX, lane);
    for (l = 0; l < W; l++) wmr_plant(x + l * WMR_NX, tau + 2 * l, p + l * WMR_NP, lib + l * WMR_NX);
}

void shim_ref(int which, const double *t, const double *rp, double *lane, double *lib)
{
    double rs[WMR_NRP * W], os[WMR_NREF * W];
    const double *arg[2];
    double *res[1];
    int l;
    soa(rp, WMR_NRP, rs);
    arg[0] = t; arg[1] = rs; res[0] = os;
    if (which == 0) wmr_ref_circle_kernel_lanes(arg, res);
    else wmr_ref_lemniscate_kernel_lanes(arg, res);
    aos(os, WMR_NREF, lane);
    for (l = 0; l < W; l++) {
        if (which == 0) wmr_ref_circle(t + l, rp + l * WMR_NRP, lib + l * WMR_NREF);
        else wmr_ref_lemniscate(t + l, rp + l * WMR_NRP, lib + l * WMR_NREF);
    }
}

/* status: lane form, then the library's step on a context made by wmr_init */
void shim_exact(const double *x, const double *ref, const double *p, const double *k,
                double *tau_l, double *diag_l, int *st_l, double *tau_b, double *diag_b, int *st_b)
{
    double xs[WMR_NX * W], rs[WMR_NREF * W], ps[WMR_NP * W], ks[WMR_NK * W];
    double ts[2 * W], ds[WMR_NDIAG * W];
    int l;
    soa(x, WMR_NX, xs); soa(ref, WMR_NREF, rs); soa(p, WMR_NP, ps); soa(k, WMR_NK, ks);
    wmr_loop_exact_lanes(xs, rs, ps, ks, ts, ds, st_l);
    aos(ts, 2, tau_l); aos(ds, WMR_NDIAG, diag_l);
    for (l = 0; l < W; l++) {
        wmr_ctx c;
        if (wmr_init(&c, p + l * WMR_NP, k + l * WMR_NK) != WMR_OK) { st_b[l] = -1; continue; }
        st_b[l] = wmr_ctrl_exact_step(&c, x + l * WMR_NX, ref + l * WMR_NREF, tau_b + 2 * l,
                                      diag_b + l * WMR_NDIAG);
    }
}
"""

P0 = np.array([0.05, 0.135, 4.0, 2.5, 0.05])
K0 = np.array([2.5, 8.0, 6.5, 60.0, 9.0])
D = ctypes.POINTER(ctypes.c_double)
I = ctypes.POINTER(ctypes.c_int)


@pytest.fixture(scope="module")
def shim(tmp_path_factory):
    d = tmp_path_factory.mktemp("lanes")
    src = d / "shim.c"
    src.write_text(SHIM)
    lib = d / "libshim.so"
    gdir = csim.generated_dir()
    strict = ["-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-pedantic",
              *csim.LOOP_FLAGS, "-fPIC", "-shared"]
    res = subprocess.run(["cc", *strict, *csim.includes(gdir), str(src), *map(str, csim.LOOP_SOURCES),
                          *map(str, sorted(gdir.glob("*.c"))), *csim.LIBS, "-o", str(lib)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    so = ctypes.CDLL(str(lib))
    return so, so.shim_lanes()


def _ptr(a, kind=D):
    return a.ctypes.data_as(kind)


def _params(rng, w):
    p = P0 * rng.uniform(0.7, 1.3, (w, 5))
    p[:, 4] = rng.uniform(-0.1, 0.1, w)
    p[:, 3] = np.maximum(p[:, 3], p[:, 2] * p[:, 4] ** 2)
    return p


def test_plant_and_references_match_the_library(shim):
    so, w = shim
    rng = np.random.default_rng(5)
    for _ in range(200):
        x = np.column_stack([rng.uniform(-5, 5, (w, 2)), rng.uniform(-40, 40, w),
                             rng.uniform(-30, 30, (w, 2))])
        tau = rng.uniform(-5, 5, (w, 2))
        p = _params(rng, w)
        lane, lib = np.zeros((w, 5)), np.zeros((w, 5))
        so.shim_plant(_ptr(x), _ptr(tau), _ptr(p), _ptr(lane), _ptr(lib))
        np.testing.assert_allclose(lane, lib, rtol=1e-13, atol=1e-13 * np.abs(lib).max())
        for which in (0, 1):
            t = rng.uniform(0, 200, w)
            rp = np.column_stack([rng.uniform(0.5, 2, w), rng.uniform(0.01, 0.5, w),
                                  rng.uniform(-3, 3, w), rng.uniform(-5, 5, w)])
            lane, lib = np.zeros((w, 10)), np.zeros((w, 10))
            so.shim_ref(which, _ptr(t), _ptr(rp), _ptr(lane), _ptr(lib))
            np.testing.assert_allclose(lane, lib, rtol=1e-13, atol=1e-13 * np.abs(lib).max())


def _exact(so, w, x, ref, p, k):
    out = [np.zeros((w, 2)), np.zeros((w, 7)), np.zeros(w, np.int32),
           np.zeros((w, 2)), np.zeros((w, 7)), np.zeros(w, np.int32)]
    so.shim_exact(_ptr(x), _ptr(ref), _ptr(p), _ptr(k), _ptr(out[0]), _ptr(out[1]),
                  _ptr(out[2], I), _ptr(out[3]), _ptr(out[4]), _ptr(out[5], I))
    return out


def test_exact_law_in_lanes_follows_the_library_step(shim):
    """Random valid inputs, then the error paths: a NaN or an Inf in x or ref, D = 0 exactly
    (ref[7] = k1 (theta - theta_r)), |N| > WMR_PHI2_MAX |D| (D tiny): the same status, zero
    torque and diagnostics on error, D reported as the library reports it."""
    so, w = shim
    rng = np.random.default_rng(9)
    seen = set()
    for it in range(300):
        x = np.column_stack([rng.uniform(-5, 5, (w, 2)), rng.uniform(-3, 3, w),
                             rng.uniform(-20, 20, (w, 2))])
        ref = rng.uniform(-3, 3, (w, 10))
        p = _params(rng, w)
        k = K0 * rng.uniform(0.5, 2.0, (w, 5))
        kind = it % 4
        if kind == 1:                                   # non-finite inputs
            bad = rng.integers(0, 15, w)
            for l in range(w):
                (x if bad[l] < 5 else ref)[l, bad[l] % 5 if bad[l] < 5 else bad[l] - 5] = \
                    (np.nan, np.inf, -np.inf)[l % 3]
        elif kind == 2:                                 # D = 0 exactly
            ref[:, 7] = k[:, 0] * (x[:, 2] - ref[:, 6])
        elif kind == 3:                                 # D tiny: |phi2| beyond the bound
            ref[:, 7] = k[:, 0] * (x[:, 2] - ref[:, 6]) + 1e-300
        tl, dl, sl, tb, db, sb = _exact(so, w, x, ref, p, k)
        np.testing.assert_array_equal(sl, sb)
        seen |= set(sl.tolist())
        ok = sl == 0
        scale = max(1.0, float(np.abs(tb).max()))
        np.testing.assert_allclose(tl[ok], tb[ok], rtol=1e-11, atol=1e-11 * scale)
        np.testing.assert_allclose(dl[ok], db[ok], rtol=1e-11, atol=1e-11 * max(1.0, np.abs(db).max()))
        assert (tl[~ok] == 0).all() and (dl[~ok][:, 1:] == 0).all()
        np.testing.assert_allclose(dl[~ok][:, 0], db[~ok][:, 0], rtol=1e-12, atol=0)
    assert {0, 1, 2} <= seen
