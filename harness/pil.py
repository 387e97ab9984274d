"""``python -m harness.pil``: processor-in-the-loop runs of the float controller.

The float step functions run on the emulated Cortex-M4F (QEMU ``mps2-an386``, firmware
``harness/c/pil_fw.c`` with the start-up code and linker script of ``codegen/c/mcu/``);
each control period the host sends the state (and the reference jet) over UART0 and
receives the torques; the host integrates the plant with the closed-loop simulator's RK4
(``wmr_loop_rk4`` of ``harness/c/wmr_loop.c``, double, zero-order hold).  The same loop runs a second time with
the same controller code compiled for the host (float, ``harness/c/pil_ctrl.c``), and the
two trajectories are compared: the largest position deviation must stay within ``--tol``.

Scenarios (Sec. 6, :func:`harness.scenarios.scenario`, exact variant, float): ``circle``
(tracking, ``wmr_ctrl_exact_step_f`` with diag NULL) and ``forward_parking`` (posture,
``wmr_posture_step_f`` with the default goal and terminal mode, measured wheel speeds).
The controller's parameters and gains are the scenario's rounded to float; the plant uses
them in double.  Noise-free.

QEMU runs with ``-icount shift=0``: the SysTick ticks of every controller call are the same
in every run; the report gives the instructions per call (mean and largest over the run,
from the ticks and a calibration block of nops) next to the llvm-mca estimate of
``make bench``.

Exit status 0 when every run stays within the tolerance and every controller call
returned the same status on both sides, 1 otherwise, 2 on bad options.
"""
from __future__ import annotations

import argparse
import ctypes
import json
import pathlib
import struct
import subprocess
import sys

import numpy as np

from . import csim

ROOT = pathlib.Path(__file__).resolve().parents[1]
HC = ROOT / "harness" / "c"
GEN = ROOT / "generated_c"
OUT = ROOT / "build" / "pil"
SCENARIOS = ("circle", "forward_parking")
#: Default tolerance on the position deviation PIL vs host float [m].
TOL = 1e-5
#: Clock of the real-chip estimate (STM32F4-class Cortex-M4F) for the cycle report [Hz].
F_CPU = 168e6
#: The emulator: instruction counting (-icount shift=0: one instruction per virtual ns),
#: so that the SysTick ticks of a call are the same in every run.
QEMU = ["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-display", "none",
        "-monitor", "none", "-serial", "stdio", "-icount", "shift=0", "-semihosting-config",
        "enable=on,target=native"]
#: Length of the firmware's calibration block of nops (PIL_CAL_NOPS of pil_fw.c).
CAL_NOPS = 20000

_F = np.float32
_D = ctypes.POINTER(ctypes.c_double)
_FP = ctypes.POINTER(ctypes.c_float)


class PILError(RuntimeError):
    """Build, protocol or emulator failure."""


def _run(cmd):
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if p.returncode != 0:
        raise PILError(f"{' '.join(map(str, cmd))}\n{p.stderr[-3000:]}")
    return p


def build_firmware(outdir=OUT):
    """Cross-compile and link the PIL firmware; returns the ELF path."""
    from codegen import mcu
    outdir = pathlib.Path(outdir)
    (outdir / "obj").mkdir(parents=True, exist_ok=True)
    inc = ["-I", GEN, "-I", mcu.MCU_SRC, "-I", HC]
    srcs = [*sorted(GEN.glob("wmr_*_f.c")), HC / "pil_ctrl.c", HC / "pil_fw.c",
            mcu.MCU_SRC / "startup.c"]
    objs = []
    for src in srcs:
        obj = outdir / "obj" / (src.stem + ".o")
        flags = [f for f in mcu.CFLAGS if f != "-pedantic"] if src.name == "startup.c" \
            else list(mcu.CFLAGS)
        _run(["arm-none-eabi-gcc", *flags, *inc, "-c", src, "-o", obj])
        objs.append(obj)
    elf = outdir / "wmr_pil.elf"
    _run(["arm-none-eabi-gcc", *mcu.ARCH, "-O2", "-nostartfiles", "-T", mcu.MCU_SRC / "link.ld",
          "-Wl,--gc-sections", "--specs=nano.specs", "--specs=nosys.specs", "-o", elf, *objs,
          "-lm"])
    return elf


def build_host(outdir=OUT, cc="cc"):
    """The host library: generated C, the same controller glue, the simulator's RK4."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lib = outdir / "libwmr_pil_host.so"
    _run([cc, *csim.CFLAGS, "-fPIC", "-shared", "-Werror", *csim.includes(GEN), "-o", lib,
          *sorted(GEN.glob("wmr_*.c")), HC / "pil_ctrl.c", HC / "pil_host.c", *csim.LOOP_SOURCES,
          *csim.LIBS])
    return lib


class Target:
    """The firmware on QEMU, driven over UART0 (QEMU's stdio)."""

    def __init__(self, elf):
        self.proc = subprocess.Popen(
            QEMU + ["-kernel", str(elf)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)

    def _read(self, n):
        buf = b""
        while len(buf) < n:
            chunk = self.proc.stdout.read(n - len(buf))
            if not chunk:
                raise PILError("the emulator closed the UART: "
                               + self.proc.stderr.read().decode(errors="replace")[-2000:])
            buf += chunk
        return buf

    def _send(self, op, *vecs):
        payload = b"".join(np.asarray(v, dtype="<f4").tobytes() for v in vecs)
        self.proc.stdin.write(op + payload)

    def init(self, p, k):
        self._send(b"I", p, k)
        return struct.unpack("<i", self._read(4))[0]

    def _reply(self):
        st, t0, t1 = struct.unpack("<iff", self._read(12))
        return st, np.array([t0, t1], dtype=_F)

    def track(self, x, ref):
        self._send(b"T", x, ref)
        return self._reply()

    def posture(self, x):
        self._send(b"P", x)
        return self._reply()

    def ticks(self):
        """SysTick ticks of the controller calls: (last, calls, sum, largest)."""
        self._send(b"C")
        return struct.unpack("<IIII", self._read(16))

    def instructions_per_tick(self):
        """Instructions per SysTick tick, from a block of CAL_NOPS nops (with -icount
        shift=0 every instruction takes the same virtual time)."""
        self._send(b"K")
        return CAL_NOPS / struct.unpack("<I", self._read(4))[0]

    def close(self):
        try:
            self.proc.stdin.write(b"Q")
            self.proc.stdin.close()
            self.proc.wait(timeout=20)
        except (BrokenPipeError, subprocess.TimeoutExpired):
            self.proc.kill()
        return self.proc.returncode


class Host:
    """The same controller glue compiled for the host (float), plus the plant step."""

    def __init__(self, lib):
        self.lib = ctypes.CDLL(str(lib))
        self.lib.pil_ctrl_size.restype = ctypes.c_size_t
        self.c = ctypes.create_string_buffer(self.lib.pil_ctrl_size())
        self.lib.pil_rk4.argtypes = [_D, _D, _D, ctypes.c_double]

    def init(self, p, k):
        p, k = (np.ascontiguousarray(v, dtype=_F) for v in (p, k))
        return self.lib.pil_ctrl_init(self.c, p.ctypes.data_as(_FP), k.ctypes.data_as(_FP))

    def track(self, x, ref):
        x, ref = (np.ascontiguousarray(v, dtype=_F) for v in (x, ref))
        tau = np.zeros(2, dtype=_F)
        st = self.lib.pil_ctrl_track(self.c, x.ctypes.data_as(_FP), ref.ctypes.data_as(_FP),
                                     tau.ctypes.data_as(_FP))
        return st, tau

    def posture(self, x):
        x = np.ascontiguousarray(x, dtype=_F)
        tau = np.zeros(2, dtype=_F)
        st = self.lib.pil_ctrl_posture(self.c, x.ctypes.data_as(_FP), tau.ctypes.data_as(_FP))
        return st, tau

    def rk4(self, x, tau, p, h):
        tau = np.ascontiguousarray(tau, dtype=np.float64)
        self.lib.pil_rk4(x.ctypes.data_as(_D), tau.ctypes.data_as(_D), p.ctypes.data_as(_D), h)

    def reference(self, shape, t, rp):
        out = np.zeros(10)
        tt = np.array([t], dtype=np.float64)
        fn = getattr(self.lib, f"wmr_ref_{shape}")
        st = fn(tt.ctypes.data_as(_D), rp.ctypes.data_as(_D), out.ctypes.data_as(_D))
        if st != 0:
            raise PILError(f"wmr_ref_{shape} returned {st}")
        return out


def closed_loop(name, ctrl, host, t_end):
    """One run of scenario ``name`` with controller ``ctrl`` (a :class:`Target` or :class:`Host`).

    Returns
    -------
    dict
        ``x`` (n+1, 5) trajectory, ``status`` (n,) controller statuses, ``tau`` (n, 2).
    """
    from . import scenarios
    sc = scenarios.scenario(name, "exact", "float")
    p = np.array(sc.p, dtype=np.float64)
    st = ctrl.init(np.array(sc.p, dtype=_F), np.array(sc.k, dtype=_F))
    if st != 0:
        raise PILError(f"{name}: controller init returned {st}")
    n = int(round(t_end / sc.dt_ctrl))
    sub = int(round(sc.dt_ctrl / sc.dt))
    x = np.array(sc.x0, dtype=np.float64)
    rp = np.array(sc.rp, dtype=np.float64)
    traj = np.zeros((n + 1, 5))
    traj[0] = x
    status = np.zeros(n, dtype=int)
    taus = np.zeros((n, 2))
    for i in range(n):
        xf = x.astype(_F)
        if sc.reference == "posture":
            s, tau = ctrl.posture(xf)
        else:
            ref = host.reference(sc.reference, i * sc.dt_ctrl, rp).astype(_F)
            s, tau = ctrl.track(xf, ref)
        status[i] = s
        taus[i] = tau
        for _ in range(sub):
            host.rk4(x, taus[i], p, sc.dt)
        traj[i + 1] = x
    return {"x": traj, "status": status, "tau": taus}


def compare(name, target, host, t_end):
    """PIL vs host float for one scenario; returns the report entry."""
    a = closed_loop(name, target, host, t_end)
    b = closed_loop(name, host, host, t_end)
    dev = np.hypot(a["x"][:, 0] - b["x"][:, 0], a["x"][:, 1] - b["x"][:, 1])
    return {"t_end": t_end, "steps": int(len(a["status"])),
            "max_position_deviation_m": float(dev.max()),
            "max_heading_deviation_rad": float(np.abs(a["x"][:, 2] - b["x"][:, 2]).max()),
            "max_torque_deviation_Nm": float(np.abs(a["tau"] - b["tau"]).max()),
            "status_mismatches": int((a["status"] != b["status"]).sum()),
            "nonzero_status_steps": int((a["status"] != 0).sum()),
            "final_position_m": [float(v) for v in a["x"][-1, :2]],
            **_cost(target)}


def _cost(target):
    """Ticks and instructions per controller call on the target (deterministic: -icount)."""
    last, calls, total, most = target.ticks()
    per_tick = target.instructions_per_tick()
    return {"last_call_ticks": last, "calls": calls, "ticks_sum": total, "ticks_max": most,
            "instructions_per_tick": per_tick,
            "instructions_per_call_mean": total / max(calls, 1) * per_tick,
            "instructions_per_call_max": most * per_tick}


def run(scenarios=SCENARIOS, t_end=10.0, tol=TOL, outdir=OUT, log=print):
    """Build, run every scenario on the target and on the host, write ``pil.json``."""
    outdir = pathlib.Path(outdir)
    elf = build_firmware(outdir)
    host = Host(build_host(outdir))
    report = {"tol_m": tol, "scenarios": {}}
    ok = True
    for name in scenarios:
        target = Target(elf)
        try:
            r = compare(name, target, host, t_end)
        finally:
            rc = target.close()
        r["qemu_exit"] = rc
        r["within_tol"] = (r["max_position_deviation_m"] <= tol and r["status_mismatches"] == 0
                           and rc == 0)
        ok &= r["within_tol"]
        report["scenarios"][name] = r
        log(f"pil: {name:16s} {r['steps']} periods, max position deviation "
            f"{r['max_position_deviation_m']:.3g} m (tol {tol:g}), heading "
            f"{r['max_heading_deviation_rad']:.3g} rad, torque {r['max_torque_deviation_Nm']:.3g}"
            f" N m, status mismatches {r['status_mismatches']}, "
            f"{r['instructions_per_call_mean']:.0f} instructions/call (mean; largest "
            f"{r['instructions_per_call_max']:.0f}): {'ok' if r['within_tol'] else 'FAIL'}")
    report["ok"] = bool(ok)
    (outdir / "pil.json").write_text(json.dumps(report, indent=2, sort_keys=True) + "\n")
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m harness.pil", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--t-end", type=float, default=10.0, help="horizon per scenario [s]")
    ap.add_argument("--scenario", action="append", choices=SCENARIOS,
                    help="scenario to run (repeatable; default: all)")
    ap.add_argument("--tol", type=float, default=TOL, help="position tolerance [m]")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    if not args.t_end > 0 or not args.tol > 0:
        ap.error("--t-end and --tol must be > 0")
    rep = run(tuple(args.scenario or SCENARIOS), args.t_end, args.tol, args.out)
    return 0 if rep["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
