"""docs/results.md: the Sec. 6 results side by side with the paper's Table 3.

Written by ``make figures`` from ``build/sim`` (the runs of ``make sim``), a few extra C
runs that explain the differences (feasible heading, noise readings, horizons; into
``build/sim/extra``) and a pointer to the C-vs-Python cross-check of the tests.  Everything in the note is
computed; only the prose is typed here.
"""
from __future__ import annotations

import json
import math

import numpy as np

from derive import params as P

from . import csim, metrics
from .scenarios import (AICARDI_GAINS, BASELINE, INNER_KW, KANAYAMA_GAINS, NOISE_POWER,
                        NOISE_SEED, POSTURE_HORIZON, SCENARIOS, scenario)
from .sim import TAU_MAX_SIM, TAU_MAX_TRACTION

DOC = csim.ROOT / "docs" / "results.md"
CTRL_NAME = {"paper": "paper", "exact": "exact", "kanayama": "Kanayama", "aicardi": "Aicardi",
             "exact_raw": "exact raw, singularity test",
             "exact_dmin": "exact raw, abs(D) < 1e-6 (former guard)",
             "robust": "robust (extension)",
             "robust_sat": f"robust (extension), {TAU_MAX_SIM:g} N m limit",
             "track": f"tracking mode (shipped), {TAU_MAX_TRACTION:g} N m, wrapped heading",
             "exact_lim": f"exact, posture mode under {TAU_MAX_TRACTION:g} N m (planned approach)"}


def _ctrl_name(name, ctrl):
    if ctrl == "exact" and scenario(name, "exact").task == "posture":
        return "exact, posture mode (shipped)"
    return CTRL_NAME[ctrl]


def _pos_rmse(m):
    return math.hypot(m["rmse_x"], m["rmse_y"])


def _limited_text(m):
    """One limited run in words: divergence, settle time, final error, peak torque."""
    if m["diverged"]:
        return f"diverged at t = {m['t_stop']:.3g} s"
    settle = ("never settles within 2 cm" if m["settling_time_2cm"] is None
              else f"settles within 2 cm after {m['settling_time_2cm']:.3g} s")
    return (f"{settle}, final position error {m['final_position_error']:.3g} m, peak torque "
            f"{m['peak_abs_tau']:.3g} N m")


def _fmt(v, nd=4):
    if v is None:
        return "--"
    if isinstance(v, bool):
        return "**yes**" if v else "no"
    if isinstance(v, int):
        return str(v)
    if v == 0:
        return "0"
    if abs(v) >= 1e4 or abs(v) < 1e-3:
        return f"{v:.2e}"
    return f"{v:.{nd}g}"


def _rmse_window(data, t0=None, t1=None):
    t = data["t"]
    sel = np.ones_like(t, bool)
    if t0 is not None:
        sel &= t >= t0
    if t1 is not None:
        sel &= t <= t1
    return tuple(float(np.sqrt(np.mean(data[k][sel] ** 2))) for k in ("x_e", "y_e", "theta_e"))


def _extra_run(tag, sc, force=False):
    out = csim.ROOT / "build" / "sim" / "extra" / f"{tag}.csv"
    meta = csim.run(sc, out, force=force)
    data = csim.load_csv(meta["csv"])
    return data, meta, metrics.compute(data, meta)


def _extra_runs(items):
    """:func:`_extra_run` of every ``(tag, scenario)``, side by side (the simulator is a
    process of its own), results in the order given."""
    import os
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max_workers=max(1, len(os.sched_getaffinity(0)))) as pool:
        return list(pool.map(lambda it: _extra_run(*it), items))


def _two_plants(w, summary, smj, trac):
    """The traction findings and Table 3 / the summary on both plants."""
    from robots import load
    rob = load("paper")
    r, L, m, I, d = rob.p()
    w("## Robots (`robots/`)")
    w("")
    w("Each robot is a folder of data; `robots.load(name)` reads it, `p()` gives the "
      "controller's (r, L, m, I, d) about p0 and `python -m robots` writes its MuJoCo models "
      "(`<name>_sphere.xml`, `<name>_cylinder.xml`), whose compiled mass, centre of mass and "
      "yaw inertia about p0 equal p to 1e-9 (`tests/test_robots.py`).")
    w("")
    w("| robot | r [m] | L [m] | m [kg] | I about p0 [kg m^2] | d [m] | wheel spin inertia "
      "[kg m^2] | rotor inertia at the wheel [kg m^2] | motor | encoder | load per drive "
      "wheel [N] |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in ("paper", "burger"):
        rb = load(name)
        pr_ = rb.p()
        a_ = rb.actuator
        motor = (f"{a_['tau_stall']:g} N m stall, {a_['omega_free']:.3g} rad/s no-load"
                 if a_["tau_stall"] > 0 else "none (ideal torque)")
        w(f"| {name} | {pr_[0]:.4g} | {pr_[1]:.4g} | {pr_[2]:.6g} | {pr_[3]:.6g} | {pr_[4]:.4g} | "
          f"{rb.wheel_spin_inertia():.3g} | {a_['rotor_inertia']:.3g} | {motor} | "
          f"{a_['encoder_cpr'] or 'exact'} | {rb.static_wheel_load():.3g} |")
    w("")
    w("Where the numbers come from:")
    w("")
    for name in ("paper", "burger"):
        for k, v in load(name).sources.items():
            w(f"- {name}, {k}: {v}")
    w("")
    w("The model's right wheel (omega_r; v + L omega = r omega_r, eq. (7)) is the wheel at "
      "y = -L, the URDF's `wheel_right_link`. ROBOTIS' URDF puts its wheel joints at "
      f"rpy = (-1.57, 0, 0), {1e3 * (math.pi / 2 - 1.57):.1f} mrad off a lateral axle; the "
      "wheel inertias are rotated as given, the MuJoCo hinge axes are exactly lateral (the "
      f"model's assumption). The Burger's centre of mass lies {1e3 * load('burger').p()[4]:.1f} "
      "mm behind its axle (d > 0) on the centre line.")
    w("")
    w("## Traction: the torque a floor passes")
    w("")
    w("The derived plant (13) has infinite traction and ideal torque sources. A wheel can "
      "only pass the torque its contact carries: mu N_wheel r at rest, less or more under "
      "acceleration as the load moves between the drive wheels and the caster. Measured on "
      "MuJoCo (`harness/traction.py`, `build/sim/traction.json`): the largest constant torque "
      "per wheel, applied from rest for 0.1 s in open loop, under which no wheel's contact "
      "point slides faster than 1 cm/s. Robots of `robots/` (the paper robot: Table 1 with "
      "the geometry chosen in `robots/paper/robot.toml`; the TurtleBot3 Burger from ROBOTIS' "
      "URDF, with the XL430's rotor inertia reflected through its 258.5:1 gear).")
    w("")
    w("| robot | weight | load per drive wheel | mu | static mu N r | both forward | both "
      "backward | turn in place |")
    w("|---|---|---|---|---|---|---|---|")
    for robot, row in trac.items():
        for mu in ("1.0", "0.3"):
            t = row[mu]
            w(f"| {robot} | {row['weight_N']:.1f} N | {row['wheel_load_N']:.2f} N | {float(mu):g} "
              f"| {t['static']:.3f} N m | {t['forward']:.3f} N m | {t['backward']:.3f} N m | "
              f"{t['turn']:.3f} N m |")
    w("")
    pt = trac["paper"]["1.0"]
    bt = trac["burger"]["1.0"]
    w(f"Paper robot: pushing both wheels forward pitches it back onto its caster and the wheels "
      f"slip from {pt['forward']:.2f} N m at mu = 1 ({trac['paper']['0.3']['forward']:.2f} N m at "
      f"mu = 0.3), below the static {pt['static']:.2f} N m; braking loads the wheels "
      f"({pt['backward']:.2f} N m). Burger: the reflected rotor inertia "
      f"({load('burger').actuator['rotor_inertia']:.2g} kg m^2 per wheel, against "
      f"{load('burger').wheel_spin_inertia():.2g} kg m^2 of the wheel itself) takes most of a "
      f"forward torque, so the wheels pass {bt['forward']:.2f} N m forward, above mu N r; "
      f"pushing backward beyond {bt['backward']:.3f} N m (at either mu) tips it forward off its "
      "caster, which carries only "
      f"{load('burger').mass() * 9.81 - 2 * load('burger').static_wheel_load():.2f} N of its "
      "weight (the model has no front support). Its 1.4 N m stall torque can spin its wheels "
      "out on any floor.")
    w("")
    asks = {n: summary[n]["exact"]["first_abs_tau"] for n in SCENARIOS}
    w("What the Sec. 6 starts ask of the paper robot (first control sample, `exact`, derived "
      "plant): " + ", ".join(f"{n} {v:.3g} N m" for n, v in asks.items()) + "; every one is "
      f"tens to hundreds of times the {pt['forward']:.2f} N m a floor with mu = 1 passes. The "
      f"1.5 N m limit of the limited runs (`robust_sat`, the saturation studies) is "
      "not a traction figure: it is twice what the wheels pass at rest.")
    w("")
    w(f"Table 1's inertia: I = {I:g} kg m^2 for a robot of m = {m:g} kg with a {2 * L:g} m track "
      f"is a radius of gyration sqrt(I/m) = {math.sqrt(I / m):.2f} m, about six times the half "
      "track: no robot of that size has it (a uniform 0.4 m x 0.3 m plate of the same mass has "
      f"{m * (0.4 ** 2 + 0.3 ** 2) / 12:.2f} kg m^2). The MuJoCo model realises it by giving the chassis that yaw inertia (a flat "
      "ring's Ixx = Iyy = Izz/2); the paper's simulations use it as printed, and so does "
      "everything here.")
    w("")
    w("## Both plants side by side")
    w("")
    w("Every run of `make sim` again on MuJoCo 4.0 (`plant=mujoco`: the paper robot of "
      "`robots/`, sphere wheels, floor friction 1, elliptic friction cone, 1 ms timestep, the "
      "controller sees the state as MuJoCo's sensors give it; `build/sim/summary_mujoco.json`). "
      "With contact that cannot slip (`contact=ideal`) MuJoCo agrees with the derived plant "
      "(open loop within 1 mm over 2 s, closed loop from a start on the reference within 5 mm, "
      "`tests/test_mujoco.py`); with a real floor every Sec. 6 start spins the wheels out:")
    w("")
    w("| trajectory | quantity | paper's Table 3 | exact, derived | exact, MuJoCo | robust "
      f"{TAU_MAX_SIM:g} N m, derived | robust {TAU_MAX_SIM:g} N m, MuJoCo | tracking mode "
      f"{TAU_MAX_TRACTION:g} N m, derived | tracking mode {TAU_MAX_TRACTION:g} N m, MuJoCo |")
    w("|---|---|---|---|---|---|---|---|---|")
    for name in ("circle", "lemniscate"):
        for q, key in (("x (m)", "x"), ("y (m)", "y"), ("theta (rad)", "theta")):
            w(f"| {name} | {q} | {t3_value(name, key):g} | {_fmt(summary[name]['exact']['rmse_' + key])} "
              f"| {_fmt(smj[name]['exact']['rmse_' + key])} | "
              f"{_fmt(summary[name]['robust_sat']['rmse_' + key])} | "
              f"{_fmt(smj[name]['robust_sat']['rmse_' + key])} | "
              f"{_fmt(summary[name]['track']['rmse_' + key])} | "
              f"{_fmt(smj[name]['track']['rmse_' + key])} |")
    w("")
    w("RMSE over the run until it stops (a diverged MuJoCo run stops early, so its RMSE "
      "covers only the first fraction of a second).")
    w("")
    w("| scenario | controller | derived: final pos err | derived: diverged | MuJoCo: final pos "
      "err | MuJoCo: peak slip | MuJoCo: slipping samples | MuJoCo: diverged |")
    w("|---|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        for ctrl in summary[name]:
            a, b = summary[name][ctrl], smj[name][ctrl]
            div = lambda m_: "yes (t = %.3g s)" % m_["t_stop"] if m_["diverged"] else "no"  # noqa: E731
            w(f"| {name} | {_ctrl_name(name, ctrl)} | {_fmt(a['final_position_error'])} | {div(a)} | "
              f"{_fmt(b['final_position_error'])} | {b['peak_slip']:.3g} m/s | "
              f"{b['slip_samples']} | {div(b)} |")
    w("")


def _tracking_mode(w, targets):
    """The tracking mode (wmr_track_step) on MuJoCo with the limits a floor sets."""
    from . import targets as T
    w("## The tracking mode on a real floor (`wmr_track_step`)")
    w("")
    w("The shipped tracking mode (extension, `derive/ext_track.py`: a kinematic virtual "
      "control in the robot frame with no division, integral backstepping through the "
      "inverse dynamics (12), torque and motor budgets by design, a command filter, a "
      "wheel-speed observer) on MuJoCo, as a robot runs it: "
      + T.__doc__.split("Every run is ", 1)[1].split("\n\n")[0].replace("\n", " ").strip()
      + " Made by `make sim` (`harness/targets.py`, `build/sim/targets.json`); a run meets its "
      "target when it does not diverge, no wheel slides faster than 1 cm/s after 1 s and the "
      "mean position error over the last 10 s is within the bound (\"bounded\": no bound, the "
      "reference is beyond the robot).")
    w("")
    w("| run | horizon [s] | mean error, last 10 s [m] | max error, last 10 s [m] | last slip "
      "[s] | peak torque applied [N m] | target | met |")
    w("|---|---|---|---|---|---|---|---|")
    for r in targets["runs"]:
        slip = "none" if r["last_slip_t"] is None else f"{r['last_slip_t']:.3g}"
        bound = "bounded" if r["bound"] is None else f"<= {r['bound']:g} m"
        w(f"| {r['what']} | {r['t_end']:g} | {_fmt(r['tail_mean_error'])} | "
          f"{_fmt(r['tail_max_error'])} | {slip} | {_fmt(r['peak_abs_tau_applied'], 3)} | "
          f"{bound} | {'yes' if r['met'] else '**no**'} |")
    w("")
    w("One run by hand: `python -m harness run --scenario circle --controller track "
      "plant=mujoco heading=wrapped encoder=4096 tau_max=0.5 t_end=60`.")
    w("")


def t3_value(name, key):
    return P.table3()[name][key]


def write(out):
    """Write docs/results.md from the runs in ``out``."""
    summary = json.loads((out / "summary.json").read_text())
    fcheck = json.loads((out / "float_check.json").read_text())
    t3 = P.table3()
    L = []
    w = L.append
    w("# Results: the closed loop of Sec. 6, reproduced in C")
    w("")
    w("Generated by `make figures` (`python -m harness figures`) from the runs of `make sim`; "
      "do not edit by hand. The simulator is `harness/c/wmr_sim.c` linked with the generated "
      "controller and plant of `generated_c/`; scenarios are built in `harness/scenarios.py` "
      "from `derive/tables.toml` (Tables 1-2, eqs. (74)-(75)); metrics are defined in "
      "`harness/metrics.py`.")
    w("")
    w("## Choices the paper leaves open")
    w("")
    rp_c = scenario("circle", "exact").rp
    rp_l = scenario("lemniscate", "exact").rp
    w("| item | choice |")
    w("|---|---|")
    w(f"| horizon | tracking: one period of the reference, 2 pi / w = "
      f"{2 * math.pi / rp_c[1]:.2f} s (circle), {2 * math.pi / rp_l[1]:.2f} s (lemniscate); "
      f"posture: {POSTURE_HORIZON:g} s |")
    w("| integration | fixed-step RK4 of the plant (13), dt = 1 ms; controller sampled every "
      "1 ms, zero-order hold on the torques; no torque saturation (settable `tau_max`) |")
    w(f"| heading reference | theta_r(t) = theta_r0 + thetadot_r t, thetadot_r = {rp_c[3]:g} rad/s "
      f"(Table 2), theta_r0 = {rp_c[2]:g} (not stated in the paper) |")
    w(f"| noise | band-limited white noise on the measured wheel speeds: a Gaussian sample every "
      f"1 ms (held), variance = power / 1 ms, so power "
      f"{NOISE_POWER['lemniscate'][0]:g} / {NOISE_POWER['lemniscate'][1]:g} (lemniscate, right / "
      f"left) gives sigma = {math.sqrt(NOISE_POWER['lemniscate'][0] / 1e-3):.2f} / "
      f"{math.sqrt(NOISE_POWER['lemniscate'][1] / 1e-3):.2f} rad/s and "
      f"{NOISE_POWER['parallel_parking'][0]:g} / {NOISE_POWER['parallel_parking'][1]:g} "
      f"(parallel parking) gives {math.sqrt(NOISE_POWER['parallel_parking'][0] / 1e-3):.2f} / "
      f"{math.sqrt(NOISE_POWER['parallel_parking'][1] / 1e-3):.2f} rad/s; seed {NOISE_SEED} |")
    w("| divergence | a run stops at the first non-finite state, abs(x0) or abs(y0) > 100 m, or a "
      "wheel speed > 1e4 rad/s, and is marked diverged |")
    w(f"| tracking baseline | Kanayama et al. (ICRA 1990), (Kx, Ky, Ktheta) = "
      f"({KANAYAMA_GAINS['kanayama_kx']:g} 1/s, {KANAYAMA_GAINS['kanayama_ky']:g} 1/m^2, "
      f"{KANAYAMA_GAINS['kanayama_kth']:g} 1/m), their simulation gains as commonly quoted, in SI "
      "units (not checked against the original text); it tracks "
      "the path with its tangent heading (a feasible reference), so its theta error is "
      "against the tangent |")
    w(f"| posture baseline | Aicardi et al. (IEEE RAM 1995), polar coordinates, (gamma, k, h) = "
      f"({AICARDI_GAINS['aicardi_gamma']:g}, {AICARDI_GAINS['aicardi_k']:g}, "
      f"{AICARDI_GAINS['aicardi_h']:g}), the values of their simulations as reproduced in later "
      "papers (not checked against the original text) |")
    w(f"| baseline inner loop | (v, omega) command -> wheel speeds via eq. (7) -> "
      f"d(omega_wheel)/dt = {INNER_KW:g} (omega_d - omega_meas) realised by inverse dynamics of "
      "the generated plant (same model knowledge as the backstepping controller) |")
    w("")

    # ---------------------------------------------------------------- Table 3
    w("## Table 3 side by side")
    w("")
    w("RMSE over the whole run (t = 0 included), 10 ms grid. `paper` is the controller with the "
      "derivatives printed below (58); `exact` uses exact total derivatives.")
    w("")
    w("| trajectory | quantity | paper's Table 3 | ours: paper | ours: exact | ours: Kanayama "
      f"| extension: robust | extension: robust, {TAU_MAX_SIM:g} N m |")
    w("|---|---|---|---|---|---|---|---|")
    for name in ("circle", "lemniscate"):
        for q, key in (("x (m)", "x"), ("y (m)", "y"), ("theta (rad)", "theta")):
            row = summary[name]
            w(f"| {name} | {q} | {t3[name][key]:g} | {_fmt(row['paper']['rmse_' + key])} | "
              f"{_fmt(row['exact']['rmse_' + key])} | {_fmt(row['kanayama']['rmse_' + key])} | "
              f"{_fmt(row['robust']['rmse_' + key])} | {_fmt(row['robust_sat']['rmse_' + key])} |")
    w("")
    w("The two `robust` columns are our extension (`derive/ext_robust.py`), not the paper's: "
      "integral action, adaptation of b = r/(2L), bounded virtual controls and a per-wheel "
      "torque limit. Unlimited, its position RMSE, sqrt(rmse_x^2 + rmse_y^2), is "
      + " / ".join(f"{_pos_rmse(summary[n]['robust']) / _pos_rmse(summary[n]['exact']):.3f}"
                   for n in ("circle", "lemniscate"))
      + " times the exact variant's (circle / lemniscate). With "
      f"{TAU_MAX_SIM:g} N m per wheel (the law asks up to "
      f"{max(summary[n]['robust']['peak_abs_tau'] for n in ('circle', 'lemniscate')):.0f} N m "
      "unlimited) it does not diverge: circle "
      f"{_limited_text(summary['circle']['robust_sat'])}; lemniscate (with the paper's noise) "
      f"{_limited_text(summary['lemniscate']['robust_sat'])}.")
    w("")

    _two_plants(w, summary, json.loads((out / "summary_mujoco.json").read_text()),
                json.loads((out / "traction.json").read_text()))
    _tracking_mode(w, json.loads((out / "targets.json").read_text()))

    # ---------------------------------------------------------------- full summary
    w("## All scenarios and controllers (`build/sim/summary.json`)")
    w("")
    w("Units: m, rad, s, N m. settle = time after which the position error stays below 2 cm "
      "to the end (-- : not settled at the end or diverged). worst status: 0 = WMR_OK, "
      "2 = WMR_E_SINGULAR (phi2 of (62) undefined or beyond WMR_PHI2_MAX, or, for the "
      "former-guard run, abs(D) < 1e-6; the controller outputs zero torque), 3 = "
      "WMR_E_NONFINITE_OUTPUT (a result overflowed; zero torque). On the posture scenarios "
      "`exact` is the shipped posture mode (`wmr_posture_step`: the exact law in the goal "
      "frame, wheel speeds from successive poses, terminal mode with the library's default "
      "tolerances); `exact raw` is the law (62)/(69) alone on the measured wheel speeds.")
    w("")
    w("| scenario | controller | rmse x | rmse y | rmse theta | max pos err | final pos err | "
      "settle 2 cm | first within 2 cm | peak abs tau | int tau^2 | worst status | "
      "singular samples | diverged |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        for ctrl, m in summary[name].items():
            div = _fmt(m["diverged"]) + (f" (t = {m['t_stop']:.3g} s)" if m["diverged"] else "")
            w(f"| {name} | {_ctrl_name(name, ctrl)} | {_fmt(m['rmse_x'])} | {_fmt(m['rmse_y'])} | "
              f"{_fmt(m['rmse_theta'])} | {_fmt(m['max_position_error'])} | "
              f"{_fmt(m['final_position_error'])} | {_fmt(m['settling_time_2cm'])} | "
              f"{_fmt(m['first_time_2cm'])} | {_fmt(m['peak_abs_tau'])} | "
              f"{_fmt(m['tau_sq_integral'])} | {m['worst_status']} | "
              f"{100 * m['singular_fraction']:.0f} % | {div} |")
    w("")

    # ---------------------------------------------------------------- why they differ
    sx = {}
    for name in ("circle", "lemniscate"):
        for ctrl in ("paper", "exact"):
            d = csim.load_csv(out / f"{name}_{ctrl}.csv")
            sx[(name, ctrl)] = (_rmse_window(d, t1=20.0), _rmse_window(d, t0=20.0))
    feas = scenario("circle", "exact", rp=(rp_c[0], rp_c[1], math.pi / 2, rp_c[1]))
    _, _, mfeas = _extra_run("circle_exact_tangent_heading", feas, force=True)
    feas_x0 = feas.with_(x0=(feas.x0[0], feas.x0[1], math.pi / 2 - 0.01, 0.0, 0.0))
    _, _, mfeas0 = _extra_run("circle_exact_tangent_heading_C1", feas_x0)
    vmax_c = rp_c[0] * rp_c[1]
    vmax_l = rp_l[0] * rp_l[1] * math.sqrt(5.0)
    w("## Where and why our numbers differ from the paper's")
    w("")
    w("**1. The heading reference is not feasible, which sets a floor under the tracking "
      "error.** The paper tracks (74)/(75) with theta_r(t) = 5 t (Table 2), a heading that is "
      "not tangent to the path, so the reference violates the reference model (31): the "
      "residual x_r' sin(theta_r) - y_r' cos(theta_r) "
      "(`derive.sec4_tracking.reference_feasibility_residual`) is not zero. A robot that "
      "spins at 5 rad/s while its axle midpoint follows the path would have to slide "
      "sideways; it cannot, so the backstepping controller settles into a lateral oscillation "
      f"of amplitude about abs(v_r) / thetadot_r: {100 * vmax_c / rp_c[3]:.1f} cm on the circle "
      f"(abs(v_r) = {vmax_c:g} m/s), up to {100 * vmax_l / rp_l[3]:.1f} cm on the lemniscate. "
      "The RMSE after the transient (t >= 20 s) therefore does not go to zero:")
    w("")
    w("| run | RMSE x, y, theta for t <= 20 s | RMSE x, y, theta for t >= 20 s |")
    w("|---|---|---|")
    for (name, ctrl), (a, b) in sx.items():
        w(f"| {name} {ctrl} | {', '.join(_fmt(v) for v in a)} | {', '.join(_fmt(v) for v in b)} |")
    w("")
    w("With a feasible heading (the circle's tangent, theta_r = pi/2 + 0.05 t, the same "
      "reference function with rp = (1, 0.05, pi/2, 0.05)) the exact controller drives the "
      f"final position error to {_fmt(mfeas['final_position_error'])} m "
      f"(RMSE {_fmt(mfeas['rmse_x'])}, {_fmt(mfeas['rmse_y'])}, {_fmt(mfeas['rmse_theta'])}, "
      "all from the start). That start violates C1 of Prop. 5 (thetadot_r(0) = 0.05 is "
      "too small for the 37 deg initial heading error), so the harness refuses it unless "
      "forced (`build/sim/extra/circle_exact_tangent_heading.scn` is marked `forced=1`); from "
      f"theta(0) = pi/2 - 0.01, which satisfies C1, the final error is "
      f"{_fmt(mfeas0['final_position_error'])} m. So the residual error of the reproduction "
      "runs is the reference's fault, not the controller's.")
    w("")
    ratios = [summary[n][c]["rmse_" + q] / t3[n][q] for n in ("circle", "lemniscate")
              for c in ("paper", "exact") for q in ("x", "y", "theta")]
    w("**2. The horizon.** RMSE includes the initial transient from (0.3, -0.7, 37 deg), about "
      "1 m from the start of the reference, so it falls as the horizon grows, towards the "
      "floor of item 1 (with the noise on, for the lemniscate). The paper does not say how "
      "long it simulates; we use one period of the reference. Our full-period RMSE is "
      f"{min(ratios):.2g} to {max(ratios):.2g} times the paper's. RMSE of the exact controller "
      "over [0, T]:")
    w("")
    w("| run | T = 10 s | T = 20 s | T = 60 s | full period |")
    w("|---|---|---|---|---|")
    for name in ("circle", "lemniscate"):
        d = csim.load_csv(out / f"{name}_exact.csv")
        cells = [", ".join(_fmt(v) for v in _rmse_window(d, t1=T)) for T in (10.0, 20.0, 60.0, None)]
        w(f"| {name} exact (x, y, theta) | " + " | ".join(cells) + " |")
    w("")
    w("The paper's circle values (about 1.1 cm, 0.01 rad) lie between our transient-dominated "
      "short-horizon values and the floor, so they are consistent with some horizon longer "
      "than ours; the lemniscate values are below what our noise reading leaves after the "
      "transient (item 3). The comparison is only as good as the unstated horizon and noise "
      "scaling allow.")
    w("")
    # noise readings
    w("**3. The noise.** The paper's 'signal power' has no stated sample time. With our "
      "reading (variance = power / 1 ms) the wheel-speed noise has a standard deviation of "
      "several rad/s, against wheel speeds of about 1 rad/s for the forward motion and "
      "+-13.5 rad/s for the 5 rad/s spin. The effect of the reading, exact controller "
      f"({POSTURE_HORIZON:g} s for posture; the posture mode also at 60 s):")
    w("")
    w("| scenario | controller | noise reading | sigma r / l (rad/s) | rmse x | rmse y | "
      "rmse theta | final pos err | final theta err | diverged |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    t_div, mode_ok = [], []
    for name in ("lemniscate", "parallel_parking"):
        pr, pl = NOISE_POWER[name]
        readings = [("power / 1 ms (ours)", (pr, pl), 1e-3),
                    ("power / 10 ms, held 10 ms", (pr, pl), 1e-2),
                    ("power / 100 ms, held 100 ms", (pr, pl), 1e-1),
                    ("variance = power, 1 ms", (pr * 1e-3, pl * 1e-3), 1e-3),
                    ("no noise", (0.0, 0.0), 1e-3)]
        variants = ([("exact", {}, None)] if name == "lemniscate" else
                    [("exact raw (measured speeds)", {"posture_mode": "raw",
                                                      "speed_estimate": "measured"}, None),
                     ("exact, posture mode", {}, None),
                     ("exact, posture mode, 60 s", {"t_end": 60.0}, None),
                     ("exact, posture mode, float, 60 s", {"t_end": 60.0,
                                                          "precision": "float"}, None)])
        cases = [(vlab, over, tag, pw, ndt) for vlab, over, _ in variants
                 for tag, pw, ndt in readings]
        results = _extra_runs([
            (f"{name}_exact_noise_{ndt:g}_{pw[0]:g}_"
             + "_".join(f"{k}{v}" for k, v in sorted(over.items())),
             scenario(name, "exact", noise_power=pw, noise_dt=ndt, **over))
            for vlab, over, tag, pw, ndt in cases])
        for (vlab, over, tag, pw, ndt), (_, meta, m) in zip(cases, results):
            sig = "/".join(f"{math.sqrt(p / ndt):.3g}" for p in pw)
            if m["diverged"] and "raw" in vlab:
                t_div.append(m["t_stop"])
            if "60 s" in vlab:
                mode_ok.append(not m["diverged"] and m["final_position_error"] <= 0.02
                               and m["final_theta_error"] <= math.radians(2.0))
            div = _fmt(m["diverged"]) + (f" (t = {m['t_stop']:.3g} s)" if m["diverged"] else "")
            w(f"| {name} | {vlab} | {tag} | {sig} | {_fmt(m['rmse_x'])} | "
              f"{_fmt(m['rmse_y'])} | {_fmt(m['rmse_theta'])} | "
              f"{_fmt(m['final_position_error'])} | {_fmt(m['final_theta_error'])} | {div} |")
    w("")
    w("Tracking tolerates every reading (D = thetadot_r - k1 xi1e stays near 5 rad/s). The raw "
      "posture law does not tolerate wheel-speed noise near the goal: there D = -k1 theta -> 0, "
      "and the terms in 1/D and 1/D^2 of phi2 (62) and its derivatives in (69) amplify the "
      "noise of the measured speeds without bound, so the robot is thrown off as theta "
      f"approaches 0 (here at t = {min(t_div, default=float('nan')):.3g}-"
      f"{max(t_div, default=float('nan')):.3g} s), at every reading, even the mildest "
      "(sigma 0.12 rad/s). A low-pass filter of the measured speeds does not cure this (it "
      "trades noise for lag, and any persistent error is amplified the same way). The "
      "paper's noise is on the wheel speeds only; the pose is measured exactly. The posture "
      "mode therefore, when given the control period (`wmr_set_period`), derives the wheel "
      "speeds from successive poses (`wmr_wheel_speeds`: the inverse of (7) on the pose "
      "increment; exact in omega and low by (omega dt)^2/24 in v on a circular arc, record "
      "(P3) of docs/derivation.md) and does not use the noisy readings at all. With it the "
      "posture mode parks under every reading, in double and float: "
      f"{sum(mode_ok)} of {len(mode_ok)} runs within 2 cm / 2 deg at 60 s without "
      "divergence. This relies on the pose being measured much better than the wheel "
      "speeds; with a noisy pose the increment amplifies the pose noise by 1/dt.")
    w("")
    fp = summary["forward_parking"]
    pp = summary["parallel_parking"]
    w("**4. Posture stabilisation and the singularity of (62).** The paper claims exponential "
      "convergence for forward and parallel parking (Theorem 3). The law (62) divides by "
      "D = -k1 theta, which vanishes at the goal heading; what a run shows depends on how "
      "the controller treats small D, so three treatments side by side "
      f"({POSTURE_HORIZON:g} s, `make sim`; long horizons below):")
    w("")
    w("| scenario | treatment | final pos err | final theta err | worst status | "
      "samples with a status | diverged |")
    w("|---|---|---|---|---|---|---|")
    for name, row in (("forward_parking", fp), ("parallel_parking", pp)):
        for ctrl in ("exact_dmin", "exact_raw", "exact", "paper"):
            m = row[ctrl]
            div = _fmt(m["diverged"]) + (f" (t = {m['t_stop']:.3g} s)" if m["diverged"] else "")
            w(f"| {name} | {_ctrl_name(name, ctrl)} | {_fmt(m['final_position_error'])} | "
              f"{_fmt(m['final_theta_error'])} | {m['worst_status']} | "
              f"{100 * m['nonzero_status_fraction']:.0f} % | {div} |")
    w("")
    long_cases = (
            ("raw law, former guard, 300 s", "forward_parking",
             {"posture_mode": "raw", "speed_estimate": "measured", "d_min": 1e-6}),
            ("raw law, singularity test, 300 s", "forward_parking",
             {"posture_mode": "raw", "speed_estimate": "measured"}),
            ("raw law, singularity test, float, 300 s", "forward_parking",
             {"posture_mode": "raw", "speed_estimate": "measured", "precision": "float"}),
            ("posture mode, 300 s", "forward_parking", {}),
            ("posture mode, float, 600 s", "forward_parking", {"precision": "float",
                                                              "t_end": 600.0}),
            ("posture mode, float, 120 s, from (1.3, -2.1, 0.9 rad)", "forward_parking",
             {"precision": "float", "t_end": 120.0, "x0": (1.3, -2.1, 0.9, 0.0, 0.0)}),
            ("posture mode, goal (25, -30, 2.5 rad), float, 120 s", "forward_parking",
             {"precision": "float", "t_end": 120.0, "goal": (25.0, -30.0, 2.5),
              "x0": (21.0, -28.0, 0.3, 0.0, 0.0)}))
    longs = [(tag, m, meta, d) for (tag, _, _), (d, meta, m) in zip(long_cases, _extra_runs([
        (f"long_{i}", scenario(name, "exact", out_every=100, **{"t_end": 300.0, **over}))
        for i, (tag, name, over) in enumerate(long_cases)]))]
    w("Long horizons (forward parking unless a goal is given):")
    w("")
    w("| run | first within 1 cm | final pos err | final theta err | worst status | "
      "status counts 0/1/2/3/4/5 | parked samples | diverged |")
    w("|---|---|---|---|---|---|---|---|")
    for tag, m, meta, d in longs:
        ep = np.hypot(d["x_e"], d["y_e"])
        first = float(d["t"][np.argmax(ep <= 0.01)]) if (ep <= 0.01).any() else None
        div = _fmt(m["diverged"]) + (f" (t = {m['t_stop']:.3g} s)" if m["diverged"] else "")
        w(f"| {tag} | {_fmt(first)} | {_fmt(m['final_position_error'])} | "
          f"{_fmt(m['final_theta_error'])} | {m['worst_status']} | "
          f"{'/'.join(str(c) for c in meta['status_counts'][:6])} | "
          f"{100 * meta.get('parked_samples', 0) / max(meta['control_samples'], 1):.0f} % | {div} |")
    w("")
    w(f"* The `paper` variant (derivatives as printed below (58), with the reference set to "
      f"zero, and u2 = -k5 z3 - z2 + phi3dot as in (54) and (58): the printed (69) has "
      f"-phi3dot, a sign erratum, see docs/derivation.md) diverges in forward parking (position beyond 100 m at t = "
      f"{fp['paper']['t_stop']:.3g} s). Its printed phi2dot and phi3dot (below (58)) "
      "differentiate only through eta_e and z2; they drop the terms through "
      "D = -k1 theta (phi2 = -k3 eta / D), which grow like 1/D^2 as theta -> 0, so the "
      "cancellation that Theorem 3 relies on fails exactly where the loop is most sensitive.")
    w("* The `exact` law itself parks and holds. With the library's singularity test (refuse "
      "only where phi2 = -N/D is undefined or beyond WMR_PHI2_MAX, see generated_c/README.md) "
      "the raw law runs at WMR_OK all the way in: theta decays exponentially without "
      "crossing 0 (Theorem 3 record), phi2 stays bounded, and forward parking ends at "
      f"{_fmt(fp['exact_raw']['final_position_error'])} m after {POSTURE_HORIZON:g} s. Our "
      "earlier finding that it 'cannot hold the goal' was an artefact of our own absolute "
      "threshold abs(D) < 1e-6: with it (the former-guard rows) the controller returned "
      "WMR_E_SINGULAR with zero torque near the goal "
      f"({100 * fp['exact_dmin']['nonzero_status_fraction']:.0f} % of the samples), the robot "
      "coasted, and each return above the threshold kicked it (final error "
      f"{_fmt(fp['exact_dmin']['final_position_error'])} m). The paper's C2 (xi1(t) != 0) is "
      "met along the trajectories from rest; only the limit itself is singular.")
    from .pysim import header_constant as hc
    w("* What the raw law cannot do is stay at its limit in finite arithmetic: theta and eta "
      "keep shrinking until the quotients of phi2's derivatives overflow "
      "(WMR_E_NONFINITE_OUTPUT, zero torque; in double after about 90 s, when the robot is "
      "already at rest within 1e-80 m and stays there; in float after about 30 s, where the "
      "robot then drifts and is driven off, see the float 300 s row). With a goal away from "
      "the origin the float pose resolution (about 1e-7 m and 1e-7 rad) breaks the law's "
      "cancellation near the goal much earlier. The shipped posture mode "
      "(`wmr_posture_step`) therefore switches to a terminal mode within "
      f"{1000 * hc('WMR_PARK_DEFAULT_POS_IN'):g} mm / "
      f"{math.degrees(hc('WMR_PARK_DEFAULT_TH_IN')):g} deg of the goal with both wheels "
      f"below {hc('WMR_PARK_DEFAULT_W_IN'):g} rad/s, or, within the outer tolerances, as soon "
      f"as the law asks for abs(phi2) > {hc('WMR_PARK_DEFAULT_PHI2'):g} m; there a "
      "spring-damper on the wheels' rolling angles (tau = -k_p phi - k_d omega, record (P2)) "
      "pulls the longitudinal and heading errors to zero and brings the robot to rest. It "
      f"resumes the law only when pushed beyond {100 * hc('WMR_PARK_DEFAULT_POS_OUT'):g} cm / "
      f"{math.degrees(hc('WMR_PARK_DEFAULT_TH_OUT')):g} deg (hysteresis; all settable with "
      "`wmr_set_park`). Far from the goal, where the law would ask for abs(phi2) >= "
      f"{hc('WMR_PARK_DEFAULT_PHI2_TURN'):g} m (nearly aligned with the goal heading and "
      "offset sideways: an excursion of hundreds of metres), it first turns in place to "
      f"{math.degrees(hc('WMR_PARK_DEFAULT_TH_TURN')):g} deg off the goal heading (the same "
      "hold about the turned pose), once per approach. It parks at any goal pose "
      "(`wmr_set_goal`: the state is moved into the goal frame, under which the plant is "
      "invariant, record (P1)).")
    w(f"* Parallel parking with the paper's noise: the raw law diverges (wheel speeds beyond "
      f"1e4 rad/s at t = {pp['exact_raw']['t_stop']:.3g} s; `paper` at "
      f"{pp['paper']['t_stop']:.3g} s), see item 3; the posture mode parks "
      f"(final error {_fmt(pp['exact']['final_position_error'])} m).")
    w(f"* The Aicardi et al. regulator parks in both scenarios (settled within 2 cm at "
      f"{_fmt(fp['aicardi']['settling_time_2cm'])} s and {_fmt(pp['aicardi']['settling_time_2cm'])} s, "
      "with noise in parallel parking). With noise its heading is not regulated near the goal: "
      "the polar angles are ill-defined at e = 0, and the noisy wheel speeds make the robot "
      "turn on the spot within a few mm of the goal (hence its large theta RMSE).")
    w("")
    w("**5. Torques.** The paper shows no torques. From rest with a 1 m (tracking) or 7 m "
      "(forward parking) initial error, all controllers ask for tens to hundreds of N m in "
      "the first milliseconds (peak abs tau above), unrealistic for 5 cm wheels on a 4 kg "
      "robot; the harness has a `tau_max` saturation for studies of that, off in the "
      "reproduction runs.")
    w("")
    w("**6. Baseline comparison.** The paper compares with its reference [37] (a "
      "block-backstepping controller) which we did not implement; we use well-known laws "
      "instead. On the circle, Kanayama's controller converges more slowly (settles at "
      f"{_fmt(summary['circle']['kanayama']['settling_time_2cm'])} s against "
      f"{_fmt(summary['circle']['exact']['settling_time_2cm'])} s) but, tracking a feasible "
      "reference, reaches zero error "
      f"({_fmt(summary['circle']['kanayama']['final_position_error'])} m at the end).")
    w("")

    # ---------------------------------------------------------------- float check
    w("## Float controller in the loop")
    w("")
    w("The float build (`wmr_ctrl_*_f`, `wmr_posture_step_f`, inputs rounded to float, plant "
      "in double) against the double run of the same scenario: max deviation over the run, "
      "compared while both are at WMR_OK. Documented tolerance (checked in "
      "`tests/test_harness_float.py` on short runs): position 1e-4 m, heading 1e-4 rad. The "
      "parallel-parking start theta = 180 deg is a tie: (float)pi > pi, so the float build sees "
      "-pi in the goal frame and parks by turning the other way (a mirror image, equally "
      "parked); its deviation below is therefore large while both runs park.")
    w("")
    w("| scenario | controller | compared until (s) | max pos dev (m) | max theta dev (rad) | "
      "max tau dev (N m) | float run diverged |")
    w("|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        for ctrl, r in fcheck[name].items():
            w(f"| {name} | {ctrl} | {r['compared_until']:.4g} | {_fmt(r['position'])} | "
              f"{_fmt(r['theta'])} | {_fmt(r['tau'])} | {_fmt(r['float_metrics']['diverged'])} |")
    w("")
    w("The `paper` posture runs are unstable, so their float and double trajectories separate "
      "long before the singular zone; that is a property of the loop, not of the float code.")
    w("")

    # ---------------------------------------------------------------- cross-check
    w("## C closed loop vs independent Python closed loop")
    w("")
    w("`harness/pysim.py` re-implements the loop (RK4, zero-order hold, noise generator, "
      "status handling, baselines) in Python on the CasADi functions of the model. "
      "`tests/test_harness_crosscheck.py` (in `make test`) runs every scenario with the "
      "paper, exact and baseline controllers for 2 s in both and requires the same rows, "
      "times and statuses, states equal to 1e-9 and torques to 1e-9 (1 + |tau|) (double), "
      "and the same for a multirate, saturated, noisy run.")
    w("")

    # ---------------------------------------------------------------- figures
    w("## Figures")
    w("")
    figs = {"circle": "Figs. 3-4", "lemniscate": "Figs. 5-6", "forward_parking": "Figs. 7-8",
            "parallel_parking": "Figs. 9-10"}
    for name in SCENARIOS:
        w(f"### {name} (paper's {figs[name]})")
        w("")
        w(f"![{name} states](figures/{name}_states.png)")
        w("")
        w(f"![{name} velocities](figures/{name}_velocities.png)")
        w("")
    w("## Reproduce")
    w("")
    w("```sh")
    w("make sim        # build/sim/*.csv, summary.json, float_check.json")
    w("make figures    # docs/figures/*.png, this file")
    w("python -m harness run --scenario circle --controller exact t_end=20 dt=0.0005")
    w("python -m harness run --file my.scn --force   # run an invalid scenario, marked forced")
    w("```")
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text("\n".join(L) + "\n")
    print(f"wrote {DOC}")
