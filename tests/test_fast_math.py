"""A build that would silently drop the NaN/Inf checks is refused: wmr.h stops a compilation
under -ffast-math, -Ofast or -ffinite-math-only with a clear #error, in C and C++, for the
generated sources and for a user's file that includes it; an ordinary build passes."""
import shutil
import subprocess

import pytest

from codegen import clib

GEN = clib.GENERATED
MSG = "remove the NaN and Inf checks"


def _compile(tmp_path, cc, flags, src):
    return subprocess.run([cc, *flags, f"-I{GEN}", "-c", str(src), "-o", str(tmp_path / "o.o")],
                          capture_output=True, text=True)


@pytest.mark.parametrize("flags", [["-O2", "-ffast-math"], ["-Ofast"], ["-O2", "-ffinite-math-only"]])
@pytest.mark.parametrize("src", ["wmr_ctrl_exact_f.c", "wmr_posture.c", "user"])
def test_fast_math_builds_are_refused(tmp_path, flags, src):
    if src == "user":
        path = tmp_path / "user.c"
        path.write_text('#include "wmr.h"\nint f(void) { return WMR_OK; }\n')
    else:
        path = GEN / src
    res = _compile(tmp_path, "cc", ["-std=c99", *flags], path)
    assert res.returncode != 0
    assert MSG in res.stderr


def test_cxx_fast_math_is_refused_and_plain_builds_pass(tmp_path):
    cxx = shutil.which("c++") or shutil.which("g++")
    user = tmp_path / "user.cpp"
    user.write_text('#include "wmr.h"\nint f() { return WMR_OK; }\n')
    if cxx:
        res = _compile(tmp_path, cxx, ["-O2", "-ffast-math"], user)
        assert res.returncode != 0 and MSG in res.stderr
        assert _compile(tmp_path, cxx, ["-O2"], user).returncode == 0
    for src in sorted(GEN.glob("*.c")):
        res = _compile(tmp_path, "cc", ["-std=c99", "-O2", "-fno-fast-math"], src)
        assert res.returncode == 0, (src.name, res.stderr)
