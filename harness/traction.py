"""The torque a floor passes: traction-limited wheel torque of each robot, measured on MuJoCo.

Static bound: ``mu N_wheel r`` with the normal force N_wheel on a drive wheel at rest
(:meth:`robots.description.Robot.static_wheel_load`).  Under acceleration the load moves:
pushing both wheels forward pitches the robot back onto its caster and unloads the wheels,
pushing backward loads them, turning in place leaves them as they are.  Measured here: the
largest constant torque per wheel, applied from rest for :data:`HOLD` s in open loop on the
robot's MuJoCo model, under which no wheel's contact point slides faster than
:data:`harness.scenarios.SLIP_TOL`; found by a search of :data:`ROUNDS` rounds of eight
torques each (the loop's lanes), to a resolution of about 1e-4 of the static bound.
"""
from __future__ import annotations

import numpy as np

from . import batch
from .scenarios import parse_assignments

HOLD = 0.1                     # s of constant torque from rest (speeds stay low)
ROUNDS = 4
#: wheel torque signs (right, left) of each manoeuvre
MODES = {"forward": (1.0, 1.0), "backward": (-1.0, -1.0), "turn": (1.0, -1.0)}
FRICTIONS = (1.0, 0.3)


def _slips(robot, mu, mode, taus):
    sr, sl = MODES[mode]
    sc = parse_assignments(["scenario=circle", "controller=open", "plant=mujoco",
                            f"robot={robot}", f"mu={mu}", f"t_end={HOLD}", "motor=off",
                            "encoder=0", "x0=0,0,0,0,0"])
    open_tau = np.zeros((len(taus), 6))
    open_tau[:, 0] = sr * np.asarray(taus)
    open_tau[:, 3] = sl * np.asarray(taus)
    res = batch.run(batch.cases(sc, len(taus), open_tau=open_tau))
    return (res["slip_samples"] > 0) | (res["diverged"] != 0)


def limit(robot, mu, mode):
    """Largest torque per wheel [N m] that does not slip (see the module notes)."""
    from robots import load
    rob = load(robot)
    # the rotor inertia takes part of the torque (the Burger: most of it), so search far above
    lo, hi = 0.0, 8.0 * mu * rob.static_wheel_load() * rob.r
    for _ in range(ROUNDS):
        taus = np.linspace(lo, hi, 10)[1:-1]
        slip = _slips(robot, mu, mode, taus)
        ok = taus[~slip]
        bad = taus[slip]
        lo = float(ok.max()) if ok.size else lo
        hi = float(bad[bad > lo].min()) if (bad > lo).any() else hi
    return lo


def table():
    """{robot: {mu: {"static": ..., mode: ...}}} of both robots at both frictions."""
    from robots import load
    out = {}
    for robot in ("paper", "burger"):
        rob = load(robot)
        out[robot] = {"wheel_load_N": rob.static_wheel_load(), "weight_N": rob.mass() * 9.81}
        for mu in FRICTIONS:
            row = {"static": mu * rob.static_wheel_load() * rob.r}
            for mode in MODES:
                row[mode] = limit(robot, mu, mode)
            out[robot][str(mu)] = row
    return out
