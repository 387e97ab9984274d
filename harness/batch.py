"""Many closed-loop cases per call: the batch driver ``harness/c/wmr_batch.c``.

The driver runs the loop of ``harness/c/wmr_loop.c`` -- the same code as the CSV simulator
``wmr_sim`` -- for an array of cases and returns their metrics as an array, without files.
It is a shared library (``build/harness/libwmr_batch-<hash>.so``, rebuilt when a source
changes) called through :mod:`ctypes`; :data:`CASE` and :data:`RESULT` mirror the C structs
``wmr_case`` and ``wmr_result`` and are checked against the library's own layout at load.

Metrics (per case, over the rows the CSV simulator would write: every ``out_every``
control samples, the last sample, and after a divergence the last finite state)
    ``rmse_x``, ``rmse_y``, ``rmse_theta``, ``max_position_error``, ``final_position_error``,
    ``final_theta_error`` (``|theta_e|``), ``peak_abs_tau``, ``tau_sq_integral``,
    ``settling_time`` (2 cm band, NaN if not settled), ``first_time_band``,
    ``reached_at`` (first row within ``pos_tol`` and ``th_tol``, NaN if never),
    ``ever_reached``, ``held_to_end`` (the last row is within the tolerance and the run did
    not diverge), ``held_since``, ``max_error_after_reach`` (the largest position error from
    ``reached_at`` on, NaN if never reached), ``worst_status``, ``status_count`` (control samples per
    status code 0..4, and unknown codes), ``diverged``, ``t_stop``, ``x_final``.
    The definitions are those of :mod:`harness.metrics` (tests/test_batch.py checks the
    equality on 50 cases).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import pathlib

import numpy as np

from . import csim
from .scenarios import Scenario

ROOT = csim.ROOT
C_DIR = ROOT / "harness" / "c"
BATCH_SOURCES = (*csim.LOOP_SOURCES, C_DIR / "wmr_batch.c")
#: the harness's flags (the objects are those of ``wmr_sim``: the same results) plus a
#: shared library
CFLAGS = (*csim.OBJ_FLAGS, "-shared")

#: WMR_LOOP_* of harness/c/wmr_loop.h (``robust``: the extension beyond the paper)
CONTROLLERS = {"paper": 0, "exact": 1, "kanayama": 2, "aicardi": 3, "robust": 4, "open": 5, "track": 6}
REFERENCES = {"circle": 0, "lemniscate": 1, "posture": 2, "lemniscate_tangent": 3}
PLANTS = {"derived": 0, "mujoco": 1}
NX, NP, NK, NRP, NPARK = 5, 5, 5, 4, 10  # WMR_NPARK of generated_c/wmr.h (checked at load)
NSTATUS = 6                          # status codes 0..5 (WMR_OK .. WMR_E_BAD_CTX)

CASE = np.dtype([
    ("controller", "i4"), ("precision_float", "i4"), ("reference", "i4"),
    ("rp", "f8", NRP), ("p", "f8", NP), ("p_ctrl", "f8", NP), ("k", "f8", NK), ("x0", "f8", NX),
    ("goal", "f8", 3), ("park", "f8", NPARK), ("have_park", "i4"), ("park_mode", "i4"),
    ("speed_pose", "i4"),
    ("d_min", "f8"),
    ("dt", "f8"), ("dt_ctrl", "f8"), ("t_end", "f8"), ("tau_max", "f8"), ("out_every", "i8"),
    ("noise_power", "f8", 2), ("noise_dt", "f8"), ("seed", "u8"),
    ("kx", "f8"), ("ky", "f8"), ("kth", "f8"), ("gamma", "f8"), ("ak", "f8"), ("ah", "f8"),
    ("kw", "f8"), ("bound_pos", "f8"), ("bound_omega", "f8"), ("pos_tol", "f8"),
    ("th_tol", "f8"), ("settle_band", "f8"),
    ("robust_g", "f8", 4), ("chi_max", "f8", 2), ("b_range", "f8", 2),
    ("plant", "i4"), ("mj_model", "S256"), ("mu", "f8"), ("cone_elliptic", "i4"),
    ("ideal_contact", "i4"), ("rotor_J", "f8"), ("wheel_J", "f8"), ("tau_stall", "f8"),
    ("omega_free", "f8"), ("enc_cpr", "i8"), ("heading_wrap", "i4"), ("delay", "i4"),
    ("slip_tol", "f8"), ("open_tau", "f8", 6), ("have_track_gains", "i4"),
    ("track_gains", "f8", 9), ("tail_window", "f8")], align=True)

RESULT = np.dtype([
    ("diverged", "i4"), ("reason", "u8"), ("t_stop", "f8"), ("rows", "i8"),
    ("control_samples", "i8"), ("steps", "i8"), ("parked_samples", "i8"),
    ("turn_samples", "i8"),
    ("status_count", "i8", NSTATUS + 1), ("worst_status", "i4"),
    ("rmse_x", "f8"), ("rmse_y", "f8"), ("rmse_theta", "f8"), ("max_position_error", "f8"),
    ("final_position_error", "f8"), ("final_theta_error", "f8"), ("peak_abs_tau", "f8"),
    ("tau_sq_integral", "f8"), ("settling_time", "f8"), ("first_time_band", "f8"),
    ("reached_at", "f8"), ("held_since", "f8"), ("ever_reached", "i4"), ("held_to_end", "i4"),
    ("max_error_after_reach", "f8"),
    ("x_final", "f8", NX), ("peak_slip", "f8"), ("last_slip_t", "f8"), ("slip_samples", "i8"),
    ("peak_cone", "f8"), ("peak_abs_tau_applied", "f8"), ("tail_mean_error", "f8"),
    ("tail_max_error", "f8")], align=True)

#: scalar metrics of :data:`RESULT` (``reason`` is a C pointer and is not reported)
METRICS = tuple(n for n in RESULT.names if n not in ("reason", "status_count", "x_final"))

POS_TOL = 0.01                       # m
TH_TOL = float(np.radians(1.0))      # rad
SETTLE_BAND = 0.02                   # m, as harness.metrics.SETTLE_BAND
HOLD_TOL = 0.02                      # m: once reached, a held posture run never leaves this disc
TRACK_TOL = 0.05                     # m: final position error of a successful tracking run
TAIL_WINDOW = 10.0                   # s: the tail metrics (as harness.metrics.TAIL_WINDOW)


class BatchError(ValueError):
    """A case the loop refuses (the message names the case and the problem)."""


def build(cc=None):
    """Compile the batch library against the generated C; return its path (one build at a
    time in a process: threads that ask together share it)."""
    with csim.BUILD_LOCK:
        return _build(cc)


def _build(cc):
    gdir = csim.generated_dir()
    header = gdir / "wmr.h"
    if not header.is_file():
        raise csim.BuildError(f"{header} not found: run `make codegen` first")
    cc = cc or os.environ.get("CC", "cc")
    return csim.link_cached("libwmr_batch", ".so", BATCH_SOURCES, ("-shared",), cc, gdir,
                            "the batch driver")


def generated_hash():
    """sha256 of the generated C (file names and contents) the driver links."""
    gdir = csim.generated_dir()
    h = hashlib.sha256()
    for p in sorted([*gdir.glob("*.c"), *gdir.glob("*.h")]):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


_LIBS = {}


def _layout_ok(lib):
    buf = ctypes.create_string_buffer(4096)
    n = lib.wmr_batch_layout(buf, ctypes.c_size_t(len(buf)))
    if n >= len(buf):
        raise csim.BuildError("wmr_batch_layout: buffer too small")
    c = dict(item.split(":") for item in buf.value.decode().split(","))
    for struct, dt in (("wmr_case", CASE), ("wmr_result", RESULT)):
        fields = [k.split(".", 1)[1] for k in c if k.startswith(struct + ".")]
        if fields != list(dt.names):
            raise csim.BuildError(f"{struct}: C fields {fields} != Python mirror {dt.names}")
        for name in dt.names:
            if int(c[f"{struct}.{name}"]) != dt.fields[name][1]:
                raise csim.BuildError(f"{struct}.{name}: C offset {c[f'{struct}.{name}']} != "
                                      f"Python mirror {dt.fields[name][1]}")
        if int(c[f"size.{struct}"]) != dt.itemsize:
            raise csim.BuildError(f"sizeof {struct}: C {c[f'size.{struct}']} != {dt.itemsize}")


def load(path=None):
    """The batch library (built if needed, loaded once per process, layout checked)."""
    if path is None and "default" in _LIBS:
        return _LIBS["default"]     # built and checked once per process
    default = path is None
    path = str(path or build())
    if path not in _LIBS:
        lib = ctypes.CDLL(path)
        lib.wmr_batch_layout.restype = ctypes.c_int
        lib.wmr_batch_layout.argtypes = (ctypes.c_char_p, ctypes.c_size_t)
        lib.wmr_batch_run.restype = ctypes.c_int
        lib.wmr_batch_run.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p,
                                      ctypes.POINTER(ctypes.c_long))
        lib.wmr_batch_check.restype = ctypes.c_char_p
        lib.wmr_batch_check.argtypes = (ctypes.c_void_p,)
        _layout_ok(lib)
        _LIBS[path] = lib
    if default:
        _LIBS["default"] = _LIBS[path]
    return _LIBS[path]


def cases(sc: Scenario, n=1, **columns):
    """``n`` cases equal to ``sc`` except the given columns.

    Parameters
    ----------
    sc : Scenario
        The base case (controller, reference, plant, gains, numerics).
    n : int
    **columns
        Fields of :data:`CASE` with one value or one value per case (``x0`` of shape
        ``(n, 5)``, ``p_ctrl`` of shape ``(n, 5)``, ``tau_max`` of shape ``(n,)``, ...).
        ``p_ctrl`` defaults to ``sc.p_ctrl``, else ``p`` (the controller knows the plant); ``controller`` and
        ``reference`` may be given by name.

    Returns
    -------
    numpy.ndarray of :data:`CASE`
    """
    a = np.zeros(n, CASE)
    g = sc.baseline_gains
    base = {"controller": CONTROLLERS[sc.controller], "precision_float": int(sc.precision == "float"),
            "reference": REFERENCES[sc.ref_code], "rp": sc.rp, "p": sc.p,
            "p_ctrl": sc.p if sc.p_ctrl is None else sc.p_ctrl,
            "k": sc.k, "x0": sc.x0, "dt": sc.dt, "dt_ctrl": sc.dt_ctrl, "t_end": sc.t_end,
            "tau_max": sc.tau_max, "out_every": sc.out_every, "noise_power": sc.noise_power,
            "noise_dt": sc.noise_dt, "seed": sc.seed,
            "kx": g.get("kanayama_kx", 0.0), "ky": g.get("kanayama_ky", 0.0),
            "kth": g.get("kanayama_kth", 0.0), "gamma": g.get("aicardi_gamma", 0.0),
            "ak": g.get("aicardi_k", 0.0), "ah": g.get("aicardi_h", 0.0), "kw": sc.inner_kw,
            "goal": sc.goal, "park": sc.park or (0.0,) * NPARK, "have_park": int(bool(sc.park)),
            "park_mode": int(sc.posture_mode == "park"), "d_min": sc.d_min,
            "speed_pose": int(sc.speed_estimate == "pose"),
            "bound_pos": sc.bound_pos, "bound_omega": sc.bound_omega, "pos_tol": POS_TOL,
            "th_tol": TH_TOL, "settle_band": SETTLE_BAND,
            "robust_g": sc.robust_g, "chi_max": sc.chi_max, "b_range": sc.b_range,
            "plant": PLANTS[sc.plant],
            "mj_model": sc.mj_model.encode() if sc.plant == "mujoco" else b"",
            "mu": sc.mu, "cone_elliptic": int(sc.cone == "elliptic"),
            "ideal_contact": int(sc.contact == "ideal"), "rotor_J": sc.rotor_J,
            "wheel_J": sc.wheel_J, "tau_stall": sc.motor[0] if sc.motor else 0.0,
            "omega_free": sc.motor[1] if sc.motor else 0.0, "enc_cpr": sc.encoder,
            "heading_wrap": int(sc.heading_sensor == "wrapped"), "delay": sc.delay,
            "slip_tol": sc.slip_tol, "open_tau": sc.open_tau,
            "have_track_gains": int(bool(sc.track_gains)), "tail_window": TAIL_WINDOW,
            "track_gains": sc.track_gains or (0.0,) * 9}
    if "p" in columns and "p_ctrl" not in columns:
        columns["p_ctrl"] = columns["p"]
    for name in columns:
        if name not in CASE.names:
            raise KeyError(f"unknown case field {name!r}")
    for key, val in {**base, **columns}.items():
        if key == "controller" and isinstance(val, str):
            val = CONTROLLERS[val]
        if key == "reference" and isinstance(val, str):
            val = REFERENCES[val]
        a[key] = val
    return a


def check(case_array, lib=None):
    """Raise :class:`BatchError` naming the first case the loop would refuse."""
    c = np.ascontiguousarray(case_array, dtype=CASE)
    lib = lib or load()
    for i in range(len(c)):
        msg = lib.wmr_batch_check(c[i:i + 1].ctypes.data).decode()
        if msg:
            raise BatchError(f"case {i}: {msg}")


def run(case_array, lib=None):
    """Run the cases; returns their :data:`RESULT` array (same order).

    Raises
    ------
    BatchError
        If the loop refuses a case (nothing is run then).
    """
    c = np.ascontiguousarray(case_array, dtype=CASE)
    out = np.zeros(len(c), RESULT)
    lib = lib or load()
    bad = ctypes.c_long(-1)
    st = lib.wmr_batch_run(c.ctypes.data, len(c), out.ctypes.data, ctypes.byref(bad))
    if st != 0:
        i = bad.value
        msg = lib.wmr_batch_check(c[i:i + 1].ctypes.data).decode()
        raise BatchError(f"case {i}: {msg}")
    return out
