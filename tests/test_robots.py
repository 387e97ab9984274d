"""Robot descriptions as data: the MuJoCo models generated from them have exactly the
controller's p = (r, L, m, I, d) about p0, the Burger's numbers are read from ROBOTIS' files,
and descriptions no robot can have are refused."""
import math
import pathlib
import shutil

import mujoco
import numpy as np
import pytest

from robots import InvalidRobot, description, load
from robots.mjcf import WHEELS, mjcf, path


def _compiled_p(model_path):
    """(m, x_c, y_c, I about p0) of a compiled MJCF, read from MuJoCo's own mass properties."""
    m = mujoco.MjModel.from_xml_path(str(model_path))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    p0 = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "p0")]
    mass = m.body_mass[1:].sum()
    com = (m.body_mass[1:, None] * d.xipos[1:]).sum(0) / mass - p0
    izz = 0.0
    for b in range(1, m.nbody):
        R = d.ximat[b].reshape(3, 3)
        rel = d.xipos[b] - p0
        izz += (R @ np.diag(m.body_inertia[b]) @ R.T)[2, 2] + m.body_mass[b] * (rel[0] ** 2 + rel[1] ** 2)
    return mass, com, izz, m


@pytest.mark.parametrize("name", ["paper", "burger"])
@pytest.mark.parametrize("wheel", WHEELS)
def test_compiled_model_has_the_descriptions_p(name, wheel):
    rob = load(name)
    r, L, m, I, d = rob.p()
    mass, com, izz, model = _compiled_p(path(name, wheel))
    assert mass == pytest.approx(m, rel=1e-9, abs=0)
    assert -com[0] == pytest.approx(d, rel=1e-9, abs=1e-12)
    assert abs(com[1]) < 1e-12                       # the model has no lateral offset
    assert izz == pytest.approx(I, rel=1e-9, abs=0)
    geom = model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wheel_r")]
    assert geom[0] == r
    for side, y in (("wheel_r", -L), ("wheel_l", L)):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, side)
        assert model.body_pos[b][1] == pytest.approx(y, abs=1e-15)


def test_paper_robot_is_table1():
    from derive import params
    assert load("paper").p() == pytest.approx(params.table1().as_tuple(), rel=1e-12)


def test_burger_numbers_come_from_the_urdf_and_the_driver(tmp_path):
    """Change a mass in the URDF and the wheel radius in the driver file: p follows."""
    src = description.ROBOTS["burger"]
    dst = tmp_path / "burger"
    shutil.copytree(src, dst)
    base = load("burger")
    urdf = dst / "turtlebot3_burger.urdf"
    urdf.write_text(urdf.read_text().replace('mass value="0.114"', 'mass value="0.214"'))
    yaml = dst / "burger.yaml"
    yaml.write_text(yaml.read_text().replace("radius: 0.033", "radius: 0.040"))
    rob = description._burger(dst)
    assert rob.mass() == pytest.approx(base.mass() + 0.1, rel=1e-12)
    assert rob.r == 0.040 and rob.L == pytest.approx(0.080)
    # the scan link sits 32 mm behind p0: d and I move with its mass
    assert rob.p()[4] > base.p()[4]
    assert rob.p()[3] == pytest.approx(base.p()[3] + 0.1 * 0.032 ** 2, rel=1e-9)


def test_burger_figures():
    rob = load("burger")
    r, L, m, I, d = rob.p()
    assert (r, 2 * L) == (0.033, 0.160)
    assert m == pytest.approx(0.82573504 + 2 * 0.02849894 + 0.005 + 0.114, rel=1e-12)
    assert rob.actuator["tau_stall"] == 1.4
    assert rob.actuator["omega_free"] == pytest.approx(57 * 2 * math.pi / 60)
    assert rob.actuator["encoder_cpr"] == 4096
    assert rob.limits == {"v_max": 0.22, "w_max": 2.84}
    # the static load on a drive wheel: ROBOTIS' README says about 4.7 N
    assert rob.static_wheel_load() == pytest.approx(4.7, abs=0.05)
    assert all(v for v in rob.sources.values())


def _paper_copy(tmp_path, edit):
    dst = tmp_path / "paper"
    shutil.copytree(description.ROBOTS["paper"], dst)
    toml = dst / "robot.toml"
    toml.write_text(edit(toml.read_text()))
    return dst


@pytest.mark.parametrize("old,new,msg", [
    ('mass  = { value = 0.1,', 'mass  = { value = 2.5,', "no mass for the chassis"),
    ('x      = { value = -0.2,', 'x      = { value = -0.03,', "tips over"),
    ('radius = { value = 0.02,', 'radius = { value = 0.2,', "radius <= r"),
])
def test_bad_descriptions_are_refused(tmp_path, old, new, msg):
    folder = _paper_copy(tmp_path, lambda s: s.replace(old, new))
    with pytest.raises(InvalidRobot, match=msg):
        description.check(description._paper(folder))


def test_an_inertia_no_body_can_have_is_refused():
    rob = load("paper")
    bad = description.Part("bad", 1.0, (0.0, 0.0, 0.0), (1, 0, 0, 0, 1, 0, 0, 0, 3.0))
    with pytest.raises(InvalidRobot, match="no body can have"):
        description.check(description.Robot(**{**rob.__dict__, "chassis": (bad,)}))
    with pytest.raises(InvalidRobot, match="unknown robot"):
        load("roomba")


def test_models_are_deterministic(tmp_path):
    for name in ("paper", "burger"):
        a, b = mjcf(load(name), "sphere"), mjcf(load(name), "sphere")
        assert a == b and "/work" not in a and str(pathlib.Path.home()) not in a


@pytest.mark.parametrize("name", ["paper", "burger"])
def test_wheel_conventions_match_the_model(name):
    """Equal positive torques roll the robot forward (+x at theta = 0); more torque on the
    right wheel (y = -L) turns it counter-clockwise, as omega = r (omega_r - omega_l)/(2L)."""
    m = mujoco.MjModel.from_xml_path(str(path(name, "sphere")))
    d = mujoco.MjData(m)
    t = 0.02 if name == "paper" else 0.005
    for ctrl, check in (((t, t), lambda q: q[0] > 1e-4 and abs(q[1]) < 1e-6),
                        ((t, -t), lambda q: 2 * math.atan2(q[6], q[3]) > 1e-3)):
        mujoco.mj_resetData(m, d)
        d.ctrl[:] = ctrl
        for _ in range(500):
            mujoco.mj_step(m, d)
        assert check(d.qpos), (ctrl, d.qpos[:7])
