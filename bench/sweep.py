"""Robustness sweeps with the C closed loop, two workers, a progress bar on stderr.

Posture map (``build/sweep/posture.json``, ``docs/figures/sweep_posture.png``)
    The C harness (``harness/csim.py``'s ``wmr_sim``, Table 1 parameters, Table 2 posture
    gains, no noise, RK4 1 ms) from a grid of starts: ``nxy`` x ``nxy`` positions x0, y0 in
    [-5, 5] m times ``nth`` headings theta_j = -pi + (j + 1/2) 2 pi / nth (in (-pi, pi],
    never 0, where D = -k1 theta(0) is singular), zero wheel speeds; for every variant of
    :data:`POSTURE_VARIANTS` (the shipped posture mode in double and float over 300 s, the
    raw law with the library's singularity test, the raw law with the former absolute
    threshold, the printed-derivative variant and the Aicardi baseline); and random starts
    and goal poses (:func:`random_starts_and_goals`) for the posture mode.  Outcome per run
    (:func:`classify`, rows every 0.1 s): **held**, **lost**, **not_reached**, **status**,
    **diverged**.
Model mismatch (``build/sweep/mismatch.json``, ``docs/figures/sweep_mismatch.png``)
    Circle tracking (74) of Sec. 6 (Table 2 tracking gains and start, one period
    125.7 s, no noise).  The plant keeps Table 1; the controller's (m, I, d, r, L) are the
    plant's times independent factors uniform in [1 - rel, 1 + rel] (``draws`` draws,
    seed ``seed``), for ``paper`` and ``exact``, without saturation and with
    |tau| <= ``tau_max`` per wheel.  The harness has one parameter vector for both, so
    this sweep uses the batch driver ``bench/c/sweep_mismatch.c`` (same loop, separate
    parameters; checked against the harness at zero mismatch by the tests).  Success:
    not diverged, no non-zero status, and final position error <= :data:`TRACK_TOL` m.
"""
from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from harness.batch import HOLD_TOL, POS_TOL, TH_TOL, TRACK_TOL

from . import common

OUTCOMES = ("held", "lost", "not_reached", "status", "diverged")
EVER_EVERY = 100               # CSV row every 100 steps (0.1 s) to see whether the goal was ever met
MISMATCH_PARAMS = ("m", "I", "d", "r", "L")

#: Posture variants of the sweep: label -> (controller, horizon [s], scenario overrides).
#: ``posture mode`` is what the library ships (wmr_posture_step with its defaults, wheel
#: speeds from successive poses); ``raw`` runs the law (62)/(69) alone; ``|D| < 1e-6``
#: adds the former absolute threshold (emulated by the harness) for comparison.
POSTURE_VARIANTS = {
    "exact, posture mode": ("exact", 300.0, {}),
    "exact, posture mode, float": ("exact", 300.0, {"precision": "float"}),
    "exact raw, singularity test": ("exact", 300.0, {"posture_mode": "raw",
                                                     "speed_estimate": "measured"}),
    "exact raw, singularity test, float": ("exact", 300.0, {"posture_mode": "raw",
                                                            "speed_estimate": "measured",
                                                            "precision": "float"}),
    "exact raw, |D| < 1e-6": ("exact", 30.0, {"posture_mode": "raw",
                                              "speed_estimate": "measured", "d_min": 1e-6}),
    "paper raw": ("paper", 30.0, {}),
    "aicardi": ("aicardi", 30.0, {}),
}
#: Variants of the random starts-and-goals study (the shipped mode only).
GOAL_VARIANTS = ("exact, posture mode", "exact, posture mode, float")


def posture_grid(nxy, nth):
    """The start grid: list of (x0, y0, theta)."""
    xs = np.linspace(-5.0, 5.0, nxy)
    ths = -math.pi + (np.arange(nth) + 0.5) * 2.0 * math.pi / nth
    return [(float(x), float(y), float(th)) for th in ths for y in xs for x in xs]


def random_starts_and_goals(n, seed):
    """``n`` (start, goal) pairs: goals uniform in [-20, 20]^2 x (-pi, pi], starts within
    +-5 m of their goal with any heading (never the goal's), wheels at rest; one generator
    for all pairs (:func:`studies.spec.goal_and_start`)."""
    from studies.spec import goal_and_start
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        g, st = goal_and_start(rng, 20.0, 5.0)
        out.append((st[:3], g))
    return out


def classify(rows, meta):
    """Outcome of one posture run from its 0.1 s rows and meta file.

    ``held``: the tolerance (1 cm / 1 deg) was met and, from then on, the position error
    never exceeded :data:`HOLD_TOL` and the run ended within the tolerance; ``lost``: met
    but not held; ``diverged``; ``status``: never met and a non-zero controller status;
    ``not_reached`` otherwise.
    """
    ep = np.array([math.hypot(r["x_e"], r["y_e"]) for r in rows])
    eth = np.array([abs(r["theta_e"]) for r in rows])
    inside = (ep <= POS_TOL) & (eth <= TH_TOL)
    ever = bool(inside.any())
    if meta["diverged"]:
        return "diverged", ever
    if ever:
        first = int(np.argmax(inside))
        held = ep[first:].max() <= HOLD_TOL and inside[-1]
        return ("held" if held else "lost"), ever
    return ("status" if meta["worst_status"] != 0 else "not_reached"), ever


def _rows(csv):
    with open(csv) as fh:
        header = fh.readline().strip().split(",")
        return [dict(zip(header, (float(v) for v in line.split(","))))
                for line in fh if line.strip()]


def _run_posture_cases(cases, jobs, label):
    """Run ``cases`` = [(key, Scenario)] through the C harness; returns {key: result}."""
    from harness import csim
    exe = csim.build()
    work = common.SWEEP_OUT / "posture_runs"
    work.mkdir(parents=True, exist_ok=True)
    bar = common.Progress(len(cases), label)
    lock = threading.Lock()

    def one(case):
        key, sc = case
        csv = work / f"case_{abs(hash(key))}.csv"
        scn = csim.write_scenario_file(sc, csv.with_suffix(".scn"), csv.name)
        res = subprocess.run([str(exe), scn.name], cwd=work, capture_output=True, text=True)
        if res.returncode not in (0, 3):
            raise common.BenchError(f"wmr_sim failed on {scn}: {res.stderr}")
        meta = json.loads(pathlib.Path(str(csv) + ".meta.json").read_text())
        rows = _rows(csv)
        for f in (csv, scn, pathlib.Path(str(csv) + ".meta.json")):
            f.unlink()
        outcome, ever = classify(rows, meta)
        final = rows[-1]
        with lock:
            bar.step()
        return key, {"outcome": outcome, "ever_reached": ever,
                     "worst_status": meta["worst_status"],
                     "status_counts": meta["status_counts"],
                     "turn_samples": meta.get("turn_samples", 0),
                     "final_position_error": math.hypot(final["x_e"], final["y_e"]),
                     "final_theta_error": abs(final["theta_e"]), "t_stop": meta["t_stop"]}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        results = dict(pool.map(one, cases))
    bar.close()
    return results


def _summarise(rows):
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    status = [sum(r["status_counts"][i] for r in rows) for i in range(len(rows[0]["status_counts"]))]
    return {"counts": counts, "held_rate": counts["held"] / len(rows),
            "ever_reached_rate": sum(r["ever_reached"] for r in rows) / len(rows),
            "runs_with_status": sum(r["worst_status"] != 0 for r in rows),
            "runs_with_turn": sum(r.get("turn_samples", 0) > 0 for r in rows),
            "status_samples": status,
            "outcome": [r["outcome"] for r in rows],
            "final_position_error": [r["final_position_error"] for r in rows],
            "worst_status": [r["worst_status"] for r in rows]}


def posture_map(nxy=13, nth=12, jobs=2, variants=None, p=None, k=None, horizon=None):
    """Run the posture grid through the C harness for each variant; returns the result dict.

    ``variants`` are labels of :data:`POSTURE_VARIANTS` (default all); ``p`` and ``k``
    override Table 1 and the Table 2 posture gains (validated by the caller); ``horizon``
    overrides every variant's horizon (for quick runs).
    """
    from harness.scenarios import scenario
    variants = list(POSTURE_VARIANTS) if variants is None else list(variants)
    starts = posture_grid(nxy, nth)
    over = {k_: v for k_, v in (("p", p), ("k", k)) if v is not None}
    cases = []
    for v in variants:
        ctrl, t_end, extra = POSTURE_VARIANTS[v]
        for i, (x, y, th) in enumerate(starts):
            cases.append(((v, i), scenario("forward_parking", ctrl, x0=(x, y, th, 0.0, 0.0),
                                           t_end=horizon or t_end, out_every=EVER_EVERY,
                                           **extra, **over)))
    results = _run_posture_cases(cases, jobs, "sweep posture")
    out = {"grid": {"nxy": nxy, "nth": nth, "n_starts": len(starts), "x_range": [-5, 5],
                    "theta": "-pi + (j + 1/2) 2 pi / nth", "pos_tol": POS_TOL,
                    "theta_tol_deg": 1.0, "hold_tol": HOLD_TOL},
           "starts": starts, "controllers": {}}
    for v in variants:
        r = _summarise([results[(v, i)] for i in range(len(starts))])
        r["t_end"] = horizon or POSTURE_VARIANTS[v][1]
        out["controllers"][v] = r
    return out


def posture_goals(n=500, seed=20261213, jobs=2, variants=GOAL_VARIANTS, p=None, k=None,
                  horizon=None):
    """Random starts and goal poses (:func:`random_starts_and_goals`) for the posture mode."""
    from harness.scenarios import scenario
    pairs = random_starts_and_goals(n, seed)
    over = {k_: v for k_, v in (("p", p), ("k", k)) if v is not None}
    cases = []
    for v in variants:
        ctrl, t_end, extra = POSTURE_VARIANTS[v]
        for i, ((x, y, th), g) in enumerate(pairs):
            cases.append(((v, i), scenario("forward_parking", ctrl, x0=(x, y, th, 0.0, 0.0),
                                           goal=g, t_end=horizon or t_end,
                                           out_every=EVER_EVERY, **extra, **over)))
    results = _run_posture_cases(cases, jobs, "sweep goals")
    out = {"setup": {"n": n, "seed": seed, "goals": "x_g, y_g in [-20, 20] m, theta_g in (-pi, pi]",
                     "starts": "within +-5 m of the goal, any heading, wheels at rest",
                     "pos_tol": POS_TOL, "theta_tol_deg": 1.0, "hold_tol": HOLD_TOL},
           "pairs": pairs, "controllers": {}}
    for v in variants:
        r = _summarise([results[(v, i)] for i in range(n)])
        r["t_end"] = horizon or POSTURE_VARIANTS[v][1]
        out["controllers"][v] = r
    return out


def _build_mismatch_driver(outdir=common.BUILD):
    outdir.mkdir(parents=True, exist_ok=True)
    exe = outdir / "sweep_mismatch"
    from harness.csim import CFLAGS
    common.run([common.cc(), *CFLAGS, f"-I{common.GENERATED}",
                f"-I{common.ROOT / 'harness' / 'c'}", "-o", exe,
                common.BENCH_C / "sweep_mismatch.c", *common.generated_sources("double"), "-lm"])
    return exe


def mismatch_cases(draws, rel, seed):
    """Controller parameter factors, one row of 5 per draw, in the order of p (r, L, m, I, d)."""
    rng = np.random.default_rng(seed)
    fac = rng.uniform(1.0 - rel, 1.0 + rel, size=(draws, 5))
    return fac


def run_batch(exe, lines, jobs=2, label="sweep"):
    """Feed case lines to ``jobs`` driver processes; returns the output lines in order."""
    chunks = [list(range(i, len(lines), jobs)) for i in range(jobs)]
    results = [None] * len(lines)
    bar = common.Progress(len(lines), label)
    lock = threading.Lock()
    errors = []

    def worker(idx):
        try:
            _worker(idx)
        except Exception as exc:       # re-raised in the calling thread below
            errors.append(exc)

    def _worker(idx):
        p = subprocess.Popen([str(exe)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        feeder = threading.Thread(target=lambda: (p.stdin.write("".join(lines[i] + "\n"
                                                                        for i in idx)),
                                                  p.stdin.close()))
        feeder.start()
        for i in idx:
            line = p.stdout.readline()
            if not line:
                break
            results[i] = line.split()
            with lock:
                bar.step()
        feeder.join()
        if p.wait() != 0:
            raise common.BenchError(f"{exe} failed: {p.stderr.read()}")
    threads = [threading.Thread(target=worker, args=(c,)) for c in chunks if c]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    bar.close()
    if errors:
        raise errors[0]
    if any(r is None for r in results):
        raise common.BenchError("the mismatch driver returned fewer results than cases")
    return results


VARIANT_CODE = {"paper": 0, "exact": 1, "robust": 2}


def case_line(variant, tau_max, sc, p_plant, p_ctrl):
    """One input line of ``sweep_mismatch`` (``robust``: plus its gains and bounds)."""
    vals = [VARIANT_CODE[variant], tau_max, sc.t_end, sc.dt, *sc.x0, *p_plant,
            *p_ctrl, *sc.k, *sc.rp]
    if variant == "robust":
        vals += [*sc.robust_g, *sc.chi_max, *sc.b_range]
    return " ".join(repr(float(v)) if not isinstance(v, int) else str(v) for v in vals)


def mismatch(draws=500, rel=0.2, seed=20240611, tau_max=1.5, jobs=2, t_end=None, p=None,
             k=None, controllers=("paper", "exact", "robust")):
    """Model-mismatch tracking sweep; returns the result dict.

    ``p`` (plant) and ``k`` (tracking gains) override Table 1 / Table 2.
    """
    from harness.scenarios import scenario
    exe = _build_mismatch_driver()
    over = {k_: v for k_, v in (("p", p), ("k", k)) if v is not None}
    sc = scenario("circle", "robust", noise_power=(0.0, 0.0), **over)
    if t_end:
        sc = sc.with_(t_end=t_end)
    fac = mismatch_cases(draws, rel, seed)
    p_plant = np.array(sc.p)
    configs = [(v, tm) for v in controllers for tm in (0.0, tau_max)]
    lines, keys = [], []
    for v, tm in configs:
        for i in range(draws):
            lines.append(case_line(v, tm, sc, p_plant, p_plant * fac[i]))
            keys.append((v, tm, i))
    rows = run_batch(exe, lines, jobs, "sweep mismatch")
    out = {"setup": {"scenario": "circle (74), Table 1 plant, Table 2 tracking gains, no noise",
                     "t_end": sc.t_end, "dt": sc.dt, "draws": draws, "rel": rel, "seed": seed,
                     "tau_max": tau_max, "params_perturbed": list(MISMATCH_PARAMS),
                     "success": f"not diverged, status always 0, final position error <= {TRACK_TOL} m"},
           "factors": fac.tolist(), "configs": {}}
    for v, tm in configs:
        sel = [rows[j] for j, k in enumerate(keys) if k[0] == v and k[1] == tm]
        div = np.array([int(r[0]) for r in sel], bool)
        worst = np.array([int(r[1]) for r in sel])
        rmse_pos = np.array([math.hypot(float(r[3]), float(r[4])) for r in sel])
        rmse_th = np.array([float(r[5]) for r in sel])
        final = np.array([float(r[6]) for r in sel])
        peak = np.array([float(r[7]) for r in sel])
        ok = (~div) & (worst == 0) & (final <= TRACK_TOL)
        fin = rmse_pos[~div]
        name = f"{v}_{'sat' if tm > 0 else 'nosat'}"
        sens = {}
        if (~div).sum() > 2:
            ef = final[~div]
            cols = {n: np.abs(fac[~div, j] - 1.0) for j, n in enumerate(("r", "L", "m", "I", "d"))}
            cols["b=r/(2L)"] = np.abs(fac[~div, 0] / fac[~div, 1] - 1.0)
            sens = {n: float(np.corrcoef(c, ef)[0, 1]) for n, c in cols.items()}
        out["configs"][name] = {
            "controller": v, "tau_max": tm, "success_rate": float(ok.mean()),
            "stable_rate": float(((~div) & (worst == 0)).mean()),
            "corr_final_error_vs_abs_param_error": sens,
            "diverged": int(div.sum()), "status_nonzero": int((worst != 0).sum()),
            "rmse_pos_percentiles": ({q: float(np.percentile(fin, q)) for q in (5, 25, 50, 75, 95)}
                                     if fin.size else None),
            "rmse_pos": rmse_pos.tolist(), "rmse_theta": rmse_th.tolist(),
            "final_position_error": final.tolist(), "peak_abs_tau": peak.tolist(),
            "success": ok.tolist()}
        if v == "robust":
            # the plant's b = r/(2L) relative to the controller's, against the projection
            # range [b_lo, b_hi] of b_hat (relative to the controller's b as well)
            rb = fac[:, 1] / fac[:, 0]
            out_b = (rb < sc.b_range[0]) | (rb > sc.b_range[1])
            out["configs"][name].update(
                b_range=list(sc.b_range), b_outside_range=int(out_b.sum()),
                failed_b_outside_range=int((~ok & out_b).sum()),
                failed_b_inside_range=int((~ok & ~out_b).sum()))
    return out


# ------------------------------------------------------------------ figures
def figure_posture(res, path):
    """Per variant: fraction of headings reaching and holding the target, per (x0, y0)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    nxy, nth = res["grid"]["nxy"], res["grid"]["nth"]
    ctrls = list(res["controllers"])
    fig, axes = plt.subplots(2, len(ctrls), figsize=(3.4 * len(ctrls), 7.0), squeeze=False)
    ext = (-5 - 5 / (nxy - 1), 5 + 5 / (nxy - 1)) * 2
    for j, c in enumerate(ctrls):
        r = res["controllers"][c]
        oc = np.array(r["outcome"]).reshape(nth, nxy, nxy)
        held = (oc == "held").mean(axis=0)
        bad = ((oc == "diverged") | (oc == "status") | (oc == "lost")).mean(axis=0)
        for i, (img, title, cmap) in enumerate(((held, "reached and held", "viridis"),
                                                (bad, "lost, diverged or status", "magma"))):
            ax = axes[i, j]
            im = ax.imshow(img, origin="lower", extent=ext, vmin=0, vmax=1, cmap=cmap)
            ax.set_title(f"{c}, {r['t_end']:g} s\n{title} ({100 * r['held_rate']:.1f} % held)"
                         if i == 0 else f"{c}\n{title}", fontsize=8)
            ax.set_xlabel("x0 [m]")
            ax.set_ylabel("y0 [m]")
            fig.colorbar(im, ax=ax, fraction=0.046)
    fig.suptitle(f"Posture stabilization from {res['grid']['n_starts']} starts: fraction of "
                 f"{nth} headings per (x0, y0) (C harness)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def figure_mismatch(res, path):
    """RMSE distributions (position) per configuration, and success rates."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(res["configs"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    data = [np.array(res["configs"][n]["rmse_pos"]) for n in names]
    data = [d[np.isfinite(d)] for d in data]
    axes[0].boxplot(data, tick_labels=names, showfliers=True)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("position RMSE [m] (diverged runs: up to the stop)")
    axes[0].set_title(f"circle tracking, controller params off by up to "
                      f"+-{100 * res['setup']['rel']:.0f} % ({res['setup']['draws']} draws)",
                      fontsize=9)
    rates = [100 * res["configs"][n]["success_rate"] for n in names]
    axes[1].bar(names, rates, color="tab:blue")
    axes[1].set_ylim(0, 105)
    axes[1].set_ylabel("success rate [%]")
    axes[1].set_title(f"success: no divergence, status 0, final error <= {TRACK_TOL} m\n"
                      f"sat = |tau| <= {res['setup']['tau_max']} N m per wheel", fontsize=9)
    for i, r in enumerate(rates):
        axes[1].text(i, r + 1, f"{r:.0f}", ha="center")
    for ax in axes:
        ax.tick_params(axis="x", labelrotation=25)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


#: mismatch bounds run after the main one (same draws and seed; JSON only, no figure)
REL_EXTRA = (0.3,)


def mismatch_summary(mm):
    """The compact form of a :func:`mismatch` result (setup and per-config rates)."""
    return {"setup": mm["setup"],
            "configs": {n: {k: v for k, v in r.items()
                            if k in ("controller", "tau_max", "success_rate", "stable_rate",
                                     "corr_final_error_vs_abs_param_error", "diverged",
                                     "status_nonzero", "rmse_pos_percentiles", "b_range",
                                     "b_outside_range", "failed_b_outside_range",
                                     "failed_b_inside_range")}
                        for n, r in mm["configs"].items()}}


def main(nxy=13, nth=12, draws=500, rel=0.2, seed=20240611, tau_max=1.5, jobs=2, p=None,
         k_posture=None, k_tracking=None, log=print, goal_draws=500, posture=None,
         rel_extra=REL_EXTRA):
    """Both sweeps, JSON and figures; returns the compact summary for bench.json.

    The mismatch sweep runs at ``rel`` (``build/sweep/mismatch.json`` and the figure) and
    again at every bound of ``rel_extra`` other than ``rel``
    (``build/sweep/mismatch_rel<bound>.json``).
    """
    common.SWEEP_OUT.mkdir(parents=True, exist_ok=True)
    common.FIGURES.mkdir(parents=True, exist_ok=True)
    if posture is not None:                 # a finished posture sweep, reused as it is
        post = json.loads(pathlib.Path(posture).read_text())
        goals = post["goals"]
    else:
        post = posture_map(nxy, nth, jobs, p=p, k=k_posture)
        goals = posture_goals(goal_draws, seed, jobs, p=p, k=k_posture)
        post["goals"] = goals
    (common.SWEEP_OUT / "posture.json").write_text(json.dumps(post) + "\n")
    figure_posture(post, common.FIGURES / "sweep_posture.png")
    mm = mismatch(draws, rel, seed, tau_max, jobs, p=p, k=k_tracking)
    (common.SWEEP_OUT / "mismatch.json").write_text(json.dumps(mm) + "\n")
    figure_mismatch(mm, common.FIGURES / "sweep_mismatch.png")
    keep = ("counts", "held_rate", "ever_reached_rate", "runs_with_status", "runs_with_turn",
            "status_samples",
            "t_end")
    summary = {"posture": {"grid": post["grid"],
                           "controllers": {c: {k: v for k, v in r.items() if k in keep}
                                           for c, r in post["controllers"].items()},
                           "goals": {"setup": goals["setup"], "pairs": goals["pairs"],
                                     "controllers": {c: {k: v for k, v in r.items()
                                                         if k in keep + ("outcome",)}
                                                     for c, r in goals["controllers"].items()}}},
               "mismatch": mismatch_summary(mm), "mismatch_extra": []}
    for rx in rel_extra:
        if rx == rel:
            continue
        mx = mismatch(draws, rx, seed, tau_max, jobs, p=p, k=k_tracking)
        (common.SWEEP_OUT / f"mismatch_rel{rx:g}.json").write_text(json.dumps(mx) + "\n")
        summary["mismatch_extra"].append(mismatch_summary(mx))
    for c, r in summary["posture"]["controllers"].items():
        log(f"sweep: posture {c:36s} held {100 * r['held_rate']:.1f} % "
            f"(ever {100 * r['ever_reached_rate']:.1f} %) {r['counts']}")
    for c, r in summary["posture"]["goals"]["controllers"].items():
        log(f"sweep: goals   {c:36s} held {100 * r['held_rate']:.1f} % "
            f"(ever {100 * r['ever_reached_rate']:.1f} %) {r['counts']}")
    for m in [summary["mismatch"], *summary["mismatch_extra"]]:
        for n, r in m["configs"].items():
            log(f"sweep: mismatch +-{100 * m['setup']['rel']:g} % {n:12s} success "
                f"{100 * r['success_rate']:.1f} % diverged {r['diverged']} "
                f"status {r['status_nonzero']}")
    return summary
