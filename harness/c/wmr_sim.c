/*
 * wmr_sim.c -- closed-loop simulator of the differential-drive WMR (Sec. 6 of the paper).
 *
 * Plant: eq. (13) through the generated wmr_plant(), integrated by classical fixed-step RK4
 * (step `dt`).  Controller: sampled every `dt_ctrl` (an integer multiple of `dt`), torques
 * held constant in between (zero-order hold), optional symmetric saturation |tau| <= tau_max.
 * Measurement: the controller sees the true posture and the wheel speeds plus white noise
 * (band-limited reading: a new Gaussian sample every `noise_dt`, held, variance
 * power / noise_dt; deterministic PRNG splitmix64 + Box-Muller, seed `seed`).
 *
 * Controllers:
 *   paper, exact  the generated backstepping controllers (wmr_ctrl_paper / wmr_ctrl_exact),
 *                 double or float (precision=float calls the *_f build with the inputs
 *                 rounded to float; the plant always runs in double).
 *   kanayama      tracking baseline: Y. Kanayama, Y. Kimura, F. Miyazaki, T. Noguchi,
 *                 "A stable tracking control method for an autonomous mobile robot",
 *                 Proc. IEEE ICRA 1990, pp. 384-389, eq. (9):
 *                   v = v_r cos e_th + Kx e_x,  w = w_r + v_r (Ky e_y + Kth sin e_th),
 *                 errors in the robot frame; reference posture = the path with its tangent
 *                 heading (a feasible reference).  Gains (Kx, Ky, Kth) = (10 1/s, 64 1/m^2,
 *                 16 1/m): the simulation gains of that paper as commonly quoted
 *                 (10 1/s, 6.4e-3 1/cm^2, 0.16 1/cm) in SI units (critically damped,
 *                 Kth = 2 sqrt(Ky)); not checked against the original text here.
 *   aicardi       posture baseline: M. Aicardi, G. Casalino, A. Bicchi, A. Balestrino,
 *                 "Closed loop steering of unicycle-like vehicles via Lyapunov techniques",
 *                 IEEE Robotics & Automation Magazine 2(1), 1995, pp. 27-35:
 *                   polar coordinates e = |p|, th_a = atan2(-y, -x), alpha = th_a - theta,
 *                   v = gamma cos(alpha) e,
 *                   w = k alpha + gamma cos(alpha) sin(alpha)/alpha (alpha + h th_a),
 *                 with V = (lambda e^2 + alpha^2 + h th_a^2)/2, dV/dt = -lambda gamma
 *                 e^2 cos^2 alpha - k alpha^2.  Gains set by the scenario (defaults in
 *                 harness/scenarios.py, with their source).
 *   Both baselines command (v, w); an inner loop turns them into torques: desired wheel
 *   speeds from the generated wmr_body_vel() map (inverted numerically), a first-order
 *   wheel-speed loop  d(omega)/dt = kw (omega_d - omega_meas), realised by inverse dynamics
 *   with the generated plant (which is affine in tau: omega_dot = f0 + G tau).
 *
 * Usage:  wmr_sim SCENARIO_FILE [key=value ...]      (see harness/scenarios.py for keys)
 * Output: the CSV named by `out` (one row every `out_every` control samples) and
 *         `out`.meta.json (divergence, status counts).  Exit status 0 ok, 2 bad input,
 *         3 the run diverged (stopped at the first non-finite or out-of-bound state; the
 *         last finite state is the last row, and the meta file says so).
 */
#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wmr.h"
#include "wmr_rk4.h"

#define MAXPATH 1024
#define NSTATUS 6
#define WMR_SIM_PI 3.14159265358979323846

enum { C_PAPER, C_EXACT, C_KANAYAMA, C_AICARDI };
enum { R_CIRCLE, R_LEMNISCATE, R_POSTURE };

typedef struct {
    int controller, precision_float, reference, forced, park_mode, have_park, speed_pose;
    double rp[WMR_NRP], p[WMR_NP], k[WMR_NK], x0[WMR_NX], goal[3], park[WMR_NPARK], d_min;
    int have_rp, have_p, have_k, have_x0, have_ctrl, have_ref, have_out;
    double dt, dt_ctrl, t_end, tau_max;
    long out_every;
    double noise_power[2], noise_dt;
    uint64_t seed;
    double kx, ky, kth, gamma, ak, ah, kw;
    double bound_pos, bound_omega;
    char out[MAXPATH];
} Scenario;

static void die(const char *msg, const char *arg)
{
    fprintf(stderr, "wmr_sim: error: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    exit(2);
}

static double parse_num(const char *key, const char *s)
{
    char *end;
    double v;
    while (isspace((unsigned char)*s)) s++;
    v = strtod(s, &end);
    while (isspace((unsigned char)*end)) end++;
    if (end == s || *end != '\0' || !isfinite(v)) {
        fprintf(stderr, "wmr_sim: error: %s=%s is not a finite number\n", key, s);
        exit(2);
    }
    return v;
}

static void parse_vec(const char *key, const char *s, double *dst, int n)
{
    char buf[512], *tok, *save;
    int i = 0;
    if (strlen(s) >= sizeof buf) die("value too long", key);
    strcpy(buf, s);
    for (tok = buf; ; tok = save + 1) {
        save = strchr(tok, ',');
        if (save) *save = '\0';
        if (i >= n) { fprintf(stderr, "wmr_sim: error: %s needs %d numbers\n", key, n); exit(2); }
        dst[i++] = parse_num(key, tok);
        if (!save) break;
    }
    if (i != n) { fprintf(stderr, "wmr_sim: error: %s needs %d numbers, got %d\n", key, n, i); exit(2); }
}

static char *trim(char *s)
{
    char *e;
    while (isspace((unsigned char)*s)) s++;
    e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) *--e = '\0';
    return s;
}

static void set_key(Scenario *sc, char *key, char *val)
{
    key = trim(key);
    val = trim(val);
    if (!strcmp(key, "controller")) {
        sc->have_ctrl = 1;
        if (!strcmp(val, "paper")) sc->controller = C_PAPER;
        else if (!strcmp(val, "exact")) sc->controller = C_EXACT;
        else if (!strcmp(val, "kanayama")) sc->controller = C_KANAYAMA;
        else if (!strcmp(val, "aicardi")) sc->controller = C_AICARDI;
        else die("unknown controller (paper, exact, kanayama, aicardi)", val);
    } else if (!strcmp(key, "precision")) {
        if (!strcmp(val, "double")) sc->precision_float = 0;
        else if (!strcmp(val, "float")) sc->precision_float = 1;
        else die("unknown precision (double, float)", val);
    } else if (!strcmp(key, "reference")) {
        sc->have_ref = 1;
        if (!strcmp(val, "circle")) sc->reference = R_CIRCLE;
        else if (!strcmp(val, "lemniscate")) sc->reference = R_LEMNISCATE;
        else if (!strcmp(val, "posture")) sc->reference = R_POSTURE;
        else die("unknown reference (circle, lemniscate, posture)", val);
    } else if (!strcmp(key, "rp")) { parse_vec(key, val, sc->rp, WMR_NRP); sc->have_rp = 1; }
    else if (!strcmp(key, "p")) { parse_vec(key, val, sc->p, WMR_NP); sc->have_p = 1; }
    else if (!strcmp(key, "k")) { parse_vec(key, val, sc->k, WMR_NK); sc->have_k = 1; }
    else if (!strcmp(key, "x0")) { parse_vec(key, val, sc->x0, WMR_NX); sc->have_x0 = 1; }
    else if (!strcmp(key, "goal")) parse_vec(key, val, sc->goal, 3);
    else if (!strcmp(key, "park")) { parse_vec(key, val, sc->park, WMR_NPARK); sc->have_park = 1; }
    else if (!strcmp(key, "d_min")) sc->d_min = parse_num(key, val);
    else if (!strcmp(key, "speed_estimate")) {
        if (!strcmp(val, "pose")) sc->speed_pose = 1;
        else if (!strcmp(val, "measured")) sc->speed_pose = 0;
        else die("unknown speed_estimate (pose, measured)", val);
    }
    else if (!strcmp(key, "posture_mode")) {
        if (!strcmp(val, "park")) sc->park_mode = 1;
        else if (!strcmp(val, "raw")) sc->park_mode = 0;
        else die("unknown posture_mode (park, raw)", val);
    }
    else if (!strcmp(key, "dt")) sc->dt = parse_num(key, val);
    else if (!strcmp(key, "dt_ctrl")) sc->dt_ctrl = parse_num(key, val);
    else if (!strcmp(key, "t_end")) sc->t_end = parse_num(key, val);
    else if (!strcmp(key, "tau_max")) sc->tau_max = parse_num(key, val);
    else if (!strcmp(key, "out_every")) {
        double v = parse_num(key, val);
        if (v < 1 || v != floor(v) || v > 1e9) die("out_every must be a positive integer", val);
        sc->out_every = (long)v;
    }
    else if (!strcmp(key, "noise_power_r")) sc->noise_power[0] = parse_num(key, val);
    else if (!strcmp(key, "noise_power_l")) sc->noise_power[1] = parse_num(key, val);
    else if (!strcmp(key, "noise_dt")) sc->noise_dt = parse_num(key, val);
    else if (!strcmp(key, "seed")) {
        double v = parse_num(key, val);
        if (v < 0 || v != floor(v) || v > 9007199254740992.0) die("seed must be an integer >= 0", val);
        sc->seed = (uint64_t)v;
    }
    else if (!strcmp(key, "kanayama_kx")) sc->kx = parse_num(key, val);
    else if (!strcmp(key, "kanayama_ky")) sc->ky = parse_num(key, val);
    else if (!strcmp(key, "kanayama_kth")) sc->kth = parse_num(key, val);
    else if (!strcmp(key, "aicardi_gamma")) sc->gamma = parse_num(key, val);
    else if (!strcmp(key, "aicardi_k")) sc->ak = parse_num(key, val);
    else if (!strcmp(key, "aicardi_h")) sc->ah = parse_num(key, val);
    else if (!strcmp(key, "inner_kw")) sc->kw = parse_num(key, val);
    else if (!strcmp(key, "bound_pos")) sc->bound_pos = parse_num(key, val);
    else if (!strcmp(key, "bound_omega")) sc->bound_omega = parse_num(key, val);
    else if (!strcmp(key, "forced")) sc->forced = parse_num(key, val) != 0.0;
    else if (!strcmp(key, "out")) {
        if (strlen(val) == 0 || strlen(val) >= MAXPATH - 16) die("bad output path", val);
        strcpy(sc->out, val);
        sc->have_out = 1;
    } else die("unknown key", key);
}

static void set_line(Scenario *sc, char *line, const char *where)
{
    char *eq, *s = trim(line);
    if (*s == '\0' || *s == '#') return;
    eq = strchr(s, '=');
    if (!eq) die("expected key=value", where);
    *eq = '\0';
    set_key(sc, s, eq + 1);
}

static void read_file(Scenario *sc, const char *path)
{
    char line[1024];
    FILE *fh = fopen(path, "r");
    if (!fh) die("cannot open scenario file", path);
    while (fgets(line, sizeof line, fh)) {
        if (!strchr(line, '\n') && !feof(fh)) die("line too long in", path);
        set_line(sc, line, path);
    }
    fclose(fh);
}

static void validate(Scenario *sc)
{
    int i;
    double ratio;
    if (!sc->have_ctrl) die("missing key", "controller");
    if (!sc->have_ref) die("missing key", "reference");
    if (!sc->have_p) die("missing key", "p");
    if (!sc->have_x0) die("missing key", "x0");
    if (!sc->have_out) die("missing key", "out");
    if (sc->reference != R_POSTURE && !sc->have_rp) die("missing key", "rp");
    if ((sc->controller == C_PAPER || sc->controller == C_EXACT) && !sc->have_k) die("missing key", "k");
    if (!(sc->dt > 0)) die("dt must be > 0", NULL);
    if (!(sc->dt_ctrl > 0)) die("dt_ctrl must be > 0", NULL);
    if (!(sc->t_end > 0)) die("t_end must be > 0", NULL);
    ratio = sc->dt_ctrl / sc->dt;
    if (ratio < 1.0 - 1e-9 || fabs(ratio - floor(ratio + 0.5)) > 1e-9)
        die("dt_ctrl must be an integer multiple of dt", NULL);
    if (sc->t_end / sc->dt > 1e9) die("t_end/dt exceeds 1e9 steps", NULL);
    if (sc->tau_max < 0) die("tau_max must be >= 0 (0 = no saturation)", NULL);
    for (i = 0; i < 2; i++)
        if (sc->noise_power[i] < 0) die("noise power must be >= 0", NULL);
    if ((sc->noise_power[0] > 0 || sc->noise_power[1] > 0) && !(sc->noise_dt > 0))
        die("noise_dt must be > 0 when noise is on", NULL);
    for (i = 0; i < WMR_NP; i++)
        if (i == 4 ? sc->p[i] < 0 : !(sc->p[i] > 0)) die("physical parameters must be > 0 (d >= 0)", NULL);
    if (sc->controller == C_PAPER || sc->controller == C_EXACT)
        for (i = 0; i < WMR_NK; i++)
            if (!(sc->k[i] > 0)) die("gains k1..k5 must be > 0", NULL);
    if (sc->controller == C_KANAYAMA) {
        if (sc->reference == R_POSTURE) die("kanayama is a tracking controller; reference must be circle or lemniscate", NULL);
        if (!(sc->kx > 0 && sc->ky > 0 && sc->kth > 0)) die("kanayama gains must be > 0", NULL);
    }
    if (sc->controller == C_AICARDI) {
        if (sc->reference != R_POSTURE) die("aicardi is a posture regulator; reference must be posture", NULL);
        if (!(sc->gamma > 0 && sc->ak > 0 && sc->ah > 0)) die("aicardi gains must be > 0", NULL);
    }
    if ((sc->controller == C_KANAYAMA || sc->controller == C_AICARDI)) {
        if (!(sc->kw > 0)) die("inner_kw must be > 0", NULL);
        if (sc->precision_float) die("the baselines run in double only", NULL);
    }
    if (!(sc->bound_pos > 0) || !(sc->bound_omega > 0)) die("divergence bounds must be > 0", NULL);
    if (sc->d_min < 0) die("d_min must be >= 0 (0 = off)", NULL);
    if (sc->park_mode && !(sc->controller == C_EXACT && sc->reference == R_POSTURE))
        die("posture_mode=park needs controller=exact and reference=posture", NULL);
    if (sc->speed_pose && !sc->park_mode)
        die("speed_estimate=pose needs posture_mode=park (the posture mode estimates them)", NULL);
    if (sc->have_park) {
        /* the library validates the tolerances; ask it before anything runs */
        wmr_ctx c;
        if (wmr_init(&c, sc->p, sc->k) != WMR_OK || wmr_set_park(&c, sc->park) != WMR_OK)
            die("park needs 8 numbers pos_in,pos_out,th_in,th_out,w_in,k_d,k_p,phi2_park with "
                "0 <= pos_in < pos_out, 0 <= th_in < th_out, w_in >= 0, k_d > 0, k_p >= 0, "
                "phi2_park > 0", NULL);
    }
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
    r->spare = rad * sin(2.0 * WMR_SIM_PI * u2);
    r->have = 1;
    return rad * cos(2.0 * WMR_SIM_PI * u2);
}

/* ---------------------------------------------------------------- helpers */
static double wrap(double a) { return atan2(sin(a), cos(a)); }

static void reference(const Scenario *sc, double t, double ref[WMR_NREF])
{
    int i;
    if (sc->reference == R_POSTURE) {
        /* the goal pose in the reference's slots (for the CSV errors); the law itself gets
         * the state in the goal frame and the zero reference, see backstepping() */
        for (i = 0; i < WMR_NREF; i++) ref[i] = 0.0;
        ref[0] = sc->goal[0]; ref[3] = sc->goal[1]; ref[6] = sc->goal[2];
        return;
    }
    if (sc->reference == R_CIRCLE) wmr_ref_circle(&t, sc->rp, ref);
    else wmr_ref_lemniscate(&t, sc->rp, ref);
}


/* Inner loop of the baselines: (v, w) command -> wheel torques by inverse dynamics. */
static int inner_loop(const Scenario *sc, const double xm[WMR_NX], double v, double w,
                      double tau[2])
{
    double e[WMR_NX], vw_r[2], vw_l[2], det, od[2], acc[2], f0[WMR_NX], fj[WMR_NX];
    double G[2][2], zero[2] = {0.0, 0.0}, unit[2], rhs[2];
    int i, j;
    /* wheel -> body map of eq. (7), column by column from the generated body_vel */
    for (i = 0; i < WMR_NX; i++) e[i] = 0.0;
    e[3] = 1.0; wmr_body_vel(e, sc->p, vw_r);
    e[3] = 0.0; e[4] = 1.0; wmr_body_vel(e, sc->p, vw_l);
    det = vw_r[0] * vw_l[1] - vw_l[0] * vw_r[1];
    od[0] = (vw_l[1] * v - vw_l[0] * w) / det;
    od[1] = (-vw_r[1] * v + vw_r[0] * w) / det;
    for (i = 0; i < 2; i++) acc[i] = sc->kw * (od[i] - xm[3 + i]);
    /* plant is affine in tau: omega_dot = f0 + G tau */
    wmr_plant(xm, zero, sc->p, f0);
    for (j = 0; j < 2; j++) {
        unit[0] = j == 0; unit[1] = j == 1;
        wmr_plant(xm, unit, sc->p, fj);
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

static int kanayama(const Scenario *sc, const double xm[WMR_NX], const double ref[WMR_NREF],
                    double tau[2], double *th_ref, double cmd[2])
{
    double xr = ref[0], dxr = ref[1], ddxr = ref[2], yr = ref[3], dyr = ref[4], ddyr = ref[5];
    double vr = hypot(dxr, dyr), thr, wr, c, s, ex, ey, eth;
    if (!(vr > 1e-9)) { tau[0] = tau[1] = 0.0; *th_ref = 0.0; cmd[0] = cmd[1] = 0.0; return WMR_E_SINGULAR; }
    thr = atan2(dyr, dxr);
    wr = (dxr * ddyr - dyr * ddxr) / (vr * vr);
    c = cos(xm[2]); s = sin(xm[2]);
    ex = c * (xr - xm[0]) + s * (yr - xm[1]);
    ey = -s * (xr - xm[0]) + c * (yr - xm[1]);
    eth = wrap(thr - xm[2]);
    cmd[0] = vr * cos(eth) + sc->kx * ex;
    cmd[1] = wr + vr * (sc->ky * ey + sc->kth * sin(eth));
    *th_ref = thr;
    return inner_loop(sc, xm, cmd[0], cmd[1], tau);
}

static int aicardi(const Scenario *sc, const double xm[WMR_NX], double tau[2], double cmd[2])
{
    double e = hypot(xm[0], xm[1]), tha, al, sinc;
    tha = (e > 0.0) ? atan2(-xm[1], -xm[0]) : 0.0;
    al = wrap(tha - xm[2]);
    sinc = (fabs(al) > 1e-8) ? sin(al) / al : 1.0 - al * al / 6.0;
    cmd[0] = sc->gamma * cos(al) * e;
    cmd[1] = sc->ak * al + sc->gamma * cos(al) * sinc * (al + sc->ah * tha);
    return inner_loop(sc, xm, cmd[0], cmd[1], tau);
}

/* Controller instance of a run: the library's context and state (both builds). */
typedef struct {
    wmr_ctx c; wmr_state st; wmr_ctx_f cf; wmr_state_f stf;
} Ctrl;

static void ctrl_init(const Scenario *sc, Ctrl *cs)
{
    int i, ok;
    float pf[WMR_NP], kf[WMR_NK], gf[3], parkf[WMR_NPARK];
    for (i = 0; i < WMR_NP; i++) pf[i] = (float)sc->p[i];
    for (i = 0; i < WMR_NK; i++) kf[i] = (float)sc->k[i];
    for (i = 0; i < 3; i++) gf[i] = (float)sc->goal[i];
    for (i = 0; i < WMR_NPARK; i++) parkf[i] = (float)sc->park[i];
    ok = wmr_init(&cs->c, sc->p, sc->k) == WMR_OK && wmr_init_f(&cs->cf, pf, kf) == WMR_OK
         && wmr_set_goal(&cs->c, sc->goal) == WMR_OK && wmr_set_goal_f(&cs->cf, gf) == WMR_OK;
    if (ok && sc->have_park)
        ok = wmr_set_park(&cs->c, sc->park) == WMR_OK && wmr_set_park_f(&cs->cf, parkf) == WMR_OK;
    if (ok && sc->speed_pose)
        ok = wmr_set_period(&cs->c, sc->dt_ctrl) == WMR_OK
             && wmr_set_period_f(&cs->cf, (float)sc->dt_ctrl) == WMR_OK;
    ok = ok && wmr_state_init(&cs->c, &cs->st) == WMR_OK
         && wmr_state_init_f(&cs->cf, &cs->stf) == WMR_OK;
    if (!ok) die("the controller refused its parameters (wmr_init)", NULL);
}

/* The backstepping controllers: tracking with the reference jet; posture either through the
 * library's posture mode (posture_mode=park) or as the raw law (62)/(69) on the state in the
 * goal frame with the zero reference (posture_mode=raw).  d_min > 0 emulates an absolute
 * threshold |D| < d_min (zero torque, status WMR_E_SINGULAR) on top of the library. */
static int backstepping(const Scenario *sc, Ctrl *cs, const double xm[WMR_NX],
                        const double ref_in[WMR_NREF], double tau[2], double diag[WMR_NDIAG],
                        int *mode)
{
    static const double zero_ref[WMR_NREF] = {0};
    double xg[WMR_NX], dp[WMR_NDIAG_POSTURE];
    const double *xin = xm, *ref = ref_in;
    int i, st;
    *mode = -1;
    if (sc->reference == R_POSTURE && !sc->park_mode
        && (sc->goal[0] != 0.0 || sc->goal[1] != 0.0 || sc->goal[2] != 0.0)) {
        /* goal at the origin (the paper's setting): the state as it is, bit for bit */
        if (wmr_goal_frame(xm, sc->goal, xg) != WMR_OK) {
            tau[0] = tau[1] = 0.0;
            return WMR_E_NONFINITE_OUTPUT;
        }
        xin = xg;
        ref = zero_ref;
    }
    if (!sc->precision_float) {
        if (sc->park_mode) {
            st = wmr_posture_step(&cs->c, &cs->st, xm, tau, dp);
            for (i = 0; i < WMR_NDIAG; i++) diag[i] = dp[i];
            *mode = (int)dp[WMR_DIAG_MODE];
        } else {
            st = sc->controller == C_PAPER ? wmr_ctrl_paper_step(&cs->c, xin, ref, tau, diag)
                                           : wmr_ctrl_exact_step(&cs->c, xin, ref, tau, diag);
        }
    } else {
        float xf[WMR_NX], rf[WMR_NREF], tf[2], df[WMR_NDIAG_POSTURE];
        for (i = 0; i < WMR_NX; i++) xf[i] = (float)(sc->park_mode ? xm[i] : xin[i]);
        for (i = 0; i < WMR_NREF; i++) rf[i] = (float)ref[i];
        if (sc->park_mode) {
            st = wmr_posture_step_f(&cs->cf, &cs->stf, xf, tf, df);
            *mode = (int)df[WMR_DIAG_MODE];
        } else {
            st = sc->controller == C_PAPER ? wmr_ctrl_paper_step_f(&cs->cf, xf, rf, tf, df)
                                           : wmr_ctrl_exact_step_f(&cs->cf, xf, rf, tf, df);
        }
        for (i = 0; i < 2; i++) tau[i] = tf[i];
        for (i = 0; i < WMR_NDIAG; i++) diag[i] = df[i];
    }
    if (sc->d_min > 0 && st == WMR_OK && *mode != WMR_MODE_PARKED && !(fabs(diag[WMR_DIAG_D]) >= sc->d_min)) {
        double D = diag[WMR_DIAG_D];
        for (i = 0; i < WMR_NDIAG; i++) diag[i] = 0.0;
        diag[WMR_DIAG_D] = D;
        tau[0] = tau[1] = 0.0;
        st = WMR_E_SINGULAR;
    }
    return st;
}

static const char *CSV_HEADER =
    "t,x0,y0,theta,omega_r,omega_l,x_r,y_r,theta_r,x_e,y_e,theta_e,tau_r,tau_l,"
    "D,xi1e,z1,z2,z3,eta_e,V,status,v,omega,omega_r_meas,omega_l_meas,v_cmd,omega_cmd,"
    "tau_abs_max_win,status_worst_win,tau_sq_int,mode\n";

static void write_row(FILE *out, const Scenario *sc, double t, const double x[WMR_NX],
                      const double ref[WMR_NREF], double th_ref, const double tau[2],
                      const double diag[WMR_NDIAG], int status, const double xm[WMR_NX],
                      const double cmd[2], double tau_abs_max_win, int status_worst_win,
                      double tau_sq_int, int mode)
{
    double vw[2];
    int j;
    wmr_body_vel(x, sc->p, vw);
    fprintf(out, "%.17g", t);
    for (j = 0; j < WMR_NX; j++) fprintf(out, ",%.17g", x[j]);
    fprintf(out, ",%.17g,%.17g,%.17g", ref[0], ref[3], th_ref);
    fprintf(out, ",%.17g,%.17g,%.17g", x[0] - ref[0], x[1] - ref[3], wrap(x[2] - th_ref));
    fprintf(out, ",%.17g,%.17g", tau[0], tau[1]);
    for (j = 0; j < WMR_NDIAG; j++) fprintf(out, ",%.17g", diag[j]);
    fprintf(out, ",%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", status, vw[0], vw[1],
            xm[3], xm[4], cmd[0], cmd[1]);
    fprintf(out, ",%.17g,%d,%.17g,%d\n", tau_abs_max_win, status_worst_win, tau_sq_int, mode);
}

int main(int argc, char **argv)
{
    Scenario sc;
    FILE *out, *meta;
    char meta_path[MAXPATH + 16];
    double x[WMR_NX], xm[WMR_NX] = {0}, ref[WMR_NREF] = {0}, tau[2] = {0, 0}, diag[WMR_NDIAG] = {0}, cmd[2] = {0, 0};
    double noise[2] = {0, 0}, sigma[2], th_ref = 0.0, tau_sq_int = 0.0, tau_abs_max_win = 0.0;
    double t = 0.0, t_stop = 0.0;
    long nsub, nsteps, i, ctrl_idx = 0, noise_idx = -1, rows = 0, status_count[NSTATUS + 1];
    int j, status = 0, status_worst_win = 0, worst = 0, diverged = 0, mode = -1;
    long parked_samples = 0;
    Ctrl cs;
    const char *reason = "";
    Rng rng[2];

    memset(&sc, 0, sizeof sc);
    sc.dt = 1e-3; sc.dt_ctrl = 1e-3; sc.t_end = 10.0; sc.out_every = 10;
    sc.noise_dt = 0.0; sc.seed = 1; sc.kw = 50.0;
    sc.bound_pos = 100.0; sc.bound_omega = 1e4;
    sc.park_mode = 0;
    if (argc < 2) {
        fprintf(stderr, "usage: wmr_sim SCENARIO_FILE [key=value ...]\n");
        return 2;
    }
    read_file(&sc, argv[1]);
    for (j = 2; j < argc; j++) {
        char buf[1024];
        if (strlen(argv[j]) >= sizeof buf) die("argument too long", NULL);
        strcpy(buf, argv[j]);
        set_line(&sc, buf, argv[j]);
    }
    validate(&sc);
    memset(&cs, 0, sizeof cs);
    if (sc.controller == C_PAPER || sc.controller == C_EXACT) ctrl_init(&sc, &cs);

    nsub = (long)floor(sc.dt_ctrl / sc.dt + 0.5);
    nsteps = (long)floor(sc.t_end / sc.dt + 0.5);
    for (j = 0; j < 2; j++) {
        rng[j].s = sc.seed * 2ULL + (uint64_t)j;   /* one independent stream per wheel */
        rng[j].have = 0;
        sigma[j] = sc.noise_power[j] > 0 ? sqrt(sc.noise_power[j] / sc.noise_dt) : 0.0;
    }
    for (j = 0; j <= NSTATUS; j++) status_count[j] = 0;
    for (j = 0; j < WMR_NX; j++) x[j] = sc.x0[j];

    out = fopen(sc.out, "w");
    if (!out) die("cannot write", sc.out);
    fputs(CSV_HEADER, out);

    for (i = 0; ; i++) {
        t = (double)i * sc.dt;
        if (i % nsub == 0) {
            /* ---- control sample: measure, compute, hold */
            if (sigma[0] > 0 || sigma[1] > 0) {
                long idx = (long)floor(t / sc.noise_dt + 1e-9);
                if (idx != noise_idx) {
                    noise_idx = idx;
                    for (j = 0; j < 2; j++) noise[j] = sigma[j] * gauss(&rng[j]);
                }
            }
            for (j = 0; j < WMR_NX; j++) xm[j] = x[j];
            xm[3] += noise[0];
            xm[4] += noise[1];
            reference(&sc, t, ref);
            for (j = 0; j < WMR_NDIAG; j++) diag[j] = 0.0;
            cmd[0] = cmd[1] = 0.0;
            th_ref = ref[6];
            switch (sc.controller) {
            case C_PAPER: case C_EXACT: status = backstepping(&sc, &cs, xm, ref, tau, diag, &mode); break;
            case C_KANAYAMA: status = kanayama(&sc, xm, ref, tau, &th_ref, cmd); break;
            default: status = aicardi(&sc, xm, tau, cmd); break;
            }
            if (status < 0 || status >= NSTATUS) status = NSTATUS;   /* unknown code */
            status_count[status]++;
            if (mode == WMR_MODE_PARKED) parked_samples++;
            if (status > worst) worst = status;
            if (status > status_worst_win) status_worst_win = status;
            if (sc.tau_max > 0)
                for (j = 0; j < 2; j++) {
                    if (tau[j] > sc.tau_max) tau[j] = sc.tau_max;
                    if (tau[j] < -sc.tau_max) tau[j] = -sc.tau_max;
                }
            for (j = 0; j < 2; j++)
                if (fabs(tau[j]) > tau_abs_max_win) tau_abs_max_win = fabs(tau[j]);
            if (ctrl_idx % sc.out_every == 0 || i == nsteps) {
                write_row(out, &sc, t, x, ref, th_ref, tau, diag, status, xm, cmd,
                          tau_abs_max_win, status_worst_win, tau_sq_int, mode);
                rows++;
                tau_abs_max_win = 0.0;
                status_worst_win = 0;
            }
            ctrl_idx++;
        }
        if (i >= nsteps) { t_stop = t; break; }
        {
            double xn[WMR_NX];
            for (j = 0; j < WMR_NX; j++) xn[j] = x[j];
            rk4(xn, tau, sc.p, sc.dt);
            for (j = 0; j < WMR_NX; j++) if (!isfinite(xn[j])) { diverged = 1; reason = "non-finite state"; }
            if (!diverged && (fabs(xn[0]) > sc.bound_pos || fabs(xn[1]) > sc.bound_pos))
                { diverged = 1; reason = "position beyond bound_pos"; }
            if (!diverged && (fabs(xn[3]) > sc.bound_omega || fabs(xn[4]) > sc.bound_omega))
                { diverged = 1; reason = "wheel speed beyond bound_omega"; }
            if (diverged) { t_stop = t; break; }
            for (j = 0; j < WMR_NX; j++) x[j] = xn[j];
        }
        tau_sq_int += (tau[0] * tau[0] + tau[1] * tau[1]) * sc.dt;
    }
    if (diverged) {
        /* last row: the last finite state at t_stop, marked by the meta file */
        write_row(out, &sc, t_stop, x, ref, th_ref, tau, diag, status, xm, cmd,
                  tau_abs_max_win, status_worst_win, tau_sq_int, mode);
        rows++;
    }
    if (fclose(out) != 0) die("error writing", sc.out);

    snprintf(meta_path, sizeof meta_path, "%s.meta.json", sc.out);
    meta = fopen(meta_path, "w");
    if (!meta) die("cannot write", meta_path);
    fprintf(meta, "{\"diverged\": %s, \"reason\": \"%s\", \"t_stop\": %.17g, \"t_end\": %.17g, "
            "\"forced\": %s, \"rows\": %ld, \"control_samples\": %ld, \"worst_status\": %d, "
            "\"status_counts\": [%ld, %ld, %ld, %ld, %ld, %ld, %ld], \"bound_pos\": %.17g, "
            "\"bound_omega\": %.17g, \"posture_mode\": \"%s\", \"parked_samples\": %ld}\n",
            diverged ? "true" : "false", reason, t_stop, sc.t_end, sc.forced ? "true" : "false",
            rows, ctrl_idx, worst, status_count[0], status_count[1], status_count[2],
            status_count[3], status_count[4], status_count[5], status_count[6], sc.bound_pos,
            sc.bound_omega, sc.park_mode ? "park" : "raw", parked_samples);
    fclose(meta);
    if (diverged) {
        fprintf(stderr, "wmr_sim: diverged at t=%.6g s (%s); output stops at the last finite state\n",
                t_stop, reason);
        return 3;
    }
    return 0;
}
