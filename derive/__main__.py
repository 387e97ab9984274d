"""``python -m derive``: re-derive the paper, check every equation, write the report.

Exit status: 0 when all model identities hold and the committed report was fresh;
1 when a derivation that must hold failed; 2 when a numbered equation has no record;
3 when ``docs/derivation.md`` was stale (it has been rewritten: commit it).
``--check`` only compares, without rewriting.
"""
from __future__ import annotations

import argparse
import sys
import time

from . import records, report
from .checks import DerivationFailure


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="do not rewrite docs/derivation.md")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        recs = records.all_records()
    except DerivationFailure as exc:
        print(f"derive: FAILED: {exc}", file=sys.stderr)
        return 1
    path = report.write_json(recs)
    if not args.quiet:
        w = max(len(r.eq) for r in recs) + 2
        for r in recs:
            print(f"({r.eq})".ljust(w), f"{r.verdict:13s}", r.what)
    counts = {v: sum(r.verdict == v for r in recs) for v in ("verified", "erratum", "approximation",
                                                            "unverifiable")}
    print(f"derive: {len(recs)} records " + ", ".join(f"{n} {v}" for v, n in counts.items())
          + f"; wrote {path.relative_to(report.ROOT)} in {time.perf_counter() - t0:.1f} s")
    missing = report.missing_equations(recs)
    if missing:
        print(f"derive: equations without a record: {missing}", file=sys.stderr)
        return 2
    md = report.render_markdown(recs, records.SECTIONS)
    old = report.MD_PATH.read_text() if report.MD_PATH.exists() else None
    if old != md:
        if args.check:
            print("derive: docs/derivation.md is stale (run make derive and commit it)", file=sys.stderr)
            return 3
        report.MD_PATH.parent.mkdir(parents=True, exist_ok=True)
        report.MD_PATH.write_text(md)
        print("derive: docs/derivation.md was stale and has been rewritten; commit it", file=sys.stderr)
        return 3
    print("derive: docs/derivation.md is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
