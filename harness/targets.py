"""The tracking mode on a real floor: the target runs of ``make sim`` (``build/sim/targets.json``).

Every run is the library's `wmr_track_step` (`controller=track`, double unless it says
float) on MuJoCo with the robot's own sensors: wheel speeds from encoders (4096 counts per
revolution; the Burger's XL430), the heading wrapped to (-pi, pi], the controller at 1 ms,
and a per-wheel torque limit below what the floor passes under acceleration (the paper
robot: 0.5 N m at mu = 1 and 0.15 N m at mu = 0.3 against 0.54 / 0.20 N m measured by
`harness/traction.py`; the Burger: 0.06 N m, below the 0.069 N m that tips it forward).
Measured over the last 10 s of the horizon (`tail_mean_error`, `tail_max_error`), the
last time a wheel slid faster than 1 cm/s (`last_slip_t`), the largest torque applied.
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import batch
from .csim import ROOT
from .scenarios import parse_assignments

OUT = ROOT / "build" / "sim" / "targets.json"

#: the sensors and the controller of every target run
COMMON = ("controller=track", "plant=mujoco", "heading=wrapped", "encoder=4096")
TANGENT_BURGER = "rp=1,0.15,1.5707963267948966,0.15"

#: (label, what, keys, horizon [s], bound on the tail mean error [m] or None: bounded only)
RUNS = (
    ("s6_circle", "Sec. 6 circle (theta_r' = 5 rad/s), Sec. 6 start, paper robot, mu 1, 0.5 N m",
     ("scenario=circle", "tau_max=0.5"), 60.0, 0.02),
    ("s6_circle_float", "the same, float build",
     ("scenario=circle", "tau_max=0.5", "precision=float"), 60.0, 0.02),
    ("s6_lemniscate", "Sec. 6 lemniscate, no noise, paper robot, mu 1, 0.5 N m",
     ("scenario=lemniscate", "tau_max=0.5", "noise_power_r=0", "noise_power_l=0"), 60.0, 0.03),
    ("s6_lemniscate_noise", "Sec. 6 lemniscate with the paper's wheel-speed noise, mu 1, 0.5 N m",
     ("scenario=lemniscate", "tau_max=0.5"), 60.0, 0.05),
    ("tan_circle_mu1", "circle with its tangent heading, Sec. 6 start, mu 1, 0.5 N m",
     ("scenario=circle", "heading=tangent", "tau_max=0.5"), 120.0, 0.02),
    ("tan_circle_mu03", "circle with its tangent heading, Sec. 6 start, mu 0.3, 0.15 N m",
     ("scenario=circle", "heading=tangent", "tau_max=0.15", "mu=0.3"), 120.0, 0.02),
    ("tan_lemniscate_mu1", "lemniscate with its tangent heading, Sec. 6 start, mu 1, 0.5 N m",
     ("scenario=lemniscate", "heading=tangent", "tau_max=0.5", "noise_power_r=0",
      "noise_power_l=0"), 120.0, 0.02),
    ("tan_lemniscate_mu03", "lemniscate with its tangent heading, Sec. 6 start, mu 0.3, 0.15 N m",
     ("scenario=lemniscate", "heading=tangent", "tau_max=0.15", "mu=0.3", "noise_power_r=0",
      "noise_power_l=0"), 120.0, 0.02),
    ("burger_s6_circle", "Burger, Sec. 6 circle (5 rad/s, above its 2.84 rad/s), 0.06 N m",
     ("scenario=circle", "robot=burger", "tau_max=0.06"), 60.0, None),
    ("burger_tangent", "Burger, circle with its tangent heading at 0.15 m/s, 0.06 N m",
     ("scenario=circle", "robot=burger", "tau_max=0.06", TANGENT_BURGER), 60.0, 0.01),
)


def _case(keys, t_end):
    sc = parse_assignments(["scenario=" + keys[0].split("=", 1)[1], *COMMON, *keys[1:],
                            f"t_end={t_end}"])
    return batch.cases(sc, 1)


def run():
    """Every target run, in groups of the batch driver; the rows of ``targets.json``."""
    arr = np.concatenate([_case(keys, t) for _, _, keys, t, _ in RUNS])
    res = batch.run(arr)
    rows = []
    for i, (label, what, keys, t_end, bound) in enumerate(RUNS):
        r = res[i]

        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None
        slip_t = num(r["last_slip_t"])
        no_slip = slip_t is None or slip_t <= 1.0
        ok = (not r["diverged"]) and no_slip and (
            bound is None or (num(r["tail_mean_error"]) is not None
                              and r["tail_mean_error"] <= bound))
        rows.append({"label": label, "what": what, "keys": list(COMMON) + list(keys),
                     "t_end": t_end, "bound": bound, "diverged": bool(r["diverged"]),
                     "tail_mean_error": num(r["tail_mean_error"]),
                     "tail_max_error": num(r["tail_max_error"]),
                     "last_slip_t": slip_t, "peak_abs_tau_applied": num(r["peak_abs_tau_applied"]),
                     "peak_slip": num(r["peak_slip"]), "met": bool(ok)})
    return rows


def main():
    rows = run()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"runs": rows}, indent=1) + "\n")
    for r in rows:
        e = r["tail_mean_error"]
        print(f"targets: {r['label']:22s} tail mean {e if e is None else round(e, 4)!s:>8} m  "
              f"{'met' if r['met'] else 'NOT MET'}")
    return rows
