"""Scenario files round-trip; the C simulator survives garbage input and runs clean under
valgrind."""
import shutil
import subprocess

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from harness import csim
from harness.scenarios import parse_assignments, scenario


@settings(max_examples=40, deadline=None)
@given(dt=st.floats(1e-5, 1e-2), mult=st.integers(1, 20), t_end=st.floats(0.01, 1e3),
       pr=st.floats(0, 1), pl=st.floats(0, 1), seed=st.integers(0, 2**52),
       th=st.floats(-3.0, 3.0))
def test_scenario_file_round_trip(dt, mult, t_end, pr, pl, seed, th):
    sc = scenario("lemniscate", "exact", dt=dt, dt_ctrl=dt * mult, t_end=t_end,
                  noise_power=(pr, pl), seed=seed, x0=(0.3, -0.7, th, 0.0, 0.0))
    lines = [ln for ln in sc.to_lines("o.csv") if not ln.startswith("out=")]
    back = parse_assignments(lines, base=scenario("circle", "paper"))
    assert back.with_(name=sc.name) == sc


@pytest.fixture(scope="module")
def exe():
    return csim.build()


_TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                max_size=200)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(body=_TEXT)
def test_c_parser_never_crashes(exe, tmp_path, body):
    (tmp_path / "g.scn").write_text(body + "\nout=o.csv\n")
    res = subprocess.run([str(exe), "g.scn"], cwd=tmp_path, capture_output=True, timeout=30)
    assert res.returncode == 2          # always a clean refusal (required keys are missing)
    assert b"wmr_sim: error" in res.stderr


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
@pytest.mark.parametrize("name,ctrl", [("lemniscate", "exact"), ("parallel_parking", "aicardi"),
                                       ("forward_parking", "paper")])
def test_valgrind_clean(exe, tmp_path, name, ctrl):
    sc = scenario(name, ctrl, t_end=0.05, out_every=1)
    scn = csim.write_scenario_file(sc, tmp_path / "v.scn", "v.csv")
    res = subprocess.run(["valgrind", "-q", "--error-exitcode=9", "--leak-check=full",
                          str(exe), scn.name], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
