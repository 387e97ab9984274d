"""Invalid options, parameters and gains of the bench and fuzz command lines are refused
with a clear message and exit status 2 (nothing runs)."""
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
    (("--tau-max", "-1.5"), "--tau-max must be > 0"),
    (("--tau-max", "nan"), "--tau-max must be finite"),
    (("--mismatch", "1.5"), "--mismatch must be <= 0.95"),
    (("--mismatch", "0"), "--mismatch must be > 0"),
    (("--draws", "0"), "--draws must be >= 1"),
    (("--grid", "2.5"), "--grid must be an integer"),
    (("--jobs", "0"), "--jobs must be >= 1"),
    (("--seed", "-1"), "--seed must be >= 0"),
    (("--p", "0.05,0.135,-4,2.5,0.05"), "parameter m=-4.0 must be > 0"),
    (("--p", "0.05,0.135,4,2.5"), "--p needs 5 numbers"),
    (("--p", "0.05,0.135,4,2.5,-1"), "I=2.5 < m d^2 = 4"),
    (("--k-posture", "1,1,6,20,10"), "C1 of Theorem 3"),
    (("--k-tracking", "2.5,8,0,60,9"), "gain k3=0.0 must be a finite number > 0"),
    (("--k-tracking", "2.5,8,inf,60,9"), "gain k3=inf"),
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


def test_valid_gains_pass_validation():
    from bench.__main__ import parse_args
    a = parse_args(["--k-posture", "1,10,6,20,10", "--p", "0.05,0.135,4,2.5,0", "--reps", "5"])
    assert a.k_posture == (1.0, 10.0, 6.0, 20.0, 10.0) and a.p[4] == 0.0
