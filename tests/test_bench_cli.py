"""Invalid options of the bench and fuzz command lines are refused with a clear message and
exit status 2 (nothing runs)."""
import subprocess
import sys

import pytest

from bench import common


def _run(module, *args, env=None):
    import os
    e = {**os.environ, "PYTHONPATH": str(common.ROOT), **(env or {})}
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          cwd=common.ROOT, env=e, timeout=120)


@pytest.mark.parametrize("args,msg", [
    (("--reps", "3"), "--reps must be >= 5"),
    (("--calls", "1000"), "--calls must be >= 100000"),
    (("--calls", "1e5x"), "--calls must be a number"),
    (("--reps", "7.5"), "--reps must be an integer"),
    (("--calls", "inf"), "--calls must be finite"),
    (("--grid", "13"), "unrecognized arguments"),
    (("--skip", "everything"), "invalid choice"),
])
def test_bench_cli_refuses(args, msg):
    res = _run("bench", *args)
    assert res.returncode == 2, res.stderr
    assert msg in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


@pytest.mark.parametrize("args,env,msg", [
    (("--seconds", "0"), None, "--seconds must be a positive integer"),
    (("--seconds", "abc"), None, "--seconds must be a positive integer"),
    (("--runs", "-5"), None, "--runs must be a positive integer"),
    (("--seconds", "5", "--runs", "5"), None, "not allowed with"),
    ((), {"FUZZ_SECONDS": "soon"}, "FUZZ_SECONDS must be a positive integer"),
])
def test_fuzz_cli_refuses(args, env, msg):
    res = _run("bench.fuzz", *args, env=env)
    assert res.returncode == 2, res.stderr
    assert msg in res.stderr, res.stderr
