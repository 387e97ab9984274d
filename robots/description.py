"""Robot descriptions as data: one folder per robot, read into one :class:`Robot`.

A :class:`Robot` is a set of rigid parts in the robot frame (x forward, y left, z up, origin
p0 on the floor under the midpoint of the wheel axle) plus its wheels, caster, actuators and
limits.  Both the controller's parameters ``p = (r, L, m, I, d)`` (:meth:`Robot.p`) and the
MuJoCo model (:mod:`robots.mjcf`) are produced from it, so no number is typed twice.

Robots
------
``paper``
    Table 1 of the paper (``derive/tables.toml``) plus the geometry the paper does not give,
    chosen in ``robots/paper/robot.toml``: the chassis takes whatever mass and inertia the
    wheels leave so that the whole robot has Table 1's m, I about p0 and d.
``burger``
    ROBOTIS' TurtleBot3 Burger: every link's mass, centre of mass, inertia tensor and origin
    read from ``turtlebot3_burger.urdf`` (an URDF reader, not retyped), the wheel radius and
    separation from the driver's ``burger.yaml``; the motor figures (published only in the
    e-manual) in ``robots/turtlebot3_burger/robot.toml`` with their sources.

Conventions
-----------
The model's right wheel (``omega_r``, :func:`derive.sec2_model.wheel_to_body`: v + L omega
= r omega_r) is the wheel at y = -L; the left one at y = +L.  Positive wheel speed rolls the
robot forward (hinge axis +y).  ``d`` is signed: d > 0 puts the centre of mass behind p0
(:data:`derive.sec2_model.SIGMA` = -1).
"""
from __future__ import annotations

import math
import pathlib
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent
ROBOTS = {"paper": ROOT / "paper", "burger": ROOT / "turtlebot3_burger"}
G = 9.81


class InvalidRobot(ValueError):
    """A robot description that cannot describe a differential-drive robot."""


@dataclass(frozen=True)
class Part:
    """A rigid part: mass, centre of mass (robot frame) and inertia about it (robot axes)."""

    name: str
    mass: float
    com: tuple
    inertia: tuple      # 3x3, row major
    source: str = ""

    def tensor(self):
        return np.array(self.inertia, dtype=float).reshape(3, 3)


@dataclass(frozen=True)
class Robot:
    """A differential-drive robot as data (see the module notes for the frame).

    Attributes
    ----------
    chassis : tuple of Part
        The parts fixed to the chassis (one body in the physics model).
    wheel_r, wheel_l : Part
        The right (y = -L) and left (y = +L) wheels.
    r, L : float
        Wheel radius and half track (the driver's figures).
    wheel_width : float
    caster : dict
        ``x`` (along the centre line) and ``radius`` of the frictionless ball caster.
    actuator : dict
        ``tau_stall`` [N m], ``omega_free`` [rad/s] (0: no motor line), ``encoder_cpr``
        (0: exact wheel speeds), ``rotor_inertia`` [kg m^2] reflected to the wheel.
    limits : dict
        Published speed limits (``v_max``, ``w_max``), empty if none.
    sources : dict
        Where every number comes from.
    """

    name: str
    description: str
    chassis: tuple
    wheel_r: Part
    wheel_l: Part
    r: float
    L: float
    wheel_width: float
    caster: dict
    actuator: dict
    limits: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)

    def parts(self):
        return (*self.chassis, self.wheel_r, self.wheel_l)

    def mass(self):
        return math.fsum(p.mass for p in self.parts())

    def com(self):
        """Centre of mass of the whole robot in the robot frame."""
        m = self.mass()
        return tuple(math.fsum(p.mass * p.com[i] for p in self.parts()) / m for i in range(3))

    def yaw_inertia_p0(self):
        """Inertia of the whole robot about the vertical axis through p0.

        Notes
        -----
        :math:`I = \\sum_k I_{k,zz} + m_k (x_k^2 + y_k^2)` (parallel axes), the I of eq. (9).
        """
        return math.fsum(p.tensor()[2, 2] + p.mass * (p.com[0] ** 2 + p.com[1] ** 2)
                         for p in self.parts())

    def p(self):
        """``(r, L, m, I, d)`` of the whole robot about p0 (the controller's parameters).

        Notes
        -----
        d = -x_c: the centre of mass lies a distance d behind p0 (eq. (9) with SIGMA = -1).
        The model has no lateral offset of the centre of mass; :meth:`com` gives it.
        """
        return (self.r, self.L, self.mass(), self.yaw_inertia_p0(), -self.com()[0])

    def wheel_spin_inertia(self):
        """Each wheel's inertia about its axle (y), the same for both wheels by construction."""
        return float(self.wheel_r.tensor()[1, 1])

    def rotor_inertia_total(self):
        """Inertia on each wheel's axle that the rigid-body model (13) leaves out: the wheel's
        own spin inertia plus the motor's rotor reflected through the gear."""
        return self.wheel_spin_inertia() + float(self.actuator["rotor_inertia"])

    def static_wheel_load(self):
        """Normal force on each drive wheel at rest [N] (moments about the caster contact)."""
        m, xc = self.mass(), self.com()[0]
        x_caster = self.caster["x"]
        return 0.5 * m * G * (xc - x_caster) / (0.0 - x_caster)


def _val(entry):
    return float(entry["value"]) if isinstance(entry, dict) else float(entry)


def _disc(name, mass, radius, width, y, z, source):
    """A solid disc wheel on the axle (axis y) centred at (0, y, z)."""
    i_spin = 0.5 * mass * radius ** 2
    i_diam = mass * (3 * radius ** 2 + width ** 2) / 12.0
    return Part(name, mass, (0.0, y, z), (i_diam, 0, 0, 0, i_spin, 0, 0, 0, i_diam), source)


def _paper(folder):
    from derive import params
    spec = tomllib.loads((folder / "robot.toml").read_text())
    t1 = params.table1()
    r, L, m, I, d = t1.as_tuple()
    mw, w = _val(spec["wheel"]["mass"]), _val(spec["wheel"]["width"])
    zc, hs = _val(spec["chassis"]["com_height"]), _val(spec["chassis"]["slab_height"])
    wr = _disc("wheel_r", mw, r, w, -L, r, "robot.toml [wheel]: solid disc")
    wl = _disc("wheel_l", mw, r, w, +L, r, "robot.toml [wheel]: solid disc")
    mc = m - 2 * mw
    if not mc > 0:
        raise InvalidRobot(f"paper: the wheels ({2 * mw} kg) leave no mass for the chassis of m = {m} kg")
    xc = -d * m / mc                      # the wheels sit on the axle (x = 0)
    izz_c = I - 2 * (wr.tensor()[2, 2] + mw * L ** 2) - mc * xc ** 2
    if not izz_c > 0:
        raise InvalidRobot(f"paper: Table 1's I = {I} leaves no yaw inertia for the chassis")
    ixx = 0.5 * izz_c + mc * hs ** 2 / 12.0
    chassis = Part("chassis", mc, (xc, 0.0, zc), (ixx, 0, 0, 0, ixx, 0, 0, 0, izz_c),
                   "the rest of Table 1's m and I (robot.toml [chassis])")
    act = spec.get("actuator", {})
    return Robot(
        name="paper", description=spec["description"], chassis=(chassis,), wheel_r=wr,
        wheel_l=wl, r=r, L=L, wheel_width=w,
        caster={"x": _val(spec["caster"]["x"]), "radius": _val(spec["caster"]["radius"])},
        actuator={"tau_stall": 0.0, "omega_free": 0.0, "encoder_cpr": 0,
                  "rotor_inertia": _val(act.get("rotor_inertia", 0.0))},
        sources={"r, L, m, I, d": "Table 1 (derive/tables.toml)",
                 "wheel mass, width": "robots/paper/robot.toml (chosen)",
                 "chassis": "the remainder of Table 1's m and I about p0; roll/pitch chosen",
                 "caster": "robots/paper/robot.toml (chosen)"})


# ---------------------------------------------------------------- URDF reader
def _floats(s, n=3):
    v = tuple(float(a) for a in (s or "").split()) or (0.0,) * n
    if len(v) != n:
        raise InvalidRobot(f"expected {n} numbers, got {s!r}")
    return v


def _rpy(rpy):
    """Rotation matrix of URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz Ry Rx)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def read_urdf(path):
    """Links with inertia in the frame of the URDF's root link.

    Returns
    -------
    dict
        link name -> dict(mass, com (3,), inertia (3, 3) about the com in root axes,
        origin (3,) of the link frame, R (3, 3) of the link frame), links without an
        ``<inertial>`` included with mass 0.
    """
    tree = ET.parse(path).getroot()
    links = {el.get("name").replace("${namespace}", ""): el for el in tree.findall("link")}
    parent = {}
    for j in tree.findall("joint"):
        o = j.find("origin")
        child = j.find("child").get("link").replace("${namespace}", "")
        par = j.find("parent").get("link").replace("${namespace}", "")
        xyz = _floats(o.get("xyz") if o is not None else None)
        rpy = _floats(o.get("rpy") if o is not None else None)
        axis = j.find("axis")
        parent[child] = (par, np.array(xyz), _rpy(rpy), j.get("type"),
                         _floats(axis.get("xyz")) if axis is not None else None, rpy)
    roots = [n for n in links if n not in parent]
    if len(roots) != 1:
        raise InvalidRobot(f"{path}: expected one root link, found {roots}")

    def frame(name):
        if name not in parent:
            return np.zeros(3), np.eye(3)
        par, xyz, R, *_ = parent[name]
        po, pR = frame(par)
        return po + pR @ xyz, pR @ R

    out = {}
    for name, el in links.items():
        o, R = frame(name)
        inert = el.find("inertial")
        if inert is None:
            out[name] = {"mass": 0.0, "com": o, "inertia": np.zeros((3, 3)), "origin": o, "R": R,
                         "joint": parent.get(name)}
            continue
        io = inert.find("origin")
        xyz = np.array(_floats(io.get("xyz") if io is not None else None))
        Ri = _rpy(_floats(io.get("rpy") if io is not None else None))
        a = inert.find("inertia").attrib
        Il = np.array([[float(a["ixx"]), float(a["ixy"]), float(a["ixz"])],
                       [float(a["ixy"]), float(a["iyy"]), float(a["iyz"])],
                       [float(a["ixz"]), float(a["iyz"]), float(a["izz"])]])
        Rt = R @ Ri
        out[name] = {"mass": float(inert.find("mass").get("value")), "com": o + R @ xyz,
                     "inertia": Rt @ Il @ Rt.T, "origin": o, "R": R, "joint": parent.get(name)}
    return out


def _read_driver(path):
    """(wheel radius, separation) of a ROBOTIS driver parameter file (``wheels:`` block)."""
    radius = sep = None
    in_wheels = False
    for line in pathlib.Path(path).read_text().splitlines():
        s = line.strip()
        if s.startswith("wheels:"):
            in_wheels = True
            continue
        if in_wheels and s.startswith("radius:"):
            radius = float(s.split(":", 1)[1])
        elif in_wheels and s.startswith("separation:"):
            sep = float(s.split(":", 1)[1])
        elif in_wheels and s and not line.startswith(" " * 6):
            in_wheels = False
    if radius is None or sep is None:
        raise InvalidRobot(f"{path}: no wheels.radius / wheels.separation")
    return radius, sep


def _burger(folder):
    spec = tomllib.loads((folder / "robot.toml").read_text())
    links = read_urdf(folder / spec["urdf"])
    r, sep = _read_driver(folder / spec["driver"])
    L = sep / 2.0
    wr_name, wl_name = spec["wheel_right_link"], spec["wheel_left_link"]
    for n in (wr_name, wl_name, spec["caster"]["link"]):
        if n not in links:
            raise InvalidRobot(f"burger: link {n!r} not in the URDF")
    # p0: on the floor under the midpoint of the wheel joints' origins
    p0 = 0.5 * (links[wr_name]["origin"] + links[wl_name]["origin"])
    p0[2] = 0.0

    def part(name, src):
        lk = links[name]
        return Part(name, float(lk["mass"]), tuple(float(c) for c in lk["com"] - p0),
                    tuple(float(c) for c in lk["inertia"].ravel()), src)

    chassis = tuple(part(n, f"URDF link {n}") for n in links
                    if n not in (wr_name, wl_name) and links[n]["mass"] > 0)
    wr, wl = part(wr_name, f"URDF link {wr_name}"), part(wl_name, f"URDF link {wl_name}")
    if not (wr.com[1] < 0 < wl.com[1]):
        raise InvalidRobot("burger: the right wheel must be at y < 0 and the left at y > 0")
    width = None
    for el in ET.parse(folder / spec["urdf"]).getroot().findall("link"):
        if el.get("name").replace("${namespace}", "") == wr_name:
            width = float(el.find("collision/geometry/cylinder").get("length"))
    caster_x = float(links[spec["caster"]["link"]]["origin"][0] - p0[0])
    act = spec["actuator"]
    rotor = _val(act["motor_rotor_inertia"]) * _val(act["gear_ratio"]) ** 2
    return Robot(
        name="burger", description=spec["description"], chassis=chassis, wheel_r=wr, wheel_l=wl,
        r=r, L=L, wheel_width=width,
        caster={"x": caster_x, "radius": _val(spec["caster"]["radius"])},
        actuator={"tau_stall": _val(act["tau_stall"]),
                  "omega_free": _val(act["rpm_free"]) * 2 * math.pi / 60.0,
                  "encoder_cpr": int(_val(act["encoder_cpr"])), "rotor_inertia": rotor},
        limits={k: _val(v) for k, v in spec.get("limits", {}).items()},
        sources={"r, 2L": f"{spec['driver']} wheels.radius / wheels.separation",
                 "mass properties": f"{spec['urdf']} (every link's <inertial>, joint origins)",
                 "caster": f"{spec['urdf']} link {spec['caster']['link']} (x), radius chosen",
                 **{f"actuator {k}": v["source"] for k, v in act.items()},
                 **{f"limit {k}": v["source"] for k, v in spec.get("limits", {}).items()}})


def load(name) -> Robot:
    """The robot ``name`` (one of :data:`ROBOTS`)."""
    if name not in ROBOTS:
        raise InvalidRobot(f"unknown robot {name!r}; expected one of {', '.join(ROBOTS)}")
    rob = _paper(ROBOTS[name]) if name == "paper" else _burger(ROBOTS[name])
    check(rob)
    return rob


def check(rob: Robot):
    """Raise :class:`InvalidRobot` if ``rob`` cannot be a differential-drive robot."""
    for p in rob.parts():
        if not (p.mass > 0 and all(math.isfinite(c) for c in p.com)):
            raise InvalidRobot(f"{rob.name}: part {p.name} needs a mass > 0 and a finite centre of mass")
        ev = np.linalg.eigvalsh(p.tensor())
        if not (ev.min() >= 0 and ev[0] + ev[1] >= ev[2] * (1 - 1e-9)):
            raise InvalidRobot(f"{rob.name}: part {p.name} has an inertia no body can have "
                               f"(principal moments {ev})")
    if not (rob.r > 0 and rob.L > 0 and rob.wheel_width > 0):
        raise InvalidRobot(f"{rob.name}: r, L and the wheel width must be > 0")
    if not rob.caster["x"] < 0 < rob.caster["radius"] <= rob.r:
        raise InvalidRobot(f"{rob.name}: the caster must be behind the axle (x < 0) with "
                           "0 < radius <= r")
    if not rob.caster["x"] < rob.com()[0] < 0:
        raise InvalidRobot(f"{rob.name}: the centre of mass (x = {rob.com()[0]:.4g} m) must lie "
                           "between the caster and the axle, or the robot tips over")
