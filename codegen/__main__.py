"""``python -m codegen --out DIR`` writes the generated C; ``--check DIR`` verifies it.

``--check`` regenerates into a temporary folder and compares it with ``DIR`` byte for byte;
on a mismatch it prints a summary (missing, extra and differing files with a short unified
diff) and exits with status 1.
"""
from __future__ import annotations

import argparse
import difflib
import pathlib
import sys
import tempfile


def _generate(outdir):
    from derive.model import build_model
    from .registry import GenerateContext
    return GenerateContext(build_model()).generate(outdir)


def check(target):
    """Regenerate into a temporary folder and diff against ``target``; return an exit code."""
    target = pathlib.Path(target)
    from .registry import BUILD_FILES, LANES_FILE
    with tempfile.TemporaryDirectory() as tmp:
        fresh = {p.relative_to(tmp).as_posix(): p.read_text() for p in _generate(tmp)}
    have = {p.name: p.read_text() for p in sorted(target.glob("wmr*.[ch]"))}
    have.update({n: (target / n).read_text() for n in (*BUILD_FILES, LANES_FILE)
                 if (target / n).exists()})
    bad = 0
    for name in sorted(set(fresh) | set(have)):
        if name not in have:
            print(f"check-generated: missing {target / name}")
            bad += 1
        elif name not in fresh:
            print(f"check-generated: stale (not generated any more) {target / name}")
            bad += 1
        elif have[name] != fresh[name]:
            bad += 1
            diff = list(difflib.unified_diff(have[name].splitlines(), fresh[name].splitlines(),
                                             f"{target / name}", "regenerated", lineterm="", n=1))
            print(f"check-generated: {target / name} differs ({len(diff)} diff lines)")
            print("\n".join(diff[:40]))
    if bad:
        print(f"check-generated: {bad} file(s) out of date; run `make codegen` and commit")
        return 1
    print(f"check-generated: {len(fresh)} files in {target} are up to date")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m codegen", description=__doc__)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", help="write the generated C into this folder")
    g.add_argument("--check", help="regenerate into a temporary folder and diff with this one")
    args = ap.parse_args(argv)
    if args.check:
        return check(args.check)
    files = _generate(args.out)
    print(f"codegen: {len(files)} files in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
