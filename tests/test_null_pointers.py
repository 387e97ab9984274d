"""Every pure entry point returns WMR_E_BAD_CTX on a NULL required pointer, never crashes,
and writes zeros to the outputs it was given (the status table of wmr.h); a state update
output keeps the state it was given (a refused call leaves the state as it was)."""
import ctypes

import numpy as np
import pytest

from codegen import clib, sampling

from _codegen_common import model

E_CTX = 5


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return ctypes.CDLL(str(clib.build_shared(tmp_path_factory.mktemp("nulllib"))))


def _pure_specs():
    return [s for s in model().functions if s.kind not in ("posture", "track")]


@pytest.mark.parametrize("real", ["double", "float"])
def test_null_pointers_give_bad_ctx_and_zero_outputs(lib, real):
    ct = ctypes.c_double if real == "double" else ctypes.c_float
    dt = np.float64 if real == "double" else np.float32
    checked = 0
    for spec in _pure_specs():
        fn = getattr(lib, f"wmr_{spec.name}" + ("" if real == "double" else "_f"))
        fn.restype = ctypes.c_int
        nin = len(spec.inputs)
        ins = [a[0].astype(dt) for a in sampling.sample_inputs(spec, 1, seed=5)]
        ports = [*spec.inputs, *spec.outputs]
        # valid call first: the inputs are good, so only the NULL makes it fail
        outs = [np.full(p.size, 7.0, dt) for p in spec.outputs]
        ptrs = [a.ctypes.data_as(ctypes.POINTER(ct)) for a in [*ins, *outs]]
        assert fn(*ptrs) == 0, spec.name
        for j in range(len(ports)):
            outs = [np.full(p.size, 7.0, dt) for p in spec.outputs]
            ptrs = [a.ctypes.data_as(ctypes.POINTER(ct)) for a in [*ins, *outs]]
            ptrs[j] = None
            assert fn(*ptrs) == E_CTX, (spec.name, ports[j].name)
            names = [p.name for p in spec.inputs]
            for k, o in enumerate(outs):
                if nin + k == j:
                    continue
                if spec.state_io is not None and spec.outputs[k].name == spec.state_io[1]:
                    src = names.index(spec.state_io[0])
                    want = ins[src] if j != src else np.full(o.size, 7.0, dt)
                    assert np.array_equal(o, want), (spec.name, ports[j].name)
                else:
                    assert not o.any(), (spec.name, ports[j].name, spec.outputs[k].name)
            checked += 1
    assert checked > 30
