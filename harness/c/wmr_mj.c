/*
 * wmr_mj.c -- the robot on MuJoCo (see wmr_mj.h).  Hand-written; no formulas of the paper.
 */
#define _POSIX_C_SOURCE 200809L   /* pthread: model loads are serialised */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "wmr.h"
#include "wmr_mj.h"

struct wmr_mj {
    mjModel *m;
    mjData *d;
    int qadr_base, vadr_base, qadr_w[2], vadr_w[2], geom_w[2], body_w[2], act[2];
    double r, theta;          /* wheel radius (from the wheel geom), continued heading */
};

static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;

static int id(const mjModel *m, int type, const char *name, char *err, int nerr)
{
    int i = mj_name2id(m, type, name);
    if (i < 0) snprintf(err, (size_t)nerr, "MuJoCo model: no %s named \"%s\"",
                        type == mjOBJ_JOINT ? "joint" : type == mjOBJ_GEOM ? "geom" :
                        type == mjOBJ_BODY ? "body" : "actuator", name);
    return i;
}

wmr_mj *wmr_mj_open(const char *path, const wmr_mj_opts *o, char *err, int nerr)
{
    static const char *const WHEEL[2] = {"wheel_r", "wheel_l"};
    static const char *const MOTOR[2] = {"tau_r", "tau_l"};
    wmr_mj *w;
    mjModel *m;
    char msg[1000] = "";
    int j, base, g;
    if (!(o->dt > 0) || !(o->mu >= 0) || !isfinite(o->mu)) {
        snprintf(err, (size_t)nerr, "MuJoCo: dt must be > 0 and mu >= 0");
        return NULL;
    }
    pthread_mutex_lock(&load_lock);
    m = mj_loadXML(path, NULL, msg, sizeof msg);
    pthread_mutex_unlock(&load_lock);
    if (!m) {
        snprintf(err, (size_t)nerr, "MuJoCo cannot load %s: %s", path, msg);
        return NULL;
    }
    w = (wmr_mj *)calloc(1, sizeof *w);
    if (!w) { mj_deleteModel(m); snprintf(err, (size_t)nerr, "out of memory"); return NULL; }
    w->m = m;
    if ((base = id(m, mjOBJ_JOINT, "base", err, nerr)) < 0 || m->jnt_type[base] != mjJNT_FREE) {
        if (base >= 0) snprintf(err, (size_t)nerr, "MuJoCo model: joint \"base\" must be free");
        wmr_mj_close(w);
        return NULL;
    }
    w->qadr_base = m->jnt_qposadr[base];
    w->vadr_base = m->jnt_dofadr[base];
    for (j = 0; j < 2; j++) {
        int jn = id(m, mjOBJ_JOINT, WHEEL[j], err, nerr);
        if (jn < 0 || (g = id(m, mjOBJ_GEOM, WHEEL[j], err, nerr)) < 0
            || (w->act[j] = id(m, mjOBJ_ACTUATOR, MOTOR[j], err, nerr)) < 0) {
            wmr_mj_close(w);
            return NULL;
        }
        if (m->jnt_type[jn] != mjJNT_HINGE) {
            snprintf(err, (size_t)nerr, "MuJoCo model: joint \"%s\" must be a hinge", WHEEL[j]);
            wmr_mj_close(w);
            return NULL;
        }
        w->qadr_w[j] = m->jnt_qposadr[jn];
        w->vadr_w[j] = m->jnt_dofadr[jn];
        w->geom_w[j] = g;
        w->body_w[j] = m->jnt_bodyid[jn];
        m->geom_friction[3 * g] = o->ideal ? WMR_MJ_IDEAL_MU : o->mu;
        if (o->armature >= 0) m->dof_armature[w->vadr_w[j]] = o->armature;
    }
    w->r = m->geom_size[3 * w->geom_w[0]];
    m->opt.timestep = o->dt;
    m->opt.cone = o->cone_elliptic ? mjCONE_ELLIPTIC : mjCONE_PYRAMIDAL;
    m->opt.noslip_iterations = o->ideal ? WMR_MJ_IDEAL_NOSLIP : 0;
    w->d = mj_makeData(m);
    if (!w->d) { wmr_mj_close(w); snprintf(err, (size_t)nerr, "MuJoCo: mj_makeData failed"); return NULL; }
    return w;
}

void wmr_mj_close(wmr_mj *w)
{
    if (!w) return;
    if (w->d) mj_deleteData(w->d);
    if (w->m) mj_deleteModel(w->m);
    free(w);
}

void wmr_mj_reset(wmr_mj *w, const double x0[5], const double p[5])
{
    mjModel *m = w->m;
    mjData *d = w->d;
    double vw[2], *q, *v;
    int i;
    mj_resetData(m, d);
    q = d->qpos + w->qadr_base;
    v = d->qvel + w->vadr_base;
    /* settle on the floor at rest (WMR_MJ_SETTLE s, no torque), then place it at x0 with
     * the contact loaded: no free spin of the wheels in the first steps */
    q[2] = w->r;
    q[3] = 1.0;
    for (i = 0; i * m->opt.timestep < WMR_MJ_SETTLE; i++) mj_step(m, d);
    for (i = 0; i < m->nv; i++) d->qvel[i] = 0.0;
    for (i = 0; i < m->na; i++) d->act[i] = 0.0;
    d->time = 0.0;
    q[0] = x0[0]; q[1] = x0[1];
    q[3] = cos(0.5 * x0[2]); q[4] = 0.0; q[5] = 0.0; q[6] = sin(0.5 * x0[2]);
    wmr_body_vel(x0, p, vw);
    v[0] = vw[0] * cos(x0[2]); v[1] = vw[0] * sin(x0[2]); v[2] = 0.0;
    v[3] = 0.0; v[4] = 0.0; v[5] = vw[1];
    d->qvel[w->vadr_w[0]] = x0[3];
    d->qvel[w->vadr_w[1]] = x0[4];
    w->theta = x0[2];
    mj_forward(m, d);
}

int wmr_mj_step(wmr_mj *w, const double tau[2])
{
    int bad = w->d->warning[mjWARN_BADQACC].number;
    w->d->ctrl[w->act[0]] = tau[0];
    w->d->ctrl[w->act[1]] = tau[1];
    mj_step(w->m, w->d);
    return w->d->warning[mjWARN_BADQACC].number != bad;   /* MuJoCo reset an unstable state */
}

void wmr_mj_read(wmr_mj *w, double x[5], double angle[2], double slip[2], double cone[2])
{
    const mjModel *m = w->m;
    mjData *d = w->d;
    const double *q = d->qpos + w->qadr_base;
    double yaw, dy, vel[6], f[6], c, s;
    int j, i;
    yaw = atan2(2.0 * (q[3] * q[6] + q[4] * q[5]), 1.0 - 2.0 * (q[5] * q[5] + q[6] * q[6]));
    dy = yaw - w->theta;
    dy = atan2(sin(dy), cos(dy));        /* continue the heading across +-pi */
    w->theta += dy;
    x[0] = q[0]; x[1] = q[1]; x[2] = w->theta;
    c = cos(yaw); s = sin(yaw);
    for (j = 0; j < 2; j++) {
        double om = d->qvel[w->vadr_w[j]], vf, vl;
        x[3 + j] = om;
        angle[j] = d->qpos[w->qadr_w[j]];
        /* the wheel centre's velocity (world axes) against rolling: forward r omega, no side */
        mj_objectVelocity(m, d, mjOBJ_BODY, w->body_w[j], vel, 0);
        vf = vel[3] * c + vel[4] * s - w->r * om;
        vl = -vel[3] * s + vel[4] * c;
        slip[j] = sqrt(vf * vf + vl * vl);
        cone[j] = 0.0;
    }
    for (i = 0; i < d->ncon; i++) {
        const mjContact *ct = d->contact + i;
        for (j = 0; j < 2; j++) {
            if (ct->geom[0] != w->geom_w[j] && ct->geom[1] != w->geom_w[j]) continue;
            mj_contactForce(m, d, i, f);
            if (f[0] > 0 && ct->friction[0] > 0) {
                double use = sqrt(f[1] * f[1] + f[2] * f[2]) / (ct->friction[0] * f[0]);
                if (use > cone[j]) cone[j] = use;
            }
        }
    }
}
