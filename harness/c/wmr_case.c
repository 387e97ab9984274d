/*
 * wmr_case.c -- a case of the closed loop: its defaults and its validation (see wmr_loop.h).
 * Hand-written; no formulas of the paper here.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "wmr.h"
#include "wmr_loop.h"
#include "wmr_loop_int.h"

void wmr_case_defaults(wmr_case *c)
{
    memset(c, 0, sizeof *c);
    c->dt = 1e-3; c->dt_ctrl = 1e-3; c->t_end = 10.0; c->out_every = 10;
    c->noise_dt = 0.0; c->seed = 1; c->kw = 50.0;
    c->bound_pos = 100.0; c->bound_omega = 1e4;
    c->pos_tol = 0.01; c->th_tol = WMR_LOOP_PI / 180.0; c->settle_band = 0.02;
    c->tail_window = 10.0;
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
    if (!(c->tail_window >= 0)) return "tail_window must be >= 0";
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
    if (c->controller < WMR_LOOP_PAPER || c->controller > WMR_LOOP_TRACK) return "unknown controller";
    if (c->reference < WMR_LOOP_CIRCLE || c->reference > WMR_LOOP_LEMNISCATE_TANGENT) return "unknown reference";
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
    if (c->controller == WMR_LOOP_TRACK) {
        wmr_ctx cx;
        if (c->reference == WMR_LOOP_POSTURE) return "track is the tracking mode; reference must be circle or lemniscate";
        if (c->have_track_gains
            && (wmr_init(&cx, c->p_ctrl, c->k) != WMR_OK || wmr_set_track_gains(&cx, c->track_gains) != WMR_OK))
            return "track_gains needs 9 finite gains, all > 0 except k_iy >= 0";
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
