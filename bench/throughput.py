"""Closed-loop simulation throughput: the C harness against two Python loops.

Scenario: ``circle`` with the ``exact`` controller (Table 1/2, eq. (74), no noise), fixed
RK4 step 1 ms, controller every step, zero-order hold -- the harness defaults.

* **C harness**: ``build/harness/wmr_sim`` (``harness/csim.py``), whole horizon
  (125.7 s = 125664 RK4 steps), CSV output reduced to the first and last row
  (``out_every`` huge) so that the integration is timed, not ``fprintf``; also reported
  with the default ``out_every = 10``.  Wall time of the process (median of ``reps``).
* **Python loop**: the same RK4/ZOH loop written in Python, the plant, controller and
  reference evaluated per step by the model's CasADi functions (:mod:`codegen.registry`,
  the SX functions the C is generated from); ``py_steps`` steps, per-step cost
  extrapolated to the horizon.
* **solve_ivp**: :func:`scipy.integrate.solve_ivp` (RK45, rtol 1e-6, atol 1e-9) on the same
  closed loop with the controller evaluated inside the right-hand side (continuous-time
  control: a different discretisation, so compare wall time for the same simulated
  horizon ``ivp_horizon``; its "steps" are accepted RK45 steps, each 6 RHS evaluations).
"""
from __future__ import annotations

import math
import statistics
import subprocess
import time

import numpy as np

from . import common


def _scenario(**kw):
    from harness.scenarios import scenario
    return scenario("circle", "exact", **kw)


def c_harness(reps=5, out_every=10**9, t_end=None):
    """Median wall time and RK4 steps/s of the C harness on the circle scenario."""
    from harness import csim
    exe = csim.build()
    kw = {"out_every": out_every}
    if t_end:
        kw["t_end"] = t_end
    sc = _scenario(**kw)
    outdir = common.BUILD / "throughput"
    outdir.mkdir(parents=True, exist_ok=True)
    csv = outdir / "circle_exact.csv"
    scn = csim.write_scenario_file(sc, csv.with_suffix(".scn"), csv.name)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run([str(exe), scn.name], cwd=outdir, check=True, capture_output=True)
        walls.append(time.perf_counter() - t0)
    steps = int(round(sc.t_end / sc.dt))
    wall = statistics.median(walls)
    return {"t_end": sc.t_end, "dt": sc.dt, "steps": steps, "out_every": out_every,
            "wall_runs": walls, "wall_median": wall, "steps_per_s": steps / wall}


def _casadi_functions():
    from codegen.registry import cfunction
    from derive.model import build_model
    m = build_model()
    return {n: cfunction(m.function(n)).fun for n in ("plant", "ctrl_exact", "ref_circle")}


def python_loop(steps=2000):
    """Per-step cost of the RK4/ZOH loop in Python with CasADi-evaluated functions."""
    f = _casadi_functions()
    sc = _scenario()
    p, k, rp = np.array(sc.p), np.array(sc.k), np.array(sc.rp)
    x = np.array(sc.x0, dtype=float)
    h = sc.dt
    plant = f["plant"]

    def rhs(xx, tau):
        return np.asarray(plant(xx, tau, p)).ravel()
    t0 = time.perf_counter()
    for i in range(steps):
        t = i * h
        ref = np.asarray(f["ref_circle"](t, rp)).ravel()
        tau, _diag = f["ctrl_exact"](x, ref, p, k)
        tau = np.asarray(tau).ravel()
        k1 = rhs(x, tau)
        k2 = rhs(x + 0.5 * h * k1, tau)
        k3 = rhs(x + 0.5 * h * k2, tau)
        k4 = rhs(x + h * k3, tau)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    wall = time.perf_counter() - t0
    full = int(round(sc.t_end / sc.dt))
    return {"steps": steps, "wall": wall, "steps_per_s": steps / wall,
            "extrapolated_wall_full_horizon": wall / steps * full, "final_state": x.tolist()}


def scipy_ivp(horizon=10.0):
    """solve_ivp (RK45) on the continuous-time closed loop over ``horizon`` seconds."""
    from scipy.integrate import solve_ivp
    f = _casadi_functions()
    sc = _scenario()
    p, k, rp = np.array(sc.p), np.array(sc.k), np.array(sc.rp)
    nrhs = [0]

    def rhs(t, x):
        nrhs[0] += 1
        ref = np.asarray(f["ref_circle"](t, rp)).ravel()
        tau, _ = f["ctrl_exact"](x, ref, p, k)
        return np.asarray(f["plant"](x, tau, p)).ravel()
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, horizon), np.array(sc.x0, dtype=float), method="RK45",
                    rtol=1e-6, atol=1e-9)
    wall = time.perf_counter() - t0
    nsteps = len(sol.t) - 1
    return {"horizon": horizon, "method": "RK45", "rtol": 1e-6, "atol": 1e-9,
            "accepted_steps": nsteps, "rhs_evaluations": nrhs[0], "wall": wall,
            "steps_per_s": nsteps / wall, "wall_per_simulated_s": wall / horizon,
            "success": bool(sol.success)}


def _time_batch(arr, reps, target):
    """Median wall time and steps/s of ``reps`` batch-driver calls on ``arr`` (one core)."""
    from harness import batch
    batch.run(arr[:1])                 # built, loaded and warm before timing
    walls, steps = [], 0
    for _ in range(reps):
        t0 = time.perf_counter()
        res = batch.run(arr)
        walls.append(time.perf_counter() - t0)
        steps = int(res["steps"].sum())
    wall = statistics.median(walls)
    return {"cases": len(arr), "steps": steps, "wall_runs": walls, "wall_median": wall,
            "steps_per_s": steps / wall, "target_steps_per_s": target,
            "diverged": int(res["diverged"].sum())}


def batch_driver(reps=5, cases=64, t_end=None):
    """Median wall time and RK4 steps/s of the batch driver (``harness/batch.py``), one core.

    ``cases`` copies of the circle scenario in one call (groups of WMR_LOOP_LANES in
    lockstep, the metrics computed in C, no files); the library is loaded before timing.
    The target of the batch driver is >= 1e7 steps/s.
    """
    from harness import batch
    kw = {"t_end": t_end} if t_end else {}
    sc = _scenario(**kw)
    return {"t_end": sc.t_end, "dt": sc.dt, **_time_batch(batch.cases(sc, cases), reps, 1e7)}


def mujoco_driver(reps=5, cases=8, t_end=20.0):
    """Median MuJoCo closed-loop steps/s of the batch driver on one core (target >= 2e5).

    The paper robot of ``robots/`` on MuJoCo (floor friction 1, 1 ms timestep), the exact
    tracking law every step, ``cases`` copies of the circle with its tangent heading started
    on the reference (the robot stays within traction, nothing diverges early).
    """
    from harness import batch
    from harness.scenarios import parse_assignments
    sc = parse_assignments(["scenario=circle", "controller=exact", "plant=mujoco",
                            "heading=tangent", f"t_end={t_end}", "x0=1,0,1.5707963267948966,0,0"])
    return {"t_end": t_end, **_time_batch(batch.cases(sc, cases), reps, 2e5)}


def measure(reps=5, py_steps=2000, ivp_horizon=10.0, log=print):
    """The ``throughput`` section of bench.json, with the ratios."""
    c = c_harness(reps)
    c_csv = c_harness(reps, out_every=10)
    py = python_loop(py_steps)
    ivp = scipy_ivp(ivp_horizon)
    bd = batch_driver(reps)
    mj = mujoco_driver(reps)
    c_wall_per_s = c["wall_median"] / c["t_end"]
    from harness import csim
    res = {"c_harness": c, "c_harness_csv10": c_csv, "python_loop": py, "solve_ivp": ivp,
           "batch_driver": bd, "mujoco_driver": mj, "loop_cflags": " ".join((*csim.CFLAGS, *csim.LIBS)),
           "ratio_c_vs_python_steps": c["steps_per_s"] / py["steps_per_s"],
           "ratio_c_vs_python_steps_csv10": c_csv["steps_per_s"] / py["steps_per_s"],
           "ratio_c_vs_solve_ivp_wall_per_simulated_s": ivp["wall_per_simulated_s"] / c_wall_per_s,
           "ratio_c_vs_solve_ivp_steps": c["steps_per_s"] / ivp["steps_per_s"]}
    log(f"bench: batch driver {bd['steps_per_s']:.3g} RK4 steps/s (target 1e7)")
    log(f"bench: MuJoCo closed loop {mj['steps_per_s']:.3g} steps/s per core (target 2e5)")
    log(f"bench: C harness {c['steps_per_s']:.3g} RK4 steps/s; Python loop "
        f"{py['steps_per_s']:.3g} steps/s (x{res['ratio_c_vs_python_steps']:.0f}); solve_ivp "
        f"{ivp['steps_per_s']:.3g} steps/s, wall/sim-s ratio x"
        f"{res['ratio_c_vs_solve_ivp_wall_per_simulated_s']:.0f}")
    return res
