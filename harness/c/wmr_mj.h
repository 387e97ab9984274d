/*
 * wmr_mj.h -- the robot on MuJoCo (C API of libmujoco), the loop's second plant.
 *
 * A model generated from a robot description (robots/, python -m robots) with the names
 * robots/mjcf.py lists: free joint "base" of body "chassis" (frame on the axle midpoint
 * p0), hinges and geoms "wheel_r" (y = -L) and "wheel_l" (y = +L), motors "tau_r"/"tau_l".
 * The state the loop sees is read from MuJoCo as a robot would measure it: p0 from the
 * chassis frame, the heading from its orientation (continued across +-pi here; the loop
 * wraps it when the sensor does), the wheel speeds and angles from the hinges (relative to
 * the chassis, as encoders on the motors see them).  Hand-written; no formulas of the paper.
 */
#ifndef WMR_MJ_H
#define WMR_MJ_H

typedef struct wmr_mj wmr_mj;

typedef struct {
    double dt;            /* physics timestep [s] */
    double mu;            /* sliding friction of the wheels on the floor */
    int cone_elliptic;    /* 1 elliptic friction cone, 0 pyramidal */
    int ideal;            /* 1: contact that cannot slip (noslip solver, mu = WMR_MJ_IDEAL_MU) */
    double armature;      /* < 0: the model's; else the rotor inertia on each wheel hinge */
} wmr_mj_opts;

#define WMR_MJ_IDEAL_MU 100.0
#define WMR_MJ_IDEAL_NOSLIP 30
#define WMR_MJ_SETTLE 0.2      /* s on the floor at rest before a run */

/* Load the model at path (thread safe: loads are serialised), apply opts; NULL and a message
 * in err on failure. */
wmr_mj *wmr_mj_open(const char *path, const wmr_mj_opts *o, char *err, int nerr);
void wmr_mj_close(wmr_mj *w);

/* Place the robot at x0 = (x, y, theta, omega_r, omega_l) on the floor, its chassis moving
 * with the body velocity (v, w) of its wheel speeds (rolling, wmr_body_vel of p), after
 * letting it settle on the floor at rest (the height and the contact it settles to). */
void wmr_mj_reset(wmr_mj *w, const double x0[5], const double p[5]);

/* One physics step with the wheel torques tau (held over the step); 1 if MuJoCo found the
 * state unstable (and reset it), else 0. */
int wmr_mj_step(wmr_mj *w, const double tau[2]);

/* x = (x, y, theta continuous, omega_r, omega_l); wheel angles [rad]; per wheel the slip
 * speed of the contact point [m/s] and the fraction of the friction cone used (0 when not in
 * contact, 1 on the cone). */
void wmr_mj_read(wmr_mj *w, double x[5], double angle[2], double slip[2], double cone[2]);

#endif
