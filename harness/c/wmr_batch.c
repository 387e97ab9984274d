/*
 * wmr_batch.c -- many closed-loop cases per call, metrics into an array, no files.
 *
 * The loop is wmr_loop.c, the same code the CSV simulator wmr_sim.c runs, without the row
 * callback, on groups of WMR_LOOP_LANES cases in lockstep.  Built as a shared library and called from Python (harness/batch.py, ctypes);
 * wmr_batch_layout() describes the structs so that the caller can check its mirror of them.
 * Hand-written; no formulas of the paper here.
 */
#include <stddef.h>
#include <stdio.h>

#include "wmr.h"
#include "wmr_loop.h"

/* Check every case, then run them.  Returns 0, or 2 with *bad the index of the first case
 * that wmr_case_check refuses (nothing is run then; its message: wmr_batch_check). */
int wmr_batch_run(const wmr_case *cases, long n, wmr_result *out, long *bad)
{
    long i;
    *bad = -1;
    for (i = 0; i < n; i++)
        if (wmr_case_check(&cases[i])) { *bad = i; return 2; }
    for (i = 0; i < n; i += WMR_LOOP_LANES)
        wmr_loop_run_lanes(&cases[i], n - i < WMR_LOOP_LANES ? n - i : WMR_LOOP_LANES, &out[i],
                           NULL, NULL);
    return 0;
}

const char *wmr_batch_check(const wmr_case *c)
{
    const char *msg = wmr_case_check(c);
    return msg ? msg : "";
}

#define WMR_BATCH_CASE_FIELDS(X) \
    X(wmr_case, controller) \
    X(wmr_case, precision_float) \
    X(wmr_case, reference) \
    X(wmr_case, rp) \
    X(wmr_case, p) \
    X(wmr_case, p_ctrl) \
    X(wmr_case, k) \
    X(wmr_case, x0) \
    X(wmr_case, goal) \
    X(wmr_case, park) \
    X(wmr_case, have_park) \
    X(wmr_case, park_mode) \
    X(wmr_case, speed_pose) \
    X(wmr_case, d_min) \
    X(wmr_case, dt) \
    X(wmr_case, dt_ctrl) \
    X(wmr_case, t_end) \
    X(wmr_case, tau_max) \
    X(wmr_case, out_every) \
    X(wmr_case, noise_power) \
    X(wmr_case, noise_dt) \
    X(wmr_case, seed) \
    X(wmr_case, kx) \
    X(wmr_case, ky) \
    X(wmr_case, kth) \
    X(wmr_case, gamma) \
    X(wmr_case, ak) \
    X(wmr_case, ah) \
    X(wmr_case, kw) \
    X(wmr_case, bound_pos) \
    X(wmr_case, bound_omega) \
    X(wmr_case, pos_tol) \
    X(wmr_case, th_tol) \
    X(wmr_case, settle_band) \
    X(wmr_case, robust_g) \
    X(wmr_case, chi_max) \
    X(wmr_case, b_range) \
    X(wmr_case, plant) \
    X(wmr_case, mj_model) \
    X(wmr_case, mu) \
    X(wmr_case, cone_elliptic) \
    X(wmr_case, ideal_contact) \
    X(wmr_case, rotor_J) \
    X(wmr_case, wheel_J) \
    X(wmr_case, tau_stall) \
    X(wmr_case, omega_free) \
    X(wmr_case, enc_cpr) \
    X(wmr_case, heading_wrap) \
    X(wmr_case, delay) \
    X(wmr_case, slip_tol) \
    X(wmr_case, open_tau) \
    X(wmr_case, have_track_gains) \
    X(wmr_case, track_gains) \
    X(wmr_case, tail_window) \

#define WMR_BATCH_RESULT_FIELDS(X) \
    X(wmr_result, diverged) \
    X(wmr_result, reason) \
    X(wmr_result, t_stop) \
    X(wmr_result, rows) \
    X(wmr_result, control_samples) \
    X(wmr_result, steps) \
    X(wmr_result, parked_samples) \
    X(wmr_result, turn_samples) \
    X(wmr_result, status_count) \
    X(wmr_result, worst_status) \
    X(wmr_result, rmse_x) \
    X(wmr_result, rmse_y) \
    X(wmr_result, rmse_theta) \
    X(wmr_result, max_position_error) \
    X(wmr_result, final_position_error) \
    X(wmr_result, final_theta_error) \
    X(wmr_result, peak_abs_tau) \
    X(wmr_result, tau_sq_integral) \
    X(wmr_result, settling_time) \
    X(wmr_result, first_time_band) \
    X(wmr_result, reached_at) \
    X(wmr_result, held_since) \
    X(wmr_result, ever_reached) \
    X(wmr_result, held_to_end) \
    X(wmr_result, max_error_after_reach) \
    X(wmr_result, x_final) \
    X(wmr_result, peak_slip) \
    X(wmr_result, last_slip_t) \
    X(wmr_result, slip_samples) \
    X(wmr_result, peak_cone) \
    X(wmr_result, peak_abs_tau_applied) \
    X(wmr_result, tail_mean_error) \
    X(wmr_result, tail_max_error) \

#define WMR_BATCH_PUT(s, f) \
    if (len >= 0 && (size_t)len < n) \
        len += snprintf(buf + len, n - (size_t)len, "%s.%s:%lu,", #s, #f, (unsigned long)offsetof(s, f));

/* "wmr_case.name:offset,...,wmr_result.name:offset,...,size.wmr_case:N,size.wmr_result:N"
 * into buf (the caller checks its mirror of the structs); returns the length snprintf
 * reports (>= n: truncated). */
int wmr_batch_layout(char *buf, size_t n)
{
    int len = 0;
    if (n) buf[0] = '\0';
    WMR_BATCH_CASE_FIELDS(WMR_BATCH_PUT)
    WMR_BATCH_RESULT_FIELDS(WMR_BATCH_PUT)
    if (len >= 0 && (size_t)len < n)
        len += snprintf(buf + len, n - (size_t)len, "size.wmr_case:%lu,size.wmr_result:%lu",
                        (unsigned long)sizeof(wmr_case), (unsigned long)sizeof(wmr_result));
    return len;
}
