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
    assert pm["stack_measured"] <= 512
    # the text of controller + mode + context against 8 KiB is reported (not met since the
    # check words: generated_c/README.md gives the figure)
    assert pm["within_budget"] == (pm["ctrl_mode_ctx_text"] <= 8 * 1024)
    assert pm["ctrl_mode_ctx_text"] <= 9 * 1024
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


def test_float_firmware_with_every_macro_links_no_double_helper(mcu_build, tmp_path):
    """The programs of codegen/c/mcu/programs.c, one of them using every real-valued
    macro of wmr.h (the NAME_F forms), link no double helper (nm of the ELF); the same
    program with the double macros does -- the check can fail."""
    _, out = mcu_build
    progs = json.loads((out / "size.json").read_text())["programs"]
    assert set(progs) == set(mcu.PROGRAMS)
    for name, r in progs.items():
        assert r["double_helpers"] == [], (name, r["double_helpers"])
        assert 0 < r["library_text"] < r["text"], name
    header = (mcu.ROOT / "generated_c" / "wmr.h").read_text()
    used = mcu.macros_header(header).count("WMR_USE(")
    assert used >= 30 and "WMR_USE(WMR_PHI2_MAX_F)" in mcu.macros_header(header)
    bad = mcu.programs(tmp_path, double_macros=True)["macros"]["double_helpers"]
    assert "__aeabi_f2d" in bad and any(s.startswith("__aeabi_dcmp") for s in bad), bad


def test_readme_reports_the_program_sizes(mcu_build):
    import pathlib
    import re
    _, out = mcu_build
    progs = json.loads((out / "size.json").read_text())["programs"]
    readme = (pathlib.Path(__file__).resolve().parents[1] / "generated_c" / "README.md").read_text()
    for name in ("step", "track", "posture"):
        r = progs[name]
        row = re.search(rf"^\| `{name}` program \|[^|]*\| (\d+) B \| (\d+) B \|", readme, re.M)
        assert row, name
        assert (int(row.group(1)), int(row.group(2))) == (r["library_text"], r["text"]), name
