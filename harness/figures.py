"""``make figures``: docs/figures/*.png like the paper's Figures 3-10, and docs/results.md.

For each scenario, ``<scenario>_states.png`` (x-y path, x(t), y(t), x_e, y_e, theta_e; as
Figs. 3, 5, 7, 9) and ``<scenario>_velocities.png`` (v and omega of eq. (7); as Figs. 4, 6,
8, 10), each comparing paper, exact and the baseline, from the CSVs of ``make sim``.
"""
from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import csim, report  # noqa: E402
from .scenarios import BASELINE, SCENARIOS  # noqa: E402
from .sim import OUT, csv_path  # noqa: E402

FIG_DIR = csim.ROOT / "docs" / "figures"
STYLE = {"paper": dict(color="tab:red", lw=1.0), "exact": dict(color="tab:blue", lw=1.0),
         "kanayama": dict(color="tab:green", lw=1.0), "aicardi": dict(color="tab:green", lw=1.0)}
TITLE = {"circle": "Circle (74), Fig. 3/4", "lemniscate": "Lemniscate (75) with noise, Fig. 5/6",
         "forward_parking": "Forward parking from (-5, -5, 90 deg), Fig. 7/8",
         "parallel_parking": "Parallel parking from (0, -1, 180 deg) with noise, Fig. 9/10"}
PNG_META = {"Software": None}


def _label(ctrl, meta):
    lab = {"paper": "paper (printed derivatives)", "exact": "exact derivatives",
           "kanayama": "Kanayama et al. 1990", "aicardi": "Aicardi et al. 1995"}[ctrl]
    if ctrl == "exact" and meta.get("posture_mode") == "park":
        lab = "exact, posture mode (shipped)"
    if meta["diverged"]:
        lab += f" (diverged, t = {meta['t_stop']:.3g} s)"
    return lab


def _load(name, out):
    runs = {}
    for ctrl in ("paper", "exact", BASELINE[name]):
        p = csv_path(name, ctrl, out=out)
        meta = json.loads((p.parent / (p.name + ".meta.json")).read_text())
        runs[ctrl] = (csim.load_csv(p), meta)
    return runs


def _limits(runs, keys, ref=None, pad=0.1):
    vals = [np.asarray(d[k]) for d, m in runs.values() if not m["diverged"] for k in keys]
    if ref is not None:
        vals.append(np.asarray(ref))
    v = np.concatenate(vals)
    lo, hi = float(np.min(v)), float(np.max(v))
    span = max(hi - lo, 1e-3)
    return lo - pad * span, hi + pad * span


def states_figure(name, runs, path):
    """x-y path, x(t), y(t) and the three errors, all controllers."""
    fig, ax = plt.subplots(2, 3, figsize=(13, 7.5))
    first = next(iter(runs.values()))[0]
    tracking = name in ("circle", "lemniscate")
    if tracking:
        ax[0, 0].plot(first["x_r"], first["y_r"], "k--", lw=0.8, label="reference")
        ax[0, 1].plot(first["t"], first["x_r"], "k--", lw=0.8, label="reference")
        ax[0, 2].plot(first["t"], first["y_r"], "k--", lw=0.8, label="reference")
    else:
        ax[0, 0].plot([0], [0], "k*", ms=10, label="goal")
    for ctrl, (d, meta) in runs.items():
        st = STYLE[ctrl]
        lab = _label(ctrl, meta)
        ax[0, 0].plot(d["x0"], d["y0"], label=lab, **st)
        ax[0, 1].plot(d["t"], d["x0"], **st)
        ax[0, 2].plot(d["t"], d["y0"], **st)
        ax[1, 0].plot(d["t"], d["x_e"], **st)
        ax[1, 1].plot(d["t"], d["y_e"], **st)
        ax[1, 2].plot(d["t"], d["theta_e"], **st)
        ax[0, 0].plot(d["x0"][:1], d["y0"][:1], "ko", ms=4)
    ax[0, 0].set_xlim(*_limits(runs, ["x0"], first["x_r"] if tracking else [0.0]))
    ax[0, 0].set_ylim(*_limits(runs, ["y0"], first["y_r"] if tracking else [0.0]))
    ax[0, 1].set_ylim(*_limits(runs, ["x0"], first["x_r"] if tracking else [0.0]))
    ax[0, 2].set_ylim(*_limits(runs, ["y0"], first["y_r"] if tracking else [0.0]))
    for a, key in ((ax[1, 0], "x_e"), (ax[1, 1], "y_e")):
        a.set_ylim(*_limits(runs, [key]))
    if tracking:   # the steady state after the transient, where the residual oscillation lives
        for a, key in ((ax[1, 0], "x_e"), (ax[1, 1], "y_e"), (ax[1, 2], "theta_e")):
            ins = a.inset_axes([0.35, 0.12, 0.6, 0.4])
            for ctrl, (d, meta) in runs.items():
                sel = d["t"] >= 20.0
                ins.plot(d["t"][sel], d[key][sel], **{**STYLE[ctrl], "lw": 0.5})
            ins.set_title("t >= 20 s", fontsize=7)
            ins.tick_params(labelsize=6)
            ins.grid(True, lw=0.3)
    ax[0, 0].set_aspect("equal", adjustable="box")
    labels = [("x (m)", "y (m)", "(a) x-y path"), ("t (s)", "x (m)", "(b) x(t)"),
              ("t (s)", "y (m)", "(c) y(t)"), ("t (s)", "x_e (m)", "(d) x_e = x - x_r"),
              ("t (s)", "y_e (m)", "(e) y_e = y - y_r"),
              ("t (s)", "theta_e (rad)", "(f) theta_e (wrapped)")]
    for a, (xl, yl, tl) in zip(ax.ravel(), labels):
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.set_title(tl, fontsize=10)
        a.grid(True, lw=0.3)
    ax[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(TITLE[name] + " -- states and errors")
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata=PNG_META)
    plt.close(fig)


def velocities_figure(name, runs, path):
    """v(t) and omega(t) of eq. (7) from the true wheel speeds, all controllers."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    for ctrl, (d, meta) in runs.items():
        ax[0].plot(d["t"], d["v"], label=_label(ctrl, meta), **STYLE[ctrl])
        ax[1].plot(d["t"], d["omega"], **STYLE[ctrl])
    ax[0].set_ylim(*_limits(runs, ["v"]))
    ax[1].set_ylim(*_limits(runs, ["omega"]))
    for a, (yl, tl) in zip(ax, (("v (m/s)", "(a) linear velocity v"),
                                ("omega (rad/s)", "(b) angular velocity omega"))):
        a.set_xlabel("t (s)")
        a.set_ylabel(yl)
        a.set_title(tl, fontsize=10)
        a.grid(True, lw=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle(TITLE[name] + " -- velocities")
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata=PNG_META)
    plt.close(fig)


def main(out=OUT, fig_dir=FIG_DIR):
    """Draw every figure and write docs/results.md."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    if not summary_path.is_file():
        raise SystemExit(f"{summary_path} not found: run `make sim` first")
    import multiprocessing as mp
    import os
    # the figures (matplotlib) in a second process while this one writes the report (its
    # extra runs in C); in this process when only one CPU is available
    if len(os.sched_getaffinity(0)) > 1:
        proc = mp.get_context("fork").Process(target=_draw, args=(out, fig_dir))
        proc.start()
        report.write(out)
        proc.join()
        if proc.exitcode != 0:
            raise SystemExit(f"drawing the figures failed (exit status {proc.exitcode})")
    else:
        _draw(out, fig_dir)
        report.write(out)


def _draw(out, fig_dir):
    for name in SCENARIOS:
        runs = _load(name, out)
        states_figure(name, runs, fig_dir / f"{name}_states.png")
        velocities_figure(name, runs, fig_dir / f"{name}_velocities.png")
        print(f"wrote {fig_dir / (name + '_states.png')}, {name}_velocities.png", flush=True)
