"""generated_c/ as a library a build system consumes: the consumer project tests/consumer/
is configured and built with CMake three ways (add_subdirectory, installed package via
find_package(wmr CONFIG), pkg-config) on the host, and cross-compiled for the Cortex-M4F
with the generated toolchain file; the README's control-loop example is what it builds."""
import os
import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GEN = ROOT / "generated_c"
CONSUMER = ROOT / "tests" / "consumer"
TOOLCHAIN = GEN / "cmake" / "arm-none-eabi-cortex-m4f.cmake"


def _run(cmd, env=None):
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                       env={**os.environ, **(env or {})})
    assert p.returncode == 0, f"{' '.join(map(str, cmd))}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    return p.stdout


def _configure_build(build, *defs, env=None, src=CONSUMER):
    _run(["cmake", "-S", src, "-B", build, "-DCMAKE_BUILD_TYPE=Release", *defs], env=env)
    _run(["cmake", "--build", build, "-j", "2"], env=env)


def _check_programs(build):
    out = _run([build / "control_loop"])
    mt = re.fullmatch(r"faults (\d+) V (\S+) xi1e (\S+) eta_e (\S+)\n", out)
    assert mt and int(mt.group(1)) == 0, out
    assert 0 <= float(mt.group(2)) < 1e-2
    out = _run([build / "double_build"])
    assert float(out.split()[1]) < 1e-12, out


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    """The library built from generated_c/CMakeLists.txt and installed into a temp prefix."""
    tmp = tmp_path_factory.mktemp("wmr_install")
    _configure_build(tmp / "build", src=GEN)
    _run(["cmake", "--install", tmp / "build", "--prefix", tmp / "prefix"])
    return tmp / "prefix"


def test_add_subdirectory(tmp_path):
    _configure_build(tmp_path / "b", "-DWMR_VIA=subdir")
    _check_programs(tmp_path / "b")


def test_installed_package_layout(prefix):
    libdir = next(p for p in (prefix / "lib", prefix / "lib64") if p.exists())
    for f in ("libwmr.a", "libwmr_f.a", "cmake/wmr/wmrConfig.cmake",
              "cmake/wmr/wmrConfigVersion.cmake", "cmake/wmr/wmrTargets.cmake",
              "pkgconfig/wmr.pc", "pkgconfig/wmr_f.pc"):
        assert (libdir / f).exists(), f
    assert (prefix / "include" / "wmr.h").read_text() == (GEN / "wmr.h").read_text()
    # the float archive holds only float code: every exported entry point ends in _f
    syms = _run(["nm", "-g", "--defined-only", libdir / "libwmr_f.a"])
    names = re.findall(r" T (\w+)", syms)
    assert names and all(n.endswith("_f") for n in names), names


def test_find_package(prefix, tmp_path):
    _configure_build(tmp_path / "b", "-DWMR_VIA=package", f"-DCMAKE_PREFIX_PATH={prefix}")
    _check_programs(tmp_path / "b")


def test_find_package_rejects_a_wrong_major_version(prefix, tmp_path):
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(v C)\nfind_package(wmr 99 CONFIG REQUIRED)\n")
    p = subprocess.run(["cmake", "-S", tmp_path / "src", "-B", tmp_path / "b",
                        f"-DCMAKE_PREFIX_PATH={prefix}"], capture_output=True, text=True)
    assert p.returncode != 0 and "wmr" in p.stderr


def test_pkg_config(prefix, tmp_path):
    pcdir = next(p for p in prefix.glob("lib*/pkgconfig"))
    env = {"PKG_CONFIG_PATH": str(pcdir)}
    _configure_build(tmp_path / "b", "-DWMR_VIA=pkgconfig", env=env)
    _check_programs(tmp_path / "b")
    # and by hand: cc $(pkg-config --cflags --libs wmr_f)
    flags = _run(["pkg-config", "--cflags", "--libs", "wmr_f"], env=env).split()
    exe = tmp_path / "by_hand"
    _run(["cc", "-std=c99", "-O2", "-o", exe, GEN / "examples" / "control_loop.c", *flags])
    assert _run([exe]).startswith("faults 0 ")


def test_cross_compile_cortex_m4f(tmp_path):
    _configure_build(tmp_path / "b", "-DWMR_VIA=subdir", f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}")
    elf = tmp_path / "b" / "control_loop"
    head = _run(["arm-none-eabi-readelf", "-h", elf])
    assert "ARM" in head and "hard-float ABI" in head
    attrs = _run(["arm-none-eabi-readelf", "-A", elf])
    assert "Tag_CPU_name: \"7E-M\"" in attrs or "Cortex-M4" in attrs or "v7E-M" in attrs, attrs
    assert "VFPv4-D16" in attrs
    # the float library contains no double-precision helper
    lib = tmp_path / "b" / "wmr" / "libwmr_f.a"
    undef = _run(["arm-none-eabi-nm", "-u", lib])
    assert not re.search(r"__aeabi_d|__aeabi_f2d|\b(sin|cos)\b", undef), undef


def _compile_commands(build):
    import json
    return {pathlib.Path(c["file"]).name: c["command"]
            for c in json.loads((build / "compile_commands.json").read_text())}


def test_no_build_type_gives_the_documented_flags(tmp_path):
    """Without CMAKE_BUILD_TYPE the library is built with -O2 (RelWithDebInfo at the top
    level; -O2 on the wmr targets as a subproject of a build without a type)."""
    _run(["cmake", "-S", GEN, "-B", tmp_path / "top", "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"])
    cmd = _compile_commands(tmp_path / "top")["wmr_track_f.c"]
    assert " -O2 " in cmd and " -O3" not in cmd, cmd
    assert "RelWithDebInfo" in (tmp_path / "top" / "CMakeCache.txt").read_text()
    _run(["cmake", "-S", CONSUMER, "-B", tmp_path / "sub", "-DWMR_VIA=subdir",
          "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"])
    cmds = _compile_commands(tmp_path / "sub")
    assert " -O2" in cmds["wmr_track_f.c"], cmds["wmr_track_f.c"]
    assert " -O2" not in cmds["control_loop.c"]       # the parent's own targets: its choice


def test_cross_build_defaults_give_the_documented_program_sizes(tmp_path):
    """The toolchain file and the default build type, as a user runs them: sections per
    function and --gc-sections; a tracking-only program linked against the installed
    float archive holds exactly the library code codegen/mcu.py measures (size.json,
    the README's table)."""
    from codegen import mcu
    b = tmp_path / "m4f"
    _run(["cmake", "-S", GEN, "-B", b, f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}",
          "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"])
    _run(["cmake", "--build", b, "-j", "2"])
    cmd = _compile_commands(b)["wmr_track_f.c"]
    for flag in ("-O2", "-ffunction-sections", "-fdata-sections", "-mfloat-abi=hard"):
        assert flag in cmd, (flag, cmd)
    cache = (b / "CMakeCache.txt").read_text()
    assert "--gc-sections" in cache
    lib = b / "libwmr_f.a"
    ref = mcu.programs(tmp_path / "ref")
    for name in ("track", "posture"):
        elf = tmp_path / f"{name}.elf"
        _run(["arm-none-eabi-gcc", *mcu.ARCH, "-O2", "-g", "-DNDEBUG", "-std=c99",
              "-ffunction-sections", "-fdata-sections", f"-DWMR_PROGRAM_{name.upper()}",
              "-I", GEN, mcu.MCU_SRC / "programs.c", lib, "--specs=nano.specs",
              "--specs=nosys.specs", "-Wl,--gc-sections", "-lm", "-o", elf])
        assert mcu.linked_text(elf, mcu.code_symbols(lib)) == ref[name]["library_text"], name
