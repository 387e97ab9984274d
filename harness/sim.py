"""``make sim``: every scenario x controller of Sec. 6 in C, metrics to build/sim/summary.json.

Runs, for each scenario of :data:`harness.scenarios.SCENARIOS`: ``paper``, ``exact`` (on the
posture scenarios: the shipped posture mode), for posture also the raw law with the
library's singularity test (``exact_raw``) and with the former |D| < 1e-6 threshold
(``exact_dmin``), and the scenario's baseline, in double; and the same without the baseline
with the float controller (for the float-vs-double check, ``build/sim/float_check.json``).
On the tracking scenarios also the ``robust`` extension (our design, not the paper's),
unlimited and with 1.5 N m per wheel (``robust_sat``), and the tracking mode at 0.5 N m
(``track``); on the posture scenarios the posture mode at 0.5 N m (``exact_lim``).  Every double run again on MuJoCo
(:data:`MUJOCO`: the paper robot of ``robots/``, floor friction 1; ``summary_mujoco.json``).
The tracking mode's target runs on MuJoCo (:mod:`harness.targets`, ``targets.json``).
Runs go two at a time (one per core); each writes
``build/sim/<scenario>_<controller>[_float|_mujoco].csv``.
"""
from __future__ import annotations

import json
import os
import pathlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import csim, metrics
from .scenarios import BASELINE, SCENARIOS, TAU_MAX_LIMITED, scenario

OUT = csim.ROOT / "build" / "sim"


#: torque limit per wheel of the limited ``robust`` run of ``make sim`` (N m)
TAU_MAX_SIM = TAU_MAX_LIMITED
#: the Table 1 robot's traction-limited torque under acceleration at floor friction 1 (N m),
#: the limit of the shipped modes' runs (``track``, ``exact_lim``)
TAU_MAX_TRACTION = 0.5


#: Posture variants of ``make sim`` beside the controllers: label -> (controller, overrides).
#: ``exact`` on a posture scenario is the shipped posture mode (wmr_posture_step, wheel
#: speeds from successive poses); ``exact_raw`` the law (62)/(69) alone with the library's
#: singularity test on the measured speeds; ``exact_dmin`` the same with the former
#: absolute threshold |D| < 1e-6 (emulated by the harness); ``exact_lim`` the posture mode
#: under the traction-limited torque (its planned approach), the heading wrapped.
POSTURE_VARIANTS = {
    "exact_lim": ("exact", {"tau_max": TAU_MAX_TRACTION, "heading_sensor": "wrapped"}),
    "exact_raw": ("exact", {"posture_mode": "raw", "speed_estimate": "measured"}),
    "exact_dmin": ("exact", {"posture_mode": "raw", "speed_estimate": "measured",
                             "d_min": 1e-6}),
}


#: Tracking runs of the extensions (our design, not the paper's): label -> (controller,
#: overrides); ``robust_sat`` with the per-wheel limit TAU_MAX_SIM; ``track`` the shipped
#: tracking mode under the traction-limited torque, the heading wrapped.
TRACKING_VARIANTS = {
    "robust": ("robust", {}),
    "robust_sat": ("robust", {"tau_max": TAU_MAX_SIM}),
    "track": ("track", {"tau_max": TAU_MAX_TRACTION, "heading_sensor": "wrapped"}),
}


def labels(name):
    """Run labels of scenario ``name`` in table order."""
    if scenario(name, "exact").task == "posture":
        extra = list(POSTURE_VARIANTS)
    else:
        extra = list(TRACKING_VARIANTS)
    return ["paper", "exact", *extra, BASELINE[name]]


def scenario_of(name, label, **kw):
    """The :class:`~harness.scenarios.Scenario` of one labelled run."""
    for table in (POSTURE_VARIANTS, TRACKING_VARIANTS):
        if label in table:
            ctrl, over = table[label]
            return scenario(name, ctrl, **{**over, **kw})
    return scenario(name, label, **kw)


#: the second plant of ``make sim``: the Table 1 robot on MuJoCo, floor friction 1
MUJOCO = {"plant": "mujoco", "mu": 1.0}


def run_list():
    """(scenario, label, precision) of every run of ``make sim`` (precision ``mujoco``: the
    double run on the second plant)."""
    runs = []
    for name in SCENARIOS:
        for lab in labels(name):
            runs.append((name, lab, "double"))
            runs.append((name, lab, "mujoco"))
        for lab in labels(name):
            if lab not in (BASELINE[name],):
                runs.append((name, lab, "float"))
    return runs


def csv_path(name, ctrl, precision="double", out=OUT):
    """Where the CSV of one run goes."""
    suffix = "" if precision == "double" else f"_{precision}"
    return pathlib.Path(out) / f"{name}_{ctrl}{suffix}.csv"


def float_deviation(dd, df):
    """Max |float run - double run| over the common rows (position m, heading rad, tau N m).

    Compared only up to the first time either run leaves WMR_OK (afterwards the
    singular-zone behaviour of the two differs by design) and only while neither diverged.
    """
    n = min(len(dd["t"]), len(df["t"]))
    ok = (dd["status_worst_win"][:n] == 0) & (df["status_worst_win"][:n] == 0)
    m = int(np.argmin(ok)) if not ok.all() else n
    if m == 0:
        return {"compared_until": 0.0, "position": None, "theta": None, "tau": None}
    pos = np.hypot(dd["x0"][:m] - df["x0"][:m], dd["y0"][:m] - df["y0"][:m]).max()
    th = np.abs(dd["theta"][:m] - df["theta"][:m]).max()
    tau = max(np.abs(dd["tau_r"][:m] - df["tau_r"][:m]).max(),
              np.abs(dd["tau_l"][:m] - df["tau_l"][:m]).max())
    return {"compared_until": float(dd["t"][m - 1]), "position": float(pos), "theta": float(th),
            "tau": float(tau)}


def main(out=OUT, jobs=None, horizon=None):
    """Run everything; write ``summary.json`` and ``float_check.json`` into ``out``.

    Parameters
    ----------
    out : path-like
    jobs : int, optional
        Parallel runs (default: number of CPUs, at most 4).
    horizon : float, optional
        Override every run's ``t_end`` (for quick checks).

    Returns
    -------
    dict
        The summary.
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exe = csim.build()
    runs = run_list()

    def one(item):
        name, ctrl, prec = item
        kw = {"t_end": horizon} if horizon else {}
        if prec == "mujoco":
            kw.update(MUJOCO)
        sc = scenario_of(name, ctrl, precision="float" if prec == "float" else "double", **kw)
        return item, csim.run(sc, csv_path(name, ctrl, prec, out), exe=exe)

    from . import targets, traction
    jobs = jobs or min(4, os.cpu_count() or 1)
    with ThreadPoolExecutor(max_workers=2) as side:
        # the traction table (MuJoCo) and the targets (C lanes) beside the runs
        trac = side.submit(traction.table)
        targ = side.submit(targets.run)
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            metas = dict(pool.map(one, runs))
        trac, targ = trac.result(), targ.result()
    loaded = {}

    def load(path):                     # each CSV parsed once
        if path not in loaded:
            loaded[path] = csim.load_csv(path)
        return loaded[path]
    summary, fcheck, smj = {}, {}, {}
    for (name, ctrl, prec), meta in metas.items():
        if prec == "float":
            continue
        data = load(meta["csv"])
        m = metrics.compute(data, meta)
        m.update(first_abs_tau=float(max(abs(data["tau_r"][0]), abs(data["tau_l"][0]))),
                 peak_slip=meta["peak_slip"], last_slip_t=meta["last_slip_t"],
                 slip_samples=meta["slip_samples"], peak_cone=meta["peak_cone"])
        (smj if prec == "mujoco" else summary).setdefault(name, {})[ctrl] = m
    for (name, ctrl, prec), meta in metas.items():
        if prec != "float":
            continue
        dd = load(metas[(name, ctrl, "double")]["csv"])
        df = load(meta["csv"])
        fcheck.setdefault(name, {})[ctrl] = {
            **float_deviation(dd, df),
            "float_metrics": metrics.compute(df, meta)}
    summary = {n: {c: summary[n][c] for c in labels(n)} for n in SCENARIOS}
    smj = {n: {c: smj[n][c] for c in labels(n)} for n in SCENARIOS}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n")
    (out / "summary_mujoco.json").write_text(json.dumps(smj, indent=2, sort_keys=False) + "\n")
    (out / "traction.json").write_text(json.dumps(trac, indent=2) + "\n")
    (out / "targets.json").write_text(json.dumps({"runs": targ}, indent=1) + "\n")
    (out / "float_check.json").write_text(json.dumps(fcheck, indent=2) + "\n")
    return summary


def print_table(summary):
    """A short plain-text table of the summary to stdout."""
    cols = ("rmse_x", "rmse_y", "rmse_theta", "final_position_error", "settling_time_2cm",
            "peak_abs_tau", "worst_status", "diverged")
    print(f"{'scenario':18s} {'controller':9s} " + " ".join(f"{c[:12]:>12s}" for c in cols))
    for name, row in summary.items():
        for ctrl, m in row.items():
            vals = []
            for c in cols:
                v = m[c]
                vals.append(f"{'-' if v is None else (v if isinstance(v, (bool, int)) else f'{v:.4g}')!s:>12s}")
            print(f"{name:18s} {ctrl:9s} " + " ".join(vals))
