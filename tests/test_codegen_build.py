"""Static properties of the generated C: strict compiles (gcc, clang), cppcheck, no heap and
no mutable globals, a real single-precision build (ARM objects link no double helper), the
fixed API of wmr.h, deterministic generation and a working check-generated."""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from codegen import cpost
from codegen.__main__ import check
from codegen.mcu import ARCH, FORBIDDEN
from codegen.registry import GenerateContext

from derive.model import build_model


def model():
    return build_model()

ROOT = pathlib.Path(__file__).resolve().parents[1]
GEN = ROOT / "generated_c"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
#: beyond the strict set: warnings MCU projects commonly add (also clean)
EXTRA = ["-Wconversion", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes",
         "-Wcast-qual", "-Wundef", "-Wfloat-equal", "-Wredundant-decls", "-Wvla"]
DOUBLE_SRC = sorted(p for p in GEN.glob("wmr_*.c") if not p.stem.endswith("_f"))
FLOAT_SRC = sorted(GEN.glob("wmr_*_f.c"))

API = """
int wmr_ctrl_paper(const double x[5], const double ref[10], const double p[5], const double k[5], double tau[2], double diag[7]);
int wmr_ctrl_exact(const double x[5], const double ref[10], const double p[5], const double k[5], double tau[2], double diag[7]);
int wmr_plant(const double x[5], const double tau[2], const double p[5], double xdot[5]);
int wmr_T(const double x[5], const double p[5], double z[5]);
int wmr_Tinv(const double z[5], const double p[5], double x[5]);
int wmr_body_vel(const double x[5], const double p[5], double vw[2]);
int wmr_ref_circle(const double t[1], const double rp[4], double ref[10]);
int wmr_ref_lemniscate(const double t[1], const double rp[4], double ref[10]);
int wmr_ctrl_paper_step(const wmr_ctx *ctx, const double x[5], const double ref[10], double tau[2], double *diag);
int wmr_ctrl_exact_step(const wmr_ctx *ctx, const double x[5], const double ref[10], double tau[2], double *diag);
int wmr_posture_step(const wmr_ctx *ctx, wmr_state *st, const double x[5], double tau[2], double *diag);
int wmr_init(wmr_ctx *ctx, const double p[WMR_NP], const double k[WMR_NK]);
int wmr_set_goal(wmr_ctx *ctx, const double goal[3]);
int wmr_set_park(wmr_ctx *ctx, const double park[WMR_NPARK]);
int wmr_set_period(wmr_ctx *ctx, double dt);
int wmr_state_init(const wmr_ctx *ctx, wmr_state *st);
int wmr_goal_frame(const double x[5], const double goal[3], double xg[5]);
int wmr_wheel_speeds(const double x[5], const double pose_prev[3], const double dt[1], const double p[5], double omega[2]);
"""
#: the functions of the context file (no kernel of their own)
CTX_API = ("wmr_init", "wmr_set_goal", "wmr_set_park", "wmr_set_period", "wmr_state_init",
           "wmr_set_torque_limit", "wmr_set_motor", "wmr_set_track_gains",
           "wmr_set_track_period", "wmr_apply_limits", "wmr_track_limits")
MACROS = {"WMR_NX": "5", "WMR_NREF": "10", "WMR_NP": "5", "WMR_NK": "5", "WMR_NTAU": "2",
          "WMR_NDIAG": "7", "WMR_NZ": "5", "WMR_NRP": "4", "WMR_DIAG_D": "0",
          "WMR_DIAG_XI1E": "1", "WMR_DIAG_Z1": "2", "WMR_DIAG_Z2": "3", "WMR_DIAG_Z3": "4",
          "WMR_DIAG_ETA_E": "5", "WMR_DIAG_V": "6", "WMR_OK": "0", "WMR_E_NONFINITE_INPUT": "1",
          "WMR_E_SINGULAR": "2", "WMR_E_NONFINITE_OUTPUT": "3", "WMR_E_BAD_PARAM": "4",
          "WMR_E_BAD_CTX": "5", "WMR_PHI2_MAX": "1e3", "WMR_NPARK": "10",
          "WMR_NDIAG_POSTURE": "8", "WMR_DIAG_MODE": "7", "WMR_MODE_LAW": "0",
          "WMR_MODE_PARKED": "1"}


def exported_api():
    """Every public symbol the library must export, double and float."""
    names = set(CTX_API)
    for f in model().functions:
        if f.kind == "posture":
            names.add("wmr_posture_step")
            continue
        if f.kind == "track":
            names.add("wmr_track_step")
            continue
        names.add(f"wmr_{f.name}")
        if f.kind == "controller":
            names.add(f"wmr_{f.name}_step")
    return {n + s for n in names for s in ("", "_f")}


#: The library's internal symbols (not in wmr.h): the check words of the context and the
#: state, defined once in wmr_ctx.c and called by the tracking and posture steps.
INTERNAL = {n + s for n in ("wmr_internal_ctx_ok", "wmr_internal_track_ok",
                            "wmr_internal_apply_limits",
                            "wmr_internal_cfg_word", "wmr_internal_pos_word",
                            "wmr_internal_trk_word") for s in ("", "_f")}


def _compile(cc, srcs, flags, outdir):
    subprocess.run([cc, *flags, "-I", str(GEN), "-c", *map(str, srcs)], check=True,
                   cwd=outdir, capture_output=True, text=True)
    return sorted(pathlib.Path(outdir).glob("*.o"))


@pytest.fixture(scope="module")
def host_objects(tmp_path_factory):
    out = tmp_path_factory.mktemp("objs")
    return _compile("gcc", DOUBLE_SRC + FLOAT_SRC, STRICT, out)


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_strict_compile(cc, tmp_path):
    _compile(cc, DOUBLE_SRC, STRICT + EXTRA, tmp_path)
    (tmp_path / "f").mkdir()
    _compile(cc, FLOAT_SRC, STRICT + EXTRA + ["-Wdouble-promotion", "-Wfloat-conversion"],
             tmp_path / "f")


def test_cppcheck_clean():
    p = subprocess.run(["cppcheck", "--enable=all", "--std=c99", "--error-exitcode=1",
                        "--suppress=missingIncludeSystem", "--suppress=unusedFunction",
                        "--inline-suppr", "-q", "-I", str(GEN), str(GEN)],
                       capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "" and p.stderr.strip() == "", p.stderr


def test_only_math_h_and_no_heap():
    for src in sorted(GEN.glob("wmr*.[ch]")):
        text = src.read_text()
        includes = re.findall(r"#\s*include\s*([<\"][^>\"]+[>\"])", text)
        # <stdint.h> is a freestanding header (the check words' exact-width integers)
        assert set(includes) <= {"<math.h>", "<stdint.h>", '"wmr.h"'}, (src.name, includes)
        for word in ("malloc", "calloc", "realloc", "free(", "alloca", "casadi_mem"):
            assert word not in text, (src.name, word)


def test_no_mutable_globals_and_only_api_exported(host_objects):
    exported = set()
    for obj in host_objects:
        out = subprocess.run(["nm", str(obj)], capture_output=True, text=True,
                             check=True).stdout
        for line in out.splitlines():
            parts = line.split()
            kind, sym = parts[-2], parts[-1]
            assert kind.upper() not in ("D", "B", "C", "G", "S", "V"), (obj.name, line)
            if kind == "T":
                exported.add(sym)
            if kind == "U":
                if sym.startswith("wmr_"):          # the posture mode calls the library
                    assert sym in exported_api() | INTERNAL, line
                    assert sym.endswith("_f") == obj.stem.endswith("_f"), (obj.name, sym)
                    continue
                assert re.fullmatch(r"(sin|cos|sincos|sqrt|fabs|tan|atan2|fmax|fmin|ceil)f?"
                                    r"|memset|memcpy", sym), line
                if obj.stem.endswith("_f"):
                    assert sym in ("sinf", "cosf", "sincosf", "sqrtf", "fabsf", "tanf",
                                   "atan2f", "fmaxf", "fminf", "memset", "memcpy"), (obj.name, sym)
    assert exported == exported_api() | INTERNAL
    header = (GEN / "wmr.h").read_text()
    assert not any(n in header for n in INTERNAL)        # not part of the API


@pytest.mark.parametrize("opt", ["-O2", "-Os", "-O0"])
def test_float_objects_are_single_precision_on_cortex_m4f(opt, tmp_path):
    objs = _compile("arm-none-eabi-gcc", FLOAT_SRC,
                    [*ARCH, *[f for f in STRICT if f != "-O2"], opt, "-Wdouble-promotion"],
                    tmp_path)
    assert len(objs) == len(FLOAT_SRC)
    for obj in objs:
        out = subprocess.run(["arm-none-eabi-nm", str(obj)], capture_output=True, text=True,
                             check=True).stdout
        syms = [line.split()[-1] for line in out.splitlines() if line.strip()]
        bad = [s for s in syms if FORBIDDEN.match(s) or s.startswith("__aeabi_d")
               or s in ("__aeabi_f2d", "__muldf3", "sin", "cos")]
        assert not bad, (obj.name, bad)
        assert any(s in ("sinf", "cosf") for s in syms) or any(
            n in obj.name for n in ("body_vel", "ctx", "posture"))


def test_header_api_is_fixed():
    header = (GEN / "wmr.h").read_text()
    for line in API.strip().splitlines():
        assert line in header, line
        fl = line.replace("double", "float").replace("(", "_f(", 1)
        for t in ("wmr_ctx", "wmr_state"):
            fl = fl.replace(f"{t} *", f"{t}_f *")
        assert fl in header, fl
    for name, val in MACROS.items():
        assert re.search(rf"#define {name} {re.escape(val)}\b", header), name


def test_equation_numbers_in_generated_comments():
    for spec in model().functions:
        for suffix in ("", "_f"):
            text = (GEN / f"wmr_{spec.name}{suffix}.c").read_text()
            assert f"Equations: {spec.equations}." in text
    assert all(f"Equations: {s.equations}." in (GEN / "wmr.h").read_text()
               for s in model().functions)


def test_generation_is_deterministic(tmp_path):
    """The files of `python -m codegen` in another process with another hash seed are
    those rendered here, and name no path or time."""
    first = GenerateContext(model()).render()
    seed = "4711" if os.environ.get("PYTHONHASHSEED") != "4711" else "0"
    d = tmp_path / "out"
    env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-m", "codegen", "--out", str(d)], check=True,
                   env=env, cwd=tmp_path, capture_output=True)
    out = {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*"))
           if p.is_file()}
    assert {k: v.decode() for k, v in out.items()} == first
    for name, text in first.items():
        for bad in (str(ROOT), str(tmp_path), "/tmp/", "/home/", "/work/", "/usr/"):
            assert bad not in text, (name, bad)
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\b\d\d:\d\d:\d\d\b", text), name


def test_committed_files_are_current():
    assert check(GEN) == 0


def test_check_generated_detects_drift(tmp_path, capsys):
    work = tmp_path / "g"
    shutil.copytree(GEN, work)
    assert check(work) == 0
    victim = work / "wmr_ctrl_exact.c"
    victim.write_text(victim.read_text().replace("a01", "a02", 1))
    (work / "wmr_stale.c").write_text("/* stale */\n")
    (work / "wmr_T_f.c").unlink()
    capsys.readouterr()
    assert check(work) == 1
    out = capsys.readouterr().out
    assert "wmr_ctrl_exact.c differs" in out
    assert "stale" in out and "wmr_stale.c" in out
    assert "missing" in out and "wmr_T_f.c" in out


def test_float_postprocessing_and_whitelist():
    src = "a0=5.0000000000000000e-01;\na1=-2.;\na2=sin(a0);\na3=sqrt(a1);\n"
    out = cpost.to_float(src)
    assert out == "a0=5.0000000000000000e-01f;\na1=-2.f;\na2=sinf(a0);\na3=sqrtf(a1);\n"
    cpost.validate(out, {"sinf", "sqrtf"}, "float")
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.validate("a0=1.5;", set(), "float")           # double literal
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.validate("a0=sin(a1);", {"sin"}, "float")      # double libm call
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.validate("a0=casadi_mystery(a1);", {"sinf"}, "float")
    with pytest.raises(cpost.UnexpectedCasadiOutput):
        cpost.validate("a0=global_state;", set(), "double")


def test_the_host_library_is_rebuilt_when_a_source_header_or_flag_changes(tmp_path, monkeypatch):
    """codegen.clib keeps one build per content: the same sources and flags load the kept
    library; a changed source, header or flag gives a new build, with the new behaviour."""
    import ctypes
    from codegen import clib
    monkeypatch.setattr(clib, "CACHE", tmp_path / "cache")
    src = tmp_path / "src"
    src.mkdir()
    (src / "v.h").write_text("#define V 1\n")
    (src / "v.c").write_text('#include "v.h"\nint v(void);\nint v(void) { return V; }\n')

    calls = []

    def value(**kw):
        calls.append(1)                 # a folder per load (one path is dlopen'ed once)
        lib = clib.build_shared(tmp_path / f"out{len(calls)}", src, **kw)
        return ctypes.CDLL(str(lib)).v(), len(list(clib.CACHE.glob("*.so")))
    assert value() == (1, 1)
    assert value() == (1, 1)                        # kept: nothing compiled
    (src / "v.h").write_text("#define V 2\n")
    assert value() == (2, 2)
    (src / "v.c").write_text('#include "v.h"\nint v(void);\nint v(void) { return -V; }\n')
    assert value() == (-2, 3)
    assert value(extra=("-DV_UNUSED=1",)) == (-2, 4)
