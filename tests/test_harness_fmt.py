"""The simulator's number format (harness/c/wmr_fmt.c): the text of "%.17g", exactly.

Every CSV number of ``make sim`` goes through ``wmr_fmt_g17``; it must write what the C
library's ``snprintf("%.17g")`` writes (so the CSVs are the ones glibc would give, and
every double round-trips).  The check runs in C over random bit patterns, log-uniform
values across and past the fast range [1e-6, 1e17), exact ties at the 17th digit, the
powers of ten with their neighbours, and the special values.
"""
import pathlib
import subprocess

import pytest

from harness import csim

HERE = pathlib.Path(__file__).parent
FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic")


def _build(tmp_path, *extra):
    exe = tmp_path / "fmt_g17_check"
    cmd = ["cc", *FLAGS, *extra, f"-I{csim.FMT_SOURCE.parent}", str(HERE / "c" / "fmt_g17_check.c"),
           str(csim.FMT_SOURCE), "-lm", "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return exe


@pytest.mark.parametrize("seed", [1, 20240607])
def test_g17_is_the_c_library_text(tmp_path, seed):
    res = subprocess.run([str(_build(tmp_path)), "100000", str(seed)], capture_output=True,
                         text=True)
    checked, bad = map(int, res.stdout.split()[-2:])
    assert res.returncode == 0 and bad == 0, res.stdout
    assert checked > 500_000


def test_g17_without_int128_is_snprintf(tmp_path):
    # the fallback when the compiler has no unsigned __int128
    exe = _build(tmp_path, "-U__SIZEOF_INT128__")
    res = subprocess.run([str(exe), "20000", "7"], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout


def test_the_simulator_writes_with_it():
    assert csim.FMT_SOURCE in csim.SIM_SOURCES
    assert "wmr_fmt_g17" in csim.SIM_SOURCE.read_text()
