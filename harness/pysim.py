"""An independent Python implementation of the closed loop, for cross-checking the C.

It uses the CasADi functions of the model (:func:`codegen.sx.casadi_functions`, the same
derivation the C is generated from, evaluated by CasADi's own virtual machine), the same
RK4 step, zero-order hold, noise generator (splitmix64 + Box-Muller) and status
semantics as ``harness/c/wmr_sim.c``, re-implemented here line by line, so that the two
agree to rounding when both are right.  The baselines (Kanayama, Aicardi + inner loop)
are re-implemented here too.
"""
from __future__ import annotations

import functools
import math
import re

import numpy as np

from .scenarios import Scenario

MASK = (1 << 64) - 1
STATUS_OK, STATUS_NONFINITE_INPUT, STATUS_SINGULAR, STATUS_NONFINITE_OUTPUT, STATUS_BAD_PARAM = range(5)
MODE_LAW, MODE_PARKED, MODE_TURN = 0, 1, 2


@functools.lru_cache(maxsize=None)
def functions():
    """The model's CasADi functions (built once per process)."""
    from codegen.sx import casadi_functions
    from derive.model import build_model
    return casadi_functions(build_model())


@functools.lru_cache(maxsize=None)
def denominators():
    """(D, N, ...) of each controller, phi2 = -N / D, from the model (the C's guard kernel;
    its first two entries; the rest are the values it passes on to the law)."""
    from codegen.registry import cfunction
    from derive.model import build_model
    return {f.name: cfunction(f).den for f in build_model().functions if f.kind == "controller"}


def header_constant(name):
    """A numeric ``#define`` of the generated header (WMR_PHI2_MAX, WMR_PARK_DEFAULT_*)."""
    from .csim import generated_dir
    text = (generated_dir() / "wmr.h").read_text()
    m = re.search(rf"#\s*define\s+{name}\s+\(?\s*([0-9.eE+-]+)", text)
    if not m:
        raise KeyError(f"{name} is not defined in wmr.h")
    return float(m.group(1))


PARK_KEYS = ("POS_IN", "POS_OUT", "TH_IN", "TH_OUT", "W_IN", "K_D", "K_P", "PHI2", "PHI2_TURN",
             "TH_TURN")


class Rng:
    """splitmix64 + Box-Muller, bit-identical to the C simulator's generator."""

    def __init__(self, seed):
        self.s = seed & MASK
        self.spare = None

    def _next(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (float(self._next() >> 11) + 1.0) * (1.0 / 9007199254740992.0)

    def gauss(self):
        if self.spare is not None:
            v, self.spare = self.spare, None
            return v
        u1, u2 = self.uniform(), self.uniform()
        rad = math.sqrt(-2.0 * math.log(u1))
        pi = 3.14159265358979323846
        self.spare = rad * math.sin(2.0 * pi * u2)
        return rad * math.cos(2.0 * pi * u2)


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class _Loop:
    def __init__(self, sc: Scenario):
        self.sc = sc
        self.F = functions()
        self.p = np.array(sc.p, float)
        self.k = np.array(sc.k, float)
        self.rp = np.array(sc.rp, float)
        self.phi2_max = header_constant("WMR_PHI2_MAX")
        self.goal = np.array(sc.goal, float)
        self.park = (np.array(sc.park, float) if sc.park else
                     np.array([header_constant(f"WMR_PARK_DEFAULT_{k}") for k in PARK_KEYS]))
        self.mode = MODE_LAW
        self.turned = False
        self.turn = None
        self.prev = None

    def plant(self, x, tau):
        return np.array(self.F["plant"](x, tau, self.p)).ravel()

    def ref(self, t):
        if self.sc.reference == "posture":
            return np.zeros(10)
        return np.array(self.F["ref_" + self.sc.reference](t, self.rp)).ravel()

    def law(self, name, xm, ref):
        """One controller call with the library's singularity test (phi2 = -N/D)."""
        if not (np.all(np.isfinite(xm)) and np.all(np.isfinite(ref))):
            return np.zeros(2), np.zeros(7), STATUS_NONFINITE_INPUT
        D, N = np.array(denominators()[name](xm, ref, self.p, self.k)).ravel()[:2]
        if not (math.isfinite(D) and math.isfinite(N)) or abs(N) > self.phi2_max * abs(D) \
                or not abs(D) > 0:
            diag = np.zeros(7)
            diag[0] = D if math.isfinite(D) else 0.0
            return np.zeros(2), diag, STATUS_SINGULAR
        tau, diag = self.F[name](xm, ref, self.p, self.k)
        tau, diag = np.array(tau).ravel(), np.array(diag).ravel()
        if not (np.all(np.isfinite(tau)) and np.all(np.isfinite(diag))):
            return np.zeros(2), np.zeros(7), STATUS_NONFINITE_OUTPUT
        return tau, diag, STATUS_OK

    def posture_mode(self, xm):
        """The terminal-mode state machine of ``wmr_posture_step``, re-implemented."""
        xw = np.array(xm, float)
        if self.sc.speed_estimate == "pose" and self.prev is not None:
            xw[3:5] = np.array(self.F["wheel_speeds"](xm, self.prev, self.sc.dt_ctrl,
                                                      self.p)).ravel()
        if self.sc.speed_estimate == "pose":
            self.prev = np.array(xm[:3], float)
        def frame(pose):
            xg = np.array(self.F["goal_frame"](xw, pose)).ravel()
            return xg, [np.array(v).ravel() for v in
                        self.F["posture"](xg, self.park, self.p, self.k)]
        xg, (err, hold, dn) = frame(self.goal)
        pin, pout, tin, tout, win, _, _, phi2, phi2_turn, th_turn = self.park
        within_outer = err[0] <= pout and err[1] <= tout
        ill = not abs(dn[1]) <= phi2 * abs(dn[0])
        far = not abs(dn[1]) < phi2_turn * abs(dn[0])
        if self.mode == MODE_TURN and within_outer:
            self.mode = MODE_LAW
        if self.mode == MODE_LAW and ((err[0] <= pin and err[1] <= tin and err[2] <= win)
                                      or (within_outer and ill)):
            self.mode, self.turned = MODE_PARKED, False
        elif self.mode == MODE_LAW and not within_outer and far and not self.turned:
            self.mode = MODE_TURN
            self.turn = np.array([xm[0], xm[1],
                                  self.goal[2] + (-th_turn if xg[2] < 0 else th_turn)])
        elif self.mode == MODE_PARKED and not within_outer:
            self.mode = MODE_LAW
        if self.mode == MODE_TURN:
            _, (err_t, hold, _) = frame(self.turn)
            if err_t[1] <= tin and err_t[2] <= win:
                self.mode, self.turned = MODE_LAW, True
        tau, diag, st = np.zeros(2), np.zeros(7), STATUS_OK
        if self.mode == MODE_LAW:
            tau, diag, st = self.law("ctrl_exact", xg, np.zeros(10))
            if st in (STATUS_SINGULAR, STATUS_NONFINITE_OUTPUT) and within_outer:
                self.mode, self.turned = MODE_PARKED, False
        if self.mode in (MODE_PARKED, MODE_TURN):
            tau, diag, st = hold, np.zeros(7), STATUS_OK
        return tau, diag, st

    def backstepping(self, xm, ref):
        name = "ctrl_" + self.sc.controller
        if self.sc.reference == "posture":
            if self.sc.posture_mode == "park":
                tau, diag, st = self.posture_mode(xm)
            else:
                xg = (np.array(self.F["goal_frame"](xm, self.goal)).ravel()
                      if np.any(self.goal != 0) else xm)
                tau, diag, st = self.law(name, xg, np.zeros(10))
        else:
            tau, diag, st = self.law(name, xm, ref)
        if self.sc.d_min > 0 and st == STATUS_OK and not (
                self.sc.posture_mode == "park" and self.mode == MODE_PARKED) \
                and not abs(diag[0]) >= self.sc.d_min:
            return np.zeros(2), diag, STATUS_SINGULAR
        return tau, diag, st

    def inner(self, xm, v, w):
        F, p = self.F, self.p
        cr = np.array(F["body_vel"]([0, 0, 0, 1, 0], p)).ravel()
        cl = np.array(F["body_vel"]([0, 0, 0, 0, 1], p)).ravel()
        det = cr[0] * cl[1] - cl[0] * cr[1]
        od = ((cl[1] * v - cl[0] * w) / det, (-cr[1] * v + cr[0] * w) / det)
        acc = [self.sc.inner_kw * (od[i] - xm[3 + i]) for i in range(2)]
        f0 = self.plant(xm, [0.0, 0.0])
        G = np.zeros((2, 2))
        for j in range(2):
            fj = self.plant(xm, [1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0])
            G[:, j] = fj[3:5] - f0[3:5]
        det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
        r0, r1 = acc[0] - f0[3], acc[1] - f0[4]
        tau = np.array([(G[1, 1] * r0 - G[0, 1] * r1) / det, (-G[1, 0] * r0 + G[0, 0] * r1) / det])
        if not np.all(np.isfinite(tau)):
            return np.zeros(2), STATUS_NONFINITE_OUTPUT
        return tau, STATUS_OK

    def kanayama(self, xm, ref):
        g = self.sc.baseline_gains
        xr, dxr, ddxr, yr, dyr, ddyr = ref[:6]
        vr = math.hypot(dxr, dyr)
        if not vr > 1e-9:
            return np.zeros(2), 0.0, STATUS_SINGULAR
        thr = math.atan2(dyr, dxr)
        wr = (dxr * ddyr - dyr * ddxr) / (vr * vr)
        c, s = math.cos(xm[2]), math.sin(xm[2])
        ex = c * (xr - xm[0]) + s * (yr - xm[1])
        ey = -s * (xr - xm[0]) + c * (yr - xm[1])
        eth = _wrap(thr - xm[2])
        v = vr * math.cos(eth) + g["kanayama_kx"] * ex
        w = wr + vr * (g["kanayama_ky"] * ey + g["kanayama_kth"] * math.sin(eth))
        tau, st = self.inner(xm, v, w)
        return tau, thr, st

    def aicardi(self, xm):
        g = self.sc.baseline_gains
        e = math.hypot(xm[0], xm[1])
        tha = math.atan2(-xm[1], -xm[0]) if e > 0 else 0.0
        al = _wrap(tha - xm[2])
        sinc = math.sin(al) / al if abs(al) > 1e-8 else 1.0 - al * al / 6.0
        v = g["aicardi_gamma"] * math.cos(al) * e
        w = g["aicardi_k"] * al + g["aicardi_gamma"] * math.cos(al) * sinc * (al + g["aicardi_h"] * tha)
        return self.inner(xm, v, w)

    def rk4(self, x, tau, h):
        k1 = self.plant(x, tau)
        k2 = self.plant(x + 0.5 * h * k1, tau)
        k3 = self.plant(x + 0.5 * h * k2, tau)
        k4 = self.plant(x + h * k3, tau)
        return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def simulate(sc: Scenario):
    """Run ``sc`` (double precision) in Python.

    Returns
    -------
    dict of numpy arrays
        ``t``, ``x`` (rows x 5), ``tau`` (rows x 2), ``status``, at the same rows as the C
        simulator's CSV (every ``out_every`` control samples and the last sample).
    """
    if sc.precision != "double":
        raise ValueError("the Python simulation is double only")
    if sc.controller == "robust":
        raise ValueError("the Python simulation has no robust variant (a stateful extension); "
                         "run it with the C harness")
    if sc.p_ctrl is not None and tuple(sc.p_ctrl) != tuple(sc.p):
        raise ValueError("the Python simulation has no p_ctrl != p (its controller knows the "
                         "plant); run the mismatch with the C harness")
    lp = _Loop(sc)
    nsub = int(math.floor(sc.dt_ctrl / sc.dt + 0.5))
    nsteps = int(math.floor(sc.t_end / sc.dt + 0.5))
    sigma = [math.sqrt(pw / sc.noise_dt) if pw > 0 else 0.0 for pw in sc.noise_power]
    rngs = [Rng(sc.seed * 2 + j) for j in range(2)]
    noise = [0.0, 0.0]
    noise_idx = -1
    x = np.array(sc.x0, float)
    tau = np.zeros(2)
    rows_t, rows_x, rows_tau, rows_st = [], [], [], []
    ctrl_idx = 0
    i = 0
    while True:
        t = i * sc.dt
        if i % nsub == 0:
            if sigma[0] > 0 or sigma[1] > 0:
                idx = int(math.floor(t / sc.noise_dt + 1e-9))
                if idx != noise_idx:
                    noise_idx = idx
                    noise = [sigma[j] * rngs[j].gauss() for j in range(2)]
            xm = x.copy()
            xm[3] += noise[0]
            xm[4] += noise[1]
            ref = lp.ref(t)
            if sc.controller in ("paper", "exact"):
                tau, _, st = lp.backstepping(xm, ref)
            elif sc.controller == "kanayama":
                tau, _, st = lp.kanayama(xm, ref)
            else:
                tau, st = lp.aicardi(xm)
            if sc.tau_max > 0:
                tau = np.clip(tau, -sc.tau_max, sc.tau_max)
            if ctrl_idx % sc.out_every == 0 or i == nsteps:
                rows_t.append(t)
                rows_x.append(x.copy())
                rows_tau.append(np.array(tau, float))
                rows_st.append(st)
            ctrl_idx += 1
        if i >= nsteps:
            break
        xn = lp.rk4(x, np.asarray(tau, float), sc.dt)
        if not np.all(np.isfinite(xn)) or abs(xn[0]) > sc.bound_pos or abs(xn[1]) > sc.bound_pos \
                or abs(xn[3]) > sc.bound_omega or abs(xn[4]) > sc.bound_omega:
            break
        x = xn
        i += 1
    return {"t": np.array(rows_t), "x": np.array(rows_x), "tau": np.array(rows_tau),
            "status": np.array(rows_st)}
