"""Command line of the harness.

``python -m harness build``
    compile the C simulator and the batch driver against ``generated_c/`` (``make all``
    runs it beside the model build; ``sim`` reuses the binaries while the sources hash
    the same).
``python -m harness sim``
    every scenario x controller in C; ``build/sim/summary.json`` (``make sim``).
``python -m harness figures``
    ``docs/figures/*.png`` and ``docs/results.md`` from ``build/sim`` (``make figures``).
``python -m harness run [--scenario NAME] [--file FILE] [key=value ...] [--force]``
    one run; invalid input is refused before anything runs unless ``--force``.
``python -m harness golden [--regenerate]``
    check (default) or regenerate ``tests/golden/``.
"""
from __future__ import annotations

import argparse
import sys
import time


def _cmd_build(args):
    from . import batch, csim
    t0 = time.perf_counter()
    paths = [csim.build(), batch.build()]
    print(f"built {', '.join(p.name for p in paths)} ({time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_sim(args):
    from . import sim
    t0 = time.perf_counter()
    summary = sim.main(horizon=args.horizon, jobs=args.jobs)
    sim.print_table(summary)
    print(f"wrote {sim.OUT / 'summary.json'} ({time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_figures(args):
    from . import figures
    figures.main()
    return 0


def _cmd_run(args):
    from . import csim, metrics
    from .scenarios import InvalidScenario, check, parse_assignments, read_scenario_file, scenario
    try:
        if args.file:
            sc = read_scenario_file(args.file)
            if args.scenario:
                raise InvalidScenario("give either --scenario or --file, not both")
        else:
            sc = scenario(args.scenario or "circle", args.controller or "exact")
        if args.controller and args.file:
            sc = parse_assignments([f"controller={args.controller}"], base=sc)
        if args.set:
            sc = parse_assignments(args.set, base=sc)
        sc = check(sc, force=args.force)
    except InvalidScenario as exc:
        print(f"harness: error: {exc}", file=sys.stderr)
        return 2
    if sc.forced:
        print("harness: warning: running an invalid scenario because of --force; the run is "
              "marked forced", file=sys.stderr)
    out = args.out or str(csim.ROOT / "build" / "run" / f"{sc.name}_{sc.controller}.csv")
    meta = csim.run(sc, out, force=args.force)
    m = metrics.compute(csim.load_csv(meta["csv"]), meta)
    for k, v in m.items():
        print(f"{k:22s} {v}")
    print(f"wrote {meta['csv']}")
    if meta["diverged"]:
        print(f"harness: the run diverged at t = {meta['t_stop']:.4g} s ({meta['reason']})",
              file=sys.stderr)
        return 3
    return 0


def _cmd_golden(args):
    from . import golden
    if args.regenerate:
        golden.regenerate()
        print(f"regenerated {golden.GOLDEN_DIR}")
        return 0
    bad = golden.check()
    for line in bad:
        print(line)
    print("golden: OK" if not bad else "golden: MISMATCH")
    return 0 if not bad else 1


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m harness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="compile the C simulator and the batch driver")
    b.set_defaults(fn=_cmd_build)
    s = sub.add_parser("sim", help="run all scenarios (make sim)")
    s.add_argument("--horizon", type=float, default=None, help="override every t_end [s]")
    s.add_argument("--jobs", type=int, default=None, help="parallel runs")
    s.set_defaults(fn=_cmd_sim)
    f = sub.add_parser("figures", help="draw docs/figures and write docs/results.md")
    f.set_defaults(fn=_cmd_figures)
    r = sub.add_parser("run", help="one run")
    r.add_argument("--scenario", help="circle, lemniscate, forward_parking, parallel_parking")
    r.add_argument("--controller", help="paper, exact, robust (extension), kanayama, aicardi")
    r.add_argument("--file", help="key=value scenario file (scenario=<name> selects the base)")
    r.add_argument("--out", help="CSV path")
    r.add_argument("--force", action="store_true",
                   help="run even if the scenario is invalid (the run is marked forced)")
    r.add_argument("set", nargs="*", metavar="key=value",
                   help="overrides, e.g. dt=0.0005 t_end=20 k=2.5,8,6.5,60,9 noise_power_r=0.01")
    r.set_defaults(fn=_cmd_run)
    g = sub.add_parser("golden", help="check or regenerate tests/golden")
    g.add_argument("--regenerate", action="store_true", help="rewrite the golden CSVs")
    g.set_defaults(fn=_cmd_golden)
    args = ap.parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
