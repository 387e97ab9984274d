/*
 * wmr_loop.c -- the closed loop of one case (see wmr_loop.h and the description of the
 * simulator at the top of wmr_sim.c): the groups of cases in lockstep, measurement and
 * sensors, zero-order hold, saturation, the plant step (the lanes' RK4 of the generated
 * plant, the axle-inertia RK4 of wmr_actuate.c, or MuJoCo through wmr_mj.c), divergence and
 * the metrics over the rows.  Validation is in wmr_case.c, the controllers in
 * wmr_control.c.  Hand-written; no formulas of the paper here.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "wmr.h"
#include "wmr_loop.h"
#include "wmr_loop_int.h"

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

/* ---------------------------------------------------------------- metrics over the rows */
typedef struct {
    double sx, sy, sth, maxe, ep, eth, last_t, tail_sum, tail_max;
    long n, tail_n;
    double first_band, first_tol, after_out_band, after_out_tol, max_after;
    int last_in_band, last_in_tol, have_out_band, have_out_tol, ever;
} Acc;

static void acc_row(Acc *a, const wmr_case *c, double t, const double x[WMR_NX],
                    const double ref[WMR_NREF], double th_ref)
{
    double ex = x[0] - ref[0], ey = x[1] - ref[3], eth = wmr_loop_wrap(x[2] - th_ref);
    double ep = hypot(ex, ey);
    int in_band = ep <= c->settle_band, in_tol = ep <= c->pos_tol && fabs(eth) <= c->th_tol;
    a->sx += ex * ex; a->sy += ey * ey; a->sth += eth * eth; a->n++;
    if (t >= c->t_end - c->tail_window - 1e-9) {
        a->tail_sum += ep;
        if (a->tail_n == 0 || ep > a->tail_max) a->tail_max = ep;
        a->tail_n++;
    }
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
    int special;                 /* on MuJoCo, or a motor line, encoder or axle inertia */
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
    double dn[2 * W], cs[4 * W], in_ok[W], a2[W], out_ok[W], den[W], refn[WMR_NREF * W];
    const double *arg[5];
    double *res[2];
    int j, l;
    /* theta_r in the representation nearest theta, as the library's step does */
    for (j = 0; j < WMR_NREF * W; j++) refn[j] = ref[j];
    for (l = 0; l < W; l++)
        refn[WMR_REF_THETA * W + l] = ref[WMR_REF_THETA * W + l]
            + 2.0 * WMR_LOOP_PI * ceil((x[WMR_X_THETA * W + l] - ref[WMR_REF_THETA * W + l])
                                       / (2.0 * WMR_LOOP_PI) - 0.5);
    /* the carry of the kernels: sin, cos of theta and of theta_r (the library computes it
     * with its own routine, here glibc's vector sin and cos: a few ulps apart) */
#pragma omp simd
    for (l = 0; l < W; l++) {
        cs[l] = sin(x[WMR_X_THETA * W + l]);
        cs[W + l] = cos(x[WMR_X_THETA * W + l]);
        cs[2 * W + l] = sin(refn[WMR_REF_THETA * W + l]);
        cs[3 * W + l] = cos(refn[WMR_REF_THETA * W + l]);
    }
    arg[0] = x; arg[1] = refn; arg[2] = p; arg[3] = k; arg[4] = cs;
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
    L->special = c->plant == WMR_LOOP_MUJOCO || c->tau_stall > 0 || c->enc_cpr > 0
                 || c->rotor_J + c->wheel_J > 0;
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
    res->tail_mean_error = (!L->diverged && a->tail_n > 0) ? a->tail_sum / (double)a->tail_n : NAN;
    res->tail_max_error = (!L->diverged && a->tail_n > 0) ? a->tail_max : NAN;
    res->held_to_end = !L->diverged && a->last_in_tol;
    res->held_since = res->held_to_end ? (a->have_out_tol ? a->after_out_tol : 0.0) : NAN;
    for (j = 0; j < WMR_NX; j++) res->x_final[j] = L->x[j];
    /* without a motor line the torque reaching the wheels is the one commanded */
    res->peak_abs_tau_applied = L->c->tau_stall > 0 ? L->peak_applied : L->peak;
    wmr_mj_close(L->mj);
    L->mj = NULL;
}

int wmr_loop_run_lanes(const wmr_case *cases, long n, wmr_result *res, wmr_row_fn row_fn, void *user)
{
    Lane lanes[W];
    Soa s;
    long i, active = 0;
    int l, j, k, ret = 0, any[3], motors = 0, specials = 0;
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
    for (l = 0; l < W; l++) {
        if (lanes[l].done) continue;
        motors |= lanes[l].c->tau_stall > 0;
        specials |= lanes[l].special;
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
            if (c->reference == WMR_LOOP_POSTURE || c->reference == WMR_LOOP_LEMNISCATE_TANGENT) {
                wmr_loop_reference(c, L->t, L->ref);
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
                        L->status = wmr_loop_d_min_gate(c, L->status, L->mode, L->tau, L->diag);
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
        if (motors) {
            for (l = 0; l < W; l++) {   /* the motor line at the wheels' present speeds */
                const wmr_case *c = lanes[l].c;
                for (j = 0; j < 2; j++)
                    s.tau_a[j * W + l] = lanes[l].done ? 0.0 : wmr_loop_motor_clip(c, s.tau[j * W + l], s.x[(3 + j) * W + l]);
            }
        } else {
            for (j = 0; j < 2 * W; j++) s.tau_a[j] = s.tau[j];
        }
        {
            int derived = 0;   /* a group all on MuJoCo skips the lanes' RK4 */
            for (l = 0; l < W && !derived; l++) derived = !lanes[l].done && !lanes[l].mj;
            if (derived) rk4_lanes(s.x, s.tau_a, s.p, s.h, s.xn);
        }
        for (l = 0; l < W && specials; l++) {   /* lanes with an actuator, encoder, axle
                                                   inertia, or on MuJoCo */
            Lane *L = &lanes[l];
            const wmr_case *c = L->c;
            double x[WMR_NX], xn[WMR_NX], ta[2];
            if (L->done || !L->special) continue;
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
                wmr_loop_rk4_axle(x, ta, c->p, c->rotor_J + c->wheel_J, c->dt, xn);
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
