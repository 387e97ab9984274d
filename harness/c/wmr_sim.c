/*
 * wmr_sim.c -- closed-loop simulator of the differential-drive WMR (Sec. 6 of the paper).
 *
 * Plant: eq. (13) through the generated wmr_plant(), integrated by classical fixed-step RK4
 * (step `dt`).  Controller: sampled every `dt_ctrl` (an integer multiple of `dt`), torques
 * held constant in between (zero-order hold), optional symmetric saturation |tau| <= tau_max.
 * Measurement: the controller sees the true posture and the wheel speeds plus white noise
 * (band-limited reading: a new Gaussian sample every `noise_dt`, held, variance
 * power / noise_dt; deterministic PRNG splitmix64 + Box-Muller, seed `seed`); as a robot
 * has them if asked: the heading wrapped to (-pi, pi] (heading_wrap=1), the wheel speeds
 * from encoder count differences (encoder=counts per revolution).
 * Plant `plant=derived` (above; rotor_J + wheel_J add an inertia on each wheel's axle) or
 * `plant=mujoco` (the robot's MJCF mj_model on MuJoCo, timestep dt: contact, friction mu,
 * load transfer; wmr_mj.c).  Actuators: the torque limit tau_max, the DC-motor line
 * motor=tau_stall,omega_free, a compute delay of one control period (delay=1).
 * Controller `open`: tau_i = A_i + B_i sin(w_i t) (open_tau), for checking the plants.
 *
 * Controllers:
 *   robust        EXTENSION beyond the paper (derive/ext_robust.py): the generated
 *                 wmr_ctrl_robust, integral action, adaptive b = r/(2L), torque limit
 *                 tau_max inside the law (scaling + anti-windup); its state lives in the
 *                 loop's controller instance (wmr_loop.c).
 *   p_ctrl        the parameters the controllers believe (default p, the plant's).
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
 * The loop itself (measurement, controller dispatch, ZOH, saturation, RK4, divergence,
 * metrics) is wmr_loop.c, shared with the batch driver wmr_batch.c; this file parses the
 * scenario and writes the CSV and the meta file.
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
#include "wmr_fmt.h"
#include "wmr_loop.h"

#define MAXPATH 1024

typedef struct {
    wmr_case c;
    int forced;
    int have_rp, have_p, have_k, have_x0, have_ctrl, have_ref, have_out;
    int have_p_ctrl, have_robust_g;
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
        if (!strcmp(val, "paper")) sc->c.controller = WMR_LOOP_PAPER;
        else if (!strcmp(val, "exact")) sc->c.controller = WMR_LOOP_EXACT;
        else if (!strcmp(val, "kanayama")) sc->c.controller = WMR_LOOP_KANAYAMA;
        else if (!strcmp(val, "aicardi")) sc->c.controller = WMR_LOOP_AICARDI;
        else if (!strcmp(val, "robust")) sc->c.controller = WMR_LOOP_ROBUST;
        else if (!strcmp(val, "open")) sc->c.controller = WMR_LOOP_OPEN;
        else if (!strcmp(val, "track")) sc->c.controller = WMR_LOOP_TRACK;
        else die("unknown controller (paper, exact, robust, kanayama, aicardi, open, track)", val);
    } else if (!strcmp(key, "precision")) {
        if (!strcmp(val, "double")) sc->c.precision_float = 0;
        else if (!strcmp(val, "float")) sc->c.precision_float = 1;
        else die("unknown precision (double, float)", val);
    } else if (!strcmp(key, "reference")) {
        sc->have_ref = 1;
        if (!strcmp(val, "circle")) sc->c.reference = WMR_LOOP_CIRCLE;
        else if (!strcmp(val, "lemniscate")) sc->c.reference = WMR_LOOP_LEMNISCATE;
        else if (!strcmp(val, "posture")) sc->c.reference = WMR_LOOP_POSTURE;
        else if (!strcmp(val, "lemniscate_tangent")) sc->c.reference = WMR_LOOP_LEMNISCATE_TANGENT;
        else die("unknown reference (circle, lemniscate, posture, lemniscate_tangent)", val);
    } else if (!strcmp(key, "rp")) { parse_vec(key, val, sc->c.rp, WMR_NRP); sc->have_rp = 1; }
    else if (!strcmp(key, "p")) { parse_vec(key, val, sc->c.p, WMR_NP); sc->have_p = 1; }
    else if (!strcmp(key, "p_ctrl")) { parse_vec(key, val, sc->c.p_ctrl, WMR_NP); sc->have_p_ctrl = 1; }
    else if (!strcmp(key, "robust_g")) { parse_vec(key, val, sc->c.robust_g, 4); sc->have_robust_g = 1; }
    else if (!strcmp(key, "chi_max")) parse_vec(key, val, sc->c.chi_max, 2);
    else if (!strcmp(key, "b_range")) parse_vec(key, val, sc->c.b_range, 2);
    else if (!strcmp(key, "k")) { parse_vec(key, val, sc->c.k, WMR_NK); sc->have_k = 1; }
    else if (!strcmp(key, "x0")) { parse_vec(key, val, sc->c.x0, WMR_NX); sc->have_x0 = 1; }
    else if (!strcmp(key, "goal")) parse_vec(key, val, sc->c.goal, 3);
    else if (!strcmp(key, "park")) { parse_vec(key, val, sc->c.park, WMR_NPARK); sc->c.have_park = 1; }
    else if (!strcmp(key, "d_min")) sc->c.d_min = parse_num(key, val);
    else if (!strcmp(key, "speed_estimate")) {
        if (!strcmp(val, "pose")) sc->c.speed_pose = 1;
        else if (!strcmp(val, "measured")) sc->c.speed_pose = 0;
        else die("unknown speed_estimate (pose, measured)", val);
    }
    else if (!strcmp(key, "posture_mode")) {
        if (!strcmp(val, "park")) sc->c.park_mode = 1;
        else if (!strcmp(val, "raw")) sc->c.park_mode = 0;
        else die("unknown posture_mode (park, raw)", val);
    }
    else if (!strcmp(key, "dt")) sc->c.dt = parse_num(key, val);
    else if (!strcmp(key, "dt_ctrl")) sc->c.dt_ctrl = parse_num(key, val);
    else if (!strcmp(key, "t_end")) sc->c.t_end = parse_num(key, val);
    else if (!strcmp(key, "tau_max")) sc->c.tau_max = parse_num(key, val);
    else if (!strcmp(key, "out_every")) {
        double v = parse_num(key, val);
        if (v < 1 || v != floor(v) || v > 1e9) die("out_every must be a positive integer", val);
        sc->c.out_every = (long)v;
    }
    else if (!strcmp(key, "noise_power_r")) sc->c.noise_power[0] = parse_num(key, val);
    else if (!strcmp(key, "noise_power_l")) sc->c.noise_power[1] = parse_num(key, val);
    else if (!strcmp(key, "noise_dt")) sc->c.noise_dt = parse_num(key, val);
    else if (!strcmp(key, "seed")) {
        double v = parse_num(key, val);
        if (v < 0 || v != floor(v) || v > 9007199254740992.0) die("seed must be an integer >= 0", val);
        sc->c.seed = (uint64_t)v;
    }
    else if (!strcmp(key, "kanayama_kx")) sc->c.kx = parse_num(key, val);
    else if (!strcmp(key, "kanayama_ky")) sc->c.ky = parse_num(key, val);
    else if (!strcmp(key, "kanayama_kth")) sc->c.kth = parse_num(key, val);
    else if (!strcmp(key, "aicardi_gamma")) sc->c.gamma = parse_num(key, val);
    else if (!strcmp(key, "aicardi_k")) sc->c.ak = parse_num(key, val);
    else if (!strcmp(key, "aicardi_h")) sc->c.ah = parse_num(key, val);
    else if (!strcmp(key, "inner_kw")) sc->c.kw = parse_num(key, val);
    else if (!strcmp(key, "bound_pos")) sc->c.bound_pos = parse_num(key, val);
    else if (!strcmp(key, "bound_omega")) sc->c.bound_omega = parse_num(key, val);
    else if (!strcmp(key, "forced")) sc->forced = parse_num(key, val) != 0.0;
    else if (!strcmp(key, "plant")) {
        if (!strcmp(val, "derived")) sc->c.plant = WMR_LOOP_DERIVED;
        else if (!strcmp(val, "mujoco")) sc->c.plant = WMR_LOOP_MUJOCO;
        else die("unknown plant (derived, mujoco)", val);
    }
    else if (!strcmp(key, "mj_model")) {
        if (strlen(val) == 0 || strlen(val) >= WMR_LOOP_PATH) die("bad MuJoCo model path", val);
        strcpy(sc->c.mj_model, val);
    }
    else if (!strcmp(key, "mu")) sc->c.mu = parse_num(key, val);
    else if (!strcmp(key, "cone")) {
        if (!strcmp(val, "elliptic")) sc->c.cone_elliptic = 1;
        else if (!strcmp(val, "pyramidal")) sc->c.cone_elliptic = 0;
        else die("unknown cone (elliptic, pyramidal)", val);
    }
    else if (!strcmp(key, "contact")) {
        if (!strcmp(val, "soft")) sc->c.ideal_contact = 0;
        else if (!strcmp(val, "ideal")) sc->c.ideal_contact = 1;
        else die("unknown contact (soft, ideal)", val);
    }
    else if (!strcmp(key, "robot") || !strcmp(key, "wheel")) {
        /* informational: the model file mj_model is that robot's with that wheel */
        if (strlen(val) == 0) die("empty value", key);
    }
    else if (!strcmp(key, "rotor_J")) sc->c.rotor_J = parse_num(key, val);
    else if (!strcmp(key, "wheel_J")) sc->c.wheel_J = parse_num(key, val);
    else if (!strcmp(key, "motor") && !strcmp(val, "off")) sc->c.tau_stall = sc->c.omega_free = 0.0;
    else if (!strcmp(key, "motor")) {
        double m2[2];
        parse_vec(key, val, m2, 2);
        sc->c.tau_stall = m2[0];
        sc->c.omega_free = m2[1];
    }
    else if (!strcmp(key, "encoder")) {
        double v = parse_num(key, val);
        if (v < 0 || v != floor(v) || v > 1e8) die("encoder must be an integer count in [0, 1e8]", val);
        sc->c.enc_cpr = (long)v;
    }
    else if (!strcmp(key, "heading_sensor")) {
        if (!strcmp(val, "continuous")) sc->c.heading_wrap = 0;
        else if (!strcmp(val, "wrapped")) sc->c.heading_wrap = 1;
        else die("unknown heading_sensor (continuous, wrapped)", val);
    }
    else if (!strcmp(key, "delay")) sc->c.delay = (int)parse_num(key, val);
    else if (!strcmp(key, "slip_tol")) sc->c.slip_tol = parse_num(key, val);
    else if (!strcmp(key, "open_tau")) parse_vec(key, val, sc->c.open_tau, 6);
    else if (!strcmp(key, "track_gains")) { parse_vec(key, val, sc->c.track_gains, WMR_NKT); sc->c.have_track_gains = 1; }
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
    const char *msg;
    int controller = sc->c.controller;
    if (!sc->have_ctrl) die("missing key", "controller");
    if (!sc->have_ref) die("missing key", "reference");
    if (!sc->have_p) die("missing key", "p");
    if (!sc->have_x0) die("missing key", "x0");
    if (!sc->have_out) die("missing key", "out");
    if (sc->c.reference != WMR_LOOP_POSTURE && !sc->have_rp) die("missing key", "rp");
    if ((controller == WMR_LOOP_PAPER || controller == WMR_LOOP_EXACT || controller == WMR_LOOP_ROBUST)
        && !sc->have_k) die("missing key", "k");
    if (controller == WMR_LOOP_ROBUST && !sc->have_robust_g) die("missing key", "robust_g");
    if (!sc->have_p_ctrl)   /* without p_ctrl the controller knows the plant */
        memcpy(sc->c.p_ctrl, sc->c.p, sizeof sc->c.p);
    msg = wmr_case_check(&sc->c);
    if (msg) die(msg, NULL);
}

static double wrap(double a) { return atan2(sin(a), cos(a)); }

static const char *CSV_HEADER =
    "t,x0,y0,theta,omega_r,omega_l,x_r,y_r,theta_r,x_e,y_e,theta_e,tau_r,tau_l,"
    "D,xi1e,z1,z2,z3,eta_e,V,status,v,omega,omega_r_meas,omega_l_meas,v_cmd,omega_cmd,"
    "tau_abs_max_win,status_worst_win,tau_sq_int,mode,slip_r,slip_l,cone_r,cone_l,theta_meas\n";

typedef struct { FILE *out; const Scenario *sc; } Writer;

/* One CSV field: "," (unless first) and the number as "%.17g" writes it. */
static char *put(char *p, double v, int first)
{
    if (!first) *p++ = ',';
    return p + wmr_fmt_g17(p, v);
}

static char *put_int(char *p, int v)
{
    return p + sprintf(p, ",%d", v);
}

static int write_row(void *user, const wmr_row *r)
{
    Writer *w = (Writer *)user;
    char line[40 * (WMR_FMT_G17_SIZE + 1) + 2];
    char *p = line;
    double vw[2];
    int j;
    wmr_body_vel(r->x, w->sc->c.p, vw);
    p = put(p, r->t, 1);
    for (j = 0; j < WMR_NX; j++) p = put(p, r->x[j], 0);
    p = put(p, r->ref[0], 0);
    p = put(p, r->ref[3], 0);
    p = put(p, r->th_ref, 0);
    p = put(p, r->x[0] - r->ref[0], 0);
    p = put(p, r->x[1] - r->ref[3], 0);
    p = put(p, wrap(r->x[2] - r->th_ref), 0);
    p = put(p, r->tau[0], 0);
    p = put(p, r->tau[1], 0);
    for (j = 0; j < WMR_NDIAG; j++) p = put(p, r->diag[j], 0);
    p = put_int(p, r->status);
    p = put(p, vw[0], 0);
    p = put(p, vw[1], 0);
    p = put(p, r->xm[3], 0);
    p = put(p, r->xm[4], 0);
    p = put(p, r->cmd[0], 0);
    p = put(p, r->cmd[1], 0);
    p = put(p, r->tau_abs_max_win, 0);
    p = put_int(p, r->status_worst_win);
    p = put(p, r->tau_sq_int, 0);
    p = put_int(p, r->mode);
    p = put(p, r->slip[0], 0);
    p = put(p, r->slip[1], 0);
    p = put(p, r->cone[0], 0);
    p = put(p, r->cone[1], 0);
    p = put(p, r->xm[2], 0);
    *p++ = '\n';
    fwrite(line, 1, (size_t)(p - line), w->out);
    return 0;
}

int main(int argc, char **argv)
{
    Scenario sc;
    FILE *meta;
    char meta_path[MAXPATH + 16], slip_t[40], tail_mean[40], tail_max[40];
    wmr_result res;
    Writer w;
    const long *n;
    int j;

    memset(&sc, 0, sizeof sc);
    wmr_case_defaults(&sc.c);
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

    w.sc = &sc;
    w.out = fopen(sc.out, "w");
    if (!w.out) die("cannot write", sc.out);
    fputs(CSV_HEADER, w.out);
    if (wmr_loop_run(&sc.c, &res, write_row, &w) < 0)
        die(sc.c.plant == WMR_LOOP_MUJOCO ? "the controller refused its parameters (wmr_init), "
            "or MuJoCo could not load the model" : "the controller refused its parameters (wmr_init)", NULL);
    if (fclose(w.out) != 0) die("error writing", sc.out);

    if (res.last_slip_t == res.last_slip_t) snprintf(slip_t, sizeof slip_t, "%.17g", res.last_slip_t);
    else strcpy(slip_t, "null");
    if (res.tail_mean_error == res.tail_mean_error) {
        snprintf(tail_mean, sizeof tail_mean, "%.17g", res.tail_mean_error);
        snprintf(tail_max, sizeof tail_max, "%.17g", res.tail_max_error);
    } else {
        strcpy(tail_mean, "null");
        strcpy(tail_max, "null");
    }
    snprintf(meta_path, sizeof meta_path, "%s.meta.json", sc.out);
    meta = fopen(meta_path, "w");
    if (!meta) die("cannot write", meta_path);
    n = res.status_count;
    fprintf(meta, "{\"diverged\": %s, \"reason\": \"%s\", \"t_stop\": %.17g, \"t_end\": %.17g, "
            "\"forced\": %s, \"rows\": %ld, \"control_samples\": %ld, \"worst_status\": %d, "
            "\"status_counts\": [%ld, %ld, %ld, %ld, %ld, %ld, %ld], \"bound_pos\": %.17g, "
            "\"bound_omega\": %.17g, \"posture_mode\": \"%s\", \"parked_samples\": %ld, "
            "\"turn_samples\": %ld, \"plant\": \"%s\", \"peak_slip\": %.17g, \"last_slip_t\": %s, "
            "\"slip_samples\": %ld, \"peak_cone\": %.17g, \"peak_abs_tau_applied\": %.17g, "
            "\"tail_window\": %.17g, \"tail_mean_error\": %s, \"tail_max_error\": %s}\n",
            res.diverged ? "true" : "false", res.reason, res.t_stop, sc.c.t_end,
            sc.forced ? "true" : "false", res.rows, res.control_samples, res.worst_status,
            n[0], n[1], n[2], n[3], n[4], n[5], n[6], sc.c.bound_pos, sc.c.bound_omega,
            sc.c.park_mode ? "park" : "raw", res.parked_samples, res.turn_samples,
            sc.c.plant == WMR_LOOP_MUJOCO ? "mujoco" : "derived", res.peak_slip, slip_t,
            res.slip_samples, res.peak_cone, res.peak_abs_tau_applied, sc.c.tail_window,
            tail_mean, tail_max);
    fclose(meta);
    if (res.diverged) {
        fprintf(stderr, "wmr_sim: diverged at t=%.6g s (%s); output stops at the last finite state\n",
                res.t_stop, res.reason);
        return 3;
    }
    return 0;
}
