"""``python -m codegen.mcu``: Cortex-M4F build, QEMU run of the golden vectors, size.json
and the controller's budget; a corrupted golden vector makes the run fail."""
import json

import pytest

from codegen import mcu


@pytest.fixture(scope="module")
def mcu_build(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcu")
    rc = mcu.build(out)
    return rc, out


def test_mcu_run_passes(mcu_build):
    rc, out = mcu_build
    log = (out / "qemu.log").read_text()
    assert rc == 0, log
    assert "mcu: PASS" in log


def test_size_report_and_budget(mcu_build):
    _, out = mcu_build
    rep = json.loads((out / "size.json").read_text())
    fns = rep["functions"]
    from derive.model import build_model
    assert set(fns) == {f.name for f in build_model().functions} | {"ctx"}
    for name, r in fns.items():
        for key in ("text", "data", "bss", "stack_static", "stack_measured"):
            assert isinstance(r[key], int), (name, key)
        assert r["data"] == 0 and r["bss"] == 0, name
        assert r["stack_measured"] >= r["stack_static"] - 16, name
        assert not any(mcu.FORBIDDEN.match(s) for s in r["undefined"]), (name, r["undefined"])
        if name == "track":     # compared with the host's float build: may be bit-equal
            assert 0 <= r["float_err_max_target"] <= mcu.FLOAT_TOL, name
        elif name != "ctx":     # the posture sequence compares torques on the target
            assert 0 < r["float_err_max_target"] <= mcu.FLOAT_TOL, name
    pm = rep["posture_mode"]
    assert pm["ctrl_mode_ctx_text"] <= 8 * 1024 and pm["stack_measured"] <= 512
    assert pm["modes_covered"] == [0, 1, 2]       # law, parked and turn ran on the target
    ce = fns["ctrl_exact"]
    assert ce["text"] <= 8 * 1024
    assert ce["stack_static"] <= 512 and ce["stack_measured"] <= 512
    assert rep["budget_ok"] is True
    assert rep["elf_double_helpers"] == []
    assert (out / "golden.c").exists()


def test_golden_mismatch_fails(tmp_path):
    assert mcu.build(tmp_path / "bad", corrupt_golden=True) != 0
    assert "mismatch" in (tmp_path / "bad" / "qemu.log").read_text()


def test_readme_reports_the_measured_sizes(mcu_build):
    import pathlib
    import re
    _, out = mcu_build
    rep = json.loads((out / "size.json").read_text())["functions"]
    readme = (pathlib.Path(__file__).resolve().parents[1] / "generated_c" / "README.md")
    rows = re.findall(r"^\| `wmr_(\w+)_f` \| (\d+) \| (\d+) \| (\d+) \| (\d+) \| (\d+) \|$",
                      readme.read_text(), flags=re.M)
    assert {r[0] for r in rows} == set(rep)
    for name, *vals in rows:
        r = rep[name]
        assert [int(v) for v in vals] == [r["text"], r["data"], r["bss"], r["stack_static"],
                                          r["stack_measured"]], name
