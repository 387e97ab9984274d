/*
 * wmr_loop.c -- the closed loop of one case (see wmr_loop.h and the description of the
 * simulator at the top of wmr_sim.c: RK4 plant, zero-order hold, saturation, noise,
 * controllers and baselines).  Hand-written; no formulas of the paper here.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "wmr.h"
#include "wmr_loop.h"

#define WMR_LOOP_PI 3.14159265358979323846

void wmr_case_defaults(wmr_case *c)
{
    memset(c, 0, sizeof *c);
    c->dt = 1e-3; c->dt_ctrl = 1e-3; c->t_end = 10.0; c->out_every = 10;
    c->noise_dt = 0.0; c->seed = 1; c->kw = 50.0;
    c->bound_pos = 100.0; c->bound_omega = 1e4;
    c->pos_tol = 0.01; c->th_tol = WMR_LOOP_PI / 180.0; c->settle_band = 0.02;
    c->mu = 1.0; c->cone_elliptic = 1; c->slip_tol = 0.01;
}

/* the plant, actuator and sensor fields; NULL or the problem */
static const char *plant_problem(const wmr_case *c)
{
    if (c->plant != WMR_LOOP_DERIVED && c->plant != WMR_LOOP_MUJOCO) return "unknown plant";
    if (c->controller == WMR_LOOP_OPEN) {
        int i;
        for (i = 0; i < 6; i++)
            if (!isfinite(c->open_tau[i])) return "open_tau must be 6 finite numbers";
    }
    if (c->plant == WMR_LOOP_MUJOCO) {
        if (c->mj_model[0] == '\0' || memchr(c->mj_model, '\0', WMR_LOOP_PATH) == NULL)
            return "plant=mujoco needs the model file (mj_model)";
        if (!(c->mu >= 0) || !isfinite(c->mu)) return "mu must be a finite number >= 0";
        if (c->cone_elliptic != 0 && c->cone_elliptic != 1) return "cone must be elliptic or pyramidal";
        if (c->ideal_contact != 0 && c->ideal_contact != 1) return "ideal_contact must be 0 or 1";
    }
    if (!(c->rotor_J >= 0) || !isfinite(c->rotor_J) || !(c->wheel_J >= 0) || !isfinite(c->wheel_J))
        return "rotor and wheel inertias must be finite and >= 0";
    if (!(c->tau_stall >= 0) || !isfinite(c->tau_stall) || !(c->omega_free >= 0)
        || !isfinite(c->omega_free) || ((c->tau_stall > 0) != (c->omega_free > 0)))
        return "motor needs tau_stall > 0 and omega_free > 0 (both 0: no motor line)";
    if (c->enc_cpr < 0 || c->enc_cpr > 100000000L) return "encoder counts per revolution must be in [0, 1e8]";
    if ((c->heading_wrap != 0 && c->heading_wrap != 1) || (c->delay != 0 && c->delay != 1))
        return "heading_wrap and delay are 0 or 1";
    if (!(c->slip_tol > 0)) return "slip_tol must be > 0";
    return NULL;
}

/* r, L, m, I (p = r, L, m, I, d) must be > 0, d finite of either sign, I >= m d^2 (I is
 * about p0); 0 = valid, 1 = a range, 2 = the inertia */
static int param_problem(const double p[WMR_NP])
{
    int i;
    for (i = 0; i < WMR_NP; i++)
        if (i == 4 ? !isfinite(p[i]) : !(p[i] > 0)) return 1;
    return p[3] >= p[2] * p[4] * p[4] ? 0 : 2;
}

static const char *const PARAM_MSG[2][2] = {
    {"physical parameters must be > 0 (d finite, of either sign)",
     "physical parameters: I < m d^2 (I is about p0: I = I_c + m d^2)"},
    {"controller parameters must be > 0 (d finite, of either sign)",
     "controller parameters: I < m d^2 (I is about p0: I = I_c + m d^2)"}};

const char *wmr_case_check(const wmr_case *c)
{
    int i;
    double ratio;
    if (c->controller < WMR_LOOP_PAPER || c->controller > WMR_LOOP_OPEN) return "unknown controller";
    if (c->reference < WMR_LOOP_CIRCLE || c->reference > WMR_LOOP_POSTURE) return "unknown reference";
    if (!(c->dt > 0)) return "dt must be > 0";
    if (!(c->dt_ctrl > 0)) return "dt_ctrl must be > 0";
    if (!(c->t_end > 0)) return "t_end must be > 0";
    ratio = c->dt_ctrl / c->dt;
    if (ratio < 1.0 - 1e-9 || fabs(ratio - floor(ratio + 0.5)) > 1e-9)
        return "dt_ctrl must be an integer multiple of dt";
    if (c->t_end / c->dt > 1e9) return "t_end/dt exceeds 1e9 steps";
    {
        const char *pm = plant_problem(c);
        if (pm) return pm;
    }
    if (!(c->tau_max >= 0)) return "tau_max must be >= 0 (0 = no saturation)";
    if (c->out_every < 1) return "out_every must be a positive integer";
    for (i = 0; i < 2; i++)
        if (!(c->noise_power[i] >= 0)) return "noise power must be >= 0";
    if ((c->noise_power[0] > 0 || c->noise_power[1] > 0) && !(c->noise_dt > 0))
        return "noise_dt must be > 0 when noise is on";
    if ((i = param_problem(c->p)) != 0) return PARAM_MSG[0][i - 1];
    if ((i = param_problem(c->p_ctrl)) != 0) return PARAM_MSG[1][i - 1];
    for (i = 0; i < WMR_NX; i++)
        if (!isfinite(c->x0[i])) return "x0 must be finite";
    for (i = 0; i < WMR_NRP; i++)
        if (!isfinite(c->rp[i])) return "rp must be finite";
    if (c->controller == WMR_LOOP_PAPER || c->controller == WMR_LOOP_EXACT
        || c->controller == WMR_LOOP_ROBUST)
        for (i = 0; i < WMR_NK; i++)
            if (!(c->k[i] > 0)) return "gains k1..k5 must be > 0";
    if (c->controller == WMR_LOOP_ROBUST) {
        const double *g = c->robust_g;
        if (c->reference == WMR_LOOP_POSTURE) return "robust is a tracking controller; reference must be circle or lemniscate";
        if (!(isfinite(g[0]) && isfinite(g[1]) && isfinite(g[2]) && isfinite(g[3])
              && g[0] >= 0 && g[1] >= 0 && g[2] > 0 && g[3] >= 0))
            return "robust_g = (c1, c2, l_o, gamma_b) needs c1, c2, gamma_b >= 0 and l_o > 0";
        if (!(c->chi_max[0] > 0 && c->chi_max[1] > 0)) return "chi_max must be > 0";
        if (!(isfinite(c->b_range[0]) && isfinite(c->b_range[1])
              && c->b_range[0] > 0 && c->b_range[0] < c->b_range[1]))
            return "b_range = (lo, hi) needs 0 < lo < hi";
    }
    if (c->controller == WMR_LOOP_KANAYAMA) {
        if (c->reference == WMR_LOOP_POSTURE) return "kanayama is a tracking controller; reference must be circle or lemniscate";
        if (!(c->kx > 0 && c->ky > 0 && c->kth > 0)) return "kanayama gains must be > 0";
    }
    if (c->controller == WMR_LOOP_AICARDI) {
        if (c->reference != WMR_LOOP_POSTURE) return "aicardi is a posture regulator; reference must be posture";
        if (!(c->gamma > 0 && c->ak > 0 && c->ah > 0)) return "aicardi gains must be > 0";
    }
    if (c->controller == WMR_LOOP_KANAYAMA || c->controller == WMR_LOOP_AICARDI) {
        if (!(c->kw > 0)) return "inner_kw must be > 0";
        if (c->precision_float) return "the baselines run in double only";
    }
    if (!(c->bound_pos > 0) || !(c->bound_omega > 0)) return "divergence bounds must be > 0";
    if (!(c->pos_tol > 0) || !(c->th_tol > 0) || !(c->settle_band > 0)) return "tolerances must be > 0";
    for (i = 0; i < 3; i++)
        if (!isfinite(c->goal[i])) return "goal must be finite";
    if (!(c->d_min >= 0)) return "d_min must be >= 0 (0 = off)";
    if (c->park_mode && !(c->controller == WMR_LOOP_EXACT && c->reference == WMR_LOOP_POSTURE))
        return "posture_mode=park needs controller=exact and reference=posture";
    if (c->speed_pose && !c->park_mode)
        return "speed_estimate=pose needs posture_mode=park (the posture mode estimates them)";
    if (c->have_park) {
        /* the library validates the tolerances; ask it before anything runs */
        wmr_ctx cx;
        if (wmr_init(&cx, c->p_ctrl, c->k) != WMR_OK || wmr_set_park(&cx, c->park) != WMR_OK)
            return "park needs 8 numbers pos_in,pos_out,th_in,th_out,w_in,k_d,k_p,phi2_park with "
                   "0 <= pos_in < pos_out, 0 <= th_in < th_out, w_in >= 0, k_d > 0, k_p >= 0, "
                   "phi2_park > 0";
    }
    return NULL;
}

/* ---------------------------------------------------------------- noise: splitmix64 + Box-Muller */
typedef struct { uint64_t s; int have; double spare; } Rng;

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double uniform01(Rng *r)   /* in (0, 1] */
{
    return ((double)(splitmix64(&r->s) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

static double gauss(Rng *r)
{
    double u1, u2, rad;
    if (r->have) { r->have = 0; return r->spare; }
    u1 = uniform01(r);
    u2 = uniform01(r);
    rad = sqrt(-2.0 * log(u1));
    r->spare = rad * sin(2.0 * WMR_LOOP_PI * u2);
    r->have = 1;
    return rad * cos(2.0 * WMR_LOOP_PI * u2);
}

/* ---------------------------------------------------------------- helpers */
static double wrap(double a) { return atan2(sin(a), cos(a)); }

static void reference(const wmr_case *c, double t, double ref[WMR_NREF])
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
    eth = wrap(thr - xm[2]);
    cmd[0] = vr * cos(eth) + c->kx * ex;
    cmd[1] = wr + vr * (c->ky * ey + c->kth * sin(eth));
    *th_ref = thr;
    return inner_loop(c, xm, cmd[0], cmd[1], tau);
}

static int aicardi(const wmr_case *c, const double xm[WMR_NX], double tau[2], double cmd[2])
{
    double e = hypot(xm[0], xm[1]), tha, al, sinc;
    tha = (e > 0.0) ? atan2(-xm[1], -xm[0]) : 0.0;
    al = wrap(tha - xm[2]);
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
    if (c->controller != WMR_LOOP_PAPER && c->controller != WMR_LOOP_EXACT) return WMR_OK;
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
    if ((st = wmr_state_init(&cs->c, &cs->st)) != WMR_OK) return st;
    return wmr_state_init_f(&cs->cf, &cs->stf);
}

/* d_min > 0: an absolute threshold |D| < d_min on top of the library (zero torque, status
 * WMR_E_SINGULAR, diag zero but D), outside the parked mode. */
static int d_min_gate(const wmr_case *c, int st, int mode, double tau[2], double diag[WMR_NDIAG])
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
    return d_min_gate(c, st, *mode, tau, diag);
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
    default: return aicardi(c, xm, tau, cmd);
    }
}

/* ---------------------------------------------------------------- metrics over the rows */
typedef struct {
    double sx, sy, sth, maxe, ep, eth, last_t;
    long n;
    double first_band, first_tol, after_out_band, after_out_tol, max_after;
    int last_in_band, last_in_tol, have_out_band, have_out_tol, ever;
} Acc;

static void acc_row(Acc *a, const wmr_case *c, double t, const double x[WMR_NX],
                    const double ref[WMR_NREF], double th_ref)
{
    double ex = x[0] - ref[0], ey = x[1] - ref[3], eth = wrap(x[2] - th_ref);
    double ep = hypot(ex, ey);
    int in_band = ep <= c->settle_band, in_tol = ep <= c->pos_tol && fabs(eth) <= c->th_tol;
    a->sx += ex * ex; a->sy += ey * ey; a->sth += eth * eth; a->n++;
    if (a->n == 1 || ep > a->maxe) a->maxe = ep;
    /* a row after one outside the band: candidate settling time */
    if (a->n > 1 && !a->last_in_band) a->after_out_band = t;
    if (a->n > 1 && !a->last_in_tol) a->after_out_tol = t;
    if (!in_band) a->have_out_band = 1;
    if (!in_tol) a->have_out_tol = 1;
    if (in_band && a->first_band != a->first_band) a->first_band = t;
    if (in_tol && a->first_tol != a->first_tol) { a->first_tol = t; a->ever = 1; a->max_after = ep; }
    if (a->ever && ep > a->max_after) a->max_after = ep;
    a->last_in_band = in_band;
    a->last_in_tol = in_tol;
    a->ep = ep; a->eth = eth; a->last_t = t;
}

/* ---------------------------------------------------------------- lanes
 * Up to WMR_LANES cases run in lockstep (step i of every case at once).  The plant, the
 * references and the exact tracking law are evaluated for all lanes per call by the lane
 * kernels of generated_c/sim/wmr_lanes.h (the library's CasADi statements, vectorised across
 * the lanes), with the entry points' rules applied per lane below; every other controller
 * is called per lane through wmr_loop_control.  A case alone runs in a group of one: the
 * other lanes are padding, so its arithmetic does not depend on the group. */
#define W WMR_LANES

typedef struct {                 /* one case of a group */
    const wmr_case *c;
    wmr_result *res;
    /* copies of the group's arrays, made where they are read one case at a time (rows,
     * the per-case controllers, the end of a run) */
    double x[WMR_NX], xm[WMR_NX], ref[WMR_NREF], tau[2], diag[WMR_NDIAG];
    double cmd[2], noise[2], sigma[2], th_ref, tau_abs_max_win, peak, t, t_stop;
    long nsub, nsteps, ctrl_idx, noise_idx, rows, sub, row_ctr, parked, turning;
    int status, status_worst_win, worst, diverged, stop, mode, done, fast, sample;
    const char *reason;
    Rng rng[2];
    Acc a;
    wmr_loop_ctrl cs;
    /* plant, actuators, sensors */
    wmr_mj *mj;                  /* MuJoCo lanes: the robot */
    double ang[2];               /* wheel angles (encoders) */
    double cnt_prev[2];          /* encoder counts at the previous sample */
    double tau_prev[2];          /* delay: the torque computed at the previous sample */
    double slip[2], cone[2];     /* latest per-wheel slip speed, cone use */
    double peak_applied;
    int have_cnt;
} Lane;

typedef struct {                 /* the group's state and the lane kernels' ports (entry j of
                                    lane l at [j * W + l]) */
    double x[WMR_NX * W], xn[WMR_NX * W], xm[WMR_NX * W], tau[2 * W], p[WMR_NP * W], h[W];
    double tsq[W], noise[2 * W], bpos[W], bomega[W];
    double t[W], rp[WMR_NRP * W], ref[WMR_NREF * W], rtmp[WMR_NREF * W];
    double pc[WMR_NP * W], k[WMR_NK * W], tau_c[2 * W], diag_c[WMR_NDIAG * W], diag[WMR_NDIAG * W];
    double samp[W], mask[W], commit[W];
    double tau_a[2 * W];         /* the torques reaching the wheels (motor line applied) */
    int st[W];
} Soa;

/* 1 where every entry of the n rows is finite: v - v is 0 for a finite v, NaN otherwise */
static void lanes_finite(const double *v, int n, double acc[W])
{
    int j, l;
    for (l = 0; l < W; l++) acc[l] = 0.0;
    for (j = 0; j < n; j++)
#pragma omp simd
        for (l = 0; l < W; l++) acc[l] += v[j * W + l] - v[j * W + l];
}

/* wmr_plant for every lane: the derivative, zero where an input or the result is not
 * finite (the parameters are checked once per case) */
static void plant_lanes(const double *x, const double *tau, const double *p, double *xdot)
{
    const double *arg[3];
    double *res[1], acc[W];
    int j, l;
    arg[0] = x; arg[1] = tau; arg[2] = p; res[0] = xdot;
    wmr_plant_kernel_lanes(arg, res);
    lanes_finite(x, WMR_NX, acc);
    {
        double a2[W], a3[W];
        lanes_finite(tau, 2, a2);
        lanes_finite(xdot, WMR_NX, a3);
#pragma omp simd
        for (l = 0; l < W; l++) acc[l] += a2[l] + a3[l];
    }
    for (j = 0; j < WMR_NX; j++)
#pragma omp simd
        for (l = 0; l < W; l++) xdot[j * W + l] = acc[l] == 0.0 ? xdot[j * W + l] : 0.0;
}

/* One fixed-step RK4 step of the plant (13) per lane, the torques held (zero-order hold),
 * step h[l]. */
static void rk4_lanes(const double *x, const double *tau, const double *p, const double *h,
                      double *xn)
{
    double k1[WMR_NX * W], k2[WMR_NX * W], k3[WMR_NX * W], k4[WMR_NX * W], xt[WMR_NX * W];
    int j, l;
    plant_lanes(x, tau, p, k1);
    for (j = 0; j < WMR_NX; j++)
#pragma omp simd
        for (l = 0; l < W; l++) xt[j * W + l] = x[j * W + l] + 0.5 * h[l] * k1[j * W + l];
    plant_lanes(xt, tau, p, k2);
    for (j = 0; j < WMR_NX; j++)
#pragma omp simd
        for (l = 0; l < W; l++) xt[j * W + l] = x[j * W + l] + 0.5 * h[l] * k2[j * W + l];
    plant_lanes(xt, tau, p, k3);
    for (j = 0; j < WMR_NX; j++)
#pragma omp simd
        for (l = 0; l < W; l++) xt[j * W + l] = x[j * W + l] + h[l] * k3[j * W + l];
    plant_lanes(xt, tau, p, k4);
    for (j = 0; j < WMR_NX; j++)
#pragma omp simd
        for (l = 0; l < W; l++)
            xn[j * W + l] = x[j * W + l] + h[l] / 6.0 * (k1[j * W + l] + 2.0 * k2[j * W + l]
                                                         + 2.0 * k3[j * W + l] + k4[j * W + l]);
}

/* wmr_ref_circle / wmr_ref_lemniscate for every lane (zero where the result is not finite;
 * t and rp are checked once per case) */
static void ref_lanes(int which, const double *t, const double *rp, double *ref)
{
    const double *arg[2];
    double *res[1], acc[W];
    int j, l;
    arg[0] = t; arg[1] = rp; res[0] = ref;
    if (which == WMR_LOOP_CIRCLE) wmr_ref_circle_kernel_lanes(arg, res);
    else wmr_ref_lemniscate_kernel_lanes(arg, res);
    lanes_finite(ref, WMR_NREF, acc);
    for (j = 0; j < WMR_NREF; j++)
#pragma omp simd
        for (l = 0; l < W; l++) ref[j * W + l] = acc[l] == 0.0 ? ref[j * W + l] : 0.0;
}

/* wmr_ctrl_exact_step for every lane (a context made by wmr_init: p and k checked): its
 * rules, lane by lane -- non-finite x or ref: WMR_E_NONFINITE_INPUT; phi2 = -N/D undefined
 * or beyond WMR_PHI2_MAX (D or N not finite, |N| > WMR_PHI2_MAX |D|, D = 0): WMR_E_SINGULAR;
 * a non-finite result: WMR_E_NONFINITE_OUTPUT; on any error zero torque and diagnostics
 * but diag[WMR_DIAG_D] = D (0 if not computed). */
void wmr_loop_exact_lanes(const double *x, const double *ref, const double *p, const double *k,
                          double *tau, double *diag, int *st)
{
    double dn[6 * W], in_ok[W], a2[W], out_ok[W], den[W];
    const double *arg[5];
    double *res[2];
    int j, l;
    arg[0] = x; arg[1] = ref; arg[2] = p; arg[3] = k; arg[4] = dn + 2 * W;
    res[0] = dn; res[1] = 0;
    wmr_ctrl_exact_kernel_den_lanes(arg, res);
    lanes_finite(x, WMR_NX, in_ok);
    lanes_finite(ref, WMR_NREF, a2);
    for (l = 0; l < W; l++) {
        double D = dn[l], N = dn[W + l];
        if (!(in_ok[l] == 0.0 && a2[l] == 0.0)) { st[l] = WMR_E_NONFINITE_INPUT; den[l] = 0.0; continue; }
        den[l] = isfinite(D) ? D : 0.0;
        if (!isfinite(D) || !isfinite(N)) st[l] = WMR_E_SINGULAR;
        else if (fabs(N) > (double)(WMR_PHI2_MAX) * fabs(D) || !(fabs(D) > 0)) st[l] = WMR_E_SINGULAR;
        else st[l] = WMR_OK;
    }
    res[0] = tau; res[1] = diag;
    wmr_ctrl_exact_kernel_lanes(arg, res);
    lanes_finite(tau, 2, out_ok);
    lanes_finite(diag, WMR_NDIAG, a2);
    for (l = 0; l < W; l++)
        if (st[l] == WMR_OK && !(out_ok[l] == 0.0 && a2[l] == 0.0)) st[l] = WMR_E_NONFINITE_OUTPUT;
    for (l = 0; l < W; l++) {
        if (st[l] == WMR_OK) continue;
        for (j = 0; j < 2; j++) tau[j * W + l] = 0.0;
        for (j = 0; j < WMR_NDIAG; j++) diag[j * W + l] = 0.0;
        diag[WMR_DIAG_D * W + l] = den[l];
    }
}

static void put_lane(double *soa, int l, const double *v, int n);

/* ---------------------------------------------------------------- actuators and sensors */
/* The DC-motor line at wheel speed om: tau = tau_stall (u - om / omega_free) for a drive
 * u in [-1, 1], and |tau| <= tau_stall (the current limit). */
static double motor_clip(const wmr_case *c, double tau, double om)
{
    double hi, lo;
    if (!(c->tau_stall > 0)) return tau;
    hi = c->tau_stall * fmin(1.0, 1.0 - om / c->omega_free);
    lo = -c->tau_stall * fmin(1.0, 1.0 + om / c->omega_free);
    return tau > hi ? hi : (tau < lo ? lo : tau);
}

/* The derived plant with an inertia J on each wheel's axle beyond the model (13) (the
 * wheel's spin, the motor's rotor): (13) is affine in tau, omega' = f0 + G tau with
 * G = M_w^-1, and the axle inertia turns M_w into M_w + J, so omega' = (1 + G J)^-1 (f0 +
 * G tau); the kinematic rows are unchanged. */
static void plant_axle(const double x[WMR_NX], const double tau[2], const double p[WMR_NP],
                       double J, double xd[WMR_NX])
{
    double f0[WMR_NX], fj[WMR_NX], G[2][2], A[2][2], b[2], det, zero[2] = {0.0, 0.0}, u[2];
    int i, j;
    wmr_plant(x, zero, p, f0);
    for (j = 0; j < 2; j++) {
        u[0] = j == 0; u[1] = j == 1;
        wmr_plant(x, u, p, fj);
        for (i = 0; i < 2; i++) G[i][j] = fj[3 + i] - f0[3 + i];
    }
    for (i = 0; i < 2; i++) {
        b[i] = f0[3 + i] + G[i][0] * tau[0] + G[i][1] * tau[1];
        for (j = 0; j < 2; j++) A[i][j] = (i == j) + J * G[i][j];
    }
    det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    for (i = 0; i < 3; i++) xd[i] = f0[i];
    xd[3] = (A[1][1] * b[0] - A[0][1] * b[1]) / det;
    xd[4] = (-A[1][0] * b[0] + A[0][0] * b[1]) / det;
}

/* One RK4 step of plant_axle (the lanes' RK4 with the axle inertia) */
static void rk4_axle(const double x[WMR_NX], const double tau[2], const double p[WMR_NP],
                     double J, double h, double xn[WMR_NX])
{
    double k1[WMR_NX], k2[WMR_NX], k3[WMR_NX], k4[WMR_NX], xt[WMR_NX];
    int j;
    plant_axle(x, tau, p, J, k1);
    for (j = 0; j < WMR_NX; j++) xt[j] = x[j] + 0.5 * h * k1[j];
    plant_axle(xt, tau, p, J, k2);
    for (j = 0; j < WMR_NX; j++) xt[j] = x[j] + 0.5 * h * k2[j];
    plant_axle(xt, tau, p, J, k3);
    for (j = 0; j < WMR_NX; j++) xt[j] = x[j] + h * k3[j];
    plant_axle(xt, tau, p, J, k4);
    for (j = 0; j < WMR_NX; j++) xn[j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}

/* What the controller sees at a sample: the heading wrapped as an IMU gives it (if asked),
 * the wheel speeds from encoder count differences over the period (if cpr > 0; the first
 * sample reads the speeds exactly); xm holds the true state on entry, noise comes after. */
static void sense(Lane *L, double xm[WMR_NX])
{
    const wmr_case *c = L->c;
    int j;
    if (c->heading_wrap) xm[2] = atan2(sin(xm[2]), cos(xm[2]));
    if (c->enc_cpr > 0) {
        double per = (double)c->enc_cpr / (2.0 * WMR_LOOP_PI);
        for (j = 0; j < 2; j++) {
            double cnt = floor(L->ang[j] * per);
            if (L->have_cnt) xm[3 + j] = (cnt - L->cnt_prev[j]) / per / c->dt_ctrl;
            L->cnt_prev[j] = cnt;
        }
        L->have_cnt = 1;
    }
}

void wmr_loop_rk4(double x[WMR_NX], const double tau[2], const double p[WMR_NP], double h)
{
    double xs[WMR_NX * W], ts[2 * W], ps[WMR_NP * W], hs[W], xn[WMR_NX * W];
    int l, j;
    for (l = 0; l < W; l++) {
        put_lane(xs, l, x, WMR_NX);
        put_lane(ts, l, tau, 2);
        put_lane(ps, l, p, WMR_NP);
        hs[l] = h;
    }
    rk4_lanes(xs, ts, ps, hs, xn);
    for (j = 0; j < WMR_NX; j++) x[j] = xn[j * W];
}

static void put_lane(double *soa, int l, const double *v, int n)
{
    int j;
    for (j = 0; j < n; j++) soa[j * W + l] = v[j];
}

static void get_lane(const double *soa, int l, double *v, int n)
{
    int j;
    for (j = 0; j < n; j++) v[j] = soa[j * W + l];
}

/* dst = mask ? src : dst, row by row */
static void blend(double *dst, const double *src, const double mask[W], int rows)
{
    int j, l;
    for (j = 0; j < rows; j++)
#pragma omp simd
        for (l = 0; l < W; l++) dst[j * W + l] = mask[l] != 0.0 ? src[j * W + l] : dst[j * W + l];
}

static int lane_init(Lane *L, const wmr_case *c, wmr_result *res)
{
    int j;
    memset(L, 0, sizeof *L);
    memset(res, 0, sizeof *res);
    L->c = c; L->res = res; L->reason = ""; L->mode = -1;
    res->last_slip_t = NAN;
    L->a.first_band = L->a.first_tol = L->a.after_out_band = L->a.after_out_tol = NAN;
    L->noise_idx = -1;
    L->nsub = (long)floor(c->dt_ctrl / c->dt + 0.5);
    L->nsteps = (long)floor(c->t_end / c->dt + 0.5);
    for (j = 0; j < 2; j++) {
        L->rng[j].s = c->seed * 2ULL + (uint64_t)j;   /* one independent stream per wheel */
        L->rng[j].have = 0;
        L->sigma[j] = c->noise_power[j] > 0 ? sqrt(c->noise_power[j] / c->noise_dt) : 0.0;
    }
    L->fast = c->controller == WMR_LOOP_EXACT && !c->precision_float && !c->park_mode
              && c->reference != WMR_LOOP_POSTURE;
    if (c->plant == WMR_LOOP_MUJOCO) {
        wmr_mj_opts o;
        char err[256];
        o.dt = c->dt; o.mu = c->mu; o.cone_elliptic = c->cone_elliptic;
        o.ideal = c->ideal_contact; o.armature = c->rotor_J;
        if ((L->mj = wmr_mj_open(c->mj_model, &o, err, sizeof err)) == NULL) return -1;
        wmr_mj_reset(L->mj, c->x0, c->p);
    }
    return wmr_loop_ctrl_init(c, &L->cs) == WMR_OK ? 0 : -1;
}

/* the case's copies of the group's arrays (x, measurement, reference, torque; the exact
 * law's diagnostics) */
static void lane_sync(Lane *L, const Soa *s, int l)
{
    get_lane(s->x, l, L->x, WMR_NX);
    get_lane(s->xm, l, L->xm, WMR_NX);
    get_lane(s->ref, l, L->ref, WMR_NREF);
    get_lane(s->tau, l, L->tau, 2);
    if (L->fast) get_lane(s->diag, l, L->diag, WMR_NDIAG);
}

/* one output row (metrics, callback); count: a regular row (resets the windows) */
static void emit_row(Lane *L, const Soa *s, int lane, double t, wmr_row_fn row_fn, void *user,
                     int count)
{
    const wmr_case *c = L->c;
    wmr_row r;
    lane_sync(L, s, lane);
    acc_row(&L->a, c, t, L->x, L->ref, L->th_ref);
    if (L->tau_abs_max_win > L->peak) L->peak = L->tau_abs_max_win;
    if (row_fn) {
        r.t = t; r.x = L->x; r.ref = L->ref; r.tau = L->tau; r.diag = L->diag; r.xm = L->xm;
        r.cmd = L->cmd; r.th_ref = L->th_ref; r.status = L->status;
        r.tau_abs_max_win = L->tau_abs_max_win; r.status_worst_win = L->status_worst_win;
        r.tau_sq_int = s->tsq[lane]; r.mode = L->mode; r.lane = lane;
        r.slip = L->slip; r.cone = L->cone;
        if ((L->stop = row_fn(user, &r)) != 0) return;
    }
    if (count) {
        L->rows++;
        L->tau_abs_max_win = 0.0;
        L->status_worst_win = 0;
    }
}

static void lane_finish(Lane *L, const Soa *s, int lane, long steps, wmr_row_fn row_fn, void *user)
{
    wmr_result *res = L->res;
    Acc *a = &L->a;
    int j;
    L->done = 1;
    res->steps = steps;
    if (L->diverged && !L->stop) {
        /* last row: the last finite state at t_stop */
        emit_row(L, s, lane, L->t_stop, row_fn, user, 0);
        L->rows++;
    }
    get_lane(s->x, lane, L->x, WMR_NX);
    res->diverged = L->diverged;
    res->reason = L->reason;
    res->t_stop = L->t_stop;
    res->rows = L->rows;
    res->control_samples = L->ctrl_idx;
    res->parked_samples = L->parked;
    res->turn_samples = L->turning;
    res->worst_status = L->worst;
    res->rmse_x = sqrt(a->sx / (double)a->n);
    res->rmse_y = sqrt(a->sy / (double)a->n);
    res->rmse_theta = sqrt(a->sth / (double)a->n);
    res->max_position_error = a->maxe;
    res->final_position_error = a->ep;
    res->final_theta_error = fabs(a->eth);
    res->peak_abs_tau = L->peak;
    res->tau_sq_integral = s->tsq[lane];
    res->settling_time = (!L->diverged && a->last_in_band) ? (a->have_out_band ? a->after_out_band : 0.0) : NAN;
    res->first_time_band = a->first_band;
    res->reached_at = a->first_tol;
    res->ever_reached = a->ever;
    res->max_error_after_reach = a->ever ? a->max_after : NAN;
    res->held_to_end = !L->diverged && a->last_in_tol;
    res->held_since = res->held_to_end ? (a->have_out_tol ? a->after_out_tol : 0.0) : NAN;
    for (j = 0; j < WMR_NX; j++) res->x_final[j] = L->x[j];
    res->peak_abs_tau_applied = L->peak_applied;
    wmr_mj_close(L->mj);
    L->mj = NULL;
}

int wmr_loop_run_lanes(const wmr_case *cases, long n, wmr_result *res, wmr_row_fn row_fn, void *user)
{
    Lane lanes[W];
    Soa s;
    long i, active = 0;
    int l, j, k, ret = 0, any[3];
    if (n < 1 || n > W) return -2;
    memset(&s, 0, sizeof s);
    for (l = 0; l < W; l++) {
        /* padding lanes (l >= n) repeat case 0's inputs and never report */
        const wmr_case *c = &cases[l < n ? l : 0];
        Lane *L = &lanes[l];
        if (l < n && lane_init(L, c, &res[l]) == 0) {
            active++;
        } else {
            if (l < n) ret = -1;
            if (l < n) wmr_mj_close(L->mj);
            memset(L, 0, sizeof *L);
            L->done = 1;
        }
        put_lane(s.x, l, c->x0, WMR_NX);
        if (L->mj) {
            double x[WMR_NX];
            wmr_mj_read(L->mj, x, L->ang, L->slip, L->cone);
            put_lane(s.x, l, x, WMR_NX);
        }
        put_lane(s.p, l, c->p, WMR_NP);
        put_lane(s.pc, l, c->p_ctrl, WMR_NP);
        put_lane(s.k, l, c->k, WMR_NK);
        put_lane(s.rp, l, c->rp, WMR_NRP);
        s.h[l] = c->dt;
        s.bpos[l] = c->bound_pos;
        s.bomega[l] = c->bound_omega;
    }
    for (i = 0; active > 0; i++) {
        /* ---- control samples: measurement (noise), references */
        any[0] = any[1] = any[2] = 0;
        for (l = 0; l < W; l++) {
            Lane *L = &lanes[l];
            const wmr_case *c = L->c;
            s.samp[l] = 0.0;
            if (L->done) continue;
            L->t = (double)i * c->dt;
            L->sample = L->sub == 0;   /* i % nsub == 0, counted instead of divided */
            if (!L->sample) continue;
            s.samp[l] = 1.0;
            if (L->sigma[0] > 0 || L->sigma[1] > 0) {
                long idx = (long)floor(L->t / c->noise_dt + 1e-9);
                if (idx != L->noise_idx) {
                    L->noise_idx = idx;
                    for (j = 0; j < 2; j++) L->noise[j] = L->sigma[j] * gauss(&L->rng[j]);
                    s.noise[l] = L->noise[0];
                    s.noise[W + l] = L->noise[1];
                }
            }
            if (c->reference == WMR_LOOP_POSTURE) {
                reference(c, L->t, L->ref);
                put_lane(s.ref, l, L->ref, WMR_NREF);
            } else {
                s.t[l] = L->t;
                any[c->reference] = 1;
            }
            if (L->fast) any[2] = 1;
        }
#pragma omp simd
        for (l = 0; l < W; l++) {   /* xm = x, the wheel speeds with their noise, at a sample */
            if (s.samp[l] != 0.0) {
                for (j = 0; j < 3; j++) s.xm[j * W + l] = s.x[j * W + l];
                s.xm[3 * W + l] = s.x[3 * W + l] + s.noise[l];
                s.xm[4 * W + l] = s.x[4 * W + l] + s.noise[W + l];
            }
        }
        for (l = 0; l < W; l++) {   /* sensors as a robot has them: wrapped heading, encoders */
            Lane *L = &lanes[l];
            double xm[WMR_NX];
            if (s.samp[l] == 0.0 || !(L->c->heading_wrap || L->c->enc_cpr > 0)) continue;
            get_lane(s.x, l, xm, WMR_NX);
            sense(L, xm);
            xm[3] += s.noise[l];
            xm[4] += s.noise[W + l];
            put_lane(s.xm, l, xm, WMR_NX);
        }
        for (k = WMR_LOOP_CIRCLE; k <= WMR_LOOP_LEMNISCATE; k++) {
            if (!any[k]) continue;
            ref_lanes(k, s.t, s.rp, s.rtmp);
            for (l = 0; l < W; l++)
                s.mask[l] = (s.samp[l] != 0.0 && lanes[l].c->reference == k) ? 1.0 : 0.0;
            blend(s.ref, s.rtmp, s.mask, WMR_NREF);
        }
        /* ---- controllers: the exact tracking law for the group at once, the others per case */
        if (any[2]) {
            wmr_loop_exact_lanes(s.xm, s.ref, s.pc, s.k, s.tau_c, s.diag_c, s.st);
            for (l = 0; l < W; l++) s.mask[l] = (s.samp[l] != 0.0 && lanes[l].fast) ? 1.0 : 0.0;
            blend(s.diag, s.diag_c, s.mask, WMR_NDIAG);
        }
        for (l = 0; l < W; l++) {
            Lane *L = &lanes[l];
            const wmr_case *c = L->c;
            if (L->done) continue;
            if (L->sample) {
                if (L->fast) {
                    L->tau[0] = s.tau_c[l];
                    L->tau[1] = s.tau_c[W + l];
                    L->cmd[0] = L->cmd[1] = 0.0;
                    L->th_ref = s.ref[6 * W + l];
                    L->mode = -1;
                    L->status = s.st[l];
                    if (c->d_min > 0) {
                        get_lane(s.diag, l, L->diag, WMR_NDIAG);
                        L->status = d_min_gate(c, L->status, L->mode, L->tau, L->diag);
                        put_lane(s.diag, l, L->diag, WMR_NDIAG);
                    }
                } else {
                    get_lane(s.xm, l, L->xm, WMR_NX);
                    get_lane(s.ref, l, L->ref, WMR_NREF);
                    L->status = wmr_loop_control(c, &L->cs, L->t, L->xm, L->ref, L->tau, L->diag,
                                                 &L->th_ref, L->cmd, &L->mode);
                }
                if (L->status < 0 || L->status >= WMR_LOOP_NSTATUS) L->status = WMR_LOOP_NSTATUS;   /* unknown code */
                L->res->status_count[L->status]++;
                if (L->mode == WMR_MODE_PARKED) L->parked++;
                if (L->mode == WMR_MODE_TURN) L->turning++;
                if (L->status > L->worst) L->worst = L->status;
                if (L->status > L->status_worst_win) L->status_worst_win = L->status;
                if (c->tau_max > 0)
                    for (j = 0; j < 2; j++) {
                        if (L->tau[j] > c->tau_max) L->tau[j] = c->tau_max;
                        if (L->tau[j] < -c->tau_max) L->tau[j] = -c->tau_max;
                    }
                if (c->delay) {   /* the torque computed now reaches the wheels next sample */
                    for (j = 0; j < 2; j++) {
                        double t_now = L->tau[j];
                        L->tau[j] = L->tau_prev[j];
                        L->tau_prev[j] = t_now;
                    }
                }
                for (j = 0; j < 2; j++)
                    if (fabs(L->tau[j]) > L->tau_abs_max_win) L->tau_abs_max_win = fabs(L->tau[j]);
                if (fmax(L->slip[0], L->slip[1]) > c->slip_tol) {
                    L->res->slip_samples++;
                    L->res->last_slip_t = L->t;
                }
                s.tau[l] = L->tau[0];
                s.tau[W + l] = L->tau[1];
                if (L->row_ctr == 0 || i == L->nsteps) {   /* ctrl_idx % out_every == 0 */
                    emit_row(L, &s, l, L->t, row_fn, user, 1);
                    if (L->stop) { ret = L->stop; lane_finish(L, &s, l, i, row_fn, user); active--; continue; }
                }
                L->ctrl_idx++;
                if (++L->row_ctr == c->out_every) L->row_ctr = 0;
            }
            if (++L->sub == L->nsub) L->sub = 0;
            if (i >= L->nsteps) { L->t_stop = L->t; lane_finish(L, &s, l, i, row_fn, user); active--; }
        }
        if (active == 0) break;
        /* ---- plant: one RK4 step of every lane; a case whose next state is not finite or
         * beyond the bounds stops at its last state */
        for (l = 0; l < W; l++) {   /* the motor line at the wheels' present speeds */
            const wmr_case *c = lanes[l].c;
            for (j = 0; j < 2; j++)
                s.tau_a[j * W + l] = lanes[l].done ? 0.0 : motor_clip(c, s.tau[j * W + l], s.x[(3 + j) * W + l]);
        }
        {
            int derived = 0;   /* a group all on MuJoCo skips the lanes' RK4 */
            for (l = 0; l < W && !derived; l++) derived = !lanes[l].done && !lanes[l].mj;
            if (derived) rk4_lanes(s.x, s.tau_a, s.p, s.h, s.xn);
        }
        for (l = 0; l < W; l++) {   /* lanes with an axle inertia, lanes on MuJoCo */
            Lane *L = &lanes[l];
            const wmr_case *c = L->c;
            double x[WMR_NX], xn[WMR_NX], ta[2];
            if (L->done) continue;
            get_lane(s.tau_a, l, ta, 2);
            for (j = 0; j < 2; j++)
                if (fabs(ta[j]) > L->peak_applied) L->peak_applied = fabs(ta[j]);
            if (L->mj) {
                int bad = wmr_mj_step(L->mj, ta);
                wmr_mj_read(L->mj, xn, L->ang, L->slip, L->cone);
                for (j = 0; j < 2; j++) {
                    if (L->slip[j] > L->res->peak_slip) L->res->peak_slip = L->slip[j];
                    if (L->cone[j] > L->res->peak_cone) L->res->peak_cone = L->cone[j];
                }
                if (bad) xn[0] = NAN;   /* MuJoCo found the state unstable: a divergence */
                put_lane(s.xn, l, xn, WMR_NX);
                continue;
            }
            if (c->rotor_J + c->wheel_J > 0) {
                get_lane(s.x, l, x, WMR_NX);
                rk4_axle(x, ta, c->p, c->rotor_J + c->wheel_J, c->dt, xn);
                put_lane(s.xn, l, xn, WMR_NX);
            }
            if (c->enc_cpr > 0)   /* the wheel angles the encoders count (trapezoid) */
                for (j = 0; j < 2; j++)
                    L->ang[j] += 0.5 * c->dt * (s.x[(3 + j) * W + l] + s.xn[(3 + j) * W + l]);
        }
        {
            double fin[W], pos[W], om[W];
            lanes_finite(s.xn, WMR_NX, fin);
#pragma omp simd
            for (l = 0; l < W; l++) {
                pos[l] = (fabs(s.xn[l]) > s.bpos[l] || fabs(s.xn[W + l]) > s.bpos[l]) ? 1.0 : 0.0;
                om[l] = (fabs(s.xn[3 * W + l]) > s.bomega[l] || fabs(s.xn[4 * W + l]) > s.bomega[l]) ? 1.0 : 0.0;
            }
            for (l = 0; l < W; l++) {
                Lane *L = &lanes[l];
                s.commit[l] = 0.0;
                if (L->done) continue;
                if (fin[l] != 0.0) L->reason = "non-finite state";
                else if (pos[l] != 0.0) L->reason = "position beyond bound_pos";
                else if (om[l] != 0.0) L->reason = "wheel speed beyond bound_omega";
                else { s.commit[l] = 1.0; continue; }
                L->diverged = 1;
                L->t_stop = L->t;
                lane_finish(L, &s, l, i, row_fn, user);
                if (L->stop) ret = L->stop;
                active--;
            }
        }
        blend(s.x, s.xn, s.commit, WMR_NX);
#pragma omp simd
        for (l = 0; l < W; l++)
            s.tsq[l] = s.commit[l] != 0.0 ? s.tsq[l] + (s.tau_a[l] * s.tau_a[l] + s.tau_a[W + l] * s.tau_a[W + l]) * s.h[l]
                                          : s.tsq[l];
    }
    return ret;
}

int wmr_loop_run(const wmr_case *c, wmr_result *res, wmr_row_fn row_fn, void *user)
{
    return wmr_loop_run_lanes(c, 1, res, row_fn, user);
}
