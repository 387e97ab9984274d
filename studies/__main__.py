"""``python -m studies``: run a shipped study (or a study file) on Dask, write its table.

    python -m studies list
    python -m studies run posture --cases 100000
    python -m studies run mismatch --cases 10000 --rel 0.2
    python -m studies run FILE.json                      (a study as JSON, see studies/spec.py)
    python -m studies run posture --scheduler tcp://HOST:8786
    python -m studies run posture --scheduler tls://HOST:8786 --tls-ca ca.pem --tls-cert c.pem --tls-key c.key
    python -m studies report                            (figures + docs/studies.md from the tables)

The path of the study's dataset (a folder of one Parquet file per chunk, with
``_study.json``; ``pyarrow.dataset.dataset(path)`` reads it as one table) is the last line
printed.  Exit status: 0 done; 2 an invalid study or option (unknown key, bad value, a
``--scheduler`` that is not tcp:// or tls://HOST:PORT, TLS files missing); 1 the engine
failed (scheduler unreachable, TLS handshake refused, no worker within
``--connect-timeout``, a worker running other code, a chunk that failed); 130 interrupted
(Ctrl-C: the chunks done are kept, the same command resumes).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys

from . import shipped
from .spec import InvalidStudy, Study


def _study(args):
    if args.study in shipped.SHIPPED:
        kw = {}
        if args.cases is not None:
            kw["cases"] = args.cases
        if args.controllers:
            kw["controllers"] = tuple(args.controllers.split(","))
        if args.horizon is not None:
            kw["horizon"] = args.horizon
        if args.chunk is not None:
            kw["chunk"] = args.chunk
        if args.rel is not None:
            if not args.study.startswith("mismatch"):
                raise InvalidStudy("--rel applies to the mismatch studies only")
            kw["rel"] = args.rel
        if args.cases is not None and args.cases < 1:
            raise InvalidStudy(f"--cases {args.cases}: must be >= 1")
        return shipped.SHIPPED[args.study](**kw)
    p = pathlib.Path(args.study)
    if not p.is_file():
        raise InvalidStudy(f"unknown study {args.study!r} (shipped: {', '.join(shipped.SHIPPED)}; "
                           f"or a JSON file)")
    try:
        d = json.loads(p.read_text())
        if not isinstance(d, dict):
            raise ValueError("expected a JSON object")
        known = {f.name for f in dataclasses.fields(Study)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise InvalidStudy(f"{p}: unknown key {unknown[0]!r} (expected {', '.join(sorted(known))})")
        d["controllers"] = tuple(d["controllers"])
        return Study(**d)
    except (ValueError, KeyError, TypeError) as exc:
        raise InvalidStudy(f"{p}: not a study: {exc}") from None


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m studies", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="the shipped studies")
    r = sub.add_parser("run", help="run one study")
    r.add_argument("study", help=f"{', '.join(shipped.SHIPPED)} or a JSON study file")
    r.add_argument("--cases", type=int, help="starts (posture) / draws (mismatch) / samples per variant")
    r.add_argument("--rel", type=float, help="mismatch: relative parameter error (0.2 = +-20 %%)")
    r.add_argument("--controllers", help="comma-separated variants, e.g. exact:park,aicardi")
    r.add_argument("--horizon", type=float, help="t_end [s]")
    r.add_argument("--chunk", type=int, help="cases per task")
    r.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    r.add_argument("--scheduler", help="existing Dask scheduler, tcp://HOST:8786 or tls://HOST:PORT")
    r.add_argument("--tls-ca", help="CA certificate (PEM) of the cluster")
    r.add_argument("--tls-cert", help="client certificate (PEM)")
    r.add_argument("--tls-key", help="client key (PEM)")
    r.add_argument("--connect-timeout", type=float, default=10.0,
                   help="seconds to wait for an existing scheduler (default 10)")
    r.add_argument("--no-cache", action="store_true", help="recompute every chunk")
    r.add_argument("--out", help="output folder (default build/studies): the study's dataset "
                   "folder <name>-<key>/ is made there")
    r.add_argument("--shared-out", action="store_true",
                   help="with --scheduler: --out is a folder every worker can write (a shared "
                        "file system); the workers write their chunks there and no result "
                        "passes through this client (default: the client writes; a "
                        "LocalCluster always writes on its workers)")
    rp = sub.add_parser("report", help="figures and docs/studies.md from the tables")
    rp.add_argument("--out", help="tables folder (default build/studies)")
    args = ap.parse_args(argv)
    if args.cmd == "list":
        for name, fn in shipped.SHIPPED.items():
            st = fn()
            print(f"{name:11s} {st.scenario:16s} {','.join(st.controllers)}")
        return 0
    if args.cmd == "report":
        from . import report
        print(report.main(args.out))
        return 0
    from . import engine
    try:
        if args.workers < 1:
            raise InvalidStudy(f"--workers {args.workers}: must be >= 1")
        st = _study(args)
        from . import spec
        spec.validate(st)
        sec = engine.security_from(args.tls_ca, args.tls_cert, args.tls_key)
        if args.scheduler is not None:
            engine.check_address(args.scheduler)
            if args.scheduler.startswith("tls://") and sec is None:
                raise InvalidStudy(f"{args.scheduler}: a tls:// scheduler needs --tls-ca, "
                                   f"--tls-cert, --tls-key")
        if args.shared_out and args.scheduler is None:
            raise InvalidStudy("--shared-out applies to --scheduler (a LocalCluster writes on its "
                               "workers anyway)")
    except InvalidStudy as exc:
        print(f"studies: error: {exc}", file=sys.stderr)
        return 2
    except engine.StudyError as exc:
        print(f"studies: error: {exc}", file=sys.stderr)
        return 2
    try:
        path = engine.run(st, scheduler=args.scheduler, workers=args.workers, security=sec,
                          out=args.out or engine.OUT, cache=not args.no_cache,
                          timeout=args.connect_timeout,
                          workers_write=True if args.shared_out else None)
    except engine.StudyError as exc:
        print(f"studies: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nstudies: interrupted; the chunks finished so far are kept: run the same "
              "command again to resume with the rest", file=sys.stderr)
        return 130
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
