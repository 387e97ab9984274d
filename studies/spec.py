"""A study as data, its validation, and the cases it stands for.

A study (:class:`Study`) names a scenario family of Sec. 6 (:data:`harness.scenarios.SCENARIOS`),
a list of controller variants (``controller`` with tags, see :func:`variants`), a sample
family (``samples``: a grid of posture starts, model-mismatch draws, start offsets, noise
seeds), levels crossed with it (``levels``: torque limits, noise powers), a horizon and the
chunk size.  Case ``i`` of the study is a pure function of the study and ``i``
(:func:`case_inputs`), so any chunk can be recomputed anywhere and gives the same cases.

Case order: ``i = (variant * n_levels + level) * n_samples + sample``.

Sample families
---------------
``posture_grid`` {nxy, nth, half_width}
    starts (x0, y0, theta0, 0, 0): x0, y0 on ``nxy`` points of [-half_width, half_width],
    theta0_j = -pi + (j + 1/2) 2 pi / nth (heading bands), zero wheel speeds; sample
    ``s = (j nxy + iy) nxy + ix``.
``mismatch`` {draws, rel, seed, params}
    the controller's (r, L, m, I, d) are the plant's times factors uniform in
    [1 - rel, 1 + rel] for the listed ``params`` (1 for the others); draw ``s`` from
    ``numpy.random.default_rng([seed, s])``.
``start_offsets`` {n, radius, heading, seed}
    the scenario's start plus uniform offsets in [-radius, radius] (x, y) and
    [-heading, heading] (theta); sample ``s`` from ``default_rng([seed, s])``.
``seeds`` {n, seed}
    the scenario's start, noise seed ``seed + s``.
``random_goals`` {n, seed, goal_half_width, start_radius}
    a goal pose with x_g, y_g uniform in [-goal_half_width, goal_half_width] and theta_g in
    [-pi, pi), a start within +-start_radius of it (x, y) with a uniform heading (never the
    goal's), wheels at rest; sample ``s`` from ``default_rng([seed, s])``.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from harness import batch
from harness import scenarios as hs

SAMPLE_KINDS = ("posture_grid", "mismatch", "start_offsets", "seeds", "random_goals")
#: The keys each kind of ``samples`` takes besides ``kind`` (any other is refused).
SAMPLE_KEYS = {"posture_grid": ("nxy", "nth", "half_width"),
               "mismatch": ("draws", "rel", "seed", "params"),
               "start_offsets": ("n", "radius", "heading", "seed"),
               "seeds": ("n", "seed"),
               "random_goals": ("n", "seed", "goal_half_width", "start_radius")}
LEVEL_KEYS = ("tau_max", "noise_power", "dt_ctrl")
PARAM_NAMES = ("r", "L", "m", "I", "d")
POSTURE_MODES = ("park", "raw")
#: variant tags: a tag -> (scenario field, value); ``field=number`` for the numeric fields
VARIANT_TAGS = {"float": ("precision", "float")}
VARIANT_FIELDS = ("d_min",)


class InvalidStudy(ValueError):
    """A study that must not run (the message says what is wrong)."""


@dataclass(frozen=True)
class Study:
    """One study.

    Attributes
    ----------
    name : str
    scenario : str
        Base scenario of :func:`harness.scenarios.scenario` (plant, gains, start, reference).
    controllers : tuple of str
        Variants ``paper``, ``exact``, ``kanayama``, ``aicardi``, ``robust``, each optionally
        followed by ``:``-separated tags: a posture mode ``park`` / ``raw`` (posture
        scenarios; default: the scenario's), ``float`` (the float build of the controller),
        ``d_min=1e-6`` (an absolute threshold |D| < d_min emulated by the harness), e.g.
        ``exact:raw:float``.
    samples : dict
        ``{"kind": ..., ...}``, see the module notes.
    levels : dict
        Field -> list of values, crossed (``tau_max`` [N m], ``noise_power`` [(P_r, P_l)],
        ``dt_ctrl`` [s]); empty: one level, the scenario's values.
    horizon : float
        t_end [s].
    chunk : int
        Cases per task.
    overrides : dict
        Scenario fields for every case (``p``, ``k``, ``noise_power``, ...).
    """

    name: str
    scenario: str
    controllers: tuple
    samples: dict
    levels: dict = field(default_factory=dict)
    horizon: float = 30.0
    chunk: int = 1000
    overrides: dict = field(default_factory=dict)

    def to_json(self):
        """Canonical JSON (sorted keys): the identity of the study."""
        d = asdict(self)
        d["controllers"] = list(self.controllers)
        return json.dumps(d, sort_keys=True, separators=(",", ":"))

    def digest(self):
        return hashlib.sha256(self.to_json().encode()).hexdigest()

    @classmethod
    def from_json(cls, text):
        d = json.loads(text)
        d["controllers"] = tuple(d["controllers"])
        return cls(**d)


# ------------------------------------------------------------------ structure
def parse_variant(label):
    """``controller[:tag]...`` -> (controller, posture mode or None, scenario fields, problems)."""
    ctrl, *tags = str(label).split(":")
    mode, fields, problems = None, {}, []
    for tag in tags:
        key, eq, val = tag.partition("=")
        if not eq and tag in POSTURE_MODES and mode is None:
            mode = tag
        elif not eq and tag in VARIANT_TAGS and VARIANT_TAGS[tag][0] not in fields:
            fields[VARIANT_TAGS[tag][0]] = VARIANT_TAGS[tag][1]
        elif eq and key in VARIANT_FIELDS and key not in fields:
            try:
                fields[key] = float(val)
            except ValueError:
                problems.append(f"{label}: {key}={val!r} is not a number")
        else:
            problems.append(f"{label}: unknown or repeated tag {tag!r} (expected a posture mode "
                            f"{', '.join(POSTURE_MODES)}, {', '.join(VARIANT_TAGS)}, or "
                            f"{', '.join(f + '=NUMBER' for f in VARIANT_FIELDS)})")
    return ctrl, mode, fields, problems


def level_list(study):
    """The crossed levels: list of dicts (field -> value)."""
    if not study.levels:
        return [{}]
    keys = sorted(study.levels)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(study.levels[k] for k in keys))]


def n_samples(study):
    s = study.samples
    if s["kind"] == "posture_grid":
        return int(s["nxy"]) ** 2 * int(s["nth"])
    if s["kind"] == "mismatch":
        return int(s["draws"])
    return int(s["n"])


def n_cases(study):
    return len(study.controllers) * len(level_list(study)) * n_samples(study)


def base_scenario(study, ctrl, mode, fields=None):
    """The scenario of a variant with the study's horizon and overrides, then the variant's
    posture mode and tag fields."""
    over = {k: (tuple(v) if isinstance(v, list) else v) for k, v in study.overrides.items()}
    sc = hs.scenario(study.scenario, ctrl, t_end=float(study.horizon), **over)
    if mode:
        sc = sc.with_(posture_mode=mode, speed_estimate="pose" if mode == "park" else "measured")
    if fields:
        sc = sc.with_(**fields)
    return sc


# ------------------------------------------------------------------ validation
def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def validate(study):
    """Raise :class:`InvalidStudy` listing every problem; return the study."""
    errs = []
    if not isinstance(study.name, str) or not study.name.isidentifier():
        errs.append(f"name {study.name!r} must be an identifier")
    if study.scenario not in hs.SCENARIOS:
        errs.append(f"unknown scenario {study.scenario!r} (expected one of {', '.join(hs.SCENARIOS)})")
    if not study.controllers:
        errs.append("controllers: empty list")
    if not (_num(study.horizon) and study.horizon > 0):
        errs.append(f"horizon {study.horizon!r} must be > 0")
    if not (isinstance(study.chunk, int) and study.chunk >= 1):
        errs.append(f"chunk {study.chunk!r} must be an integer >= 1")
    errs += _sample_problems(study.samples)
    for key, vals in study.levels.items():
        if key not in LEVEL_KEYS:
            errs.append(f"unknown level {key!r} (expected one of {', '.join(LEVEL_KEYS)})")
            continue
        if not isinstance(vals, (list, tuple)) or not vals:
            errs.append(f"level {key}: empty list")
            continue
        for v in vals:
            if key == "noise_power":
                if not (isinstance(v, (list, tuple)) and len(v) == 2 and all(_num(a) and a >= 0 for a in v)):
                    errs.append(f"level noise_power: {v!r} must be a pair (P_r, P_l) >= 0")
            elif not (_num(v) and (v >= 0 if key == "tau_max" else v > 0)):
                errs.append(f"level {key}: {v!r} out of range ({'>= 0' if key == 'tau_max' else '> 0'})")
    posture = study.scenario in hs.SCENARIOS and hs.scenario(study.scenario, "exact").reference == "posture"
    known = []
    for label in study.controllers:
        ctrl, mode, fields, problems = parse_variant(label)
        if ctrl not in hs.CONTROLLERS:
            errs.append(f"unknown controller {ctrl!r} (expected one of {', '.join(hs.CONTROLLERS)})")
        elif problems:
            errs += problems
        elif ctrl == "kanayama" and posture:
            errs.append(f"{label}: kanayama is a tracking controller; {study.scenario} is a posture scenario")
        elif ctrl == "aicardi" and not posture and study.scenario in hs.SCENARIOS:
            errs.append(f"{label}: aicardi is a posture regulator; {study.scenario} is a tracking scenario")
        else:
            known.append((label, ctrl, mode, fields))
    if len(set(map(str, study.controllers))) != len(study.controllers):
        errs.append("controllers: a variant is listed twice")
    if not errs:
        for label, ctrl, mode, fields in known:
            if study.samples["kind"] in ("posture_grid", "random_goals") and not posture:
                errs.append(f"samples {study.samples['kind']} needs a posture scenario")
                break
            try:
                sc = base_scenario(study, ctrl, mode, fields)
            except (TypeError, ValueError) as exc:
                errs.append(f"overrides: {exc}")
                break
            errs += [f"{label}: {p}" for p in hs.problems(sc)
                     if not p.startswith("posture start with theta(0)")]
            if (study.samples["kind"] == "posture_grid" and sc.posture_mode == "raw"
                    and ctrl in ("paper", "exact") and int(study.samples["nth"]) % 2 == 1):
                errs.append(f"{label}: an odd nth puts a heading band at theta = 0, where the raw "
                            f"law (62) is singular at t = 0; use an even nth")
        if not errs:
            # the C loop's own check on the first and last case of every variant and level
            n = n_samples(study)
            idx = sorted({(v * len(level_list(study)) + lv) * n + s
                          for v in range(len(study.controllers))
                          for lv in range(len(level_list(study))) for s in (0, n - 1)})
            _, cases = case_block(study, idx)
            try:
                batch.check(cases)
            except batch.BatchError as exc:
                errs.append(str(exc))
    if errs:
        raise InvalidStudy(f"study {study.name!r}: " + "; ".join(errs))
    return study


def _sample_problems(s):
    if not isinstance(s, dict) or s.get("kind") not in SAMPLE_KINDS:
        return [f"samples: kind must be one of {', '.join(SAMPLE_KINDS)}, got "
                f"{s.get('kind') if isinstance(s, dict) else s!r}"]
    k, out = s["kind"], []
    for key in sorted(set(s) - {"kind", *SAMPLE_KEYS[k]}):
        out.append(f"samples {k}: unknown key {key!r} (expected {', '.join(SAMPLE_KEYS[k])})")

    def need_int(name, lo=1):
        v = s.get(name)
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
            out.append(f"samples {k}: {name} must be an integer >= {lo}, got {v!r}")

    def need_pos(name, strict=True, hi=None):
        v = s.get(name)
        if not (_num(v) and (v > 0 if strict else v >= 0) and (hi is None or v < hi)):
            rng = f"> 0" if strict else ">= 0"
            out.append(f"samples {k}: {name} must be {rng}{f' and < {hi}' if hi else ''}, got {v!r}")
    if k == "posture_grid":
        need_int("nxy")
        need_int("nth")
        need_pos("half_width")
        if s.get("nxy") == 1:
            out.append("samples posture_grid: nxy must be >= 2 (one point has no range)")
    elif k == "mismatch":
        need_int("draws")
        need_pos("rel", hi=1.0)
        need_int("seed", 0)
        ps = s.get("params", list(PARAM_NAMES))
        if not ps or any(p not in PARAM_NAMES for p in ps):
            out.append(f"samples mismatch: params must be a non-empty subset of {PARAM_NAMES}, got {ps!r}")
    elif k == "start_offsets":
        need_int("n")
        need_pos("radius", strict=False)
        need_pos("heading", strict=False)
        need_int("seed", 0)
    elif k == "random_goals":
        need_int("n")
        need_int("seed", 0)
        need_pos("goal_half_width", strict=False)
        need_pos("start_radius")
    else:
        need_int("n")
        need_int("seed", 0)
    return out


# ------------------------------------------------------------------ cases
_BASE = {}


def _base(study, label):
    key = (study.digest(), label)
    if key not in _BASE:
        ctrl, mode, fields, _ = parse_variant(label)
        _BASE[key] = base_scenario(study, ctrl, mode, fields)
    return _BASE[key]


def goal_and_start(rng, half_width, radius):
    """One (goal, start) pair of the ``random_goals`` family, drawn from ``rng``.

    Returns
    -------
    goal : (x_g, y_g, theta_g)
        x_g, y_g uniform in [-half_width, half_width], theta_g in [-pi, pi).
    start : (x0, y0, theta0, 0, 0)
        Within +-radius of the goal, any heading but the goal's, wheels at rest.
    """
    g = (float(rng.uniform(-half_width, half_width)), float(rng.uniform(-half_width, half_width)),
         float(rng.uniform(-math.pi, math.pi)))
    th = float(rng.uniform(-math.pi, math.pi))
    while math.atan2(math.sin(th - g[2]), math.cos(th - g[2])) == 0.0:
        th = float(rng.uniform(-math.pi, math.pi))
    return g, (g[0] + float(rng.uniform(-radius, radius)),
               g[1] + float(rng.uniform(-radius, radius)), th, 0.0, 0.0)


def case_block(study, indices):
    """Cases ``indices`` of the study: (inputs, batch case array).

    ``inputs`` is a dict of columns (the table's input columns).
    """
    idx = np.asarray(indices, dtype=np.int64)
    vs, levels, ns = [str(v) for v in study.controllers], level_list(study), n_samples(study)
    nl = len(levels)
    v_i, rem = np.divmod(idx, nl * ns)
    l_i, s_i = np.divmod(rem, ns)
    arr = np.zeros(len(idx), batch.CASE)
    x0 = np.zeros((len(idx), 5))
    fac = np.ones((len(idx), 5))
    seeds = np.zeros(len(idx), np.uint64)
    goals = np.zeros((len(idx), 3))
    smp = study.samples
    for vl in sorted(set(zip(v_i.tolist(), l_i.tolist()))):
        sel = np.nonzero((v_i == vl[0]) & (l_i == vl[1]))[0]
        sc = _base(study, vs[vl[0]])
        lev = levels[vl[1]]
        if lev:
            sc = sc.with_(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in lev.items()})
        s = s_i[sel]
        m = len(sel)
        xs = np.tile(np.array(sc.x0, float), (m, 1))
        f = np.ones((m, 5))
        sd = np.full(m, sc.seed, np.uint64)
        gl = np.tile(np.array(sc.goal, float), (m, 1))
        if smp["kind"] == "posture_grid":
            nxy, nth, hw = int(smp["nxy"]), int(smp["nth"]), float(smp["half_width"])
            th_j, rem2 = np.divmod(s, nxy * nxy)
            iy, ix = np.divmod(rem2, nxy)
            grid = np.linspace(-hw, hw, nxy)
            xs[:, 0], xs[:, 1] = grid[ix], grid[iy]
            xs[:, 2] = -math.pi + (th_j + 0.5) * 2.0 * math.pi / nth
            xs[:, 3:] = 0.0
        elif smp["kind"] == "mismatch":
            use = [name in smp.get("params", PARAM_NAMES) for name in PARAM_NAMES]
            for j, si in enumerate(s):
                draw = np.random.default_rng([int(smp["seed"]), int(si)]).uniform(
                    1 - smp["rel"], 1 + smp["rel"], 5)
                f[j] = np.where(use, draw, 1.0)
        elif smp["kind"] == "start_offsets":
            scale = np.array([smp["radius"], smp["radius"], smp["heading"]], float)
            for j, si in enumerate(s):
                xs[j, :3] += np.random.default_rng([int(smp["seed"]), int(si)]).uniform(-1, 1, 3) * scale
        elif smp["kind"] == "random_goals":
            hw, rad = float(smp["goal_half_width"]), float(smp["start_radius"])
            for j, si in enumerate(s):
                gl[j], xs[j] = goal_and_start(np.random.default_rng([int(smp["seed"]), int(si)]),
                                              hw, rad)
        else:
            sd = (int(smp["seed"]) + s).astype(np.uint64)
        arr[sel] = batch.cases(sc, m, x0=xs, p_ctrl=np.array(sc.p, float) * f, seed=sd, goal=gl)
        x0[sel], fac[sel], seeds[sel], goals[sel] = xs, f, sd, gl
    inputs = {"case": idx, "variant": [vs[v] for v in v_i], "level": l_i.astype(np.int32),
              "sample": s_i, "x0": x0[:, 0], "y0": x0[:, 1], "theta0": x0[:, 2],
              "tau_max": arr["tau_max"], "noise_power_r": arr["noise_power"][:, 0],
              "noise_power_l": arr["noise_power"][:, 1], "dt_ctrl": arr["dt_ctrl"], "seed": seeds,
              "goal_x": goals[:, 0], "goal_y": goals[:, 1], "goal_theta": goals[:, 2]}
    for pi, name in enumerate(PARAM_NAMES):
        inputs[f"factor_{name}"] = fac[:, pi]
    return inputs, arr
