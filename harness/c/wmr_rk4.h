/* One fixed-step RK4 step of the plant (13) with the torques held (zero-order hold), on the
 * library's wmr_plant: the host side of the processor-in-the-loop run (pil_host.c).  The
 * closed loop (wmr_loop.c) performs the same arithmetic for a group of cases at once. */
#ifndef WMR_RK4_H
#define WMR_RK4_H

#include "wmr.h"

static void rk4(double x[WMR_NX], const double tau[2], const double p[WMR_NP], double h)
{
    double k1[WMR_NX], k2[WMR_NX], k3[WMR_NX], k4[WMR_NX], xt[WMR_NX];
    int i;
    wmr_plant(x, tau, p, k1);
    for (i = 0; i < WMR_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    wmr_plant(xt, tau, p, k2);
    for (i = 0; i < WMR_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    wmr_plant(xt, tau, p, k3);
    for (i = 0; i < WMR_NX; i++) xt[i] = x[i] + h * k3[i];
    wmr_plant(xt, tau, p, k4);
    for (i = 0; i < WMR_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

#endif
