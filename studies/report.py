"""Figures and ``docs/studies.md`` from the study tables in ``build/studies/``.

For every shipped study name the most recent table is used (``<name>-<hash>.parquet``;
its provenance says which study, commit and generated C it comes from; the run record
``<name>-<hash>.run.json`` gives the wall time, engine, worker processes, peak memory and
the machine's load average).
"""
from __future__ import annotations

import json
import math
import pathlib

import numpy as np

from harness import csim
from harness.batch import HOLD_TOL, TRACK_TOL
from harness.scenarios import ROBUST_B_RANGE as B_RANGE

from . import engine, shipped, table

DOC = csim.ROOT / "docs" / "studies.md"
FIG = csim.ROOT / "docs" / "figures"


def _tables(out):
    """{study name: [(path, table, provenance), ...]}, oldest first: the datasets
    (``<name>-<key>/`` with ``_study.json``) and single-file tables of earlier layouts."""
    found = {}
    out = pathlib.Path(out)
    paths = [*out.glob("*.parquet"), *(d for d in out.glob("*/") if (d / "_study.json").is_file())]

    def stamp(p):
        return (p / "_study.json").stat().st_mtime if p.is_dir() else p.stat().st_mtime
    for p in sorted(paths, key=stamp):
        tab, prov = table.read(p)
        name = prov.get("study", {}).get("name")
        if name:
            found.setdefault(name, []).append((p, tab, prov))
    return found


def _cols(tab):
    return {n: tab.column(n).to_numpy(zero_copy_only=False) for n in tab.column_names}


def _held(c, s):
    """Held: within the tolerance at the last row, not
    diverged, and never farther than HOLD_TOL from the goal after the first reach."""
    after = np.nan_to_num(c["max_error_after_reach"][s].astype(float), nan=np.inf)
    return c["held_to_end"][s].astype(bool) & (after <= HOLD_TOL)


def _hold_stats(c, s):
    """(ever reached, held within HOLD_TOL, finite max errors after the first reach) of the
    rows ``s``."""
    after = c["max_error_after_reach"][s].astype(float)
    return c["ever_reached"][s].astype(bool), _held(c, s), after[np.isfinite(after)]


def _f(x, nd=3):
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}g}"


def _run_record(p):
    r = (p.parent / f"{p.name}.run.json") if p.is_dir() else p.with_suffix(".run.json")
    return json.loads(r.read_text()) if r.is_file() else None


POSTURE_TITLES = {"posture": "Posture: region of attraction",
                  "posture_hold": "Posture over minutes: parked and staying parked",
                  "posture_mujoco": "Posture on MuJoCo: the paper robot on a floor with "
                                    "friction 1 (contact, slip, load transfer)"}


def _posture(entries, lines, name="posture"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    horizons = sorted({float(prov["study"]["horizon"]) for _, _, prov in entries})
    lines += [f"## {POSTURE_TITLES[name]}", "",
              "forward_parking family: Table 1 plant, Table 2 posture gains, no noise, RK4 1 ms, "
              "controller every 1 ms (ZOH), "
              f"{' / '.join(f'{h:g}' for h in horizons)} s; goal the origin. Starts: x0, y0 on an "
              "nxy x nxy grid of [-5, 5] m, theta0 in 10 heading bands theta_j = -pi + (j + 1/2) "
              "2 pi / 10, zero wheel speeds. Variants: `park` the library's posture mode "
              "(`wmr_posture_step`, its defaults, wheel speeds from successive poses), `raw` the "
              "law (62)/(69) alone with the singularity test of the library, `float` the float "
              "build, `d_min=1e-6` the raw law behind an absolute threshold abs(D) < 1e-6 (zero "
              "torque, emulated by the harness: the safeguard of an earlier release). "
              "**held**: within 1 cm / 1 deg at the last row (10 ms grid) and "
              f"not diverged; **held, {100 * HOLD_TOL:g} cm**: held and never farther than "
              f"{100 * HOLD_TOL:g} cm from the goal after the first reach "
              "(`max_error_after_reach`); **lost**: reached, then not held within "
              f"{100 * HOLD_TOL:g} cm; **ever**: within the tolerance at some row; "
              "**status**: a non-zero "
              "controller status at some sample; **diverged**: stopped at a non-finite state, "
              "abs(x), abs(y) > 100 m or a wheel speed > 1e4 rad/s.", "",
              f"| variant | starts | horizon [s] | held % | held, {100 * HOLD_TOL:g} cm % | lost % | "
              "ever reached % | status != 0 % | diverged % | median reached-at [s] | "
              "max error after reach p99 [m] | median peak abs(tau) [N m] | table |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    figs = {}                 # variant -> (starts, figure): the largest study of each variant
    rates = {}                # variant -> (held 2 cm, ever reached, horizon) of its largest table
    for p, tab, prov in entries:
        c = _cols(tab)
        hz = float(prov["study"]["horizon"])
        for v in dict.fromkeys(c["variant"].tolist()):
            s = c["variant"] == v
            n = int(s.sum())
            ra = c["reached_at"][s].astype(float)
            ever, held2, fin = _hold_stats(c, s)
            lines.append(f"| {v} | {n} | {hz:g} | {100 * c['held_to_end'][s].mean():.1f} | "
                         f"{100 * held2.mean():.1f} | {100 * (ever & ~held2).mean():.1f} | "
                         f"{100 * ever.mean():.1f} | "
                         f"{100 * (c['worst_status'][s] != 0).mean():.1f} | "
                         f"{100 * c['diverged'][s].mean():.1f} | "
                         f"{_f(float(np.nanmedian(ra)) if np.isfinite(ra).any() else None)} | "
                         f"{_f(float(np.percentile(fin, 99)) if fin.size else None)} | "
                         f"{_f(float(np.median(c['peak_abs_tau'][s])))} | `{p.name}` |")
            if n <= figs.get(v, (0, None))[0]:
                continue
            samples = sum(c[f"status_count_{j}"][s].sum() for j in range(7))
            rates[v] = (100 * held2.mean(), 100 * ever.mean(), hz,
                        100 * (c["worst_status"][s] != 0).mean(),
                        100 * c["status_count_2"][s].sum() / max(samples, 1))
            g = prov["study"]["samples"]
            nxy, nth = g["nxy"], g["nth"]
            err = c["final_position_error"][s].reshape(nth, nxy, nxy)
            held = c["held_to_end"][s].reshape(nth, nxy, nxy)
            div = c["diverged"][s].reshape(nth, nxy, nxy)
            fig, axes = plt.subplots(2, 5, figsize=(16, 6.8), squeeze=False)
            ext = (-5, 5, -5, 5)
            for j in range(nth):
                ax = axes[j // 5, j % 5]
                img = np.log10(np.clip(err[j], 1e-6, 1e2))
                img = np.where(div[j], 2.0, img)
                im = ax.imshow(img, origin="lower", extent=ext, vmin=-6, vmax=2, cmap="viridis")
                th = math.degrees(-math.pi + (j + 0.5) * 2 * math.pi / nth)
                ax.set_title(f"theta0 = {th:.0f} deg: held {100 * held[j].mean():.0f} %", fontsize=9)
                ax.set_xlabel("x0 [m]", fontsize=8)
                ax.set_ylabel("y0 [m]", fontsize=8)
            fig.colorbar(im, ax=axes, fraction=0.02, label="log10 final position error [m] (diverged: 2)")
            fig.suptitle(f"{name}, {v}: {n} starts, {hz:g} s (batch driver)")
            fig_name = f"studies_{name}_{v.replace(':', '_').replace('=', '')}.png"
            fig.savefig(FIG / fig_name, dpi=70)
            plt.close(fig)
            figs[v] = (n, fig_name)
    lines.append("")
    lines += _posture_reading(rates)
    for v, (_, fig_name) in figs.items():
        lines += [f"![{name} {v}](figures/{fig_name})", ""]


def _posture_reading(rates):
    """Sentences comparing the variants present (held within HOLD_TOL, ever reached, runs
    with a non-zero status)."""
    out = []
    for v, (h, e, hz, _, _) in rates.items():
        if "d_min=" in v:
            out.append(f"Behind an absolute threshold (`{v}`) the raw law holds the goal from "
                       f"{h:.1f} % of the starts although it reaches it from {e:.1f} %: near the "
                       "goal abs(D) falls below the threshold, the torque is set to zero and the "
                       "robot coasts away; the threshold, not (62), loses the goal.")
    for mode in ("park", "raw"):
        d, f = rates.get(f"exact:{mode}"), rates.get(f"exact:{mode}:float")
        if d and f and d[2] == f[2]:
            out.append(f"`exact:{mode}` holds from {d[0]:.1f} % of the starts in double and "
                       f"{f[0]:.1f} % in float over {d[2]:g} s (a non-zero status in "
                       f"{d[3]:.1f} % / {f[3]:.1f} % of the runs).")
    f = rates.get("exact:raw:float")
    if f and f[3] > 0:
        out.append(f"The raw law in float answers WMR_E_SINGULAR in {f[4]:.1f} % of its samples "
                   f"over {f[2]:g} s: as theta and eta shrink near the goal, phi2 = -N/D of (62) "
                   "(D = -k1 theta) becomes undefined or exceeds WMR_PHI2_MAX in float "
                   "arithmetic; the torque is zero and the "
                   "robot, at rest at the goal, stays. The posture mode's terminal mode never "
                   "gets there.")
    return [" ".join(out), ""] if out else []


def _posture_goals(entries, lines):
    lines += ["## Posture: random goal poses", "",
              "forward_parking family (Table 1 plant, Table 2 posture gains, no noise), the "
              "library's posture mode at goal poses x_g, y_g uniform in [-20, 20] m, theta_g in "
              "[-pi, pi), from starts within +-5 m of the goal with any heading, wheels at rest; "
              "one pair per case from `default_rng([seed, case])`. **held**: within 1 cm / 1 deg "
              f"at some row, never farther than {100 * HOLD_TOL:g} cm from the goal after that "
              "(`max_error_after_reach`) and within the tolerance at the last row (10 ms rows).", "",
              "| variant | pairs | horizon [s] | held % | reached, then lost % | never reached % | "
              "diverged | turned in place | max error after reach p50 / max [m] | table |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for p, tab, prov in entries:
        c = _cols(tab)
        st = prov["study"]
        for v in dict.fromkeys(c["variant"].tolist()):
            s = c["variant"] == v
            ever, held, fin = _hold_stats(c, s)
            lines.append(f"| {v} | {int(s.sum())} | {st['horizon']:g} | {100 * held.mean():.1f} | "
                         f"{100 * (ever & ~held).mean():.1f} | {100 * (~ever).mean():.1f} | "
                         f"{int(c['diverged'][s].sum())} | {int((c['turn_samples'][s] > 0).sum())} | "
                         f"{_f(float(np.median(fin)) if fin.size else None)} / "
                         f"{_f(float(fin.max()) if fin.size else None)} | `{p.name}` |")
    lines.append("")


def _posture_limited(entries, lines):
    lines += ["## Posture under limits, on MuJoCo", "",
              "The library's posture mode (`wmr_posture_step`) on a context with a torque limit "
              "below what the floor passes: its planned approach (turn, drive, turn within the "
              "tracking mode's limits) tracked by `wmr_track_step`. The robot of `robots/` on "
              "MuJoCo, wheel speeds from encoders, the heading wrapped, goals x_g, y_g uniform in "
              "[-3, 3] m with any heading, starts within 2 m (a +-1.41 m box) with any heading, "
              "at rest. **held**: within 1 cm / 1 deg at some row, never farther than "
              f"{100 * HOLD_TOL:g} cm after that, within the tolerance at the last row; **by 90 "
              "s**: held and first within the tolerance by 90 s.", "",
              "| study | variant | floor mu | abs(tau) max [N m] | pairs | horizon [s] | held % | "
              "held, reached by 90 s % | diverged | reached at p50 / max [s] | max error after "
              "reach max [m] | table |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p, tab, prov in entries:
        c = _cols(tab)
        st = prov["study"]
        for v in dict.fromkeys(c["variant"].tolist()):
            s = c["variant"] == v
            ever, held, fin = _hold_stats(c, s)
            ra = c["reached_at"][s].astype(float)
            by90 = held & (np.nan_to_num(ra, nan=np.inf) <= 90.0)
            lines.append(f"| {st['name']} | {v} | {st['overrides'].get('mu', 1.0):g} | "
                         f"{st['overrides'].get('tau_max', 0.0):g} | {int(s.sum())} | "
                         f"{st['horizon']:g} | {100 * held.mean():.1f} | {100 * by90.mean():.1f} | "
                         f"{int(c['diverged'][s].sum())} | "
                         f"{_f(float(np.nanmedian(ra)) if np.isfinite(ra).any() else None)} / "
                         f"{_f(float(np.nanmax(ra)) if np.isfinite(ra).any() else None)} | "
                         f"{_f(float(fin.max()) if fin.size else None)} | `{p.name}` |")
    lines.append("")


def _reference(st):
    """The reference of a mismatch study, in the words of the table."""
    where = ", MuJoCo" if st["overrides"].get("plant") == "mujoco" else ""
    if st["overrides"].get("heading") == "tangent":
        return f"{st['scenario']}, tangent{where}"
    return st["scenario"] + where


def _mismatch(entries, lines):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    lines += ["## Model mismatch", "",
              "Table 1 plant, Table 2 tracking gains, Sec. 6 start. The controller's "
              "(r, L, m, I, d) are the plant's times independent factors uniform in "
              "[1 - rel, 1 + rel] (one draw per case from `default_rng([seed, draw])`), without "
              f"saturation and with abs(tau) <= {shipped.TAU_MAX_SAT} N m per wheel. References: "
              "`circle` (74) with theta_r = 5 t, no noise; `lemniscate` (75) with theta_r = 5 t "
              "and the paper's wheel-speed noise; `circle, tangent` the circle with its tangent "
              "as the heading reference (feasible) from theta(0) = pi/2 - 0.01, no noise. "
              f"**success**: not diverged, status always 0, final position error <= {TRACK_TOL} m; "
              "**<= 1 mm**: the same with final error <= 1 mm. b = r/(2L) of eq. (8) turns "
              "wheel speeds into the heading rate; b0 is the controller's, b the plant's. "
              "**failed, b outside**: failures whose plant b lies outside the robust variant's "
              f"projection range [{B_RANGE[0]:g}, {B_RANGE[1]:g}] x b0; **failed, b0 < b**: "
              "failures whose controller underestimates b.", "",
              "| reference | rel | variant | abs(tau) max | draws | horizon [s] | success % | "
              "<= 1 mm % | diverged | status != 0 | final error p50 / p95 [m] | "
              "corr(final error, abs(b0/b - 1)) | failed: b outside / b0 < b |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for p, tab, prov in entries:
        c = _cols(tab)
        st = prov["study"]
        rel = st["samples"]["rel"]
        for v in dict.fromkeys(c["variant"].tolist()):
            for tm in sorted(set(c["tau_max"].tolist())):
                s = (c["variant"] == v) & (c["tau_max"] == tm)
                div = c["diverged"][s]
                fin = c["final_position_error"][s]
                ok = (~div) & (c["worst_status"][s] == 0) & (fin <= TRACK_TOL)
                b0_b = c["factor_r"][s] / c["factor_L"][s]      # controller's b / plant's b
                b = np.abs(b0_b - 1.0)
                corr = float(np.corrcoef(b[~div], fin[~div])[0, 1]) if (~div).sum() > 2 else None
                fine = ok & (fin <= 1e-3)
                outside = (1.0 / b0_b < B_RANGE[0]) | (1.0 / b0_b > B_RANGE[1])
                lines.append(f"| {_reference(st)} | +-{100 * rel:.0f} % | {v} | {tm:g} | "
                             f"{int(s.sum())} | {st['horizon']:.4g} | {100 * ok.mean():.1f} | "
                             f"{100 * fine.mean():.1f} | {int(div.sum())} | "
                             f"{int((c['worst_status'][s] != 0).sum())} | "
                             f"{_f(float(np.median(fin)))} / {_f(float(np.percentile(fin, 95)))} | "
                             f"{_f(corr, 2)} | {int((~ok & outside).sum())} / "
                             f"{int((~ok & (b0_b < 1.0)).sum())} of {int((~ok).sum())} |")
                if v == "exact" and tm == 0 and (~div).any() and _reference(st) == "circle":
                    ax.hist(np.log10(np.clip(fin[~div], 1e-6, None)), bins=60, histtype="step",
                            label=f"+-{100 * rel:.0f} % ({int(s.sum())} draws)")
    ax.set_xlabel("log10 final position error [m] (exact, no saturation)")
    ax.set_ylabel("draws")
    ax.legend()
    fig.tight_layout()
    fig.savefig(FIG / "studies_mismatch.png", dpi=80)
    plt.close(fig)
    lines += ["", "![mismatch](figures/studies_mismatch.png)", ""]


def _levels(entries, lines, title, text, key, label):
    lines += [f"## {title}", "", text, "",
              f"| variant | {label} | cases | position RMSE mean / p95 [m] | diverged | status != 0 | "
              "median peak abs(tau) [N m] |", "|---|---|---|---|---|---|---|"]
    for p, tab, prov in entries[-1:]:
        c = _cols(tab)
        rp = np.hypot(c["rmse_x"], c["rmse_y"])
        for v in dict.fromkeys(c["variant"].tolist()):
            for lev in sorted(set(c["level"].tolist())):
                s = (c["variant"] == v) & (c["level"] == lev)
                val = c[key][s][0]
                lines.append(f"| {v} | {val:g} | {int(s.sum())} | {_f(float(rp[s].mean()))} / "
                             f"{_f(float(np.percentile(rp[s], 95)))} | {int(c['diverged'][s].sum())} | "
                             f"{int((c['worst_status'][s] != 0).sum())} | "
                             f"{_f(float(np.median(c['peak_abs_tau'][s])))} |")
    lines.append("")


def _runs(found, lines):
    lines += ["## Runs: time, throughput, memory", "",
              "Each row is one `python -m studies run` on this 2-core VM, shared with other jobs "
              "while it ran (load average at start and end given: a load of 2 means both cores "
              "busy with other work, so the study got a fraction of them). RK4 steps/s = "
              "simulated steps of the cases the run computed (a resumed run: the chunks it ran) / "
              "wall time of the engine. Peak RSS: resident "
              "memory high-water mark of the client process and of the largest worker.", "",
              "| table | cases | chunks run | engine | workers | wall [s] | RK4 steps/s | "
              "peak RSS client / worker [MB] | load avg start / end |",
              "|---|---|---|---|---|---|---|---|---|"]
    for name, entries in found.items():
        for p, tab, prov in entries:
            r = _run_record(p)
            if not r or not r.get("chunks_run"):
                continue
            # steps of the chunks this run computed (a resumed run: only those)
            steps = r.get("steps_run") or int(np.sum(tab.column("steps").to_numpy()))
            lines.append(f"| `{p.name}` | {r['cases']} | {r['chunks_run']} / {r['chunks']} | "
                         f"{r['engine']} | {r['worker_processes']} | {r['wall_s']:.0f} | "
                         f"{steps / r['wall_s']:.3g} | {r['client_peak_rss_mb']:.0f} / "
                         f"{r['worker_peak_rss_mb']:.0f} | {r['load_average_start'][0]:.1f} / "
                         f"{r['load_average_end'][0]:.1f} |")
    lines.append("")


def _posture_command(st, rows):
    """The command of a posture study (for run records that do not carry it)."""
    cases = 1_000_000 if 990_000 <= rows <= 1_010_000 else rows
    return (f"python -m studies run posture --cases {cases} --controllers "
            f"{','.join(st['controllers'])} --chunk {st['chunk']}")


def _scale(found, lines):
    """The largest posture run (a million cases): its cost, and 1e7 cases projected on N
    workers from the measured cost per case."""
    best = None
    for p, tab, prov in found.get("posture", []):
        r = _run_record(p)
        if r and r.get("chunks_run") == r.get("chunks") and tab.num_rows >= 500_000:
            if best is None or tab.num_rows > best[1].num_rows:
                best = (p, tab, prov, r)
    if best is None:
        return
    p, tab, prov, r = best
    st = prov["study"]
    threads = r.get("threads") or r["worker_processes"]
    cps = r["wall_s"] * threads / tab.num_rows               # thread-seconds per case
    size = sum(f.stat().st_size for f in p.glob("chunk-*.parquet")) if p.is_dir() else p.stat().st_size
    lines += ["## A million posture cases, and ten million projected", "",
              f"`{r.get('command') or _posture_command(st, tab.num_rows)}` on this 2-core VM "
              f"(LocalCluster, {r['worker_processes']} workers of one thread; run of {r.get('date', '?')}): "
              f"**{tab.num_rows} cases of {st['horizon']:g} s in {r['wall_s'] / 60:.1f} min** "
              f"({tab.num_rows / r['wall_s']:.0f} cases/s, "
              f"{(r.get('steps_run') or 0) / r['wall_s']:.3g} RK4 steps/s), "
              f"{r['chunks']} chunks, peak RSS **client {r['client_peak_rss_mb']:.0f} MB**, "
              f"worker {r['worker_peak_rss_mb']:.0f} MB, load average "
              f"{r['load_average_start'][0]:.1f} at the start and {r['load_average_end'][0]:.1f} "
              f"at the end; the dataset `{p.name}` is {size / 1e6:.0f} MB "
              f"({size / tab.num_rows:.0f} B per case) in {r['chunks']} files.", "",
              f"Cost per case measured: {cps * 1e3:.1f} ms of one thread. Ten million cases "
              f"(`--cases 10000000`, about {1e7 * size / tab.num_rows / 1e9:.1f} GB of dataset) "
              "projected from it, assuming threads as fast as these and chunks of 2000 (5000 "
              "tasks: the scheduler's cost per task, about a millisecond, is negligible):", "",
              "| cluster | threads | wall time for 1e7 cases |", "|---|---|---|"]
    for label, n in (("this VM", 2), ("4 workers x 8 threads", 32), ("16 x 8", 128),
                     ("64 x 8", 512)):
        t = 1e7 * cps / n
        lines.append(f"| {label} | {n} | {t / 3600:.1f} h |" if t >= 5400 else
                     f"| {label} | {n} | {t / 60:.0f} min |")
    lines.append("")


def main(out=None):
    out = pathlib.Path(out or engine.OUT)
    FIG.mkdir(parents=True, exist_ok=True)
    found = _tables(out)
    head = (csim.ROOT / "studies" / "studies_head.md").read_text().rstrip().split("\n")
    lines = head + [""]
    _runs(found, lines)
    _scale(found, lines)
    for name in POSTURE_TITLES:
        if name in found:
            _posture(sorted(found[name], key=lambda e: e[1].num_rows), lines, name)
    if "posture_goals" in found:
        _posture_goals(found["posture_goals"][-1:], lines)
    lim = [e for k in sorted(found) if k.startswith("posture_limited_") for e in found[k][-1:]]
    if lim:
        _posture_limited(lim, lines)
    mm = [e for k in sorted(found) if k.startswith("mismatch_") for e in found[k][-2:]]
    if mm:
        _mismatch(mm, lines)
    if "saturation" in found:
        _levels(found["saturation"], lines, "Torque saturation",
                "circle (74) from perturbed starts (+-0.2 m, +-0.3 rad around the Sec. 6 start), "
                "no noise, 20 s, abs(tau) <= tau_max per wheel (0 = none).", "tau_max", "tau_max [N m]")
    for key, ref in (("saturation_track_circle", "circle (74), heading 5 rad/s"),
                     ("saturation_track_lemniscate", "lemniscate (75), heading 5 rad/s")):
        if key in found:
            _levels(found[key], lines, f"The tracking mode under torque limits: {ref}",
                    "the derived plant, the tracking mode (`wmr_track_step`) with the limit on "
                    "its context, from perturbed starts (+-1 m, any heading around the Sec. 6 "
                    "start), the heading wrapped, no noise, 60 s.", "tau_max", "tau_max [N m]")
    if "noise" in found:
        _levels(found["noise"], lines, "Measurement noise",
                "lemniscate (75), Sec. 6 start, 20 s; band-limited white noise on both wheel-speed "
                "readings (new sample every 1 ms, power P per wheel), 20 seeds per level.",
                "noise_power_r", "P per wheel")
    DOC.write_text("\n".join(lines).rstrip() + "\n")
    return DOC
