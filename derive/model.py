"""The one model object that flows through the pipeline: ``derive`` builds it,
``codegen`` reads only it (and the harness sees only the generated header).

A :class:`WMRModel` holds the symbolic functions to generate, each a
:class:`FunctionSpec` of named inputs (lists of SymPy symbols with units) and named
outputs (lists of SymPy expressions in those symbols), with the paper's equation
numbers for the generated-C comments.
"""
from __future__ import annotations

import functools
import hashlib
import os
import pathlib
import pickle
import sys

import sympy as sp
from dataclasses import dataclass, field

from . import memo, sec2_model, sec3_normal_form as nf, sec4_tracking as trk
from . import symbols as S


@dataclass(frozen=True)
class Port:
    """A named vector input or output of a generated function."""

    name: str
    entries: tuple            # SymPy symbols (inputs) or expressions (outputs)
    names: tuple              # one C-friendly name per entry
    units: tuple              # one unit string per entry
    doc: str

    @property
    def size(self):
        return len(self.entries)


@dataclass(frozen=True)
class FunctionSpec:
    """A function for codegen: ``outputs = f(inputs)``."""

    name: str
    inputs: tuple
    outputs: tuple
    equations: str
    doc: str
    singular_denominator: str | None = None   # name of the diagnostic entry to guard
    #: numerator N of the guarded quotient -N / D (phi2 of (43)), weighed against D
    singular_numerator: object = None
    #: how the entry points are rendered: "generic", "controller" (init/step + pure),
    #: "posture" (the terminal-mode state machine around ctrl_exact)
    kind: str = "generic"
    #: validity rules of input entries, ``((port, name, rule), ...)``; rule is ``"pos"``
    #: (finite, > 0), ``"nonneg"`` (finite, >= 0), ``"pos_or_inf"`` (> 0, +inf allowed),
    #: ``"finite"``; entries not listed follow the registry's defaults
    rules: tuple = ()
    #: ordered pairs ``((port, lo), (port, hi))`` that must satisfy lo < hi
    ordered: tuple = ()
    #: ``(input port, output port)``: the state update; on error the output is the input
    #: (when finite; else zeros), so a refused call loses nothing
    state_io: tuple | None = None


@dataclass(frozen=True)
class WMRModel:
    """All generated functions, in a fixed order, plus the symbol tables."""

    functions: tuple
    state: tuple = S.STATE
    params: tuple = S.PARAMS
    gains: tuple = S.GAINS
    reference: tuple = S.REF
    notes: dict = field(default_factory=dict)

    def function(self, name) -> FunctionSpec:
        for fn in self.functions:
            if fn.name == name:
                return fn
        raise KeyError(name)


def _in_state():
    return Port("x", S.STATE, S.STATE_NAMES, S.STATE_UNITS,
                "state x = (x0, y0, theta, omega_r, omega_l), eq. (13)")


def _in_params():
    return Port("p", S.PARAMS, S.PARAM_NAMES, S.PARAM_UNITS,
                "physical parameters (r, L, m, I, d), Table 1; L is half the track")


def _in_gains():
    return Port("k", S.GAINS, S.GAIN_NAMES, ("-",) * 5,
                "gains (k1, k2, k3, k4, k5), Table 2")


def _in_ref():
    return Port("ref", S.REF, S.REF_NAMES, S.REF_UNITS,
                "reference jet (x_r, x_r', x_r'', y_r, y_r', y_r'', theta_r, theta_r', "
                "theta_r'', theta_r''')")


def _controller_spec(variant):
    c = trk.controller(variant)
    tau = Port("tau", tuple(c["tau"]), ("tau_r", "tau_l"), ("N*m", "N*m"),
               "wheel torques tau = beta^-1 (u - alpha), eq. (23)")
    diag = Port("diag", tuple(c[k] for k in trk.DIAGNOSTICS), trk.DIAGNOSTICS,
                ("rad/s", "rad", "rad/s", "m", "m/s", "m", "-"),
                "diagnostics: D = xi2r - k1 xi1e (denominator of (43)/(62)), xi1e (32), "
                "z1 (37), z2 (49), z3 (53), eta_e (32), V = V2 + V5 (40), (73)")
    eqs = ("eq. (23), (27), (32), (35), (39), (43), (50), (54); closed forms (57), (58)"
           if variant == "paper" else
           "eq. (23), (27), (32), (35), (39), (43), (50), (54) with exact total derivatives")
    doc = {"paper": "Backstepping controller with the virtual-control derivatives as printed "
                    "below eq. (58) (tracking; posture stabilization (69) with a zero reference).",
           "exact": "Backstepping controller with exact total time derivatives of phi1, phi2, "
                    "phi3 along the closed loop and the reference (tracking and posture)."}[variant]
    return FunctionSpec(f"ctrl_{variant}", (_in_state(), _in_ref(), _in_params(), _in_gains()),
                        (tau, diag), eqs, doc, singular_denominator="D",
                        singular_numerator=c["phi2_num"], kind="controller")


def _posture_spec():
    """Parking distances and hold torque of the posture mode (our extension), on the state
    in the goal frame (``goal_frame``)."""
    from . import sec5_posture as s5
    xg = Port("xg", S.STATE, S.STATE_NAMES, S.STATE_UNITS, "state in the goal frame")
    park = Port("park", s5.PARK, s5.PARK_NAMES, s5.PARK_UNITS,
                "terminal mode: tolerances (pos_in, pos_out, th_in, th_out, w_in) and damping k_d")
    err = Port("err", tuple(s5.park_errors()), ("e_pos", "e_theta", "w_abs"),
               ("m", "rad", "rad/s"), "position error, abs heading error, max abs wheel speed")
    hold = Port("tau_hold", tuple(s5.hold_torque()), ("tau_r", "tau_l"), ("N*m", "N*m"),
                "parked-mode torque -k_d omega")
    dn = Port("dn", tuple(s5.phi2_terms()), ("D", "N"), ("rad/s", "m*rad/s"),
              "D and N of phi2 = -N / D (62)")
    return FunctionSpec("posture", (xg, park, _in_params(), _in_gains()), (err, hold, dn),
                        "eq. (62), (69) in the goal frame; terminal mode (extension)",
                        "Posture mode: the exact law (62)/(69) in the frame of a goal pose, with a "
                        "terminal (parked) mode near the goal (extension, not in the paper).",
                        kind="posture")


#: Where :func:`build_model` keeps its result between processes (``WMR_CACHE_DIR`` moves
#: it, ``WMR_MODEL_CACHE=0`` turns the cache off).
CACHE_DIR = pathlib.Path(os.environ.get("WMR_CACHE_DIR") or
                         pathlib.Path(__file__).resolve().parents[1] / "build" / "cache")

#: True when this process built the model (no usable cache).
built_here = False


def source_digest(folder=None) -> str:
    """Hash of everything the model is made of: the sources of :mod:`derive` (or of
    ``folder``) and the versions of Python and SymPy."""
    h = hashlib.sha256()
    for f in sorted(pathlib.Path(folder or pathlib.Path(__file__).parent).glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    h.update(f"{sys.version}|{sp.__version__}".encode())
    return h.hexdigest()[:20]


@functools.lru_cache(maxsize=None)
def build_model() -> WMRModel:
    """The pipeline's model object: built once per source version, shared by every process.

    Notes
    -----
    The result is pickled to ``build/cache/model-<source_digest()>.pkl``, with the
    derivation steps computed so far (:mod:`derive.memo`), and loaded from
    there by later processes (derive, codegen, mcu, figures, the tests), with SymPy's
    evaluation off while loading: the expressions come back with the structure they were
    built with (``srepr`` equal; evaluating them again would take longer than building).
    A changed source in ``derive/`` gives a new digest and a new build.
    """
    if os.environ.get("WMR_MODEL_CACHE", "1") == "0":
        return _build_model()
    path = CACHE_DIR / f"model-{source_digest()}.pkl"
    if path.exists():
        try:
            with sp.evaluate(False):
                saved = pickle.loads(path.read_bytes())
            memo.restore(saved["steps"])
            return saved["model"]
        except Exception as e:      # a cache from another environment: rebuild it
            print(f"derive.model: {path} could not be loaded ({type(e).__name__}: {e}); "
                  "rebuilding it", file=sys.stderr)
    global built_here
    built_here = True
    pending = _prefetch()
    model = _build_model()
    if pending is not None:
        pending.wait()
    save_cache(model)
    return model


def load_cached():
    """The model if this process has it or its cache holds it (loading it restores the
    derivation steps saved with it), else None: nothing is built."""
    if build_model.cache_info().currsize:
        return build_model()
    if os.environ.get("WMR_MODEL_CACHE", "1") == "0":
        return None
    if not (CACHE_DIR / f"model-{source_digest()}.pkl").exists():
        return None
    return build_model()


def spec(name):
    """One function of the model: from the model when :func:`load_cached` has it, else
    built alone by the code :func:`build_model` uses for it (``"track"``: the records of
    the tracking mode need its kernel, not the whole model)."""
    m = load_cached()
    if m is not None:
        return m.function(name)
    return {"track": _track_spec}[name]()


def save_cache(model=None):
    """Write the model and every derivation step computed so far (:mod:`derive.memo`)
    to the cache of this source version (atomically: concurrent writers leave one whole
    file)."""
    if os.environ.get("WMR_MODEL_CACHE", "1") == "0":
        return
    path = CACHE_DIR / f"model-{source_digest()}.pkl"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    saved = {"model": model if model is not None else build_model(),
             "steps": memo.snapshot()}
    tmp.write_bytes(pickle.dumps(saved, protocol=pickle.HIGHEST_PROTOCOL))
    os.replace(tmp, path)


def _prefetch():
    """Start the slow steps that need nothing else of the model (the lemniscate's tangent
    jet, the wheel speeds from two poses: a third of the build) on the second CPU."""
    from . import sec5_posture, sec6_simulation
    return memo.background([(sec5_posture.wheel_speeds_from_pose,),
                            (sec6_simulation.tangent_jet, "lemniscate")])


def _build_model() -> WMRModel:
    """Build the pipeline's model object from the derivation."""
    xdot = sec2_model.xdot()
    plant = FunctionSpec(
        "plant", (_in_state(), Port("tau", S.TAU, ("tau_r", "tau_l"), ("N*m", "N*m"),
                                    "wheel torques"), _in_params()),
        (Port("xdot", tuple(xdot), tuple(n + "_dot" for n in S.STATE_NAMES),
              ("m/s", "m/s", "rad/s", "rad/s^2", "rad/s^2"), "xdot = f(x) + g(x) tau, eq. (13)"),),
        "eq. (8), (12), (13)", "Plant of the WMR: kinematics (8) cascaded with dynamics (12).")
    T = nf.diffeomorphism()
    Tmap = FunctionSpec(
        "T", (_in_state(), _in_params()),
        (Port("z", tuple(T), S.NORMAL_NAMES, ("m", "rad", "rad/s", "m", "m/s"),
              "normal coordinates z = (eta, xi1, xi2, xi3, xi4), eq. (27)"),),
        "eq. (27)", "Diffeomorphism z = T(x).")
    zsyms = Port("z", S.NORMAL, S.NORMAL_NAMES, ("m", "rad", "rad/s", "m", "m/s"),
                 "normal coordinates (eta, xi1, xi2, xi3, xi4)")
    Tinv = FunctionSpec(
        "Tinv", (zsyms, _in_params()),
        (Port("x", tuple(nf.inverse_T()), S.STATE_NAMES, S.STATE_UNITS,
              "state x = T^-1(z), eq. (28) (global form, no 1/cos)"),),
        "eq. (28)", "Inverse diffeomorphism x = T^-1(z).")
    vw = sec2_model.body_velocities()
    body = FunctionSpec(
        "body_vel", (_in_state(), _in_params()),
        (Port("vw", tuple(vw), ("v", "omega"), ("m/s", "rad/s"),
              "linear and angular velocity, eq. (7)"),),
        "eq. (7)", "Body velocities (v, omega) from the wheel speeds (Figs. 4, 6, 8, 10).")
    from . import sec5_posture as s5
    goal_frame = FunctionSpec(
        "goal_frame", (_in_state(), Port("goal", s5.GOAL, ("x_g", "y_g", "theta_g"),
                                         ("m", "m", "rad"), "goal pose (x_g, y_g, theta_g)")),
        (Port("xg", tuple(s5.goal_frame_state()), S.STATE_NAMES, S.STATE_UNITS,
              "state in the goal frame, heading error wrapped into (-pi, pi]"),),
        "posture in the goal frame (extension)",
        "The state in the frame of a goal pose (rigid motion; the plant (13) is invariant).")
    wheel_speeds = FunctionSpec(
        "wheel_speeds", (_in_state(), Port("pose_prev", s5.POSE_PREV, ("x_p", "y_p", "theta_p"),
                                           ("m", "m", "rad"), "pose at the previous sample"),
                         Port("dt", (s5.dt_s,), ("dt",), ("s",), "sample period"),
                         _in_params()),
        (Port("omega", tuple(s5.wheel_speeds_from_pose()), ("omega_r", "omega_l"),
              ("rad/s", "rad/s"), "mean wheel speeds over the last period"),),
        "eq. (7) inverted on the pose increment (extension)",
        "Wheel speeds from two successive poses (the posture mode's noise-free estimate).")
    fns = (_controller_spec("paper"), _controller_spec("exact"), _posture_spec(), _track_spec(),
           *_approach_specs(), _robust_spec(), goal_frame,
           wheel_speeds, plant, Tmap, Tinv, body, *_reference_specs())
    return WMRModel(functions=fns, notes={
        "sigma": sec2_model.SIGMA,
        "reference_feasibility_residual": str(trk.reference_feasibility_residual()),
    })


__all__ = ["Port", "FunctionSpec", "WMRModel", "build_model"]


def _robust_spec():
    """The ``robust`` variant (an extension beyond the paper, :mod:`derive.ext_robust`)."""
    from . import ext_robust as R
    c = R.controller()
    g = Port("g", R.RGAINS, R.RGAIN_NAMES, R.RGAIN_UNITS,
             "integral gains (c1, c2) and adaptation gains (l_o, gamma_b) of the robust "
             "variant (extension, not in the paper)")
    cs = Port("cs", R.WSTATE, R.WSTATE_NAMES, R.WSTATE_UNITS,
             "controller state (chi1, chi2, theta_hat, b_hat): integrals of xi1e and eta_e, "
             "heading estimate, estimate of b = r/(2L); initialise with (0, 0, theta, r/(2L))")
    lim = Port("lim", R.RLIMITS, R.RLIMIT_NAMES, R.RLIMIT_UNITS,
               "torque limit per wheel (+inf: none), controller period, integrator bounds "
               "(+inf: none), range [b_lo, b_hi] of the estimate b_hat")
    tau = Port("tau", tuple(c["tau_cmd"]), ("tau_r", "tau_l"), ("N*m", "N*m"),
               "wheel torques sigma beta^-1 (u - alpha), eq. (23) with the robust u, "
               "|tau| <= tau_max")
    diag = Port("diag", tuple(c[k] for k in R.DIAGNOSTICS), R.DIAGNOSTICS,
                ("rad/s", "rad", "rad/s", "m", "m/s", "m", "-", "-"),
                "diagnostics: D = xi2r + phi1 (denominator of phi2), xi1e, z1, z2, z3, eta_e, "
                "V (robust Lyapunov function), sigma (torque scaling, 1 = not limited)")
    cs_next = Port("cs_next", tuple(c["w_next"]), R.WSTATE_NAMES, R.WSTATE_UNITS,
                  "controller state after one period h (anti-windup: the integrators run at "
                  "sigma times their rate and are clamped; b_hat projected on [b_lo, b_hi])")
    rules = (("g", "c1", "nonneg"), ("g", "c2", "nonneg"), ("g", "l_o", "pos"),
             ("g", "gamma_b", "nonneg"), ("cs", "b_hat", "pos"),
             ("lim", "tau_max", "pos_or_inf"), ("lim", "h", "pos"),
             ("lim", "chi1_max", "pos_or_inf"), ("lim", "chi2_max", "pos_or_inf"),
             ("lim", "b_lo", "pos"), ("lim", "b_hi", "pos"))
    return FunctionSpec(
        "ctrl_robust", (_in_state(), _in_ref(), _in_params(), _in_gains(), g, cs, lim),
        (tau, diag, cs_next),
        "extension beyond the paper: eq. (23), (27), (32) with integral backstepping, "
        "adaptation of b = r/(2L), torque limit and anti-windup (derive/ext_robust.py)",
        "EXTENSION (our design, not the paper's): robust tracking controller, the exact law "
        "with integral action on xi1e and eta_e, an adaptive estimate of b = r/(2L) with "
        "projection, a per-wheel torque limit by scaling and anti-windup.",
        singular_denominator="D", singular_numerator=c["N"], rules=rules, ordered=((("lim", "b_lo"), ("lim", "b_hi")),),
        state_io=("cs", "cs_next"))


def _track_spec():
    """The tracking mode's kernel (an extension beyond the paper, :mod:`derive.ext_track`):
    everything the step needs from the model at one sample, in one evaluation."""
    from . import ext_track as X
    xh = Port("x", S.STATE, S.STATE_NAMES, S.STATE_UNITS,
              "state x = (x0, y0, theta, omega_r, omega_l), wheel speeds as estimated")
    kt = Port("kt", X.TGAINS, X.TGAIN_NAMES, X.TGAIN_UNITS, "gains of the tracking mode")
    chi = Port("chi", (X.chi_y,), ("chi_y",), ("m^2",), "integral of v_r e_y")
    vc, wc = X.command()
    dvc, dwc = X.command_rate()
    cmd = Port("cmd", (vc, wc, dvc, dwc), ("v_c", "omega_c", "v_c_d", "omega_c_d"),
               ("m/s", "rad/s", "m/s^2", "rad/s^2"),
               "kinematic virtual control and its exact total time derivative")
    ex, ey, eth = X.tracking_errors()
    xv, xw = X.cross_terms()
    err = Port("err", (ex, ey, eth, xv, xw, X.chi_y_rate()),
               ("e_x", "e_y", "e_theta", "x_v", "x_w", "chi_y_d"),
               ("m", "m", "rad", "m/s^2", "rad/s^2", "m^2/s"),
               "errors in the robot frame, heading error in (-pi, pi], backstepping cross terms, "
               "rate of chi_y")
    v, w = X.body_velocity()
    nu = Port("nu", (v, w), ("v", "omega"), ("m/s", "rad/s"), "body velocities, eq. (7)")
    tau = sp.Matrix(X.inverse_dynamics())
    Ta = tau.jacobian([X.a_v, X.a_w])
    tau0 = tau.subs({X.a_v: 0, X.a_w: 0})
    f, g = sec2_model.state_space()
    dyn = Port("dyn", (Ta[0, 0], Ta[0, 1], Ta[1, 0], Ta[1, 1], tau0[0], tau0[1],
                       g[3, 0], g[3, 1], g[4, 0], g[4, 1]),
               ("Ta_rv", "Ta_rw", "Ta_lv", "Ta_lw", "tau0_r", "tau0_l",
                "G_rr", "G_rl", "G_lr", "G_ll"),
               ("N*s^2", "N*m*s^2", "N*s^2", "N*m*s^2", "N*m", "N*m",
                "1/(kg*m^2)", "1/(kg*m^2)", "1/(kg*m^2)", "1/(kg*m^2)"),
               "inverse dynamics tau = Ta a + tau0 of (12); the plant's wheel accelerations are "
               "f0 + G tau = G (tau - tau0) of (13) (record T1: tau0 gives no acceleration)")
    Winv = sec2_model.wheel_to_body().inv()
    cv, cw, cc = X.budget_coefficients()
    bud = Port("bud", (cv, cw, cc, sp.Abs(Winv[0, 0]), sp.Abs(Winv[0, 1])),
               ("c_v", "c_w", "c_c", "s_v", "s_w"),
               ("N*s^2", "N*m*s^2", "N*m*s^2", "rad/m", "-"),
               "torque per unit v', omega', omega^2 at rest; wheel speed per unit v, omega")
    from .ext_track import lyapunov as _lyap
    V = Port("V", (sp.simplify(_lyap().subs({X.z_v: 0, X.z_w: 0, X.chi_v: 0, X.chi_w: 0}).subs(
        dict(zip(sp.symbols("e_x e_y e_theta", real=True), (ex, ey, eth))))),),
        ("V_kin",), ("m^2",), "kinematic Lyapunov function S(e_x, e_y) + (1 - cos e_theta)/k_y")
    return FunctionSpec(
        "track", (xh, _in_ref(), _in_params(), kt, chi), (cmd, err, nu, dyn, bud, V),
        "extension beyond the paper: eq. (7), (12), (13); integral backstepping in the robot "
        "frame (derive/ext_track.py)",
        "EXTENSION (our design, not the paper's): tracking mode, a kinematic virtual control in "
        "the robot frame with exact derivatives, integral backstepping through the inverse "
        "dynamics (12), torque and motor limits by budgets, command filter and scaling.",
        kind="track")


def _approach_specs():
    """The posture mode's planned approach under limits (extension, :mod:`derive.ext_track`):
    the plan from a pose to the goal, and its reference jet at a time."""
    from . import ext_track as X
    plan, T = X.approach_plan()
    pose = Port("pose", (X.xs_, X.ys_, X.ths_), ("x_s", "y_s", "theta_s"), ("m", "m", "rad"),
                "pose the approach starts from")
    goal = Port("goal", (X.xg_, X.yg_, X.thg_), ("x_g", "y_g", "theta_g"), ("m", "m", "rad"),
                "goal pose")
    lim = Port("lim", (X.v_pl, X.w_pl, X.a_pl, X.al_pl),
               ("v_max", "omega_max", "a_max", "alpha_max"), ("m/s", "rad/s", "m/s^2", "rad/s^2"),
               "limits of the tracking mode (wmr_track_limits); the plan uses a share of them")
    dirp = Port("dir", (X.dir_,), ("dir",), ("-",), "1: drive forward, -1: backward")
    planp = Port("plan", plan, X.PLAN_NAMES, X.PLAN_UNITS,
                 "turn by dtheta1, drive dist along the new heading, turn by dtheta2; the "
                 "segments' times")
    Tp = Port("T", (T,), ("T",), ("s",), "duration of the approach")
    spec_plan = FunctionSpec(
        "approach_plan", (pose, goal, lim, dirp), (planp, Tp),
        "posture under limits (extension, derive/ext_track.py)",
        "Plan of a turn - drive - turn approach to a goal pose within the tracking mode's "
        "limits (extension, not in the paper).",
        rules=tuple(("lim", n, "pos") for n in lim.names))
    planin = Port("plan", X.PLAN, X.PLAN_NAMES, X.PLAN_UNITS, "plan of wmr_approach_plan")
    spec_ref = FunctionSpec(
        "approach_ref", (Port("t", (X.t_ap,), ("t",), ("s",), "time since the plan's start"),
                         planin),
        (Port("ref", X.approach_reference(), S.REF_NAMES, S.REF_UNITS,
              "reference jet in the order of the controller's ref input (its third heading "
              "derivative is 0: not provided)"),),
        "posture under limits (extension, derive/ext_track.py)",
        "Reference jet of a planned approach at a time (rest to rest on each segment; "
        "extension, not in the paper).")
    return spec_plan, spec_ref


def _reference_specs():
    from . import sec6_simulation as sim
    specs = []
    for shape in sim.SHAPES:
        eq = {"circle": "(74)", "lemniscate": "(75)"}[shape]
        specs.append(FunctionSpec(
            f"ref_{shape}",
            (Port("t", (sim.t,), ("t",), ("s",), "time"),
             Port("rp", sim.REF_PARAMS, sim.REF_PARAM_NAMES, sim.REF_PARAM_UNITS,
                  "reference parameters (A, w, theta_r0, theta_r_rate)")),
            (Port("ref", sim.reference_jet(shape), S.REF_NAMES, S.REF_UNITS,
                  "reference jet in the order of the controller's ref input"),),
            f"eq. {eq}; heading theta_r0 + theta_r_rate t (Table 2)",
            f"Reference jet of the {shape} trajectory of Sec. 6."))
    specs.append(FunctionSpec(
        "ref_lemniscate_tangent",
        (Port("t", (sim.t,), ("t",), ("s",), "time"),
         Port("rp", sim.REF_PARAMS, sim.REF_PARAM_NAMES, sim.REF_PARAM_UNITS,
              "reference parameters (A, w, theta_r0, theta_r_rate)")),
        (Port("ref", sim.tangent_jet("lemniscate"), S.REF_NAMES, S.REF_UNITS,
              "reference jet in the order of the controller's ref input"),),
        "eq. (75); heading tangent to the path (extension)",
        "Reference jet of the lemniscate (75) with its tangent heading atan2(y_r', x_r') (a "
        "reference that obeys (31)), in (-pi, pi]."))
    return tuple(specs)


if __name__ == "__main__":
    import time

    # through the package module, not this __main__ copy: the pickled classes must be
    # derive.model's, or no other process can load the cache
    from derive import model as _model
    t0 = time.perf_counter()
    m = _model.build_model()
    print(f"model: {len(m.functions)} functions, {'built' if _model.built_here else 'loaded'} "
          f"(build/cache/model-{source_digest()}.pkl) in {time.perf_counter() - t0:.1f} s")
