"""The README's control-loop example is the file generated_c/examples/control_loop.c, and it
compiles strictly (float build, -Wdouble-promotion) and runs."""
import math
import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GEN = ROOT / "generated_c"
EXAMPLE = GEN / "examples" / "control_loop.c"
PARK = GEN / "examples" / "park_loop.c"
TRACK = GEN / "examples" / "track_loop.c"


@pytest.mark.parametrize("example", [EXAMPLE, PARK, TRACK], ids=lambda p: p.name)
def test_readme_shows_the_example_verbatim(example):
    readme = (GEN / "README.md").read_text()
    blocks = re.findall(rf"<!-- example: examples/{example.name} -->\n```c\n(.*?)```", readme,
                        flags=re.S)
    assert blocks, "README must embed the example"
    assert blocks[0] == example.read_text()


def test_park_example_parks_at_the_dock_and_stays(tmp_path):
    """Two minutes of the float posture mode at a goal away from the origin."""
    exe = tmp_path / "park_loop"
    srcs = sorted(str(p) for p in GEN.glob("*.c"))
    for cc in ("gcc", "clang"):
        subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                        "-Wdouble-promotion", "-I", str(GEN), "-o", str(exe), str(PARK),
                        *srcs, "-lm"], check=True, capture_output=True, text=True)
        out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
        mt = re.fullmatch(r"faults (\d+) mode (\d+) x (\S+) y (\S+) theta (\S+)\n", out)
        assert mt, out
        assert int(mt.group(1)) == 0 and int(mt.group(2)) == 1
        x, y, th = (float(mt.group(i)) for i in (3, 4, 5))
        assert math.hypot(x - 2.0, y + 1.5) < 0.01 and abs(th - math.pi / 2) < math.radians(1)


def test_track_example_follows_the_circle_within_the_limit(tmp_path):
    """Two minutes of the float tracking mode at 0.5 N m with a wrapped heading."""
    exe = tmp_path / "track_loop"
    srcs = sorted(str(p) for p in GEN.glob("*.c"))
    for cc in ("gcc", "clang"):
        subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                        "-Wdouble-promotion", "-I", str(GEN), "-o", str(exe), str(TRACK),
                        *srcs, "-lm"], check=True, capture_output=True, text=True)
        out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
        mt = re.fullmatch(r"faults (\d+) peak (\S+) error (\S+)\n", out)
        assert mt, out
        assert int(mt.group(1)) == 0
        assert float(mt.group(2)) <= 0.5 and float(mt.group(3)) < 0.01


def test_example_compiles_and_runs(tmp_path):
    exe = tmp_path / "control_loop"
    srcs = sorted(str(p) for p in GEN.glob("*.c"))
    for cc in ("gcc", "clang"):
        subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                        "-Wdouble-promotion", "-I", str(GEN), "-o", str(exe), str(EXAMPLE),
                        *srcs, "-lm"], check=True, capture_output=True, text=True)
        out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
        mt = re.fullmatch(r"faults (\d+) V (\S+) xi1e (\S+) eta_e (\S+)\n", out)
        assert mt, out
        assert int(mt.group(1)) == 0
        V = float(mt.group(2))
        assert 0 <= V < 1e-2, "the closed loop should have converged close to the reference"


def test_example_is_clean_under_valgrind(tmp_path):
    """No invalid or uninitialised memory access in a whole control loop (memcheck)."""
    exe = tmp_path / "control_loop"
    srcs = sorted(str(p) for p in GEN.glob("*.c"))
    subprocess.run(["gcc", "-std=c99", "-O1", "-g", "-I", str(GEN), "-o", str(exe),
                    str(EXAMPLE), *srcs, "-lm"], check=True, capture_output=True)
    p = subprocess.run(["valgrind", "-q", "--error-exitcode=9", "--track-origins=yes",
                        str(exe)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("faults 0 ")
