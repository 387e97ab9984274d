"""Scenarios of Sec. 6 of the paper, their validation, and the simulator's scenario files.

Every number of Tables 1 and 2 and of eqs. (74)-(75) is read from :mod:`derive.params`
and ``derive/tables.toml``; only the choices the paper leaves open are set here, each
with its reason:

Choices (all settable per run)
------------------------------
Horizons
    Tracking runs last one full period of the reference, ``2 pi / w`` (circle 125.7 s,
    lemniscate 157.1 s); posture runs last :data:`POSTURE_HORIZON` = 30 s.
Integration
    Fixed-step RK4 with ``dt`` = 1 ms; controller period ``dt_ctrl`` = 1 ms, zero-order
    hold on the torques; no torque saturation (``tau_max`` = 0) unless asked for.
Heading reference
    ``theta_r(t) = theta_r0 + thetadot_r t`` with ``thetadot_r`` = 5 rad/s (Table 2) and
    ``theta_r0`` = 0 (``tables.toml [references]``, the paper does not state it).
Noise
    The paper gives a "signal power" P per wheel.  The usual band-limited white-noise
    reading (Simulink's block) draws a new zero-mean Gaussian sample every ``noise_dt``
    and holds it, with variance ``P / noise_dt``; ``noise_dt`` defaults to the controller
    period (1 ms), so P = 0.01 gives a standard deviation of 3.16 rad/s.  Fixed seed
    :data:`NOISE_SEED`; one PRNG stream per wheel (splitmix64 + Box-Muller, in the C).
Divergence
    A run stops (and is marked diverged) at the first non-finite state, ``|x0|`` or
    ``|y0|`` beyond ``bound_pos`` = 100 m, or a wheel speed beyond ``bound_omega`` =
    1e4 rad/s.

Baselines
---------
``kanayama`` (tracking) -- Kanayama, Kimura, Miyazaki, Noguchi, ICRA 1990: gains
(Kx, Ky, Ktheta) = (10 1/s, 64 1/m^2, 16 1/m), their simulation values as commonly
quoted (10 1/s, 6.4e-3 1/cm^2, 0.16 1/cm) in SI units (not checked against the original
text here).  It tracks the path (74)/(75) with its *tangent*
heading (a feasible reference), not the 5 rad/s spin, so its theta error is measured
against the tangent heading.
``aicardi`` (posture) -- Aicardi, Casalino, Bicchi, Balestrino, IEEE RAM 1995: gains
(gamma, k, h) = (3, 6, 1), the values of the paper's simulations as reproduced in the
later literature (we could not consult the original text here).
Both drive the wheels through an inverse-dynamics wheel-speed loop of bandwidth
``inner_kw`` = 50 1/s (see ``harness/c/wmr_sim.c``).
"""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field, replace

from derive import params as P

SCENARIOS = ("circle", "lemniscate", "forward_parking", "parallel_parking")
#: ``open``: open loop, tau_i = A_i + B_i sin(w_i t) (``open_tau``), for checking the plants
CONTROLLERS = ("paper", "exact", "robust", "kanayama", "aicardi", "open", "track")
#: the variants generated from the derivation (``robust`` is an extension beyond the paper)
BACKSTEPPING = ("paper", "exact", "robust")
HEADINGS = ("rate", "tangent")
BASELINE = {"circle": "kanayama", "lemniscate": "kanayama",
            "forward_parking": "aicardi", "parallel_parking": "aicardi"}
PRECISIONS = ("double", "float")
POSTURE_MODES = ("park", "raw")
SPEED_ESTIMATES = ("pose", "measured")
PLANTS = ("derived", "mujoco")
ROBOTS = ("paper", "burger")
CONES = ("elliptic", "pyramidal")
WHEELS = ("sphere", "cylinder")
CONTACTS = ("soft", "ideal")
#: how the controller receives the heading: as the plant integrates it, or wrapped to
#: (-pi, pi] as an IMU or odometry gives it
HEADING_SENSORS = ("continuous", "wrapped")
SLIP_TOL = 0.01                 # m/s: a wheel whose contact point slides faster slips

POSTURE_HORIZON = 30.0          # s
DT = 1e-3                       # s, RK4 step
DT_CTRL = 1e-3                  # s, controller period
OUT_EVERY = 10                  # control samples per CSV row (10 ms)
NOISE_SEED = 20240607
#: the per-wheel torque limit of the limited runs (make sim, the studies): 1.5 N m, the
#: lowest limit under which the robust variant recovers from the Sec. 6 start on the derived
#: plant.  It is no traction figure: the Table 1 robot's drive wheels carry about 15 N each,
#: so a floor with mu = 1 passes at most about 0.74 N m per wheel at rest and less under
#: acceleration (docs/results.md, "Traction"); on MuJoCo these runs slip.
TAU_MAX_LIMITED = 1.5
BOUND_POS = 100.0               # m
BOUND_OMEGA = 1e4               # rad/s
INNER_KW = 50.0                 # 1/s, bandwidth of the baselines' wheel-speed loop

#: Kanayama et al. (1990), Sec. 5 simulation gains in SI units (Kx 1/s, Ky 1/m^2, Ktheta 1/m).
KANAYAMA_GAINS = {"kanayama_kx": 10.0, "kanayama_ky": 64.0, "kanayama_kth": 16.0}
#: Aicardi et al. (1995) gains (gamma, k, h).
AICARDI_GAINS = {"aicardi_gamma": 3.0, "aicardi_k": 6.0, "aicardi_h": 1.0}

#: Noise "signal power" of Sec. 6 per scenario, (right, left) wheel.
NOISE_POWER = {"circle": (0.0, 0.0), "lemniscate": (0.01, 0.05),
               "forward_parking": (0.0, 0.0), "parallel_parking": (0.015, 0.001)}


from derive.constants import (DEFAULT_B_RANGE as ROBUST_B_RANGE,  # noqa: E402
                              DEFAULT_CHI_MAX as ROBUST_CHI_MAX, DEFAULT_RGAINS as ROBUST_G)


class InvalidScenario(ValueError):
    """A scenario (file or command line) that must not run without ``--force``."""


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: plant, controller, reference, numerics and output.

    Attributes
    ----------
    name : str
        Scenario name (one of :data:`SCENARIOS` or a user name).
    controller : str
        ``paper``, ``exact``, ``kanayama`` or ``aicardi``.
    reference : str
        ``circle``, ``lemniscate`` or ``posture``.
    x0 : tuple of float
        Initial state (x0, y0, theta, omega_r, omega_l).
    p : tuple of float
        Physical parameters (r, L, m, I, d), L the half track.
    k : tuple of float
        Gains k1..k5 (used by paper/exact).
    rp : tuple of float
        Reference parameters (A, w, theta_r0, theta_r_rate); unused for posture.
    posture_mode : str
        ``park`` (the library's posture mode ``wmr_posture_step``: the exact law in the goal
        frame with the terminal mode; the default of the ``exact`` posture scenarios) or
        ``raw`` (the law (62)/(69) alone on the state in the goal frame, for the
        reproduction and for ``paper``).
    goal : tuple of float
        Posture goal pose (x_g, y_g, theta_g); the world origin by default.
    park : tuple of float
        Terminal-mode parameters (pos_in, pos_out, th_in, th_out, w_in, k_d, k_p,
        phi2_park, phi2_turn, th_turn); empty: the library's defaults (``WMR_PARK_DEFAULT_*`` of
        ``generated_c/wmr.h``).
    speed_estimate : str
        ``pose`` (the posture mode estimates the wheel speeds from successive poses,
        ``wmr_set_period``; the default with ``posture_mode=park``) or ``measured`` (the
        noisy wheel-speed readings go to the law).
    d_min : float
        > 0 emulates, in the harness, an absolute threshold ``|D| < d_min`` on top of the
        library's singularity test (zero torque, status 2); 0 = off.
    """

    name: str
    controller: str
    reference: str
    x0: tuple
    p: tuple
    k: tuple
    rp: tuple = (0.0, 0.0, 0.0, 0.0)
    precision: str = "double"
    t_end: float = 10.0
    dt: float = DT
    dt_ctrl: float = DT_CTRL
    tau_max: float = 0.0
    noise_power: tuple = (0.0, 0.0)
    noise_dt: float = DT_CTRL
    seed: int = NOISE_SEED
    out_every: int = OUT_EVERY
    bound_pos: float = BOUND_POS
    bound_omega: float = BOUND_OMEGA
    baseline_gains: dict = field(default_factory=dict)
    inner_kw: float = INNER_KW
    forced: bool = False
    posture_mode: str = "raw"
    goal: tuple = (0.0, 0.0, 0.0)
    park: tuple = ()
    d_min: float = 0.0
    speed_estimate: str = "measured"
    #: what the controller believes (None: the plant's ``p``)
    p_ctrl: tuple | None = None
    #: robust variant (extension): (c1, c2, l_o, gamma_b), integrator bounds, b_hat range
    #: relative to the controller's r/(2L)
    robust_g: tuple = ROBUST_G
    chi_max: tuple = ROBUST_CHI_MAX
    b_range: tuple = ROBUST_B_RANGE
    #: heading reference: ``rate`` (theta_r0 + theta_r' t, Table 2) or ``tangent`` (circle only:
    #: the path's tangent, a feasible reference)
    heading: str = "rate"
    #: the plant: ``derived`` (RK4 of the generated wmr_plant, eq. (13)) or ``mujoco`` (the
    #: robot's MJCF on MuJoCo: contact, friction, load transfer; ``dt`` is its timestep)
    plant: str = "derived"
    #: the robot description (robots/): None = Table 1 as the paper has it (on MuJoCo: the
    #: ``paper`` robot); ``paper`` or ``burger`` set p, the wheels' and rotors' inertia, the
    #: motor and the encoder from the description
    robot: str | None = None
    mu: float = 1.0             # MuJoCo: friction of the wheels on the floor
    cone: str = "elliptic"      # MuJoCo: friction cone
    wheel: str = "sphere"       # MuJoCo: wheel geometry
    contact: str = "soft"       # MuJoCo: ``ideal``: contact that cannot slip (model check)
    rotor_J: float = 0.0        # motor rotor inertia reflected to each wheel [kg m^2]
    wheel_J: float = 0.0        # derived plant: each wheel's spin inertia [kg m^2]
    motor: tuple = ()           # (tau_stall [N m], omega_free [rad/s]); (): no motor line
    encoder: int = 0            # counts per wheel revolution; 0: exact wheel speeds
    heading_sensor: str = "continuous"
    delay: int = 0              # 1: one control period of compute delay
    slip_tol: float = SLIP_TOL
    open_tau: tuple = (0.0,) * 6   # open loop: (A_r, B_r, w_r, A_l, B_l, w_l)
    track_gains: tuple = ()     # tracking mode: WMR_KT_* gains; (): the library's defaults

    @property
    def mj_model(self):
        """The MJCF file the MuJoCo plant loads (robot ``paper`` unless another is set)."""
        from robots.mjcf import path
        return str(path(self.robot or "paper", self.wheel))

    @property
    def ref_code(self):
        """The reference the C loop evaluates: ``lemniscate_tangent`` for the lemniscate with
        its tangent heading, else :attr:`reference`."""
        if self.reference == "lemniscate" and self.heading == "tangent":
            return "lemniscate_tangent"
        return self.reference

    @property
    def task(self):
        return "posture" if self.reference == "posture" else "tracking"

    def with_(self, **kw):
        """A copy with some fields replaced."""
        return replace(self, **kw)

    def to_lines(self, out):
        """The ``key=value`` lines of the C simulator's scenario file."""
        def vec(v):
            return ",".join(repr(float(a)) for a in v)
        lines = [f"# scenario {self.name}", f"controller={self.controller}",
                 f"precision={self.precision}", f"reference={self.ref_code}",
                 f"x0={vec(self.x0)}", f"p={vec(self.p)}", f"k={vec(self.k)}",
                 f"rp={vec(self.rp)}", f"dt={self.dt!r}", f"dt_ctrl={self.dt_ctrl!r}",
                 f"t_end={self.t_end!r}", f"tau_max={self.tau_max!r}",
                 f"noise_power_r={float(self.noise_power[0])!r}",
                 f"noise_power_l={float(self.noise_power[1])!r}",
                 f"noise_dt={self.noise_dt!r}", f"seed={int(self.seed)}",
                 f"out_every={int(self.out_every)}", f"bound_pos={self.bound_pos!r}",
                 f"bound_omega={self.bound_omega!r}", f"inner_kw={self.inner_kw!r}",
                 f"forced={int(bool(self.forced))}", f"posture_mode={self.posture_mode}",
                 f"goal={vec(self.goal)}", f"d_min={self.d_min!r}",
                 f"speed_estimate={self.speed_estimate}"]
        if self.park:
            lines.append(f"park={vec(self.park)}")
        if self.p_ctrl is not None:
            lines.append(f"p_ctrl={vec(self.p_ctrl)}")
        if self.controller == "robust":
            lines += [f"robust_g={vec(self.robust_g)}", f"chi_max={vec(self.chi_max)}",
                      f"b_range={vec(self.b_range)}"]
        lines += [f"{k}={float(v)!r}" for k, v in sorted(self.baseline_gains.items())]
        lines += [f"plant={self.plant}", f"rotor_J={self.rotor_J!r}", f"wheel_J={self.wheel_J!r}",
                  f"encoder={int(self.encoder)}", f"heading_sensor={self.heading_sensor}",
                  f"delay={int(self.delay)}", f"slip_tol={self.slip_tol!r}",
                  f"motor={vec(self.motor) if self.motor else 'off'}", f"mu={self.mu!r}",
                  f"cone={self.cone}", f"contact={self.contact}", f"wheel={self.wheel}"]
        if self.robot is not None:
            lines.append(f"robot={self.robot}")
        if self.controller == "open":
            lines.append(f"open_tau={vec(self.open_tau)}")
        if self.track_gains:
            lines.append(f"track_gains={vec(self.track_gains)}")
        if self.plant == "mujoco":
            lines.append(f"mj_model={self.mj_model}")
        lines.append(f"out={out}")
        return lines


def _posture_start(entry):
    return (float(entry["x"]), float(entry["y"]), math.radians(float(entry["theta_deg"])), 0.0, 0.0)


def reference_params(shape):
    """(A, w, theta_r0, theta_r_rate) of eq. (74)/(75) and Table 2, from tables.toml."""
    ref = P.load_tables()["references"][shape]
    rate = P.table2_extra("tracking")["theta_r_d"]["value"]
    return (float(ref["A"]), float(ref["w"]), float(ref["theta_r0"]), float(rate))


def scenario(name, controller, precision="double", **overrides):
    """The standard scenario ``name`` of Sec. 6 for ``controller``.

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS`.
    controller : str
        ``paper``, ``exact`` or the scenario's baseline (``kanayama`` / ``aicardi``).
    precision : {"double", "float"}
    **overrides
        Any :class:`Scenario` field.

    Returns
    -------
    Scenario
    """
    if name not in SCENARIOS:
        raise InvalidScenario(f"unknown scenario {name!r}; expected one of {', '.join(SCENARIOS)}")
    allowed = ("paper", "exact", BASELINE[name], "open") + (
        ("robust", "track") if BASELINE[name] == "kanayama" else ())
    if controller not in allowed:
        raise InvalidScenario(f"controller {controller!r} does not apply to {name}; expected "
                              f"{', '.join(allowed)}")
    p = P.table1().as_tuple()
    if name in ("circle", "lemniscate"):
        k = P.table2("tracking").as_tuple()
        extra = P.table2_extra("tracking")
        x0 = _posture_start(extra["initial_posture"])
        rp = reference_params(name)
        t_end = 2.0 * math.pi / rp[1]
        reference = name
        bg = dict(KANAYAMA_GAINS) if controller == "kanayama" else {}
    else:
        k = P.table2("posture").as_tuple()
        x0 = _posture_start(P.table2_extra("posture")[name])
        rp = (0.0, 0.0, 0.0, 0.0)
        t_end = POSTURE_HORIZON
        reference = "posture"
        bg = dict(AICARDI_GAINS) if controller == "aicardi" else {}
    mode = "park" if (reference == "posture" and controller == "exact") else "raw"
    sc = Scenario(name=name, controller=controller, reference=reference, x0=x0, p=p, k=k,
                  rp=rp, precision=precision, t_end=t_end, noise_power=NOISE_POWER[name],
                  baseline_gains=bg, posture_mode=mode,
                  speed_estimate="pose" if mode == "park" else "measured")
    return sc.with_(**overrides) if overrides else sc


def problems(sc: Scenario):
    """Every reason ``sc`` is invalid, as readable strings (empty: valid).

    Checks the numerics (steps, horizon, noise), the names, the physical parameters, and
    for the backstepping controllers the conditions of the paper: C1 of Theorem 3,
    ``(k1+k2)^2 - 4(1+k1 k2) > 0`` (:meth:`derive.params.Gains.theorem3_c1`), which makes
    the eigenvalues of the heading loop (70) real so that ``xi1e`` does not overshoot; for
    tracking C1 of Prop. 5, ``|theta_r'(0)| > k1 |theta(0) - theta_r(0)|`` (48); for posture
    ``theta(0) != 0`` (Theorem 3, C2: D = -k1 theta is the denominator of (62)).
    """
    out = []

    def finite(v):
        return isinstance(v, (int, float)) and math.isfinite(v)

    if sc.controller not in CONTROLLERS:
        out.append(f"unknown controller {sc.controller!r} (expected {', '.join(CONTROLLERS)})")
    if sc.reference not in ("circle", "lemniscate", "posture"):
        out.append(f"unknown reference {sc.reference!r} (expected circle, lemniscate, posture)")
    if sc.precision not in PRECISIONS:
        out.append(f"unknown precision {sc.precision!r} (expected double, float)")
    for key in ("dt", "dt_ctrl", "t_end", "noise_dt"):
        v = getattr(sc, key)
        if not finite(v) or v <= 0:
            out.append(f"{key}={v!r} must be a finite number > 0")
    if not out:
        ratio = sc.dt_ctrl / sc.dt
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
            out.append(f"dt_ctrl={sc.dt_ctrl} must be an integer multiple of dt={sc.dt}")
        if sc.t_end / sc.dt > 1e9:
            out.append("t_end/dt exceeds 1e9 steps")
    if not finite(sc.tau_max) or sc.tau_max < 0:
        out.append(f"tau_max={sc.tau_max!r} must be >= 0 (0 = no saturation)")
    if len(sc.noise_power) != 2 or not all(finite(v) and v >= 0 for v in sc.noise_power):
        out.append(f"noise powers {sc.noise_power!r} must be two finite numbers >= 0")
    if not (isinstance(sc.out_every, int) and sc.out_every >= 1):
        out.append(f"out_every={sc.out_every!r} must be a positive integer")
    if len(sc.x0) != 5 or not all(finite(v) for v in sc.x0):
        out.append(f"x0={sc.x0!r} must be 5 finite numbers")
    try:
        P.Physical(*sc.p)
    except (P.InvalidParameter, TypeError) as exc:
        out.append(f"physical parameters: {exc}")
    if sc.p_ctrl is not None:
        try:
            P.Physical(*sc.p_ctrl)
        except (P.InvalidParameter, TypeError) as exc:
            out.append(f"p_ctrl (the controller's parameters): {exc}")
    if sc.controller == "robust":
        g = sc.robust_g
        if len(g) != 4 or not all(finite(v) for v in g) or not (
                g[0] >= 0 and g[1] >= 0 and g[2] > 0 and g[3] >= 0):
            out.append(f"robust_g={g!r} = (c1, c2, l_o, gamma_b) needs 4 finite numbers, "
                       "c1, c2, gamma_b >= 0, l_o > 0")
        if len(sc.chi_max) != 2 or not all(isinstance(v, (int, float)) and v > 0 for v in sc.chi_max):
            out.append(f"chi_max={sc.chi_max!r} needs 2 numbers > 0 (inf: no bound)")
        b = sc.b_range
        if len(b) != 2 or not all(finite(v) for v in b) or not 0 < b[0] < b[1]:
            out.append(f"b_range={b!r} needs 0 < lo < hi (relative to the controller's r/(2L))")
        if sc.reference == "posture":
            out.append("robust is a tracking controller; it needs a circle or lemniscate reference")
    if sc.heading not in HEADINGS:
        out.append(f"heading={sc.heading!r} (expected {', '.join(HEADINGS)})")
    if sc.controller in BACKSTEPPING:
        try:
            gains = P.Gains(*sc.k)
        except (P.InvalidParameter, TypeError) as exc:
            out.append(f"gains: {exc}")
            gains = None
        if gains is not None and gains.theorem3_c1() <= 0:
            out.append(f"gains violate condition C1 of Theorem 3: (k1+k2)^2 - 4(1+k1 k2) = "
                       f"{gains.theorem3_c1():.6g} <= 0")
        if gains is not None and len(sc.x0) == 5 and all(finite(v) for v in sc.x0):
            if sc.reference == "posture" and len(sc.goal) == 3:
                dth = math.atan2(math.sin(sc.x0[2] - sc.goal[2]), math.cos(sc.x0[2] - sc.goal[2]))
                if dth == 0.0:
                    out.append("posture start with theta(0) = theta_g: D = -k1 (theta(0) - "
                               "theta_g) = 0, the control (62) is singular (Theorem 3, C2)")
            elif len(sc.rp) == 4 and all(finite(v) for v in sc.rp):
                lhs = abs(sc.rp[3])
                rhs = gains.k1 * abs(sc.x0[2] - sc.rp[2])
                if not lhs > rhs:
                    out.append(f"tracking start violates condition C1 of Prop. 5 (48): "
                               f"|theta_r'(0)| = {lhs:.6g} <= k1 |theta(0) - theta_r(0)| = {rhs:.6g}")
    if sc.controller == "track" and sc.reference == "posture":
        out.append("track is the tracking mode; it needs a circle or lemniscate reference "
                   "(posture: controller exact with posture_mode=park)")
    if sc.track_gains and (len(sc.track_gains) != 9 or not all(
            math.isfinite(g) and (g > 0 or (i == 4 and g == 0))
            for i, g in enumerate(sc.track_gains))):
        out.append("track_gains needs 9 finite gains k_x, k_theta, k_y, l_y, k_iy, k_v, k_i, "
                   "l_f, l_w, all > 0 except k_iy >= 0")
    if sc.controller == "kanayama" and sc.reference == "posture":
        out.append("kanayama is a tracking controller; it needs a circle or lemniscate reference")
    if sc.controller == "aicardi" and sc.reference != "posture":
        out.append("aicardi is a posture regulator; it needs the posture reference")
    if sc.controller in ("kanayama", "aicardi") and sc.precision != "double":
        out.append("the baselines run in double only")
    if sc.reference != "posture" and (len(sc.rp) != 4 or not all(finite(v) for v in sc.rp)):
        out.append(f"rp={sc.rp!r} must be 4 finite numbers")
    if sc.posture_mode not in POSTURE_MODES:
        out.append(f"unknown posture_mode {sc.posture_mode!r} (expected park, raw)")
    elif sc.posture_mode == "park" and not (sc.controller == "exact"
                                            and sc.reference == "posture"):
        out.append("posture_mode=park needs controller exact and the posture reference")
    if sc.speed_estimate not in SPEED_ESTIMATES:
        out.append(f"unknown speed_estimate {sc.speed_estimate!r} (expected pose, measured)")
    elif sc.speed_estimate == "pose" and sc.posture_mode != "park":
        out.append("speed_estimate=pose needs posture_mode=park (the posture mode estimates "
                   "the wheel speeds)")
    if len(sc.goal) != 3 or not all(finite(v) for v in sc.goal):
        out.append(f"goal={sc.goal!r} must be 3 finite numbers x_g,y_g,theta_g")
    out.extend(park_problems(sc.park))
    if not finite(sc.d_min) or sc.d_min < 0:
        out.append(f"d_min={sc.d_min!r} must be >= 0 (0 = off)")
    out.extend(plant_problems(sc))
    return out


def plant_problems(sc: Scenario):
    """Why the plant, robot, actuator and sensor settings of ``sc`` are invalid."""
    out = []

    def finite(v):
        return isinstance(v, (int, float)) and math.isfinite(v)

    for key, allowed in (("plant", PLANTS), ("cone", CONES), ("wheel", WHEELS),
                         ("contact", CONTACTS), ("heading_sensor", HEADING_SENSORS)):
        if getattr(sc, key) not in allowed:
            out.append(f"{key}={getattr(sc, key)!r} (expected {', '.join(allowed)})")
    if sc.robot is not None and sc.robot not in ROBOTS:
        out.append(f"robot={sc.robot!r} (expected {', '.join(ROBOTS)})")
    if not finite(sc.mu) or sc.mu < 0:
        out.append(f"mu={sc.mu!r} must be a finite number >= 0")
    for key in ("rotor_J", "wheel_J"):
        if not finite(getattr(sc, key)) or getattr(sc, key) < 0:
            out.append(f"{key}={getattr(sc, key)!r} must be a finite number >= 0")
    if sc.motor and (len(sc.motor) != 2 or not all(finite(v) and v > 0 for v in sc.motor)):
        out.append(f"motor={sc.motor!r} needs tau_stall,omega_free > 0 (or off)")
    if not (isinstance(sc.encoder, int) and 0 <= sc.encoder <= 10 ** 8):
        out.append(f"encoder={sc.encoder!r} must be an integer count per revolution in [0, 1e8]")
    if sc.delay not in (0, 1):
        out.append(f"delay={sc.delay!r} must be 0 or 1 (control periods)")
    if not finite(sc.slip_tol) or sc.slip_tol <= 0:
        out.append(f"slip_tol={sc.slip_tol!r} must be > 0")
    if sc.plant == "mujoco" and sc.wheel in WHEELS and (sc.robot is None or sc.robot in ROBOTS):
        if not pathlib.Path(sc.mj_model).is_file():
            out.append(f"MuJoCo model {sc.mj_model} not found: run `make codegen`")
    if sc.plant == "derived" and sc.contact == "ideal":
        out.append("contact=ideal is a MuJoCo setting (the derived plant never slips)")
    return out


def with_robot(sc: Scenario, name):
    """``sc`` for the robot ``name`` of ``robots/``: its p (the controller's too unless
    ``p_ctrl`` is set), the wheels' spin and the motors' rotor inertia, its motor line and
    encoder.

    Notes
    -----
    The derived plant gets the wheels' own spin inertia as ``wheel_J`` (MuJoCo has it in
    the wheel bodies), both plants the reflected rotor inertia as ``rotor_J``.
    """
    from robots import InvalidRobot, load
    try:
        rob = load(name)
    except InvalidRobot as exc:
        raise InvalidScenario(str(exc)) from None
    a = rob.actuator
    motor = (a["tau_stall"], a["omega_free"]) if a["tau_stall"] > 0 else ()
    return sc.with_(robot=name, p=rob.p(), wheel_J=rob.wheel_spin_inertia(),
                    rotor_J=float(a["rotor_inertia"]), motor=motor, encoder=int(a["encoder_cpr"]))


def park_names():
    """Names of the terminal-mode parameters, in the order of ``park`` (the model's port)."""
    from derive.sec5_posture import PARK_NAMES
    return PARK_NAMES


def park_problems(park):
    """Why the terminal-mode parameters ``park`` are invalid (empty: valid or defaults).

    Notes
    -----
    The rule of ``wmr_set_park``: ten finite numbers (pos_in, pos_out, th_in, th_out,
    w_in, k_d, k_p, phi2_park, phi2_turn, th_turn) with 0 <= pos_in < pos_out,
    0 <= th_in < th_out, w_in >= 0, k_d > 0, k_p >= 0, phi2_park > 0, phi2_turn > 0,
    0 < th_turn <= pi.
    """
    if not park:
        return []
    names = park_names()
    if len(park) != len(names) or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                          for v in park):
        return [f"park={park!r} must be {len(names)} finite numbers {','.join(names)}"]
    pin, pout, tin, tout, win, kd, kp, phi2, phi2_turn, th_turn = park
    out = []
    if not 0 <= pin < pout:
        out.append(f"park: need 0 <= pos_in < pos_out, got {pin!r}, {pout!r}")
    if not 0 <= tin < tout:
        out.append(f"park: need 0 <= th_in < th_out, got {tin!r}, {tout!r}")
    if not win >= 0:
        out.append(f"park: need w_in >= 0, got {win!r}")
    if not kd > 0:
        out.append(f"park: need k_d > 0, got {kd!r}")
    if not kp >= 0:
        out.append(f"park: need k_p >= 0, got {kp!r}")
    if not phi2 > 0:
        out.append(f"park: need phi2_park > 0, got {phi2!r}")
    if not phi2_turn > 0:
        out.append(f"park: need phi2_turn > 0, got {phi2_turn!r}")
    if not 0 < th_turn <= math.pi:
        out.append(f"park: need 0 < th_turn <= pi, got {th_turn!r}")
    return out


def check(sc: Scenario, force=False):
    """Raise :class:`InvalidScenario` listing all problems, unless ``force``.

    Returns
    -------
    Scenario
        ``sc``, with ``forced=True`` when problems were overridden (the run is marked).
    """
    errs = problems(sc)
    if errs and not force:
        raise InvalidScenario(f"invalid scenario {sc.name!r}:\n  - " + "\n  - ".join(errs)
                              + "\n(use --force to run it anyway; the run is then marked forced)")
    return sc.with_(forced=True) if errs else sc


_VEC_KEYS = {"x0": 5, "p": 5, "k": 5, "rp": 4, "goal": 3, "park": None,   # park: park_names()
             "p_ctrl": 5, "robust_g": 4, "chi_max": 2, "b_range": 2, "open_tau": 6,
             "track_gains": 9}
_FLOAT_KEYS = ("dt", "dt_ctrl", "t_end", "tau_max", "noise_dt", "bound_pos", "bound_omega",
               "inner_kw", "d_min")
_INT_KEYS = ("seed", "out_every")
_STR_KEYS = ("controller", "reference", "precision", "name", "posture_mode", "speed_estimate",
             "plant", "cone", "wheel", "contact", "heading_sensor")
_FLOAT_KEYS += ("mu", "rotor_J", "wheel_J", "slip_tol")
_INT_KEYS += ("encoder", "delay")


def parse_assignments(lines, base: Scenario | None = None, where="<command line>"):
    """Apply ``key=value`` lines (scenario-file syntax) to ``base``.

    Accepts the keys of :meth:`Scenario.to_lines` plus ``scenario=<name>`` (start from a
    standard scenario), ``theta0_deg`` and ``noise_power_r/l``.  Raises
    :class:`InvalidScenario` on unknown keys or malformed values.
    """
    kv = []
    for n, raw in enumerate(lines, 1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        if "=" not in s:
            raise InvalidScenario(f"{where}:{n}: expected key=value, got {s!r}")
        k, v = (a.strip() for a in s.split("=", 1))
        kv.append((k, v, n))
    sc = base
    ctrl = next((v for k, v, _ in kv if k == "controller"), None)
    for k, v, n in kv:
        if k == "scenario":
            sc = scenario(v, ctrl or (sc.controller if sc else "exact"))
    if sc is None:
        raise InvalidScenario(f"{where}: no base scenario; give scenario=<{'|'.join(SCENARIOS)}>")
    for k, v, n in kv:   # the robot first: the other keys may override what it sets
        if k == "robot":
            if v not in ROBOTS:
                raise InvalidScenario(f"{where}:{n}: bad value for robot: {v!r} (expected "
                                      f"{', '.join(ROBOTS)})")
            sc = with_robot(sc, v)
    upd = {}
    bg = dict(sc.baseline_gains)
    noise = list(sc.noise_power)
    for k, v, n in kv:
        try:
            if k in ("scenario", "out", "robot"):
                continue
            if k == "mj_model":   # what the simulator loads: follows from robot and wheel
                continue
            if k in _VEC_KEYS:
                vals = tuple(float(a) for a in v.split(","))
                want = _VEC_KEYS[k] or len(park_names())
                if len(vals) != want:
                    raise ValueError(f"needs {want} numbers")
                upd[k] = vals
            elif k in _FLOAT_KEYS:
                upd[k] = float(v)
            elif k in _INT_KEYS:
                f = float(v)
                if f != int(f):
                    raise ValueError("must be an integer")
                upd[k] = int(f)
            elif k == "reference" and v == "lemniscate_tangent":
                upd["reference"] = "lemniscate"
                upd["heading"] = "tangent"
            elif k in _STR_KEYS:
                upd[k] = v
            elif k == "heading":
                # the reference heading (rate, tangent) and/or how it is measured
                # (continuous, wrapped), comma separated: heading=tangent,wrapped
                for tok in v.split(","):
                    tok = tok.strip()
                    if tok in HEADINGS:
                        upd["heading"] = tok
                    elif tok in HEADING_SENSORS:
                        upd["heading_sensor"] = tok
                    else:
                        raise ValueError(f"expected {', '.join(HEADINGS + HEADING_SENSORS)}")
            elif k == "motor":
                if v.strip() in ("off", "0", "0,0"):
                    upd[k] = ()
                else:
                    vals = tuple(float(a) for a in v.split(","))
                    if len(vals) != 2:
                        raise ValueError("needs tau_stall,omega_free (or off)")
                    upd[k] = vals
            elif k == "forced":
                upd[k] = bool(int(v))
            elif k == "theta0_deg":
                x0 = list(upd.get("x0", sc.x0))
                x0[2] = math.radians(float(v))
                upd["x0"] = tuple(x0)
            elif k == "noise_power_r":
                noise[0] = float(v)
            elif k == "noise_power_l":
                noise[1] = float(v)
            elif k.startswith("kanayama_") or k.startswith("aicardi_"):
                bg[k] = float(v)
            else:
                raise InvalidScenario(f"{where}:{n}: unknown key {k!r}")
        except ValueError as exc:
            raise InvalidScenario(f"{where}:{n}: bad value for {k}: {v!r} ({exc})") from None
    upd["noise_power"] = tuple(noise)
    upd["baseline_gains"] = bg
    out = sc.with_(**upd)
    if "heading" in upd and ("rp" not in upd or out.reference == "lemniscate"):
        out = with_heading(out, upd["heading"])
    return out


def with_heading(sc, heading):
    """``sc`` with the heading reference ``heading`` (``rate`` or ``tangent``).

    Notes
    -----
    The circle (74) x_r = A cos(w t), y_r = A sin(w t) has the tangent heading
    theta_r = pi/2 + w t, so ``tangent`` sets rp = (A, w, pi/2, w): a reference that obeys
    (31) (the residual of :func:`derive.sec4_tracking.reference_feasibility_residual` is 0).
    The lemniscate's tangent is not linear in t: ``tangent`` selects the generator
    ``wmr_ref_lemniscate_tangent`` (atan2(y_r', x_r') and its derivatives), rp unchanged.
    """
    if heading not in HEADINGS:
        raise InvalidScenario(f"heading={heading!r} (expected {', '.join(HEADINGS)})")
    if heading == "rate":
        return sc.with_(heading="rate", rp=reference_params(sc.reference)) if \
            sc.reference in ("circle", "lemniscate") else sc.with_(heading="rate")
    if sc.reference == "lemniscate":
        return sc.with_(heading="tangent")   # the generator ref_lemniscate_tangent
    if sc.reference != "circle":
        raise InvalidScenario("heading=tangent needs a circle or lemniscate reference")
    A, w = sc.rp[0], sc.rp[1]
    return sc.with_(heading="tangent", rp=(A, w, math.pi / 2, w))


def read_scenario_file(path):
    """A :class:`Scenario` from a ``key=value`` file (see :func:`parse_assignments`)."""
    path = pathlib.Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise InvalidScenario(f"cannot read scenario file {path}: {exc}") from None
    return parse_assignments(lines, where=str(path))
