/*
 * wmr_loop_int.h -- what the files of the closed loop share among themselves (not part of
 * the loop's interface wmr_loop.h).
 */
#ifndef WMR_LOOP_INT_H
#define WMR_LOOP_INT_H

#include "wmr.h"
#include "wmr_loop.h"

#define WMR_LOOP_PI 3.14159265358979323846

/* atan2(sin a, cos a) */
double wmr_loop_wrap(double a);

/* The reference jet of a case at t (posture: the goal pose in the reference's slots). */
void wmr_loop_reference(const wmr_case *c, double t, double ref[WMR_NREF]);

/* d_min > 0: an absolute threshold abs(D) < d_min on top of the library (zero torque, status
 * WMR_E_SINGULAR, diag zero but D), outside the parked mode. */
int wmr_loop_d_min_gate(const wmr_case *c, int st, int mode, double tau[2], double diag[WMR_NDIAG]);

/* The DC-motor line of the case at wheel speed om (tau unchanged without one). */
double wmr_loop_motor_clip(const wmr_case *c, double tau, double om);

/* One RK4 step of the derived plant with the inertia J on each wheel's axle. */
void wmr_loop_rk4_axle(const double x[WMR_NX], const double tau[2], const double p[WMR_NP],
                       double J, double h, double xn[WMR_NX]);

#endif
