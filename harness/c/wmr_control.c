/*
 * wmr_control.c -- the controllers of the closed loop: dispatch to the library's step
 * functions (both builds, the posture mode, the robust variant), the baselines (Kanayama,
 * Aicardi, with their inverse-dynamics wheel-speed loop), the open-loop input, and the
 * references of a case (see wmr_loop.h and wmr_sim.c).  Hand-written; no formulas of the
 * paper here.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "wmr.h"
#include "wmr_loop.h"
#include "wmr_loop_int.h"

/* ---------------------------------------------------------------- helpers */
double wmr_loop_wrap(double a) { return atan2(sin(a), cos(a)); }

void wmr_loop_reference(const wmr_case *c, double t, double ref[WMR_NREF])
{
    int i;
    if (c->reference == WMR_LOOP_POSTURE) {
        /* the goal pose in the reference's slots (for the errors); the law itself gets
         * the state in the goal frame and the zero reference, see backstepping() */
        for (i = 0; i < WMR_NREF; i++) ref[i] = 0.0;
        ref[0] = c->goal[0]; ref[3] = c->goal[1]; ref[6] = c->goal[2];
        return;
    }
    if (c->reference == WMR_LOOP_CIRCLE) wmr_ref_circle(&t, c->rp, ref);
    else if (c->reference == WMR_LOOP_LEMNISCATE_TANGENT) wmr_ref_lemniscate_tangent(&t, c->rp, ref);
    else wmr_ref_lemniscate(&t, c->rp, ref);
}

/* ---------------------------------------------------------------- controllers */
/* Inner loop of the baselines: (v, w) command -> wheel torques by inverse dynamics. */
static int inner_loop(const wmr_case *c, const double xm[WMR_NX], double v, double w,
                      double tau[2])
{
    double e[WMR_NX], vw_r[2], vw_l[2], det, od[2], acc[2], f0[WMR_NX], fj[WMR_NX];
    double G[2][2], zero[2] = {0.0, 0.0}, unit[2], rhs[2];
    int i, j;
    /* wheel -> body map of eq. (7), column by column from the generated body_vel */
    for (i = 0; i < WMR_NX; i++) e[i] = 0.0;
    e[3] = 1.0; wmr_body_vel(e, c->p_ctrl, vw_r);
    e[3] = 0.0; e[4] = 1.0; wmr_body_vel(e, c->p_ctrl, vw_l);
    det = vw_r[0] * vw_l[1] - vw_l[0] * vw_r[1];
    od[0] = (vw_l[1] * v - vw_l[0] * w) / det;
    od[1] = (-vw_r[1] * v + vw_r[0] * w) / det;
    for (i = 0; i < 2; i++) acc[i] = c->kw * (od[i] - xm[3 + i]);
    /* plant is affine in tau: omega_dot = f0 + G tau */
    wmr_plant(xm, zero, c->p_ctrl, f0);
    for (j = 0; j < 2; j++) {
        unit[0] = j == 0; unit[1] = j == 1;
        wmr_plant(xm, unit, c->p_ctrl, fj);
        for (i = 0; i < 2; i++) G[i][j] = fj[3 + i] - f0[3 + i];
    }
    det = G[0][0] * G[1][1] - G[0][1] * G[1][0];
    rhs[0] = acc[0] - f0[3];
    rhs[1] = acc[1] - f0[4];
    tau[0] = (G[1][1] * rhs[0] - G[0][1] * rhs[1]) / det;
    tau[1] = (-G[1][0] * rhs[0] + G[0][0] * rhs[1]) / det;
    if (!isfinite(tau[0]) || !isfinite(tau[1])) { tau[0] = tau[1] = 0.0; return WMR_E_NONFINITE_OUTPUT; }
    return WMR_OK;
}

static int kanayama(const wmr_case *c, const double xm[WMR_NX], const double ref[WMR_NREF],
                    double tau[2], double *th_ref, double cmd[2])
{
    double xr = ref[0], dxr = ref[1], ddxr = ref[2], yr = ref[3], dyr = ref[4], ddyr = ref[5];
    double vr = hypot(dxr, dyr), thr, wr, cs, sn, ex, ey, eth;
    if (!(vr > 1e-9)) { tau[0] = tau[1] = 0.0; *th_ref = 0.0; cmd[0] = cmd[1] = 0.0; return WMR_E_SINGULAR; }
    thr = atan2(dyr, dxr);
    wr = (dxr * ddyr - dyr * ddxr) / (vr * vr);
    cs = cos(xm[2]); sn = sin(xm[2]);
    ex = cs * (xr - xm[0]) + sn * (yr - xm[1]);
    ey = -sn * (xr - xm[0]) + cs * (yr - xm[1]);
    eth = wmr_loop_wrap(thr - xm[2]);
    cmd[0] = vr * cos(eth) + c->kx * ex;
    cmd[1] = wr + vr * (c->ky * ey + c->kth * sin(eth));
    *th_ref = thr;
    return inner_loop(c, xm, cmd[0], cmd[1], tau);
}

static int aicardi(const wmr_case *c, const double xm[WMR_NX], double tau[2], double cmd[2])
{
    double e = hypot(xm[0], xm[1]), tha, al, sinc;
    tha = (e > 0.0) ? atan2(-xm[1], -xm[0]) : 0.0;
    al = wmr_loop_wrap(tha - xm[2]);
    sinc = (fabs(al) > 1e-8) ? sin(al) / al : 1.0 - al * al / 6.0;
    cmd[0] = c->gamma * cos(al) * e;
    cmd[1] = c->ak * al + c->gamma * cos(al) * sinc * (al + c->ah * tha);
    return inner_loop(c, xm, cmd[0], cmd[1], tau);
}

int wmr_loop_ctrl_init(const wmr_case *c, wmr_loop_ctrl *cs)
{
    int i, st;
    float pf[WMR_NP], kf[WMR_NK], gf[3], parkf[WMR_NPARK];
    memset(cs, 0, sizeof *cs);
    if (c->controller == WMR_LOOP_ROBUST) {
        cs->robust_cs[2] = c->x0[2];                              /* theta_hat(0) = theta(0) */
        cs->robust_cs[3] = c->p_ctrl[0] / (2.0 * c->p_ctrl[1]);   /* b_hat(0): r/(2L) believed */
        return WMR_OK;
    }
    if (c->controller != WMR_LOOP_PAPER && c->controller != WMR_LOOP_EXACT
        && c->controller != WMR_LOOP_TRACK) return WMR_OK;
    for (i = 0; i < WMR_NP; i++) pf[i] = (float)c->p_ctrl[i];
    for (i = 0; i < WMR_NK; i++) kf[i] = (float)c->k[i];
    for (i = 0; i < 3; i++) gf[i] = (float)c->goal[i];
    for (i = 0; i < WMR_NPARK; i++) parkf[i] = (float)c->park[i];
    if ((st = wmr_init(&cs->c, c->p_ctrl, c->k)) != WMR_OK) return st;
    if ((st = wmr_init_f(&cs->cf, pf, kf)) != WMR_OK) return st;
    if ((st = wmr_set_goal(&cs->c, c->goal)) != WMR_OK) return st;
    if ((st = wmr_set_goal_f(&cs->cf, gf)) != WMR_OK) return st;
    if (c->have_park) {
        if ((st = wmr_set_park(&cs->c, c->park)) != WMR_OK) return st;
        if ((st = wmr_set_park_f(&cs->cf, parkf)) != WMR_OK) return st;
    }
    if (c->speed_pose) {
        if ((st = wmr_set_period(&cs->c, c->dt_ctrl)) != WMR_OK) return st;
        if ((st = wmr_set_period_f(&cs->cf, (float)c->dt_ctrl)) != WMR_OK) return st;
    }
    /* the period of the stateful modes (the tracking mode, the posture mode under limits) */
    if ((st = wmr_set_track_period(&cs->c, c->dt_ctrl)) != WMR_OK) return st;
    if ((st = wmr_set_track_period_f(&cs->cf, (float)c->dt_ctrl)) != WMR_OK) return st;
    if (c->controller == WMR_LOOP_TRACK || c->park_mode) {
        if (c->have_track_gains) {
            float ktf[WMR_NKT];
            for (i = 0; i < WMR_NKT; i++) ktf[i] = (float)c->track_gains[i];
            if ((st = wmr_set_track_gains(&cs->c, c->track_gains)) != WMR_OK) return st;
            if ((st = wmr_set_track_gains_f(&cs->cf, ktf)) != WMR_OK) return st;
        }
    }
    if (c->tau_max > 0) {   /* every mode on the context honours the limits */
        if ((st = wmr_set_torque_limit(&cs->c, c->tau_max)) != WMR_OK) return st;
        if ((st = wmr_set_torque_limit_f(&cs->cf, (float)c->tau_max)) != WMR_OK) return st;
    }
    if (c->tau_stall > 0) {
        if ((st = wmr_set_motor(&cs->c, c->tau_stall, c->omega_free)) != WMR_OK) return st;
        if ((st = wmr_set_motor_f(&cs->cf, (float)c->tau_stall, (float)c->omega_free)) != WMR_OK) return st;
    }
    if ((st = wmr_state_init(&cs->c, &cs->st)) != WMR_OK) return st;
    return wmr_state_init_f(&cs->cf, &cs->stf);
}

/* d_min > 0: an absolute threshold |D| < d_min on top of the library (zero torque, status
 * WMR_E_SINGULAR, diag zero but D), outside the parked mode. */
int wmr_loop_d_min_gate(const wmr_case *c, int st, int mode, double tau[2], double diag[WMR_NDIAG])
{
    int i;
    if (c->d_min > 0 && st == WMR_OK && mode != WMR_MODE_PARKED && !(fabs(diag[WMR_DIAG_D]) >= c->d_min)) {
        double D = diag[WMR_DIAG_D];
        for (i = 0; i < WMR_NDIAG; i++) diag[i] = 0.0;
        diag[WMR_DIAG_D] = D;
        tau[0] = tau[1] = 0.0;
        st = WMR_E_SINGULAR;
    }
    return st;
}

/* The backstepping controllers: tracking with the reference jet; posture either through the
 * library's posture mode (park_mode) or as the raw law (62)/(69) on the state in the goal
 * frame with the zero reference.  d_min > 0 emulates an absolute threshold |D| < d_min
 * (zero torque, status WMR_E_SINGULAR) on top of the library. */
static int backstepping(const wmr_case *c, wmr_loop_ctrl *cs, const double xm[WMR_NX],
                        const double ref_in[WMR_NREF], double tau[2], double diag[WMR_NDIAG],
                        int *mode)
{
    static const double zero_ref[WMR_NREF] = {0};
    double xg[WMR_NX], dp[WMR_NDIAG_POSTURE];
    const double *xin = xm, *ref = ref_in;
    int i, st;
    *mode = -1;
    if (c->reference == WMR_LOOP_POSTURE && !c->park_mode
        && (c->goal[0] != 0.0 || c->goal[1] != 0.0 || c->goal[2] != 0.0)) {
        /* goal at the origin (the paper's setting): the state as it is, bit for bit */
        if (wmr_goal_frame(xm, c->goal, xg) != WMR_OK) {
            tau[0] = tau[1] = 0.0;
            return WMR_E_NONFINITE_OUTPUT;
        }
        xin = xg;
        ref = zero_ref;
    }
    if (!c->precision_float) {
        if (c->park_mode) {
            st = wmr_posture_step(&cs->c, &cs->st, xm, tau, dp);
            for (i = 0; i < WMR_NDIAG; i++) diag[i] = dp[i];
            *mode = (int)dp[WMR_DIAG_MODE];
        } else {
            st = c->controller == WMR_LOOP_PAPER ? wmr_ctrl_paper_step(&cs->c, xin, ref, tau, diag)
                                                 : wmr_ctrl_exact_step(&cs->c, xin, ref, tau, diag);
        }
    } else {
        float xf[WMR_NX], rf[WMR_NREF], tf[2], df[WMR_NDIAG_POSTURE];
        for (i = 0; i < WMR_NX; i++) xf[i] = (float)(c->park_mode ? xm[i] : xin[i]);
        for (i = 0; i < WMR_NREF; i++) rf[i] = (float)ref[i];
        if (c->park_mode) {
            st = wmr_posture_step_f(&cs->cf, &cs->stf, xf, tf, df);
            *mode = (int)df[WMR_DIAG_MODE];
        } else {
            st = c->controller == WMR_LOOP_PAPER ? wmr_ctrl_paper_step_f(&cs->cf, xf, rf, tf, df)
                                                 : wmr_ctrl_exact_step_f(&cs->cf, xf, rf, tf, df);
        }
        for (i = 0; i < 2; i++) tau[i] = tf[i];
        for (i = 0; i < WMR_NDIAG; i++) diag[i] = df[i];
    }
    return wmr_loop_d_min_gate(c, st, *mode, tau, diag);
}

/* The robust variant (extension beyond the paper): its state (integrators, heading and b
 * estimates) lives in the controller instance and is advanced by the generated function;
 * limits from the case (tau_max = 0 -> +inf: not limited), the b_hat range relative to
 * r/(2L) of p_ctrl. */
static int robust(const wmr_case *c, wmr_loop_ctrl *inst, const double xm[WMR_NX],
                  const double ref[WMR_NREF], double tau[2], double diag[WMR_NDIAG])
{
    double lim[6], d8[WMR_NDIAG + 1], b0, *cs = inst->robust_cs;
    float xf[WMR_NX], rf[WMR_NREF], pf[WMR_NP], kf[WMR_NK], gf[4], cf[4], lf[6], tf[2],
          df[WMR_NDIAG + 1], cfn[4];
    int i, st;
    b0 = c->p_ctrl[0] / (2.0 * c->p_ctrl[1]);
    lim[0] = c->tau_max > 0 ? c->tau_max : HUGE_VAL;
    lim[1] = c->dt_ctrl;
    lim[2] = c->chi_max[0];
    lim[3] = c->chi_max[1];
    lim[4] = c->b_range[0] * b0;
    lim[5] = c->b_range[1] * b0;
    if (!c->precision_float) {
        st = wmr_ctrl_robust(xm, ref, c->p_ctrl, c->k, c->robust_g, cs, lim, tau, d8, cs);
        for (i = 0; i < WMR_NDIAG; i++) diag[i] = d8[i];
        return st;
    }
    for (i = 0; i < WMR_NX; i++) xf[i] = (float)xm[i];
    for (i = 0; i < WMR_NREF; i++) rf[i] = (float)ref[i];
    for (i = 0; i < WMR_NP; i++) pf[i] = (float)c->p_ctrl[i];
    for (i = 0; i < WMR_NK; i++) kf[i] = (float)c->k[i];
    for (i = 0; i < 4; i++) { gf[i] = (float)c->robust_g[i]; cf[i] = (float)cs[i]; }
    for (i = 0; i < 6; i++) lf[i] = (float)lim[i];
    st = wmr_ctrl_robust_f(xf, rf, pf, kf, gf, cf, lf, tf, df, cfn);
    for (i = 0; i < 2; i++) tau[i] = tf[i];
    for (i = 0; i < WMR_NDIAG; i++) diag[i] = df[i];
    for (i = 0; i < 4; i++) cs[i] = cfn[i];
    return st;
}

/* The tracking mode (an extension beyond the paper, derive/ext_track.py): the library's
 * wmr_track_step with the case's limits (tau_max, motor line) in its context; diag carries
 * e_x, e_y, e_theta, v_f, omega_f, z_v, z_omega in the slots of the backstepping diag, and
 * the command (v_f, omega_f) goes to cmd. */
static int track(const wmr_case *c, wmr_loop_ctrl *cs, const double xm[WMR_NX],
                 const double ref[WMR_NREF], double tau[2], double diag[WMR_NDIAG], double cmd[2])
{
    double dt[WMR_NDIAG_TRACK];
    int i, st;
    if (!c->precision_float) {
        st = wmr_track_step(&cs->c, &cs->st, xm, ref, tau, dt);
    } else {
        float xf[WMR_NX], rf[WMR_NREF], tf[2], df[WMR_NDIAG_TRACK];
        for (i = 0; i < WMR_NX; i++) xf[i] = (float)xm[i];
        for (i = 0; i < WMR_NREF; i++) rf[i] = (float)ref[i];
        st = wmr_track_step_f(&cs->cf, &cs->stf, xf, rf, tf, df);
        for (i = 0; i < 2; i++) tau[i] = tf[i];
        for (i = 0; i < WMR_NDIAG_TRACK; i++) dt[i] = df[i];
    }
    for (i = 0; i < WMR_NDIAG; i++) diag[i] = dt[i];
    cmd[0] = dt[WMR_TDIAG_VF];
    cmd[1] = dt[WMR_TDIAG_WF];
    return st;
}

int wmr_loop_control(const wmr_case *c, wmr_loop_ctrl *cs, double t, const double xm[WMR_NX],
                     const double ref[WMR_NREF], double tau[2], double diag[WMR_NDIAG],
                     double *th_ref, double cmd[2], int *mode)
{
    int j;
    for (j = 0; j < WMR_NDIAG; j++) diag[j] = 0.0;
    cmd[0] = cmd[1] = 0.0;
    *th_ref = ref[6];
    *mode = -1;
    switch (c->controller) {
    case WMR_LOOP_PAPER: case WMR_LOOP_EXACT: return backstepping(c, cs, xm, ref, tau, diag, mode);
    case WMR_LOOP_ROBUST: return robust(c, cs, xm, ref, tau, diag);
    case WMR_LOOP_OPEN:
        for (j = 0; j < 2; j++)
            tau[j] = c->open_tau[3 * j] + c->open_tau[3 * j + 1] * sin(c->open_tau[3 * j + 2] * t);
        return WMR_OK;
    case WMR_LOOP_KANAYAMA: return kanayama(c, xm, ref, tau, th_ref, cmd);
    case WMR_LOOP_TRACK: return track(c, cs, xm, ref, tau, diag, cmd);
    default: return aicardi(c, xm, tau, cmd);
    }
}
