"""The A1 model loader and the model facts the controller derives from it."""

import json
import logging
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from a1_models import PUBLIC_STYLE, write_stretched

from a1studio.control.config import ControllerConfig
from a1studio.control.model_facts import COM_X, COM_Z, MASS, ModelError, default_facts
from a1studio.params import ParamError, defaults
from a1studio.processes import free_endpoint, ready_child
from a1studio.sim.model_loader import load_robot, load_scene
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig

RIGHT_LEGS, LEFT_LEGS = (0, 2), (1, 3)


def test_facts_of_models_a1_are_the_published_figures():
    """Today's figures (DESIGN section 3), rounded to 0.1 mm, with the thigh COM inboard."""
    facts = load_robot().facts
    side = np.array([-1.0, 1.0, -1.0, 1.0])  # right, left, right, left
    front = np.array([1.0, 1.0, -1.0, -1.0])
    np.testing.assert_allclose(facts.leg_geometry[:, :3], np.column_stack([0.183 * front, 0.047 * side, np.zeros(4)]))
    np.testing.assert_allclose(facts.leg_geometry[:, 3], 0.08505 * side)
    np.testing.assert_allclose(facts.leg_geometry[:, 4:], 0.2)
    assert facts.foot_radius_m == pytest.approx(0.02)
    np.testing.assert_allclose(facts.leg_links[:, :, MASS], [[0.696, 1.013, 0.226]] * 4)
    coms = facts.leg_links[:, :, COM_X : COM_Z + 1]
    np.testing.assert_allclose(coms[:, 0], np.column_stack([-0.0033 * front, 0.0006 * side, np.zeros(4)]), atol=1e-4)
    # The thigh's lateral offset points inboard: +y on the right legs, -y on the left.
    np.testing.assert_allclose(
        coms[:, 1], np.column_stack([np.full(4, -0.0032), -0.0223 * side, np.full(4, -0.0273)]), atol=1e-4
    )
    assert all(coms[leg, 1, 1] > 0.02 for leg in RIGHT_LEGS) and all(coms[leg, 1, 1] < -0.02 for leg in LEFT_LEGS)
    np.testing.assert_allclose(coms[:, 2], [[0.0047, 0.0, -0.132]] * 4, atol=1e-4)
    assert facts.mass_kg == pytest.approx(4.713 + 4 * (0.696 + 1.013 + 0.226))
    assert facts.stand_height_m == pytest.approx(0.02 + 0.4 * np.cos(0.9))


def test_registry_nominal_model_defaults_are_the_facts_of_models_a1():
    registry, derived = defaults(), default_facts().nominal_values()
    for name, value in derived.items():
        tolerance = 5e-4 if name == "model.mass_kg" else 5e-5 if "com" in name else 1e-4
        assert registry[name] == pytest.approx(value, abs=tolerance), name


@pytest.mark.parametrize("model_path", [None, PUBLIC_STYLE])
def test_nominal_mass_com_and_inertia_match_mujocos_mass_matrix(model_path):
    """Legs locked at the stand pose, the free joint's 6x6 block of MuJoCo's mass matrix is the
    whole robot's spatial inertia about the trunk origin (angular part in the trunk frame)."""
    loaded = load_scene(model_path)
    m, facts = loaded.model, loaded.facts
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    d.qpos[:7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    mass = full[0, 0]
    com = d.subtree_com[m.body("trunk").id]
    about_com = full[3:6, 3:6] - mass * (com @ com * np.eye(3) - np.outer(com, com))
    assert facts.mass_kg == pytest.approx(mass, abs=1e-5)  # MuJoCo's includes the 1 mg empty payload
    np.testing.assert_allclose(facts.com_body_m, com, atol=1e-6)
    np.testing.assert_allclose(facts.inertia_body_kgm2, about_com, atol=1e-6)


def test_an_indefinite_nominal_inertia_is_refused():
    with pytest.raises(ParamError, match="positive definite"):
        ControllerConfig.from_values({"model.ixx_kgm2": 0.01, "model.izz_kgm2": 0.01, "model.ixz_kgm2": 0.05})


def test_models_a1_keeps_its_own_sensors_and_gains_the_studio_fixtures():
    m = load_scene().model
    assert m.nsensor == 19 and m.nu == 12 and m.opt.timestep == pytest.approx(0.001)
    for name in ("payload", "trunk"):
        assert m.body(name).id > 0
    for site in ("imu", "push_front", "push_top", "FR_foot", "RL_foot"):
        assert m.site(site).id >= 0
    # The payload rests on the trunk box's top face.
    np.testing.assert_allclose(m.body_pos[m.body("payload").id], [0.0, 0.0, 0.057])


def test_a_public_style_a1_loads_as_the_torque_driven_studio_a1(caplog):
    with caplog.at_level(logging.WARNING, logger="a1studio.sim.model_loader"):
        robot = MujocoRobot(SimConfig(model_path=str(PUBLIC_STYLE)))
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and "dropped the 13 visual geom(s)" in warnings[0] and "trunk.obj" in warnings[0]
    m, facts = robot.model, robot.facts
    side = np.array([-1.0, 1.0, -1.0, 1.0])
    np.testing.assert_allclose(facts.leg_geometry[:, 0], [0.1805, 0.1805, -0.1805, -0.1805])
    np.testing.assert_allclose(facts.leg_geometry[:, 3], 0.0838 * side)
    # The foot body (60 g at the foot centre) is lumped into the calf (166 g).
    np.testing.assert_allclose(facts.leg_links[:, 2, MASS], 0.226)
    calf_com_z = (0.166 * -0.107388 + 0.06 * -0.2) / 0.226
    np.testing.assert_allclose(facts.leg_links[:, 2, COM_Z], calf_com_z)
    # Torque motors, the studio's timestep and sensors; the file's own world, keyframe and options are gone.
    assert m.nu == 12 and m.opt.timestep == pytest.approx(0.001)
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], 1.0)
    np.testing.assert_allclose(m.actuator_biasprm[:, :3], 0.0)
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-33.5, 33.5]] * 12)
    assert [m.actuator(i).name for i in range(12)][:3] == ["FR_hip", "FR_thigh", "FR_calf"]
    for name in ("imu_quat", "imu_gyro", "imu_acc", "FR_touch", "RL_calf_tau", "body_gyro"):
        assert m.sensor(name).id >= 0
    with pytest.raises(KeyError):
        m.sensor("FR_hip_position")  # read the replaced position actuator
    with pytest.raises(KeyError):
        m.geom("ground")
    assert m.nkey == 1 and m.key(0).name == "stand"
    # Collision geometry and inertia untouched: 13 collision geoms and 4 feet, the file's masses; the
    # bodies that lost their meshes are drawn by massless, non-colliding copies of their collision shapes.
    colliding = [g for g in range(m.ngeom) if m.geom_contype[g] and m.geom_bodyid[g] > 0]
    assert len(colliding) == 17
    drawn = [g for g in range(m.ngeom) if m.geom_group[g] == 2 and not m.geom_contype[g] and not m.geom_conaffinity[g]]
    assert len(drawn) == 13 + 1  # and the payload
    assert "the 13 bodies left without one are drawn by their collision shapes" in warnings[0]
    assert m.body_mass[m.body("trunk").id] == pytest.approx(4.713)
    assert m.body_mass[m.body("RL_foot").id] == pytest.approx(0.06)
    # The loader keeps the file's joints (damping 1.0); the simulation gives them its world's (a1studio.sim.world).
    np.testing.assert_allclose(load_scene(PUBLIC_STYLE).model.dof_damping[6:], 1.0)
    hips, legs = m.dof_damping[6::3], np.delete(m.dof_damping[6:], np.s_[::3])
    np.testing.assert_allclose(hips, robot.world.abduction_damping_nms_per_rad)
    np.testing.assert_allclose(legs, robot.world.joint_damping_nms_per_rad)


def test_a_collision_geom_with_a_missing_mesh_is_refused(tmp_path):
    text = PUBLIC_STYLE.read_text().replace(
        '<geom class="collision" type="box" size="0.1335 0.097 0.057"/>',
        '<geom class="collision" type="mesh" mesh="trunk_mesh"/>',
    )
    path = tmp_path / "collision_mesh.xml"
    path.write_text(text)
    with pytest.raises(ModelError, match="collision geom .* on trunk uses mesh .trunk_mesh."):
        load_robot(path)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "a1studio.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    "model, flags",
    [
        ("public style", ("--duration", "4")),
        ("public style", ("--gait", "walk", "--vx", "0.1", "--duration", "5")),
        ("stretched", ("--gait", "walk", "--vx", "0.1", "--duration", "5")),
    ],
    ids=["public style stand", "public style walk", "stretched walk"],
)
def test_other_a1_models_stand_and_walk_from_the_cli(model, flags, tmp_path):
    """Closed loop on models the controller was not written for; the stretched one (3 and 2 cm longer
    links, bigger feet) rolls 12 degrees if the controller drives it with the figures of models/a1.xml."""
    path = PUBLIC_STYLE if model == "public style" else write_stretched(tmp_path)
    run = _cli("scenario", "--model", str(path), *flags, "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert not result["fell"]
    assert result["z_err_rms_m"] < 0.01
    assert max(result["roll_err_max_deg"], result["pitch_err_max_deg"]) < 5.0
    if "walk" in flags:
        assert result["forward_m"] > 0.3
    assert "dropped the 13 visual geom(s)" in run.stderr


def test_a_file_that_is_not_an_a1_gets_one_line_naming_what_is_missing(tmp_path):
    path = tmp_path / "no_rl_calf.xml"
    path.write_text(PUBLIC_STYLE.read_text().replace('<joint name="RL_calf_joint" class="calf"/>', ""))
    run = _cli("scenario", "--model", str(path), "--json")
    assert run.returncode == 2
    assert run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "missing joint RL_calf_joint" in lines[0], run.stderr


@pytest.mark.parametrize(
    "command",
    [
        ["scenario"],
        ["serve", "--port", "1"],
        ["reproduce", "--quick"],
        ["robustness", "--worlds", "1"],
        ["bridge", "--sim", "--listen", "tcp/127.0.0.1:1"],
    ],
    ids=lambda c: c[0],
)
def test_every_command_that_takes_a_model_refuses_one_that_is_not_an_a1(command, tmp_path):
    path = tmp_path / "no_rl_calf.xml"
    path.write_text(PUBLIC_STYLE.read_text().replace('<joint name="RL_calf_joint" class="calf"/>', ""))
    run = _cli(*command, "--model", str(path))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "missing joint RL_calf_joint" in lines[0], run.stderr


@pytest.mark.slow
def test_a_controller_over_zenoh_drives_the_public_style_a1_of_a_bridge():
    """(That the bridge really loads --model: the refusal test above, for `bridge --sim`.)"""
    endpoint = free_endpoint()
    bridge = [
        sys.executable,
        "-m",
        "a1studio.cli",
        "bridge",
        "--sim",
        "--pace",
        "lockstep",
        "--listen",
        endpoint,
        "--robot-id",
        "model",
        "--model",
        str(PUBLIC_STYLE),
    ]
    with ready_child(bridge, "bridge ready model sim"):
        run = _cli(
            "scenario",
            "--robot",
            "zenoh",
            "--connect",
            endpoint,
            "--robot-id",
            "model",
            "--model",
            str(PUBLIC_STYLE),
            "--gait",
            "walk",
            "--vx",
            "0.1",
            "--duration",
            "3",
            "--json",
        )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert not result["fell"] and result["forward_m"] > 0.15
    assert result["model"] == str(PUBLIC_STYLE)  # what the controller believed it drove


def test_a_missing_texture_file_leaves_its_material_untextured(tmp_path, caplog):
    text = (
        PUBLIC_STYLE.read_text()
        .replace(
            '<mesh name="trunk_mesh" file="trunk.obj"/>',
            '<mesh name="trunk_mesh" file="trunk.obj"/>\n    <texture name="skin" type="2d" file="skin.png"/>\n'
            '    <material name="painted" texture="skin"/>',
        )
        .replace(
            '<geom class="collision" type="box" size="0.1335 0.097 0.057"/>',
            '<geom class="collision" type="box" size="0.1335 0.097 0.057" material="painted"/>',
        )
    )
    path = tmp_path / "textured.xml"
    path.write_text(text)
    with caplog.at_level(logging.WARNING, logger="a1studio.sim.model_loader"):
        m = load_scene(path).model
    assert any("1 texture file(s) not found (skin.png)" in r.getMessage() for r in caplog.records)
    assert m.material("painted").id >= 0 and m.mat_texid[m.material("painted").id].max() == -1
    with pytest.raises(KeyError):
        m.texture("skin")


def test_the_slope_scene_keeps_its_angles_in_radians():
    """The A1 is attached to the scene, so the scene's own compiler setting decides its euler angles:
    the ramp rises 12 degrees (in degrees, 0.21 would be a flat 20 cm wall)."""
    model = MujocoRobot(SimConfig(terrain="slope")).model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ramp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ramp")
    normal = data.geom_xmat[ramp].reshape(3, 3)[:, 2]  # the box's top face normal, world frame
    assert np.degrees(np.arccos(normal[2])) == pytest.approx(12.0, abs=0.01)
    assert normal[0] < 0  # rising forward
