/*
 * wmr_loop.h -- the closed loop of one case, shared by the CSV simulator (wmr_sim.c) and the
 * batch driver (wmr_batch.c), so that the two cannot disagree.
 *
 * One case (wmr_case) in, its metrics (wmr_result) out, an optional callback for every output
 * row (one row every `out_every` control samples, the last sample, and after a divergence the
 * last finite state).  The metrics are computed over exactly those rows, so a CSV written
 * through the callback gives the same numbers in harness/metrics.py.  Hand-written: it only
 * sequences the generated functions of generated_c/wmr.h (no formulas of the paper here).
 */
#ifndef WMR_LOOP_H
#define WMR_LOOP_H

#include <stdint.h>

#include "wmr.h"
#include "wmr_lanes.h"
#include "wmr_mj.h"

#define WMR_LOOP_NSTATUS 6   /* status codes 0..5; index 6 counts unknown codes */

/* WMR_LOOP_ROBUST: the robust variant, an extension beyond the paper (derive/ext_robust.py) */
/* WMR_LOOP_OPEN: open loop, tau_i = A_i + B_i sin(w_i t) (open_tau), for the plants' check */
/* WMR_LOOP_TRACK: the library's tracking mode wmr_track_step (derive/ext_track.py) */
enum { WMR_LOOP_PAPER, WMR_LOOP_EXACT, WMR_LOOP_KANAYAMA, WMR_LOOP_AICARDI, WMR_LOOP_ROBUST,
       WMR_LOOP_OPEN, WMR_LOOP_TRACK };
/* WMR_LOOP_LEMNISCATE_TANGENT: the lemniscate (75) with its tangent heading (evaluated per case) */
enum { WMR_LOOP_CIRCLE, WMR_LOOP_LEMNISCATE, WMR_LOOP_POSTURE, WMR_LOOP_LEMNISCATE_TANGENT };
/* the plant: the RK4 of the generated wmr_plant (eq. (13)) or the robot on MuJoCo */
enum { WMR_LOOP_DERIVED, WMR_LOOP_MUJOCO };
#define WMR_LOOP_PATH 256

typedef struct {
    int controller;              /* WMR_LOOP_PAPER ... WMR_LOOP_ROBUST */
    int precision_float;         /* 1: the *_f controller build (inputs rounded to float) */
    int reference;               /* WMR_LOOP_CIRCLE, WMR_LOOP_LEMNISCATE, WMR_LOOP_POSTURE */
    double rp[WMR_NRP];          /* reference parameters */
    double p[WMR_NP];            /* plant parameters (r, L, m, I, d) */
    double p_ctrl[WMR_NP];       /* parameters the controller believes (= p without mismatch) */
    double k[WMR_NK];            /* gains k1..k5 */
    double x0[WMR_NX];           /* initial state */
    double goal[3];              /* posture goal pose (x_g, y_g, theta_g) */
    double park[WMR_NPARK];      /* terminal-mode parameters (used when have_park) */
    int have_park;               /* 0: the library's defaults */
    int park_mode;               /* posture: 1 wmr_posture_step (terminal mode), 0 raw law */
    int speed_pose;              /* park mode: wheel speeds estimated from poses (wmr_set_period) */
    double d_min;                /* > 0: emulate |D| < d_min -> zero torque, status 2 */
    double dt, dt_ctrl, t_end;   /* RK4 step, controller period (multiple of dt), horizon */
    double tau_max;              /* |tau| <= tau_max per wheel, 0 = no saturation */
    long out_every;              /* control samples per output row (and metric sample) */
    double noise_power[2], noise_dt;
    uint64_t seed;
    double kx, ky, kth;          /* kanayama gains */
    double gamma, ak, ah;        /* aicardi gains */
    double kw;                   /* baselines' wheel-speed loop bandwidth */
    double bound_pos, bound_omega;
    double pos_tol, th_tol;      /* goal tolerance of the reached/held metrics [m], [rad] */
    double settle_band;          /* band of the settling metrics [m] */
    /* robust variant (extension beyond the paper): gains (c1, c2, l_o, gamma_b), integrator
     * bounds (chi1_max, chi2_max; +inf: none), range (lo, hi) of b_hat relative to the
     * controller's r/(2L) of p_ctrl; its torque limit is tau_max (0: none) inside the law */
    double robust_g[4];
    double chi_max[2];
    double b_range[2];
    /* plant (derived RK4 or MuJoCo), actuators and sensors, in both plants */
    int plant;                   /* WMR_LOOP_DERIVED, WMR_LOOP_MUJOCO */
    char mj_model[WMR_LOOP_PATH];/* MuJoCo: the MJCF file (robots/, python -m robots) */
    double mu;                   /* MuJoCo: friction of the wheels on the floor */
    int cone_elliptic;           /* MuJoCo: 1 elliptic friction cone, 0 pyramidal */
    int ideal_contact;           /* MuJoCo: contact that cannot slip (the model check) */
    double rotor_J;              /* motor rotor inertia reflected to each wheel [kg m^2] */
    double wheel_J;              /* derived plant: each wheel's own spin inertia (MuJoCo
                                    has it in the wheel body) [kg m^2] */
    double tau_stall, omega_free;/* DC-motor line: |tau| within tau_stall (1 -+ omega /
                                    omega_free), at most tau_stall; 0 = off */
    long enc_cpr;                /* encoder counts per wheel revolution; 0 = exact speeds */
    int heading_wrap;            /* 1: the controller sees theta wrapped to (-pi, pi] */
    int delay;                   /* 1: one control period of compute delay */
    double slip_tol;             /* slip speed counted as slipping [m/s] */
    double open_tau[6];          /* open loop: (A_r, B_r, w_r, A_l, B_l, w_l) */
    /* tracking mode: its gains (WMR_KT_*) when have_track_gains, else the library's */
    int have_track_gains;
    double track_gains[WMR_NKT];
    double tail_window;          /* the tail metrics cover rows with t >= t_end - tail_window [s] */
} wmr_case;

typedef struct {                 /* one output row, as the CSV writes it */
    double t;
    const double *x, *ref, *tau, *diag, *xm, *cmd;
    double th_ref;
    int status;
    double tau_abs_max_win;      /* max |tau| over the samples since the previous row */
    int status_worst_win;        /* worst status since the previous row */
    double tau_sq_int;           /* running integral of tau_r^2 + tau_l^2 */
    int mode;                    /* posture mode of the controller, -1 without */
    long lane;                   /* index of the case in the group of wmr_loop_run_lanes */
    const double *slip, *cone;   /* per wheel: slip speed [m/s], friction-cone use (MuJoCo) */
} wmr_row;

typedef int (*wmr_row_fn)(void *user, const wmr_row *row);   /* non-zero return: stop */

typedef struct {
    int diverged;                /* stopped at a non-finite or out-of-bound state */
    const char *reason;          /* "" or why it diverged */
    double t_stop;
    long rows, control_samples, steps, parked_samples, turn_samples;
    long status_count[WMR_LOOP_NSTATUS + 1];
    int worst_status;
    /* metrics over the rows (harness/metrics.py) */
    double rmse_x, rmse_y, rmse_theta;
    double max_position_error, final_position_error, final_theta_error;   /* |theta_e| */
    double peak_abs_tau, tau_sq_integral;
    double settling_time;        /* NaN: not settled (or diverged) */
    double first_time_band;      /* first row time within settle_band, NaN if never */
    double reached_at;           /* first row time within (pos_tol, th_tol), NaN if never */
    double held_since;           /* row time from which the tolerance holds to the end, NaN if not */
    int ever_reached, held_to_end;
    double max_error_after_reach; /* max position error from reached_at (inclusive) to the end,
                                     NaN if never reached */
    double x_final[WMR_NX];
    double peak_slip;            /* largest slip speed of a wheel [m/s] (0 on the derived plant) */
    double last_slip_t;          /* last time a wheel slipped beyond slip_tol, NaN if never */
    long slip_samples;           /* control samples with a wheel beyond slip_tol */
    double peak_cone;            /* largest friction-cone use of a wheel */
    double peak_abs_tau_applied; /* largest |tau| reaching the wheels (after limits) */
    double tail_mean_error;      /* mean position error over the rows of the last tail_window
                                    seconds of t_end (NaN if diverged or no such row) */
    double tail_max_error;       /* max position error over the same rows (NaN likewise) */
} wmr_result;

/* Defaults of the harness (harness/scenarios.py): dt 1 ms, ... ; fields not listed are 0. */
void wmr_case_defaults(wmr_case *c);

/* NULL if the case can run, else a message naming the problem. */
const char *wmr_case_check(const wmr_case *c);

/* Controller instance of a run: the library's context and state (both builds). */
typedef struct {
    wmr_ctx c; wmr_state st; wmr_ctx_f cf; wmr_state_f stf;
    double robust_cs[4];         /* robust variant: (chi1, chi2, theta_hat, b_hat) */
} wmr_loop_ctrl;

/* Initialise the controller instance of a case; 0 or a non-zero status of the library. */
int wmr_loop_ctrl_init(const wmr_case *c, wmr_loop_ctrl *cs);

/* Controller dispatch: one control sample, measured state xm, reference ref at t.
 * Writes tau (before saturation), diag (WMR_NDIAG, zero for the baselines), the heading
 * reference th_ref, the (v, w) command of the baselines and the posture mode (-1 if the
 * controller has none); returns the status code. */
int wmr_loop_control(const wmr_case *c, wmr_loop_ctrl *cs, double t, const double xm[WMR_NX],
                     const double ref[WMR_NREF], double tau[2], double diag[WMR_NDIAG],
                     double *th_ref, double cmd[2], int *mode);

/* Cases simulated in lockstep per group (the lanes of generated_c/sim/wmr_lanes.h). */
#define WMR_LOOP_LANES WMR_LANES

/* Run n (1 <= n <= WMR_LOOP_LANES) cases, each checked by the caller with wmr_case_check,
 * in lockstep: step i of every case at once, the plant, the references and the exact
 * tracking law evaluated for the group per call.  A case's results do not depend on the
 * group it runs in.  Returns 0, the callback's last non-zero value if it stopped a case
 * (that case ends there, the others go on), -1 if a controller refused its parameters
 * (that case's result stays zero), -2 for n out of range. */
int wmr_loop_run_lanes(const wmr_case *cases, long n, wmr_result *res, wmr_row_fn row, void *user);

/* One case: wmr_loop_run_lanes with n = 1. */
int wmr_loop_run(const wmr_case *c, wmr_result *res, wmr_row_fn row, void *user);

/* One RK4 step of one case with the torques held, on the loop's lane kernels (every lane
 * holds the case): the arithmetic of a step of wmr_loop_run. */
void wmr_loop_rk4(double x[WMR_NX], const double tau[2], const double p[WMR_NP], double h);

/* wmr_ctrl_exact_step of the library for WMR_LOOP_LANES lanes at once (structure of
 * arrays: entry j of lane l at [j * WMR_LOOP_LANES + l]; p, k valid as after wmr_init):
 * the same status rules, zero outputs on error with diag[WMR_DIAG_D] = D. */
void wmr_loop_exact_lanes(const double *x, const double *ref, const double *p, const double *k,
                          double *tau, double *diag, int *st);

#endif
