/*
 * wmr_actuate.c -- actuators of the closed loop on the derived plant: the DC-motor line and
 * the RK4 of the plant (13) with an inertia on each wheel's axle (see wmr_loop_int.h).
 * Hand-written; no formulas of the paper here.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "wmr.h"
#include "wmr_loop.h"
#include "wmr_loop_int.h"

/* The DC-motor line at wheel speed om: tau = tau_stall (u - om / omega_free) for a drive
 * u in [-1, 1], and |tau| <= tau_stall (the current limit). */
double wmr_loop_motor_clip(const wmr_case *c, double tau, double om)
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
void wmr_loop_rk4_axle(const double x[WMR_NX], const double tau[2], const double p[WMR_NP],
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
