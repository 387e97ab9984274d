"""Robustness sweeps with the C closed loop, two workers, a progress bar on stderr.

Posture map (``build/sweep/posture.json``, ``docs/figures/sweep_posture.png``)
    The C harness (``harness/csim.py``'s ``wmr_sim``, Table 1 parameters, Table 2 posture
    gains, no noise, RK4 1 ms, 30 s) from a grid of starts: ``nxy`` x ``nxy`` positions
    x0, y0 in [-5, 5] m times ``nth`` headings theta_j = -pi + (j + 1/2) 2 pi / nth (in
    (-pi, pi], never 0, where D = -k1 theta(0) is singular), zero wheel speeds; for
    ``paper``, ``exact`` and the ``aicardi`` baseline.  Outcome per start: **reached**
    (at t = 30 s the position error is <= 1 cm and the heading error <= 1 deg),
    **diverged** (the harness stopped at a non-finite or out-of-bound state), **status**
    (not reached and the controller returned a non-zero status at some sample, e.g.
    WMR_E_SINGULAR with zero torque), or **not reached** (finite, no status, outside the
    tolerance at 30 s).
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

from . import common

POS_TOL = 0.01                 # m
TH_TOL = math.radians(1.0)     # rad
TRACK_TOL = 0.05               # m, final position error of a successful tracking run
OUTCOMES = ("reached", "not_reached", "status", "diverged")
EVER_EVERY = 100               # CSV row every 100 steps (0.1 s) to see whether the goal was ever met
MISMATCH_PARAMS = ("m", "I", "d", "r", "L")


def posture_grid(nxy, nth):
    """The start grid: list of (x0, y0, theta)."""
    xs = np.linspace(-5.0, 5.0, nxy)
    ths = -math.pi + (np.arange(nth) + 0.5) * 2.0 * math.pi / nth
    return [(float(x), float(y), float(th)) for th in ths for y in xs for x in xs]


def _classify(final, meta):
    if meta["diverged"]:
        return "diverged"
    ep = math.hypot(final["x_e"], final["y_e"])
    if ep <= POS_TOL and abs(final["theta_e"]) <= TH_TOL:
        return "reached"
    return "status" if meta["worst_status"] != 0 else "not_reached"


def _last_row(csv):
    return _rows(csv)[-1]


def _rows(csv):
    with open(csv) as fh:
        header = fh.readline().strip().split(",")
        return [dict(zip(header, (float(v) for v in line.split(","))))
                for line in fh if line.strip()]


def _ever_reached(rows):
    """Whether the tolerance was met at some sampled time (not necessarily kept)."""
    return any(math.hypot(r["x_e"], r["y_e"]) <= POS_TOL and abs(r["theta_e"]) <= TH_TOL
               for r in rows)


def posture_map(nxy=13, nth=12, jobs=2, t_end=30.0, controllers=("paper", "exact", "aicardi"),
                p=None, k=None):
    """Run the posture grid through the C harness; returns the result dict.

    ``p`` and ``k`` override Table 1 and the Table 2 posture gains (validated by the caller).
    """
    from harness import csim
    from harness.scenarios import scenario
    exe = csim.build()
    starts = posture_grid(nxy, nth)
    work = common.SWEEP_OUT / "posture_runs"
    work.mkdir(parents=True, exist_ok=True)
    items = [(c, i) for c in controllers for i in range(len(starts))]
    bar = common.Progress(len(items), "sweep posture")
    lock = threading.Lock()

    def one(item):
        ctrl, i = item
        x, y, th = starts[i]
        over = {k_: v for k_, v in (("p", p), ("k", k)) if v is not None}
        sc = scenario("forward_parking", ctrl, x0=(x, y, th, 0.0, 0.0), t_end=t_end,
                      out_every=EVER_EVERY, **over)
        csv = work / f"{ctrl}_{i}.csv"
        scn = csim.write_scenario_file(sc, csv.with_suffix(".scn"), csv.name)
        res = subprocess.run([str(exe), scn.name], cwd=work, capture_output=True, text=True)
        if res.returncode not in (0, 3):
            raise common.BenchError(f"wmr_sim failed on {scn}: {res.stderr}")
        meta = json.loads(pathlib.Path(str(csv) + ".meta.json").read_text())
        rows = _rows(csv)
        final = rows[-1]
        for f in (csv, scn, pathlib.Path(str(csv) + ".meta.json")):
            f.unlink()
        with lock:
            bar.step()
        return item, {"outcome": _classify(final, meta), "worst_status": meta["worst_status"],
                      "ever_reached": _ever_reached(rows),
                      "final_position_error": math.hypot(final["x_e"], final["y_e"]),
                      "final_theta_error": abs(final["theta_e"]), "t_stop": meta["t_stop"]}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        results = dict(pool.map(one, items))
    bar.close()
    out = {"grid": {"nxy": nxy, "nth": nth, "n_starts": len(starts), "x_range": [-5, 5],
                    "theta": "-pi + (j + 1/2) 2 pi / nth", "t_end": t_end,
                    "pos_tol": POS_TOL, "theta_tol_deg": 1.0},
           "starts": starts, "controllers": {}}
    for c in controllers:
        rows = [results[(c, i)] for i in range(len(starts))]
        counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
        out["controllers"][c] = {
            "counts": counts, "success_rate": counts["reached"] / len(rows),
            "reached_with_status": sum(r["outcome"] == "reached" and r["worst_status"] != 0
                                       for r in rows),
            "ever_reached_rate": sum(r["ever_reached"] for r in rows) / len(rows),
            "outcome": [r["outcome"] for r in rows],
            "final_position_error": [r["final_position_error"] for r in rows],
            "worst_status": [r["worst_status"] for r in rows]}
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


def case_line(variant, tau_max, sc, p_plant, p_ctrl):
    """One input line of ``sweep_mismatch``."""
    vals = [1 if variant == "exact" else 0, tau_max, sc.t_end, sc.dt, *sc.x0, *p_plant,
            *p_ctrl, *sc.k, *sc.rp]
    return " ".join(repr(float(v)) if not isinstance(v, int) else str(v) for v in vals)


def mismatch(draws=500, rel=0.2, seed=20240611, tau_max=1.5, jobs=2, t_end=None, p=None,
             k=None):
    """Model-mismatch tracking sweep; returns the result dict.

    ``p`` (plant) and ``k`` (tracking gains) override Table 1 / Table 2.
    """
    from harness.scenarios import scenario
    exe = _build_mismatch_driver()
    over = {k_: v for k_, v in (("p", p), ("k", k)) if v is not None}
    sc = scenario("circle", "exact", noise_power=(0.0, 0.0), **over)
    if t_end:
        sc = sc.with_(t_end=t_end)
    fac = mismatch_cases(draws, rel, seed)
    p_plant = np.array(sc.p)
    configs = [(v, tm) for v in ("paper", "exact") for tm in (0.0, tau_max)]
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
    return out


# ------------------------------------------------------------------ figures
def figure_posture(res, path):
    """Per controller: fraction of headings reaching the target, per (x0, y0)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    nxy, nth = res["grid"]["nxy"], res["grid"]["nth"]
    ctrls = list(res["controllers"])
    fig, axes = plt.subplots(2, len(ctrls), figsize=(4.2 * len(ctrls), 7.6), squeeze=False)
    ext = (-5 - 5 / (nxy - 1), 5 + 5 / (nxy - 1)) * 2
    for j, c in enumerate(ctrls):
        oc = np.array(res["controllers"][c]["outcome"]).reshape(nth, nxy, nxy)
        reached = (oc == "reached").mean(axis=0)
        bad = ((oc == "diverged") | (oc == "status")).mean(axis=0)
        for i, (img, title, cmap) in enumerate(((reached, "reached 1 cm / 1 deg", "viridis"),
                                                (bad, "diverged or status code", "magma"))):
            ax = axes[i, j]
            im = ax.imshow(img, origin="lower", extent=ext, vmin=0, vmax=1, cmap=cmap)
            ax.set_title(f"{c}: {title}\n(fraction of {nth} headings; total "
                         f"{100 * res['controllers'][c]['success_rate']:.0f} % reached)"
                         if i == 0 else f"{c}: {title}", fontsize=9)
            ax.set_xlabel("x0 [m]")
            ax.set_ylabel("y0 [m]")
            fig.colorbar(im, ax=ax, fraction=0.046)
    fig.suptitle(f"Posture stabilization from {res['grid']['n_starts']} starts, 30 s (C harness)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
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
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(nxy=13, nth=12, draws=500, rel=0.2, seed=20240611, tau_max=1.5, jobs=2, p=None,
         k_posture=None, k_tracking=None, log=print):
    """Both sweeps, JSON and figures; returns the compact summary for bench.json."""
    common.SWEEP_OUT.mkdir(parents=True, exist_ok=True)
    common.FIGURES.mkdir(parents=True, exist_ok=True)
    post = posture_map(nxy, nth, jobs, p=p, k=k_posture)
    (common.SWEEP_OUT / "posture.json").write_text(json.dumps(post) + "\n")
    figure_posture(post, common.FIGURES / "sweep_posture.png")
    mm = mismatch(draws, rel, seed, tau_max, jobs, p=p, k=k_tracking)
    (common.SWEEP_OUT / "mismatch.json").write_text(json.dumps(mm) + "\n")
    figure_mismatch(mm, common.FIGURES / "sweep_mismatch.png")
    summary = {"posture": {"grid": post["grid"],
                           "controllers": {c: {k: v for k, v in r.items()
                                               if k in ("counts", "success_rate",
                                                        "reached_with_status",
                                                        "ever_reached_rate")}
                                           for c, r in post["controllers"].items()}},
               "mismatch": {"setup": mm["setup"],
                            "configs": {n: {k: v for k, v in r.items()
                                            if k in ("controller", "tau_max", "success_rate",
                                                     "stable_rate",
                                                     "corr_final_error_vs_abs_param_error",
                                                     "diverged", "status_nonzero",
                                                     "rmse_pos_percentiles")}
                                        for n, r in mm["configs"].items()}}}
    for c, r in summary["posture"]["controllers"].items():
        log(f"sweep: posture {c:8s} reached {100 * r['success_rate']:.1f} % "
            f"(ever {100 * r['ever_reached_rate']:.1f} %) {r['counts']}")
    for n, r in summary["mismatch"]["configs"].items():
        log(f"sweep: mismatch {n:12s} success {100 * r['success_rate']:.1f} % "
            f"diverged {r['diverged']} status {r['status_nonzero']}")
    return summary
