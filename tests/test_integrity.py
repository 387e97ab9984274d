"""Integrity of the context and the state: every function that takes them refuses, with
WMR_E_BAD_CTX and zero torque, a struct whose fields were changed after init other than
through a setter, a zeroed struct (a step before init), and accepts it again once the field
holds its value again (a refusal changes nothing).  The field layout comes from the
compiler (offsetof in a small C program), the structs are opaque buffers otherwise."""
import ctypes
import math
import subprocess

import numpy as np
import pytest

from codegen import clib
from derive import params as P

OK, E_CTX = 0, 5
NBUF = 4096
CTX_REALS = ("p", 5), ("k", 5), ("goal", 3), ("park", 10), ("dt", 1), ("kt", 9), ("lim", 3), ("h", 1)
STATE_FIELDS = ("mode", "have_prev", "turned", "prev", "turn", "have_apr", "apr", "apr_T",
                "apr_t", "apr_hold", "trk_init", "trk_nuf", "trk_chi", "trk_wh")
INTS = {"mode", "have_prev", "turned", "have_apr", "trk_init"}
#: the fields of the context each function reads (and so checks), as wmr.h documents
_LAW, _TRK = ("p", "k"), ("p", "k", "kt", "lim", "h")
READS = {"ctrl_exact_step": _LAW, "ctrl_paper_step": _LAW, "track_step": _TRK,
         "track_limits": _TRK, "apply_limits": _TRK,
         "posture_step": tuple(f for f, _ in CTX_REALS)}
#: the fields of the state the tracking step reads (the posture step reads all)
TRACK_STATE = ("trk_init", "trk_nuf", "trk_chi", "trk_wh")


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return ctypes.CDLL(str(clib.build_shared(tmp_path_factory.mktemp("integrity"))))


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    """{(struct, field): (offset, size)} of both builds, from offsetof."""
    d = tmp_path_factory.mktemp("layout")
    lines = ['#include <stddef.h>', '#include <stdio.h>', '#include "wmr.h"', "int main(void) {"]
    for t in ("wmr_ctx", "wmr_ctx_f"):
        for f, _ in CTX_REALS:
            lines.append(f'  printf("{t} {f} %zu %zu\\n", offsetof({t}, {f}), '
                         f'sizeof((({t} *)0)->{f}));')
    for t in ("wmr_state", "wmr_state_f"):
        for f in STATE_FIELDS:
            lines.append(f'  printf("{t} {f} %zu %zu\\n", offsetof({t}, {f}), '
                         f'sizeof((({t} *)0)->{f}));')
    lines += ["  return 0;", "}"]
    (d / "layout.c").write_text("\n".join(lines) + "\n")
    subprocess.run(["cc", "-std=c99", f"-I{clib.GENERATED}", "-o", str(d / "layout"),
                    str(d / "layout.c")], check=True)
    out = subprocess.run([str(d / "layout")], capture_output=True, text=True, check=True).stdout
    return {(t, f): (int(o), int(s)) for t, f, o, s in (ln.split() for ln in out.splitlines())}


class API:
    def __init__(self, lib, real):
        self.real, self.lib = real, lib
        self.ct = ctypes.c_double if real == "double" else ctypes.c_float
        self.sfx = "" if real == "double" else "_f"

    def fn(self, name):
        f = getattr(self.lib, f"wmr_{name}{self.sfx}")
        f.restype = ctypes.c_int
        return f

    def arr(self, v):
        return (self.ct * len(v))(*[self.ct(float(a)) for a in v])

    def ctx(self):
        c = ctypes.create_string_buffer(NBUF)
        assert self.fn("init")(c, self.arr(P.table1().as_tuple()),
                               self.arr(P.table2("posture").as_tuple())) == OK
        assert self.fn("set_goal")(c, self.arr([0.5, -0.3, 0.2])) == OK
        assert self.fn("set_track_period")(c, self.ct(1e-3)) == OK
        return c

    def state(self, c):
        s = ctypes.create_string_buffer(NBUF)
        assert self.fn("state_init")(c, s) == OK
        return s

    def calls(self, c, s):
        """Status of every function that takes a context (and a state), on (c, s)."""
        x, ref = self.arr([0.1, 0.2, 0.3, 1.0, 0.5]), self.arr([0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0])
        out = {}
        for name in ("ctrl_exact_step", "ctrl_paper_step"):
            tau = (self.ct * 2)(7.0, 7.0)
            out[name] = (self.fn(name)(c, x, ref, tau, None), tuple(tau))
        tau = (self.ct * 2)(7.0, 7.0)
        out["track_step"] = (self.fn("track_step")(c, s, x, ref, tau, None), tuple(tau))
        tau = (self.ct * 2)(7.0, 7.0)
        out["posture_step"] = (self.fn("posture_step")(c, s, x, tau, None), tuple(tau))
        lim = (self.ct * 4)(7.0, 7.0, 7.0, 7.0)
        out["track_limits"] = (self.fn("track_limits")(c, lim), tuple(lim[:2]))
        tau = (self.ct * 2)(0.1, 0.1)
        out["apply_limits"] = (self.fn("apply_limits")(c, x, tau, None), tuple(tau))
        return out


@pytest.fixture(params=("double", "float"))
def api(lib, request):
    return API(lib, request.param)


def _changed(raw, off, size, api, is_int):
    """A different value in one field (a new bit pattern)."""
    if is_int:
        v = ctypes.c_int.from_buffer(raw, off)
        v.value = v.value + 7
        return
    arr = (api.ct * (size // ctypes.sizeof(api.ct))).from_buffer(raw, off)
    arr[0] = -arr[0] * 1.5 - 0.25 if arr[0] == 0 or math.isfinite(arr[0]) else 1.0


def test_one_field_of_the_context_changed_after_init_is_refused(api, layout):
    t = "wmr_ctx" + api.sfx
    base = api.ctx()
    s = api.state(base)
    good = api.calls(base, s)
    assert all(st == OK for st, _ in good.values()), good
    for f, n in CTX_REALS:
        off, size = layout[(t, f)]
        step = size // n
        for i in range(n):
            c = ctypes.create_string_buffer(base.raw, NBUF)
            _changed(c, off + i * step, step, api, False)
            s = api.state(base)
            res = api.calls(c, s)
            for name, (st, out) in res.items():
                reads_it = f in READS[name]
                if reads_it:
                    assert st == E_CTX and all(v == 0 for v in out), (f, i, name, st, out)
                else:
                    assert st == OK, (f, i, name, st)      # a field it does not read
            # every setter refuses it too, and leaves it as it is
            before = c.raw
            assert api.fn("set_goal")(c, api.arr([0, 0, 0])) == E_CTX
            assert api.fn("set_torque_limit")(c, api.ct(1.0)) == E_CTX
            assert api.fn("set_track_period")(c, api.ct(1e-3)) == E_CTX
            assert api.fn("state_init")(c, ctypes.create_string_buffer(NBUF)) == E_CTX
            assert c.raw == before


def test_the_examples_of_a_changed_context_and_a_step_before_init(api, layout):
    """ctx.p[0] = -0.05 and ctx.k[0] = -2.5 after init; a zeroed and a 0xA5-filled struct."""
    t = "wmr_ctx" + api.sfx
    for f, v in (("p", -0.05), ("k", -2.5), ("p", 0.06), ("k", 2.6)):
        c = api.ctx()
        off, _ = layout[(t, f)]
        api.ct.from_buffer(c, off).value = v
        st, tau = api.calls(c, api.state(api.ctx()))["ctrl_exact_step"]
        assert st == E_CTX and tau == (0, 0), (f, v)
    for fill in (0x00, 0xA5):
        c = ctypes.create_string_buffer(bytes([fill]) * NBUF, NBUF)
        s = ctypes.create_string_buffer(bytes([fill]) * NBUF, NBUF)
        res = api.calls(c, s)
        assert all(st == E_CTX for st, _ in res.values()), res


def test_one_field_of_the_state_changed_by_the_caller_is_refused(api, layout):
    """After some posture and tracking steps, any one state field written by the caller:
    both stateful steps refuse the state; restored, the steps run again."""
    t = "wmr_state" + api.sfx
    c = api.ctx()
    assert api.fn("set_torque_limit")(c, api.ct(0.5)) == OK     # the approach fields in use
    s = api.state(c)
    x = api.arr([0.1, 0.2, 0.3, 1.0, 0.5])
    for _ in range(5):
        tau = (api.ct * 2)()
        assert api.fn("posture_step")(c, s, x, tau, None) == OK
    for f in STATE_FIELDS:
        off, size = layout[(t, f)]
        n = 1 if f in INTS else size // ctypes.sizeof(api.ct)
        for i in range(n):
            bad = ctypes.create_string_buffer(s.raw, NBUF)
            _changed(bad, off + i * (size // n), size // n, api, f in INTS)
            keep = bad.raw
            res = api.calls(c, bad)
            st, out = res["posture_step"]
            assert st == E_CTX and all(v == 0 for v in out), (f, i, st)
            st, out = res["track_step"]
            if f in TRACK_STATE:
                assert st == E_CTX and all(v == 0 for v in out), (f, i, st)
                assert bad.raw == keep                   # a refused state is not touched
            else:
                assert st == OK, (f, i, st)              # not a field the tracking step reads
    # unchanged: still accepted (the steps reseal what they advance)
    res = api.calls(c, s)
    assert res["track_step"][0] == OK and res["posture_step"][0] == OK


def test_a_copy_is_a_valid_context_and_the_setters_reseal(api, layout):
    """What is not caught, by design: a byte copy of an initialised context or state is
    valid (copies are how contexts are stored); a change through a setter is not a
    corruption."""
    c = api.ctx()
    copy = ctypes.create_string_buffer(c.raw, NBUF)
    s = api.state(c)
    assert all(st == OK for st, _ in api.calls(copy, s).values())
    assert api.fn("set_torque_limit")(copy, api.ct(0.3)) == OK
    st, tau = api.calls(copy, api.state(copy))["track_step"]
    assert st == OK and np.all(np.abs(tau) <= 0.3 + 1e-6)
