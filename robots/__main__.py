"""``python -m robots --out DIR`` writes the MuJoCo models; ``--check DIR`` diffs them."""
from __future__ import annotations

import argparse
import os
import pathlib
import sys
import tempfile

from .description import ROBOTS, load
from .mjcf import WHEELS, mjcf, path


def generate(root):
    """Write every robot's models under ``root`` (one folder per robot; a file only when its
    text changed); return the paths."""
    root = pathlib.Path(root)
    out = []
    for name in ROBOTS:
        rob = load(name)
        for wheel in WHEELS:
            p = path(name, wheel, root)
            p.parent.mkdir(parents=True, exist_ok=True)
            text = mjcf(rob, wheel)
            if not p.is_file() or p.read_text() != text:
                tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
                tmp.write_text(text)
                os.replace(tmp, p)       # whole: a simulation reading it sees one version
            out.append(p)
    return out


def check(root):
    root = pathlib.Path(root)
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for p in generate(tmp):
            rel = p.relative_to(tmp)
            have = root / rel
            if not have.is_file() or have.read_text() != p.read_text():
                print(f"check-generated: {have} is missing or out of date; run `make codegen`")
                bad += 1
    print(f"check-generated: MuJoCo models {'out of date' if bad else 'up to date'}")
    return 1 if bad else 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m robots", description=__doc__)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out")
    g.add_argument("--check")
    a = ap.parse_args(argv)
    if a.check:
        return check(a.check)
    files = generate(a.out)
    print(f"robots: {len(files)} MuJoCo models")
    return 0


if __name__ == "__main__":
    sys.exit(main())
