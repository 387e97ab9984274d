"""No undefined behaviour in the generated C (UBSan, valgrind).

* Valid inputs (the sampling domain, |D| >= 0.05, and small |D| down to 2e-6) and every
  rejected input (NaN, +-Inf, zero or negative parameters, D = 0):
  no UBSan report at all, including ``float-divide-by-zero`` (the guards run before anything
  divides).
* Absurd but finite inputs (1e+-300): allowed to divide by an underflowed quantity, which
  C99 Annex F / IEEE 754 defines (+-Inf or NaN, reported as WMR_E_NONFINITE_OUTPUT); no
  other UBSan report.
"""
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GEN = ROOT / "generated_c"

SCRIPT = r'''
import sys
import numpy as np
from codegen import clib, sampling
from derive.model import build_model
m = build_model()
lib = clib.WMRLib(sys.argv[1], m.functions)
FUNCS = [f for f in m.functions if f.kind not in ("posture", "track")]   # plain arrays
def phase(name):
    sys.stderr.write("@@phase " + name + "\n"); sys.stderr.flush()
phase("valid")
for spec in FUNCS:
    for real in ("double", "float"):
        ins = sampling.sample_inputs(spec, 200, 1)
        st, _ = lib.call(spec.name, ins, real)
        assert (st == 0).all()
        if spec.singular_denominator:
            small = sampling.sample_inputs(spec, 200, 2, d_floor=2e-6)
            names = [p.name for p in spec.inputs]
            x, ref = small[names.index("x")], small[names.index("ref")]
            if spec.state_io:   # robust variant: at xi1e = 0, D = theta_r' - chi1 (1 + k1 c1)
                ic = names.index(spec.state_io[0])
                chi = [i for i, n in enumerate(spec.inputs[ic].names) if n.startswith("chi")]
                small[ic][:, chi] = 0.0
            ref[:, 6] = x[:, 2]
            ref[:, 7] = np.geomspace(2e-6, 1e-2, 200) * np.where(np.arange(200) % 2, 1, -1)
            lib.call(spec.name, small, real)
            ref[:, 7] = 0.0
            st, _ = lib.call(spec.name, small, real)
            assert (st == 2).all()
        for j, port in enumerate(spec.inputs):
            for val in (np.nan, np.inf, -np.inf, 0.0, -1.0):
                b = [a[:3].copy() for a in ins]
                b[j][:, :] = val
                lib.call(spec.name, b, real)
phase("extreme")
for spec in FUNCS:
    ins = sampling.sample_inputs(spec, 3, 3)
    for real in ("double", "float"):
        for j, port in enumerate(spec.inputs):
            for val in (1e300, 1e-300, 1e30, 1e-30, -1e300):
                b = [a.copy() for a in ins]
                b[j][:, :] = val
                lib.call(spec.name, b, real)
phase("end")
'''


@pytest.fixture(scope="module")
def ubsan_lib(tmp_path_factory):
    out = tmp_path_factory.mktemp("ubsan") / "libwmr_ubsan.so"
    srcs = sorted(str(p) for p in GEN.glob("*.c"))
    subprocess.run(["gcc", "-std=c99", "-O1", "-g", "-fPIC", "-shared",
                    "-fsanitize=undefined,float-divide-by-zero,float-cast-overflow",
                    "-fno-sanitize-recover=all", "-fsanitize-recover=float-divide-by-zero",
                    "-o", str(out), *srcs, "-lm"], check=True, capture_output=True)
    return out


def test_no_undefined_behaviour(ubsan_lib, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT), UBSAN_OPTIONS="print_stacktrace=0")
    p = subprocess.run([sys.executable, "-c", SCRIPT, str(ubsan_lib)], env=env,
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    err = p.stderr
    assert "@@phase end" in err
    valid = err.split("@@phase valid", 1)[1].split("@@phase extreme", 1)[0]
    extreme = err.split("@@phase extreme", 1)[1].split("@@phase end", 1)[0]
    assert "runtime error" not in valid, valid
    for line in extreme.splitlines():
        if "runtime error" in line:
            assert "division by zero" in line, line
