"""The C harness under AddressSanitizer + UndefinedBehaviorSanitizer: every scenario of
Sec. 6 with paper, exact and its baseline, briefly; no sanitizer report, clean exit."""
import os
import re
import shutil
import subprocess

import pytest

from bench import common
from harness import csim
from harness.scenarios import BASELINE, SCENARIOS, scenario

SAN = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer")
ENV = {**os.environ, "ASAN_OPTIONS": "abort_on_error=0:detect_leaks=0",
       "UBSAN_OPTIONS": "print_stacktrace=1"}


@pytest.fixture(scope="module")
def san_sim(tmp_path_factory):
    d = tmp_path_factory.mktemp("san")
    exe = d / "wmr_sim_san"
    common.run([common.cc(), "-std=c99", "-O1", "-g", *SAN, *csim.LOOP_FLAGS,
                *csim.includes(common.GENERATED),
                "-o", exe, *csim.SIM_SOURCES, *common.generated_sources(), *csim.LIBS])
    return exe


def _run(exe, sc, d):
    csv = d / f"{sc.name}_{sc.controller}.csv"
    scn = csim.write_scenario_file(sc, csv.with_suffix(".scn"), csv.name)
    return subprocess.run([str(exe), scn.name], cwd=d, capture_output=True, text=True, env=ENV)


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenarios_clean_under_asan_ubsan(san_sim, tmp_path, name):
    for ctrl in ("paper", "exact", BASELINE[name]):
        sc = scenario(name, ctrl, t_end=2.0)
        res = _run(san_sim, sc, tmp_path)
        assert "runtime error" not in res.stderr, res.stderr
        assert "AddressSanitizer" not in res.stderr, res.stderr
        assert res.returncode in (0, 3), (ctrl, res.returncode, res.stderr)
        assert (tmp_path / f"{sc.name}_{ctrl}.csv").stat().st_size > 0


def test_float_controller_clean_under_asan_ubsan(san_sim, tmp_path):
    res = _run(san_sim, scenario("lemniscate", "exact", precision="float", t_end=1.0), tmp_path)
    assert res.returncode == 0 and "runtime error" not in res.stderr, res.stderr


def test_sanitizer_build_does_report(tmp_path):
    """The instrumented build really detects an out-of-bounds read (the test can fail)."""
    src = tmp_path / "oob.c"
    src.write_text("#include <stdlib.h>\nint main(int c, char **v) { int *a = malloc(4 * sizeof"
                   " *a); int r = a[c + 3]; free(a); return r; }\n")
    exe = tmp_path / "oob"
    common.run([common.cc(), "-g", *SAN, "-o", exe, src])
    res = subprocess.run([str(exe)], capture_output=True, text=True, env=ENV)
    assert res.returncode != 0 and "AddressSanitizer" in res.stderr


needs_clang = pytest.mark.skipif(not (shutil.which("clang") or shutil.which("clang-14")),
                                 reason="clang not installed (tools/sysdeps.sh)")


@needs_clang
def test_libfuzzer_smoke_over_committed_corpus(tmp_path):
    from bench import fuzz
    rc, stats = fuzz.run(runs=2000, outdir=tmp_path, quiet=True)
    assert rc == 0, stats.get("crash_report")
    assert stats["executions"] and stats["executions"] >= 2000
    assert stats["seed_files"] >= 16 and not stats["crashes"]
    assert stats["coverage_edges"] > 100
    cov = stats["status_coverage"]
    assert len(cov) == 18
    for name in ("wmr_ctrl_paper", "wmr_ctrl_exact", "wmr_ctrl_robust", "wmr_ctrl_robust_f"):
        ok, nonfinite, singular, _overflow, badparam = cov[name]
        assert ok > 0 and nonfinite > 0 and singular > 0 and badparam > 0, cov[name]
    steps = stats["step_status_coverage"]
    assert len(steps) == 12
    for name in ("wmr_ctrl_paper_step", "wmr_ctrl_exact_step_f"):
        ok, nonfinite, _sing, _overflow, _bad, badctx = steps[name]
        assert ok > 0 and nonfinite > 0 and badctx > 0, steps[name]
        assert steps[name + "_garbage"][5] > 0, steps[name + "_garbage"]
    # the posture mode: its setters' refusals, a non-finite state, garbage states
    for name in ("wmr_posture_step", "wmr_posture_step_f"):
        ok, nonfinite, _sing, _overflow, _bad, badctx = steps[name]
        assert ok > 0 and nonfinite > 0, steps[name]
        assert steps[name + "_garbage"][5] > 0, steps[name + "_garbage"]


def _fuzz_broken_copy(tmp_path, name, old, new):
    """Run the fuzzer, without fuzzing, on the committed corpus against a copy of the
    generated C in which ``old`` (which must be there) is replaced by ``new`` in ``name``."""
    from bench import fuzz
    broken = tmp_path / "gen"
    shutil.copytree(common.GENERATED, broken)
    f = broken / name
    text = f.read_text()
    assert old in text
    f.write_text(text.replace(old, new))
    exe = fuzz.build(tmp_path / "out", gdir=broken)     # the other objects from the cache
    return subprocess.run([str(exe), "-runs=0", f"-artifact_prefix={tmp_path}/",
                           str(fuzz.CORPUS)], capture_output=True, text=True)


@needs_clang
def test_fuzzer_catches_a_broken_contract(tmp_path):
    """A copy of the generated C whose controller reports NaN inputs as OK must crash the
    fuzzer on the committed NaN seed."""
    res = _fuzz_broken_copy(tmp_path, "wmr_ctrl_paper.c", "status = WMR_E_NONFINITE_INPUT;",
                            "status = WMR_OK;")
    assert res.returncode != 0
    assert re.search(r"fuzz_wmr: wmr_ctrl_paper(_step)? returned", res.stderr)


@needs_clang
def test_fuzzer_catches_a_step_that_accepts_a_bad_context(tmp_path):
    """A copy whose exact step skips the check word must crash the fuzzer on the
    committed init + step seeds (refused init, a context changed after init)."""
    res = _fuzz_broken_copy(tmp_path, "wmr_ctrl_exact.c",
                            "ctx->chk[0] != wmr_ctrl_exact_law_word(ctx)", "0")
    assert res.returncode != 0
    assert "fuzz_wmr: wmr_ctrl_exact_step returned" in res.stderr


@needs_clang
def test_fuzzer_catches_a_robust_call_that_loses_the_state(tmp_path):
    """A copy of the robust variant that zeroes the state on a refused call (instead of
    returning it unchanged) must crash the fuzzer on the committed robust seeds."""
    keep = "wmr_ctrl_robust_put(cs_next, cs, 4, wmr_ctrl_robust_all_finite(cs, 4));"
    res = _fuzz_broken_copy(tmp_path, "wmr_ctrl_robust.c", keep, "")
    assert res.returncode != 0
    assert "fuzz_wmr: wmr_ctrl_robust returned" in res.stderr
    assert "state changed by a refused call" in res.stderr
