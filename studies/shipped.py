"""The shipped studies (data).  Adding a controller variant or mode is one entry of a list.

``posture``     region of attraction: forward_parking (Table 1 plant, Table 2 posture gains),
                a grid of starts x0, y0 in [-5, 5] m, 10 heading bands, 30 s.
``posture_hold``   the same grid family over 300 s for the law in its two modes, double and
                float: a parked robot must stay parked for minutes.
``posture_goals``  the shipped posture mode at random goal poses (x_g, y_g in [-20, 20] m,
                any heading) from starts within +-5 m of them, 300 s.
``mismatch``    circle tracking (74) with the controller's (r, L, m, I, d) off by uniform
                factors in [1 - rel, 1 + rel], without and with |tau| <= 1.5 N m.
``mismatch_period``  the same over one period of the circle (125.7 s), 500 draws.
``mismatch_lemniscate``  the same on the lemniscate (75) with the paper's wheel-speed
                noise, over one period of the reference.
``mismatch_tangent``     the same on the circle with a feasible heading reference (the
                path's tangent, theta_r = pi/2 + w t) from theta(0) = pi/2 - 0.01, over one
                period: the accuracy the law reaches when the reference allows it.
``saturation``  circle tracking from perturbed starts (+-0.2 m, +-0.3 rad) at torque
                limits from none to 0.5 N m.
``noise``       lemniscate tracking with wheel-speed noise of power 0 .. 0.05 per wheel,
                20 seeds per level.
``posture_mujoco``   the posture grid on MuJoCo (the paper robot of robots/ on a floor
                with friction 1): the shipped posture mode and the paper's law, 30 s.
``mismatch_mujoco``  circle tracking under +-rel parameter mismatch on MuJoCo, without a
                limit and at the paper robot's traction-limited torque under
                acceleration (0.5 N m at friction 1, docs/results.md "Traction").
``mismatch_track_mujoco`` the tracking mode under +-20 % mismatch on MuJoCo at 0.5 N m.
``saturation_track*`` the tracking mode on the derived plant from perturbed starts at
                0.15-1.5 N m (circle, lemniscate).
``posture_limited_*`` the posture mode under the torque a floor passes (its planned
                approach), on MuJoCo with encoders and a wrapped heading, random goals and
                starts within 2 m: the paper robot and the Burger, floor friction 1 and 0.3.
"""
from __future__ import annotations

import math

from harness import scenarios as hs

from .spec import Study

#: every controller variant and mode the project has, per task (one line to add one);
#: ``exact:raw:d_min=1e-6`` is the raw law behind a former absolute threshold |D| < 1e-6
POSTURE_VARIANTS = ("exact:park", "exact:park:float", "exact:raw", "exact:raw:float",
                    "exact:raw:d_min=1e-6", "paper", "aicardi")
#: the backstepping law in its two posture modes and both builds (the long-horizon study)
HOLD_VARIANTS = ("exact:park", "exact:park:float", "exact:raw", "exact:raw:float")
TRACKING_VARIANTS = ("exact", "paper", "kanayama", "robust")
BACKSTEPPING_VARIANTS = ("exact", "paper", "robust")

POSTURE_NTH = 10
MISMATCH_SEED = 20240611
GOALS_SEED = 20261213
TAU_MAX_SAT = hs.TAU_MAX_LIMITED   # N m per wheel


#: the second plant of the MuJoCo studies (the Table 1 robot, floor friction 1)
MUJOCO = {"plant": "mujoco", "mu": 1.0}
#: N m per wheel: below the paper robot's traction-limited torque under acceleration
#: (0.54 N m at mu = 1, harness/traction.py)
TAU_MAX_TRACTION = 0.5


def posture(cases=100_000, controllers=POSTURE_VARIANTS, horizon=30.0, chunk=500,
            name="posture", overrides=None):
    """Posture grid with about ``cases`` starts per variant (nxy^2 x 10 headings)."""
    nxy = max(2, int(round(math.sqrt(cases / POSTURE_NTH))))
    return Study(name, "forward_parking", tuple(controllers),
                 {"kind": "posture_grid", "nxy": nxy, "nth": POSTURE_NTH, "half_width": 5.0},
                 horizon=horizon, chunk=chunk, overrides=overrides or {})


def posture_mujoco(cases=1000, controllers=("exact:park", "paper"), horizon=30.0, chunk=50):
    """The posture grid on MuJoCo (about ``cases`` starts per variant)."""
    return posture(cases, controllers, horizon, chunk, name="posture_mujoco", overrides=dict(MUJOCO))


def mismatch_mujoco(cases=200, rel=0.2, controllers=("exact", "robust"), horizon=20.0, chunk=25,
                    tau_max=(0.0, TAU_MAX_TRACTION)):
    """``cases`` mismatch draws per variant and limit on the circle, on MuJoCo."""
    return _mismatch_study("mismatch_mujoco", "circle", cases, rel, controllers, horizon, chunk,
                           tau_max, {"noise_power": [0.0, 0.0], **MUJOCO})


def posture_hold(cases=2000, controllers=HOLD_VARIANTS, horizon=300.0, chunk=50):
    """The posture grid over minutes: about ``cases`` starts per variant, 300 s."""
    return posture(cases, controllers, horizon, chunk, name="posture_hold")


def _mismatch_study(name, scenario, cases, rel, controllers, horizon, chunk, tau_max,
                    overrides=None):
    """A mismatch study: ``cases`` draws of all five controller parameters per variant and
    torque limit."""
    return Study(f"{name}_{int(round(100 * rel))}", scenario, tuple(controllers),
                 {"kind": "mismatch", "draws": int(cases), "rel": float(rel), "seed": MISMATCH_SEED,
                  "params": ["r", "L", "m", "I", "d"]},
                 levels={"tau_max": list(tau_max)}, horizon=float(horizon), chunk=chunk,
                 overrides=overrides or {})


def mismatch(cases=10_000, rel=0.2, controllers=BACKSTEPPING_VARIANTS, horizon=20.0,
             chunk=250, tau_max=(0.0, TAU_MAX_SAT)):
    """``cases`` mismatch draws per variant and torque limit."""
    return _mismatch_study("mismatch", "circle", cases, rel, controllers, horizon, chunk,
                           tau_max, {"noise_power": [0.0, 0.0]})


def posture_goals(cases=500, controllers=("exact:park", "exact:park:float"), horizon=300.0,
                  chunk=25):
    """Random goal poses (x_g, y_g in [-20, 20] m, any heading) and starts within +-5 m."""
    return Study("posture_goals", "forward_parking", tuple(controllers),
                 {"kind": "random_goals", "n": int(cases), "seed": GOALS_SEED,
                  "goal_half_width": 20.0, "start_radius": 5.0},
                 horizon=horizon, chunk=chunk)


def saturation(cases=50, controllers=TRACKING_VARIANTS, horizon=20.0, chunk=100):
    return Study("saturation", "circle", tuple(controllers),
                 {"kind": "start_offsets", "n": int(cases), "radius": 0.2, "heading": 0.3, "seed": 7},
                 levels={"tau_max": [0.0, 10.0, 3.0, 1.5, 1.0, 0.5]}, horizon=horizon,
                 chunk=chunk, overrides={"noise_power": [0.0, 0.0]})


def noise(cases=20, controllers=TRACKING_VARIANTS, horizon=20.0, chunk=50):
    return Study("noise", "lemniscate", tuple(controllers), {"kind": "seeds", "n": int(cases), "seed": 1},
                 levels={"noise_power": [[0.0, 0.0], [1e-4, 1e-4], [1e-3, 1e-3], [1e-2, 1e-2],
                                         [5e-2, 5e-2]]},
                 horizon=horizon, chunk=chunk)


def mismatch_period(cases=500, rel=0.2, controllers=BACKSTEPPING_VARIANTS, horizon=None,
                    chunk=50, tau_max=(0.0, TAU_MAX_SAT)):
    """Mismatch draws on the circle over one period of the reference."""
    return _mismatch_study("mismatch_period", "circle", cases, rel, controllers,
                           hs.scenario("circle", "exact").t_end if horizon is None else horizon,
                           chunk, tau_max, {"noise_power": [0.0, 0.0]})


def mismatch_lemniscate(cases=500, rel=0.2, controllers=BACKSTEPPING_VARIANTS, horizon=None,
                        chunk=50, tau_max=(0.0, TAU_MAX_SAT)):
    """Mismatch draws on the lemniscate with the paper's noise (horizon: one period)."""
    sc = hs.scenario("lemniscate", "exact")
    return _mismatch_study("mismatch_lemniscate", "lemniscate", cases, rel, controllers,
                           sc.t_end if horizon is None else horizon, chunk, tau_max)


def mismatch_tangent(cases=500, rel=0.2, controllers=BACKSTEPPING_VARIANTS, horizon=None,
                     chunk=50, tau_max=(0.0, TAU_MAX_SAT)):
    """Mismatch draws on the circle with its tangent as the heading reference."""
    sc = hs.with_heading(hs.scenario("circle", "exact"), "tangent")
    x0 = list(sc.x0)
    x0[2] = math.pi / 2 - 0.01
    return _mismatch_study("mismatch_tangent", "circle", cases, rel, controllers,
                           sc.t_end if horizon is None else horizon, chunk, tau_max,
                           {"noise_power": [0.0, 0.0], "heading": "tangent", "rp": list(sc.rp),
                            "x0": x0})


#: the torque limit per wheel of the limited posture studies: below what the floor passes
#: under acceleration (docs/results.md "Traction"; the Burger: below the 0.069 N m that tips it)
POSTURE_LIMIT = {("paper", 1.0): 0.5, ("paper", 0.3): 0.15, ("burger", 1.0): 0.06,
                 ("burger", 0.3): 0.06}
LIMITED_SEED = 20261217


def _robot_overrides(robot):
    """The scenario fields of a robot of robots/ (its p, axle inertias, motor, encoder)."""
    sc = hs.with_robot(hs.scenario("forward_parking", "exact"), robot)
    out = {"robot": robot, "p": list(sc.p), "wheel_J": sc.wheel_J, "rotor_J": sc.rotor_J,
           "motor": list(sc.motor), "encoder": sc.encoder or 4096}
    return out


def posture_limited(robot="paper", mu=1.0, cases=500, controllers=("exact:park", "exact:park:float"),
                    horizon=120.0, chunk=25):
    """The posture mode under the torque a floor passes, on MuJoCo, with encoders and a
    wrapped heading: random goals (x_g, y_g in [-3, 3] m) and starts within 2 m of them
    (a +-1.41 m box), any headings."""
    over = {"plant": "mujoco", "mu": float(mu), "tau_max": POSTURE_LIMIT[(robot, float(mu))],
            "heading_sensor": "wrapped", **_robot_overrides(robot)}
    tag = f"{robot}" + ("" if float(mu) == 1.0 else f"_mu{int(round(10 * mu)):02d}")
    return Study(f"posture_limited_{tag}", "forward_parking", tuple(controllers),
                 {"kind": "random_goals", "n": int(cases), "seed": LIMITED_SEED,
                  "goal_half_width": 3.0, "start_radius": 2.0 / math.sqrt(2.0)},
                 horizon=float(horizon), chunk=chunk, overrides=over)


def posture_limited_paper(cases=500, **kw):
    return posture_limited("paper", 1.0, cases, **kw)


def posture_limited_burger(cases=500, **kw):
    return posture_limited("burger", 1.0, cases, **kw)


def posture_limited_paper_mu03(cases=200, controllers=("exact:park",), **kw):
    return posture_limited("paper", 0.3, cases, controllers, **kw)


def posture_limited_burger_mu03(cases=200, controllers=("exact:park",), **kw):
    return posture_limited("burger", 0.3, cases, controllers, **kw)


def mismatch_track_mujoco(cases=500, rel=0.2, controllers=("track",), horizon=60.0, chunk=25,
                          tau_max=(TAU_MAX_TRACTION,)):
    """The tracking mode under +-rel mismatch of all five parameters on MuJoCo, at the
    paper robot's traction-limited torque, with encoders and a wrapped heading: the Sec. 6
    circle from the Sec. 6 start."""
    return _mismatch_study("mismatch_track_mujoco", "circle", cases, rel, controllers, horizon,
                           chunk, tau_max, {"noise_power": [0.0, 0.0], "heading_sensor": "wrapped",
                                            "encoder": 4096, **MUJOCO})


def saturation_track(cases=500, controllers=("track",), horizon=60.0, chunk=100, scenario="circle"):
    """The tracking mode on the derived plant from perturbed Sec. 6 starts (+-1 m, +-pi) at
    torque limits 0.15-1.5 N m, heading wrapped: divergences and the error at the end."""
    return Study(f"saturation_track_{scenario}", scenario, tuple(controllers),
                 {"kind": "start_offsets", "n": int(cases), "radius": 1.0, "heading": math.pi,
                  "seed": 17},
                 levels={"tau_max": [1.5, 1.0, 0.5, 0.15]}, horizon=float(horizon), chunk=chunk,
                 overrides={"noise_power": [0.0, 0.0], "heading_sensor": "wrapped"})


def saturation_track_lemniscate(cases=500, **kw):
    return saturation_track(cases, scenario="lemniscate", **kw)


SHIPPED = {"posture": posture, "posture_hold": posture_hold, "posture_goals": posture_goals, "mismatch": mismatch,
           "mismatch_period": mismatch_period, "mismatch_lemniscate": mismatch_lemniscate,
           "mismatch_tangent": mismatch_tangent, "saturation": saturation, "noise": noise,
           "posture_mujoco": posture_mujoco, "mismatch_mujoco": mismatch_mujoco,
           "posture_limited_paper": posture_limited_paper,
           "posture_limited_burger": posture_limited_burger,
           "posture_limited_paper_mu03": posture_limited_paper_mu03,
           "posture_limited_burger_mu03": posture_limited_burger_mu03,
           "mismatch_track_mujoco": mismatch_track_mujoco, "saturation_track": saturation_track,
           "saturation_track_lemniscate": saturation_track_lemniscate}
