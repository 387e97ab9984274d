"""``docs/benchmarks.md`` from ``bench.json`` (deterministic structure; the numbers vary)."""
from __future__ import annotations

from . import common

NS_TARGET = 100.0     # ns/call, exact controller, double, host
PY_RATIO_TARGET = 1000.0
STEP_RATIO_TARGET = 1.0   # wmr_ctrl_exact_step (double, diag NULL) / direct CasADi construction
TRACK_RATIO_TARGET = 2.0  # wmr_track_step (double, limited context) / wmr_ctrl_exact_step
STEP_NS_TARGET = 45.0     # ns/call, wmr_ctrl_exact_step, double, diag NULL
PAPER_STEP_NS_TARGET = 25.0  # ns/call, wmr_ctrl_paper_step, double, diag NULL


def _f(v, fmt="{:.1f}"):
    return "-" if v is None else fmt.format(v)


def _met(ok):
    return "**met**" if ok else "**not met**"


def _controller(c):
    im = c["impls"]
    lines = ["## Controller cost per call on the host", "",
             f"Median of {c['reps']} runs of {c['calls_per_rep']} calls each (ns/call, "
             "`CLOCK_MONOTONIC`), and instructions per call under `valgrind --tool=callgrind` "
             "(Ir of 3n calls minus Ir of n calls, divided by 2n, minus the empty driver loop: "
             f"{_f(c['loop_overhead_ir'])} Ir, {_f(c['loop_overhead_ns'], '{:.2f}')} ns, not "
             "subtracted from the ns column). Inputs cycle over 64 valid points of "
             "`codegen.sampling` (|D| >= 0.05); the result goes to a volatile sink.", "",
             f"Compiler: `{c['compiler']}`; flags of every implementation and of the driver: "
             f"`{c['cflags']}` (portable, no `-march=native`).", "",
             "* **generated**: the committed `generated_c/` entry points (input finiteness and "
             "parameter checks, D guard, output check, diagnostics);",
             "* **(a) SymPy**: `sympy.cse` + `C99CodePrinter` of the same derived expressions "
             "(`derive.model.build_model()`), generated at bench time into `build/bench/` "
             "(tau and diag, no checks);",
             "* **(b) hand**: `bench/c/ref_hand.c`, the printed closed forms (57)/(58) typed by "
             "hand (paper variant only, tau only, no checks).", "",
             "Ratios are generated / reference (> 1: the generated code is slower). The machine "
             "is a shared 2-CPU VM: wall-clock medians of the same build vary by up to 2x "
             "between runs when other jobs run (the repetitions are interleaved across the "
             "implementations so that the ratios stay comparable); the callgrind counts are "
             "exactly repeatable and are the stable measure.", "",
             "| controller | precision | generated ns | (a) ns | (b) ns | generated Ir | (a) Ir "
             "| (b) Ir | ns ratio vs (a) | ns ratio vs (b) | Ir ratio vs (a) | Ir ratio vs (b) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for var in ("paper", "exact"):
        for prec, suf in (("double", ""), ("float", "_f")):
            g, a = im[f"gen_{var}{suf}"], im[f"sym_{var}{suf}"]
            b = im.get(f"hand_{var}{suf}")
            gi, ai, bi = g.get("ir_per_call"), a.get("ir_per_call"), (b or {}).get("ir_per_call")
            lines.append(
                f"| {var} | {prec} | {_f(g['ns_median'])} | {_f(a['ns_median'])} | "
                f"{_f(b['ns_median']) if b else '-'} | {_f(gi, '{:.0f}')} | {_f(ai, '{:.0f}')} | "
                f"{_f(bi, '{:.0f}')} | {g['ns_median'] / a['ns_median']:.2f} | "
                f"{(g['ns_median'] / b['ns_median']) if b else float('nan'):.2f} | "
                f"{_f(gi / ai if gi and ai else None, '{:.2f}')} | "
                f"{_f(gi / bi if gi and bi else None, '{:.2f}')} |".replace("| nan |", "| - |"))
    ko = c.get("kernels_only")
    if ko:
        parts = []
        for v in ("paper", "exact"):
            g = im[f"gen_{v}"].get("ir_per_call")
            k = ko[v]["ir_per_call"]
            a = im[f"sym_{v}"].get("ir_per_call")
            s = im.get(f"gen_{v}_step", {}).get("ir_per_call")
            parts.append(f"`{v}`: the kernels of a step without diagnostics (the sines and "
                         f"cosines of theta, theta_r; the guard: D, N; the law) {k:.0f} Ir; "
                         f"the step {_f(s, '{:.0f}')} Ir (kernels + context word, theta_r "
                         f"wrap, singularity test, output check, copies; x and ref tested only "
                         f"after a failure); the pure function with diagnostics "
                         f"{g:.0f} Ir; the kernels alone are {k / a:.2f} x reference (a)")
        lines += ["", "Where the generated double build spends its instructions (callgrind, "
                  "kernels exposed with `-Dstatic=` in a separate driver build): "
                  + "; ".join(parts) + "."]
    lines += ["", "### CasADi instruction counts and operation histograms", "",
              "Of the SX function each generated C file is made from (after CasADi's cse; "
              "`input`/`output`/`const` are data moves).", "",
              "| function | SX instructions | arithmetic ops | histogram |", "|---|---|---|---|"]
    for name, s in c["casadi"].items():
        hist = ", ".join(f"{k} {v}" for k, v in s["histogram"].items())
        lines.append(f"| `{name}` | {s['n_instructions']} | {s['arithmetic_ops']} | {hist} |")
    lines += ["", "SymPy cse temporaries of reference (a): " + ", ".join(
        f"`{k}` {v['cse_temporaries']}" for k, v in c["refgen"].items()) + ".", ""]
    return lines


def _steps(c):
    """The step functions against reference (c), the direct CasADi construction."""
    im = c["impls"]
    if "gen_exact_step" not in im:
        return []
    rows = [("`wmr_ctrl_exact_step`, diag NULL", "gen_exact_step", "direct_exact"),
            ("`wmr_ctrl_exact_step`, diag", "gen_exact_step_diag", "direct_exact"),
            ("`wmr_ctrl_paper_step`, diag NULL", "gen_paper_step", "direct_paper"),
            ("`wmr_ctrl_exact_step_f`, diag NULL", "gen_exact_step_f", None),
            ("`wmr_ctrl_paper_step_f`, diag NULL", "gen_paper_step_f", None),
            ("`wmr_ctrl_exact` (pure function, diag)", "gen_exact", "direct_exact")]
    lines = ["## Step functions and the direct CasADi construction", "",
             "The step functions on a context made once per input row by `wmr_init` (the "
             "context's check word, theta_r wrap, singularity test, output check, x and ref "
             "tested after a failed evaluation in the double build with diag NULL and first "
             "otherwise; the law of the lean graph `codegen/lean.py`; "
             "in the double build the sines and cosines of `codegen/c/sincos.c.in`). Reference "
             "**(c) direct**: `bench/direct.py`, the same law built by hand straight in CasADi "
             "SX (virtual-control derivatives by `jtimes`, outputs tau and D, no checks, no "
             "SymPy; the C library's `sin`/`cos`) and emitted by CasADi's plain code generator, "
             "built with the same compiler and flags and timed in the same interleaved run.", "",
             "| call | ns/call (median) | ns/call (min) | Ir/call | (c) ns (median) | (c) Ir | "
             "ratio ns (median) | ratio Ir |", "|---|---|---|---|---|---|---|---|"]
    for label, g, r in rows:
        gi = im[g]
        ri = im.get(r) if r else None
        lines.append(
            f"| {label} | {gi['ns_median']:.1f} | {gi['ns_min']:.1f} | "
            f"{_f(gi.get('ir_per_call'), '{:.0f}')} | "
            f"{_f(ri['ns_median']) if ri else '-'} | "
            f"{_f(ri.get('ir_per_call'), '{:.0f}') if ri else '-'} | "
            f"{(gi['ns_median'] / ri['ns_median']) if ri else float('nan'):.2f} | "
            f"{_f(gi['ir_per_call'] / ri['ir_per_call'] if ri and gi.get('ir_per_call') and ri.get('ir_per_call') else None, '{:.2f}')} |".replace("| nan |", "| - |"))
    d = c.get("direct")
    if d:
        lines += ["", "SX instructions of reference (c): " + ", ".join(
            f"`{k}` {v['n_instructions']}" for k, v in d.items()) + "."]
    lines.append("")
    return lines


def _cycles(cy, m):
    lines = ["## Cycles on a real Cortex-M4F (estimate)", "",
             f"`{cy['tool']}` on the assembly of the float step (`arm-none-eabi-gcc -S`, flags of "
             "`make mcu`; the functions the step links, their `bl` calls to newlib removed): "
             "cycles of one pass and the model's cycles per instruction (CPI). Cycles per call = "
             "CPI x the instructions per call counted on QEMU (step and newlib's `sinf`/`cosf`, "
             "whose instructions per call were measured alone on QEMU: "
             + ", ".join(f"`{k}` {v:.0f}" for k, v in cy["libm_instructions_per_call"].items())
             + "; the CPI of the controller code is applied to them too, and no flash wait "
             "states are assumed). Microseconds at "
             f"{cy['f_cpu_hz'] / 1e6:.0f} MHz (STM32F4 class) and the share of a "
             f"{cy['period_s'] * 1e3:.0f} ms control period.", "",
             "| step (float, diag NULL) | QEMU instructions/call | of which libm | llvm-mca "
             "instructions/pass | llvm-mca cycles/pass | CPI | est. cycles/call | us/call | "
             "share of 1 ms |", "|---|---|---|---|---|---|---|---|---|"]
    for n, f in cy["steps"].items():
        lines.append(f"| `{n}` | {f['qemu_instructions_per_call']:.0f} | "
                     f"{f['qemu_libm_instructions']:.0f} ({', '.join(f'{k} x{v}' for k, v in f['libm_calls'].items())}) | "
                     f"{f['mca_instructions_per_pass']:.0f} | {f['mca_cycles_per_pass']:.0f} | "
                     f"{f['mca_cpi']:.2f} | {f['cycles_per_call']:.0f} | "
                     f"{f['us_at_f_cpu']:.2f} | {100 * f['share_of_period']:.2f} % |")
    lines += ["", "The model is path-insensitive (every instruction of the step once, error "
              "branches included, the finiteness loops once), which is why its instruction count "
              "differs from QEMU's; the estimate uses QEMU's count of what actually executes.", ""]
    return lines


#: The step function each PIL scenario calls on the target (harness/c/pil_ctrl.c).
PIL_STEP = {"circle": "wmr_ctrl_exact_step_f", "forward_parking": "wmr_posture_step_f"}


def _pil(p, cy=None):
    lines = ["## Processor-in-the-loop (`make pil`)", "",
             "The float step functions on QEMU `mps2-an386` (firmware `harness/c/pil_fw.c`, "
             "UART0), in closed loop with the host plant (RK4 of the closed loop, `wmr_loop_rk4`, 1 ms, "
             "zero-order hold), against the same controller code compiled for the host "
             f"(float). Tolerance on the position deviation: {p['tol_m']:g} m. QEMU runs with "
             "`-icount shift=0` and the firmware restarts SysTick before each call, so the ticks "
             "of every call are the same in every run; instructions per call = ticks x the "
             "instructions per tick of a calibration block of nops run by the firmware "
             "(resolution one tick, 40 instructions, per call; the mean over the run is finer).",
             "", "| scenario | step on the target | periods | max position deviation [m] | "
             "max heading deviation [rad] | max torque deviation [N m] | status mismatches | "
             "instructions/call, mean / largest | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    for n, r in p["scenarios"].items():
        ipc = (f"{r['instructions_per_call_mean']:.0f} / {r['instructions_per_call_max']:.0f}"
               if "instructions_per_call_mean" in r else "-")
        lines.append(f"| {n} | `{PIL_STEP.get(n, '?')}` | {r['steps']} | "
                     f"{r['max_position_deviation_m']:.3g} | "
                     f"{r['max_heading_deviation_rad']:.3g} | {r['max_torque_deviation_Nm']:.3g} | "
                     f"{r['status_mismatches']} | {ipc} | {_met(r['within_tol'])} |")
    lines.append("")
    steps = (cy or {}).get("steps", {})
    rows = [(n, r, steps[PIL_STEP[n]]) for n, r in p["scenarios"].items()
            if PIL_STEP.get(n) in steps and "instructions_per_call_mean" in r]
    if rows:
        lines += ["Against the estimate of the section above (llvm-mca's CPI of the step's code "
                  "applied to the instructions executed):", "",
                  "| step | PIL instructions/call (closed loop, mean) | QEMU instructions/call "
                  "(benchmark inputs) | llvm-mca CPI | est. cycles/call from PIL | us at "
                  f"{cy['f_cpu_hz'] / 1e6:.0f} MHz |", "|---|---|---|---|---|---|"]
        for n, r, f in rows:
            cyc = f["mca_cpi"] * r["instructions_per_call_mean"]
            lines.append(f"| `{PIL_STEP[n]}` ({n}) | {r['instructions_per_call_mean']:.0f} | "
                         f"{f['qemu_instructions_per_call']:.0f} | {f['mca_cpi']:.2f} | "
                         f"{cyc:.0f} | {cyc / cy['f_cpu_hz'] * 1e6:.2f} |")
        lines.append("")
    return lines


def _throughput(t):
    c, cc, py, ivp = t["c_harness"], t["c_harness_csv10"], t["python_loop"], t["solve_ivp"]
    return ["## Closed-loop simulation throughput", "",
            "Scenario `circle`, `exact` controller (double), Table 1/2, no noise; RK4 step "
            f"{c['dt']} s, controller every step with zero-order hold (the harness defaults). "
            "The closed loop (`harness/c/wmr_loop.c`, groups of 8 cases in lockstep; a single "
            "case runs in a group of one and pays for its padding lanes) is built with "
            f"`{t.get('loop_cflags', '-std=c99 -O2 -ffp-contract=off')}`.", "",
            "| simulator | what is timed | steps/s | wall time | ratio C / this |",
            "|---|---|---|---|---|",
            f"| C harness (`wmr_sim`) | {c['steps']} RK4 steps ({c['t_end']:.1f} s), CSV reduced "
            f"to 2 rows, median of {len(c['wall_runs'])} | {c['steps_per_s']:.3g} | "
            f"{c['wall_median']:.3f} s | 1 |",
            *([f"| batch driver (`harness/c/wmr_batch.c`, the same loop, groups of 8 cases in "
               f"lockstep, metrics in C, no files; target >= 1e7: "
               f"{_met(t['batch_driver']['steps_per_s'] >= 1e7)}) | {t['batch_driver']['cases']} cases x "
               f"{t['batch_driver']['t_end']:.1f} s in one call, one core, median of "
               f"{len(t['batch_driver']['wall_runs'])} | {t['batch_driver']['steps_per_s']:.3g} | "
               f"{t['batch_driver']['wall_median']:.3f} s | "
               f"{c['steps_per_s'] / t['batch_driver']['steps_per_s']:.2f} |"]
              if "batch_driver" in t else []),
            *([f"| MuJoCo closed loop (batch driver, the paper robot on MuJoCo 4.0, 1 ms, the "
               f"exact law every step; target >= 2e5: "
               f"{_met(t['mujoco_driver']['steps_per_s'] >= 2e5)}) | {t['mujoco_driver']['cases']} "
               f"cases x {t['mujoco_driver']['t_end']:.1f} s (circle, tangent heading, from the "
               f"reference), one core, median of {len(t['mujoco_driver']['wall_runs'])} | "
               f"{t['mujoco_driver']['steps_per_s']:.3g} | {t['mujoco_driver']['wall_median']:.3f} s | "
               f"{c['steps_per_s'] / t['mujoco_driver']['steps_per_s']:.2f} |"]
              if "mujoco_driver" in t else []),
            f"| C harness, default CSV (`out_every` 10) | same, 1 row per 10 ms | "
            f"{cc['steps_per_s']:.3g} | {cc['wall_median']:.3f} s | "
            f"{c['steps_per_s'] / cc['steps_per_s']:.2f} |",
            f"| Python loop, CasADi functions per step | {py['steps']} steps, extrapolated "
            f"| {py['steps_per_s']:.3g} | {py['extrapolated_wall_full_horizon']:.0f} s "
            f"(extrapolated) | **{t['ratio_c_vs_python_steps']:.0f}** |",
            f"| `scipy.integrate.solve_ivp` RK45 (rtol {ivp['rtol']:g}, atol {ivp['atol']:g}), "
            f"control inside the RHS | {ivp['horizon']:g} s simulated: {ivp['accepted_steps']} "
            f"steps, {ivp['rhs_evaluations']} RHS calls | {ivp['steps_per_s']:.3g} | "
            f"{ivp['wall']:.2f} s ({ivp['wall_per_simulated_s']:.3f} s per simulated s) | "
            f"**{t['ratio_c_vs_solve_ivp_wall_per_simulated_s']:.0f}** (wall per simulated "
            f"second; {t['ratio_c_vs_solve_ivp_steps']:.0f} per step) |", "",
            "solve_ivp integrates the continuous-time closed loop (the controller is evaluated "
            "at every RHS call, no sampling), a different discretisation from the sampled "
            "RK4/ZOH loop, so its ratio compares wall time for the same simulated horizon. "
            f"Target: the C harness >= {PY_RATIO_TARGET:.0f} x faster than the Python loop: "
            f"{_met(t['ratio_c_vs_python_steps'] >= PY_RATIO_TARGET)} "
            f"({t['ratio_c_vs_python_steps']:.0f} x; with the default CSV output "
            f"{t['ratio_c_vs_python_steps_csv10']:.0f} x, where the CSV formatting dominates).", ""]


def _mcu(m):
    lines = ["## Cortex-M4F (emulated, QEMU mps2-an386)", "",
             f"`{m['qemu']}`; flags `{m['cflags']}`. With `-icount shift=0` one guest "
             "instruction advances virtual time by 1 ns; SysTick (processor clock) is "
             f"calibrated on {m['calibration']['nops']} nops: "
             f"{m['instructions_per_tick']:.2f} instructions per tick. Instructions/call = "
             "(ticks of the calls - ticks of the empty loop) x instructions/tick / calls "
             "(deterministic; includes newlib's `sinf`/`cosf` resp. `sin`/`cos` and, for "
             "double, libgcc's soft-double helpers: the M4F FPU is single precision only).", "",
             "| function | build | instructions/call | text [B] | stack, own code [B] | "
             "stack, measured [B] |", "|---|---|---|---|---|---|"]
    for name, f in m["functions"].items():
        build = "float (FPv4-SP)" if name.endswith("_f") else "double (soft double)"
        label = f"`wmr_{name}`"
        if f.get("reference"):
            label = (f"reference (a) SymPy `{name[4:]}`" if name.startswith("sym_")
                     else f"reference (b) hand `{name[5:]}`")
        lines.append(f"| {label} | {build} | {f['instructions_per_call']:.0f} | "
                     f"{f['text']} | {f['stack_static']} | {f['stack_measured']} |")
    ex, t = m["functions"]["ctrl_exact_f"], m["targets"]
    lines += ["", f"Targets for `wmr_ctrl_exact_f`: text <= {t['text']} B: {_met(t['text_met'])} "
              f"({ex['text']} B); stack <= {t['stack']} B: {_met(t['stack_met'])} "
              f"({ex['stack_static']} B own code, {ex['stack_measured']} B measured with libm). "
              "Stack measured by painting (start-up code of `codegen/c/mcu/`). The references "
              "(a) and (b) are bare formulas (no checks, no diag copy for (b)); their "
              "instruction counts include a wrapper call. "
              + (f"Reference (a) of the exact controller needs "
                 f"{m['functions']['sym_ctrl_exact_f']['text']} B of text and "
                 f"{m['functions']['sym_ctrl_exact_f']['stack_static']} B of own stack "
                 f"({m['functions']['sym_ctrl_exact_f']['stack_measured']} B measured with "
                 "libm and the wrapper) with the same flags: the same law fits the text "
                 "target with a different expression graph, although it executes "
                 f"{m['functions']['sym_ctrl_exact_f']['instructions_per_call']:.0f} rather "
                 f"than {ex['instructions_per_call']:.0f} instructions per call."
                 if "sym_ctrl_exact_f" in m["functions"] else ""), ""]
    return lines


def render(res):
    """The markdown text."""
    h = res["host"]
    lines = ["# Benchmarks and hostile input", "",
             "Generated by `make bench` (`python -m bench`); raw data in `build/bench/bench.json`. "
             "The numbers are from one run on the machine below; the structure of this file is "
             "fixed. The robustness studies of the controller (posture region of attraction, "
             "holding for minutes, model mismatch, saturation, noise) are `make studies`, "
             "`docs/studies.md`.", "",
             f"Host CPU: **{h['model']}** ({h.get('detail', '')}; {h['cpus']} CPUs, "
             f"{h['machine']}; ISA extensions present: {h.get('isa') or '-'}, not used by the "
             "portable -O2 build). "
             f"Compiler: `{res['compiler']}`, flags `{res['cflags']}`. "
             f"Whole `make bench`: {res['bench_wall_s']:.0f} s.", ""]
    if res["skipped"]:
        lines += [f"Sections left out of this run: {', '.join(res['skipped'])}.", ""]
    lines += ["## Targets", "", "| target | measured | verdict |", "|---|---|---|"]
    c = res.get("controller")
    if c:
        ge = c["impls"]["gen_exact"]
        ns = ge["ns_median"]
        lines.append(f"| exact controller, double, host: <= {NS_TARGET:.0f} ns/call | "
                     f"{ns:.1f} ns/call (median; runs {min(ge['ns_runs']):.1f} .. "
                     f"{max(ge['ns_runs']):.1f}; {_f(ge.get('ir_per_call'), '{:.0f}')} "
                     f"instructions) | {_met(ns <= NS_TARGET)} |")
    if c and "gen_exact_step" in c["impls"]:
        im = c["impls"]
        st, dr, ps = im["gen_exact_step"], im["direct_exact"], im["gen_paper_step"]
        ratio = st["ns_median"] / dr["ns_median"]
        lines.append(f"| `wmr_ctrl_exact_step`, double, diag NULL: <= {STEP_RATIO_TARGET:.1f} x "
                     f"the direct CasADi construction | {ratio:.2f} x ({st['ns_median']:.1f} vs "
                     f"{dr['ns_median']:.1f} ns, medians of one interleaved run; Ir "
                     f"{_f(st.get('ir_per_call'), '{:.0f}')} vs {_f(dr.get('ir_per_call'), '{:.0f}')}) "
                     f"| {_met(ratio <= STEP_RATIO_TARGET)} |")
        lines.append(f"| `wmr_ctrl_exact_step`, double, diag NULL: <= {STEP_NS_TARGET:.0f} ns/call | "
                     f"{st['ns_median']:.1f} ns (median; min {st['ns_min']:.1f}) | "
                     f"{_met(st['ns_median'] <= STEP_NS_TARGET)} |")
        lines.append(f"| `wmr_ctrl_paper_step`, double, diag NULL: <= {PAPER_STEP_NS_TARGET:.0f} "
                     f"ns/call | {ps['ns_median']:.1f} ns (median; min {ps['ns_min']:.1f}) | "
                     f"{_met(ps['ns_median'] <= PAPER_STEP_NS_TARGET)} |")
    if c and "gen_track_step" in c["impls"]:
        tr, ex = c["impls"]["gen_track_step"], c["impls"]["gen_exact_step"]
        ratio = tr["ns_median"] / ex["ns_median"]
        lines.append(f"| `wmr_track_step`, double, on a limited context: <= {TRACK_RATIO_TARGET:g} x "
                     f"`wmr_ctrl_exact_step` | {ratio:.2f} x ({tr['ns_median']:.1f} vs "
                     f"{ex['ns_median']:.1f} ns, medians of one interleaved run; Ir "
                     f"{_f(tr.get('ir_per_call'), '{:.0f}')} vs {_f(ex.get('ir_per_call'), '{:.0f}')}) "
                     f"| {_met(ratio <= TRACK_RATIO_TARGET)} |")
    m = res.get("mcu")
    if m and "track_targets" in m:
        tf, tt = m["functions"]["track_step_f"], m["track_targets"]
        lines.append(f"| `wmr_track_step_f`, Cortex-M4F: text <= {tt['text']} B (linked for a "
                     f"tracking-only program, with the limits of the context file) | {tf['text']} B | "
                     f"{_met(tt['text_met'])} |")
        lines.append(f"| `wmr_track_step_f`, Cortex-M4F: stack <= {tt['stack']} B | "
                     f"{tf['stack_static']} B own code / {tf['stack_measured']} B measured | "
                     f"{_met(tt['stack_met'])} |")
        lines.append(f"| `wmr_track_step_f`, Cortex-M4F: <= {tt['instructions']} instructions/call "
                     f"| {tf['instructions_per_call']:.0f} | {_met(tt['instructions_met'])} |")
    if m and "step_targets" in m:
        sf, stt = m["functions"]["ctrl_exact_step_f"], m["step_targets"]
        lines.append(f"| `wmr_ctrl_exact_step_f`, Cortex-M4F: text <= {stt['text']} B (linked for a "
                     f"step-only program) | {sf['text']} B | {_met(stt['text_met'])} |")
        lines.append(f"| `wmr_ctrl_exact_step_f`, Cortex-M4F: stack <= {stt['stack']} B | "
                     f"{sf['stack_static']} B own code / {sf['stack_measured']} B measured | "
                     f"{_met(stt['stack_met'])} |")
        lines.append(f"| `wmr_ctrl_exact_step_f`, Cortex-M4F: <= {stt['instructions']} "
                     f"instructions/call | {sf['instructions_per_call']:.0f} | "
                     f"{_met(stt['instructions_met'])} |")
    if m:
        ex, t = m["functions"]["ctrl_exact_f"], m["targets"]
        lines.append(f"| exact controller, float, Cortex-M4F: text <= {t['text']} B | {ex['text']} B "
                     f"| {_met(t['text_met'])} |")
        lines.append(f"| exact controller, float, Cortex-M4F: stack <= {t['stack']} B | "
                     f"{ex['stack_static']} B own code / {ex['stack_measured']} B measured | "
                     f"{_met(t['stack_met'])} |")
    t = res.get("throughput")
    if t:
        lines.append(f"| C harness >= {PY_RATIO_TARGET:.0f} x the Python loop | "
                     f"{t['ratio_c_vs_python_steps']:.0f} x | "
                     f"{_met(t['ratio_c_vs_python_steps'] >= PY_RATIO_TARGET)} |")
        bd = t.get("batch_driver")
        if bd:
            lines.append(f"| batch driver >= 1e7 closed-loop RK4 steps/s on one core (circle, exact, "
                         f"controller every step) | {bd['steps_per_s']:.3g} ({bd['cases']} cases, "
                         f"median of {len(bd['wall_runs'])}) | {_met(bd['steps_per_s'] >= 1e7)} |")
    w = res.get("wall_times")
    if w:
        for key, label in (("derive", "model cached"),
                           ("derive_cold", "cold: no model cache, as in a fresh clone; the records compute their steps, the model is not built")):
            if key in w:
                lines.append(f"| `make derive` <= {w[key]['target_s']:g} s ({label}) | "
                             f"{w[key]['wall_s']:.1f} s | {_met(w[key]['met'])} |")
    lines.append("")
    if c:
        lines += _steps(c)
        lines += _controller(c)
    if t:
        lines += _throughput(t)
    if m:
        lines += _mcu(m)
    if res.get("cycles") and m:
        lines += _cycles(res["cycles"], m)
    if res.get("pil"):
        lines += _pil(res["pil"], res.get("cycles"))
    if w:
        lines += ["## Wall time of the pipeline steps", "", "| step | command | wall time | exit |",
                  "|---|---|---|---|"]
        for k, v in w.items():
            lines.append(f"| `make {k}` | `{v['command']}` | {v['wall_s']:.1f} s | {v['exit']} |")
        lines += ["", "`derive` runs with `--check` (same work; the committed report is compared, "
                  "not rewritten), `codegen` into `build/bench/codegen_out/` (the committed "
                  "`generated_c/` is not touched). One run each, after the venv exists.", ""]
    return "\n".join(lines + _hostile(res))


def _hostile(res):
    """The section on hostile input (the fuzzer's contract and the last ``make fuzz``)."""
    lines = ["## Hostile input", "",
             "* `make fuzz` (`python -m bench.fuzz`, `FUZZ_SECONDS`, default 60; CI runs 60 s): "
             "libFuzzer target `bench/c/fuzz_wmr.c` over all 18 entry points (9 functions, "
             "double and float), built with `clang -fsanitize=fuzzer,address,undefined "
             "-fno-sanitize-recover=all`; bytes become doubles/floats directly (NaN, Inf, "
             "denormals, huge values) or as int16/256 (to reach the valid paths); it aborts "
             "when a call breaks the documented contract (status outside 0..4, a non-finite "
             "input not reported as 1, an invalid parameter not reported as 4, status 0 with a "
             "non-finite output, status != 0 with a non-zero output or torque); and `wmr_init` + the "
             "four step functions on contexts made by `wmr_init` (bad parameters must give 4 "
             "and a context every step refuses with 5) and on raw garbage context images "
             "(any status 0..5, 5 but for a check word the fuzzer builds from the compares it "
             "traces; zero torque on errors, no undefined behaviour) and on contexts and "
             "states with one byte of one field changed after init (5); the robust variant `wmr_ctrl_robust(_f)` (extension) "
             "with its own rules (+inf allowed as tau_max and the integrator bounds, b_lo < "
             "b_hi), and on status 0 |tau| <= tau_max, sigma in [0, 1], the integrators "
             "within their bounds and b_hat within [b_lo, b_hi]; on any error the state "
             "comes back unchanged. Seed corpus: "
             "`bench/corpus/` (committed; `python -m bench.fuzz --seed-corpus` rewrites it). "
             "Statistics of the last run: `build/fuzz/fuzz.json`.",
             "* `tests/test_sanitizers.py`: the C harness built with "
             "`-fsanitize=address,undefined` runs all 4 scenarios x (paper, exact, baseline) for "
             "2 s each; and a libFuzzer smoke run over the corpus.",
             "* `tests/test_bench_cli.py`: invalid options, parameters and gains of "
             "`python -m bench` and `python -m bench.fuzz` exit with status 2 and a message "
             "(the harness CLI is covered by `tests/test_harness_validation.py`).", ""]
    fz = res.get("fuzz")
    if fz:
        lines += [f"Last `make fuzz` before this report (`build/fuzz/fuzz.json`): "
                  f"{fz.get('executions')} executions ({fz.get('exec_per_sec')}/s), coverage "
                  f"{fz.get('coverage_edges')} edges / {fz.get('features')} features, working "
                  f"corpus {fz.get('corpus_files')} files from {fz.get('seed_files')} seeds, "
                  f"crashes: {len(fz.get('crashes', []))}. Status codes reached per entry point "
                  "by the corpus:", "",
                  "| entry point | 0 OK | 1 non-finite input | 2 singular | 3 non-finite output "
                  "| 4 bad parameter |", "|---|---|---|---|---|---|"]
        for n, c in (fz.get("status_coverage") or {}).items():
            lines.append(f"| `{n}` | " + " | ".join(str(v) for v in c) + " |")
        lines.append("")
        st = fz.get("step_status_coverage")
        if st:
            lines += ["Init + step (`_garbage`: raw context images):", "",
                      "| step | 0 | 1 | 2 | 3 | 4 | 5 bad context |", "|---|---|---|---|---|---|---|"]
            for n, c in st.items():
                lines.append(f"| `{n}` | " + " | ".join(str(v) for v in c) + " |")
            lines.append("")
    return lines


def write(res, path=common.DOC):
    """Write ``docs/benchmarks.md``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(res))
    return path
