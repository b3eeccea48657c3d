"""The simulated world: world files, the ideal world as the model file's physics, compliant feet against
their closed form, live changes, latency and IMU drift."""

import math

import mujoco
import numpy as np
import pytest
from studio_fixture import wait_until

from a1studio.control.foot_rubber import sink_at_rest_m, solref_for
from a1studio.params import WORLDS_DIR, ParamError, ParamStore, load_preset
from a1studio.robot import GRAVITY_MPS2, JointCommand
from a1studio.scenarios import Scenario, run_scenario
from a1studio.session import Session
from a1studio.sim.imperfections import ImuErrors
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import sim_config
from a1studio.sim.payload import PayloadSlot
from a1studio.sim.world import WorldConfig, load_world, world_defaults, world_names
from a1studio.sim_extras import Payload


def robot_in(world: str, overrides: dict[str, float | str] | None = None) -> MujocoRobot:
    return MujocoRobot(sim_config("flat", 0, load_world(world) | (overrides or {})))


def foot_contacts(robot: MujocoRobot) -> list[tuple[float, float]]:
    """(depth the foot sinks in [m], normal force [N]) of every foot contact."""
    m, d = robot.model, robot.data
    mujoco.mj_forward(m, d)
    out = []
    for i in range(d.ncon):
        if d.contact[i].geom[1] in robot.world_slot.feet or d.contact[i].geom[0] in robot.world_slot.feet:
            force = np.zeros(6)
            mujoco.mj_contactForce(m, d, i, force)
            out.append((-float(d.contact[i].dist), float(force[0])))
    return out


def test_both_world_files_set_every_parameter_and_load():
    assert {"ideal", "realistic"} <= set(world_names())
    for name in ("ideal", "realistic"):
        text = (WORLDS_DIR / f"{name}.toml").read_text()
        for key in world_defaults():
            assert f"\n{key.split('.', 1)[1]} =" in text, f"{name}.toml does not set {key}"
        WorldConfig.from_values(load_world(name))


def test_bad_world_files_are_refused_with_one_line_naming_the_problem(tmp_path):
    cases = {
        "unknown.toml": ("[sim]\nfoot_stiffnes_n_per_m = 3.0\n", "unknown parameter 'sim.foot_stiffnes_n_per_m'"),
        "stray.toml": ("[pd]\nkp_z = 50.0\n", "holds only \\[meta\\] and \\[sim\\]"),
        "range.toml": ("[sim]\nfoot_friction = 7.0\n", "sim.foot_friction: 7 is outside"),
        "whole.toml": ("[sim]\nlatency_ticks = 1.5\n", "sim.latency_ticks: expected a whole number"),
        "broken.toml": ("[sim\n", "not valid TOML"),
    }
    for name, (text, message) in cases.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(ParamError, match=message):
            load_world(str(tmp_path / name))
    with pytest.raises(ParamError, match="known worlds: ideal, realistic"):
        load_world("nowhere")


def test_ideal_world_is_exactly_the_model_files_physics():
    """The ideal world writes nothing that changes the physics as compiled: same fields, same trajectory."""
    robot = robot_in("ideal")
    plain = load_scene(None, "flat").model  # the model file as the loader builds it, no world written
    data = mujoco.MjData(plain)
    mujoco.mj_resetDataKeyframe(plain, data, plain.key("stand").id)
    PayloadSlot(plain).apply(data, Payload())  # as the robot has always done at reset
    m = robot.model
    for name in (
        "dof_damping",
        "dof_frictionloss",
        "dof_armature",
        "body_mass",
        "body_inertia",
        "geom_solref",
        "geom_solimp",
        "geom_friction",
    ):
        assert np.array_equal(getattr(m, name), getattr(plain, name)), name
    assert (m.opt.cone, m.opt.impratio) == (plain.opt.cone, plain.opt.impratio)
    torques = np.random.default_rng(3).uniform(-8, 8, size=(400, 12))
    for tau in torques:
        robot.exchange(JointCommand(tau_ff_nm=tau))
        data.ctrl[:] = tau
        mujoco.mj_step(plain, data)
    assert np.array_equal(robot.data.qpos, data.qpos)


@pytest.mark.parametrize(
    "stiffness_n_per_m, rubber_m, payload_kg", [(900.0, 0.024, 0.0), (3000.0, 0.012, 0.0), (900.0, 0.024, 6.0)]
)
def test_compliant_feet_sink_as_the_rubber_law_says(stiffness_n_per_m, rubber_m, payload_kg):
    """Closed form: a foot pressing with F sinks s with F = g(s) k s (a1studio.control.foot_rubber); the
    realistic feet (900 N/m, 2.4 cm) sink about 1 cm under the standing load. 3000 N/m over 1.2 cm and a
    6 kg load are cases the mapping was not tuned on."""
    robot = robot_in("realistic", {"sim.foot_stiffness_n_per_m": stiffness_n_per_m, "sim.foot_rubber_m": rubber_m})
    run_scenario(Scenario(controller="adaptive", payload_kg=payload_kg, duration_s=3.0, world="realistic"), robot=robot)
    contacts = foot_contacts(robot)
    assert len(contacts) == 4
    for sink_m, force_n in contacts:
        assert sink_m == pytest.approx(sink_at_rest_m(force_n, stiffness_n_per_m, rubber_m), rel=0.01)
    mass_kg = float(robot.model.body_subtreemass[robot.trunk_id])
    assert sum(f for _, f in contacts) == pytest.approx(mass_kg * GRAVITY_MPS2, rel=0.01)  # standing still
    if (stiffness_n_per_m, rubber_m, payload_kg) == (900.0, 0.024, 0.0):
        assert np.mean([s for s, _ in contacts]) == pytest.approx(0.010, abs=0.001)


def test_stiff_feet_hardly_sink():
    robot = robot_in("ideal")
    run_scenario(Scenario(duration_s=2.0, world="ideal"), robot=robot)
    assert all(s < 0.002 for s, _ in foot_contacts(robot))


def test_a_parameter_change_in_the_studio_reaches_the_running_simulation():
    robot = robot_in("ideal")
    model = robot.model
    thigh = model.jnt_dofadr[model.joint("FL_thigh_joint").id]
    hip = model.jnt_dofadr[model.joint("FL_hip_joint").id]
    trunk_mass = float(model.body_mass[robot.trunk_id])
    invweight_before = model.dof_invweight0[thigh]
    session = Session(robot, ParamStore(load_preset("iros2021") | load_world("ideal")))
    session.update_params(
        {
            "sim.joint_damping_nms_per_rad": 1.7,
            "sim.abduction_damping_nms_per_rad": 0.9,
            "sim.joint_friction_nm": 0.25,
            "sim.armature_kgm2": 0.03,
            "sim.foot_contact": "compliant",
            "sim.trunk_mass_scale": 1.1,
            "sim.latency_ticks": 2.0,
        }
    )
    session.pause(True)
    with session:
        session.step(1)
        wait_until(lambda: session.tick >= 1, what="one tick")
    assert model.dof_damping[thigh] == 1.7 and model.dof_damping[hip] == 0.9
    assert model.dof_frictionloss[thigh] == 0.25 and model.dof_armature[thigh] == 0.03
    assert model.body_mass[robot.trunk_id] == pytest.approx(1.1 * trunk_mass)
    assert model.dof_invweight0[thigh] != invweight_before  # mj_setConst ran after the armature change
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.geom_solref[robot.world_slot.feet[0], 0] < 0
    assert robot.delay.latency_ticks == 2


def test_latency_applies_each_command_whole_ticks_later():
    robot = robot_in("ideal", {"sim.latency_ticks": 3.0})
    applied = []
    for k in range(8):
        robot.exchange(JointCommand(tau_ff_nm=np.full(12, float(k + 1))))
        applied.append(float(robot.data.ctrl[0]))
    # the first three ticks still apply the reset's damping command (q_des = q, no velocity yet: ~0 N m)
    assert applied[3:] == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert all(abs(a) < 0.5 for a in applied[:3])
    robot.set_world(WorldConfig.from_values(load_world("ideal")))
    robot.exchange(JointCommand(tau_ff_nm=np.full(12, 9.0)))
    assert robot.data.ctrl[0] == 9.0  # no latency: the command acts in the tick it is sent


def test_imu_bias_random_walk_spreads_with_the_square_root_of_time():
    """After t seconds of ticks of dt, each bias axis has standard deviation sigma sqrt(t)."""
    sigma, dt_s, seconds = 0.01, 0.001, 0.4
    finals = []
    for seed in range(300):
        imu = ImuErrors(np.random.default_rng(seed))
        for _ in range(int(seconds / dt_s)):
            imu.drift(dt_s, sigma, 0.0)
        finals.append(imu.gyro_bias_radps.copy())
        assert not imu.acc_bias_mps2.any()
    spread = np.std(np.concatenate(finals))
    assert spread == pytest.approx(sigma * math.sqrt(seconds), rel=0.08)


def test_realistic_sensors_are_noisy_and_drift_but_ideal_ones_do_not_drift():
    still = JointCommand.damping(np.zeros(12))
    for world, drifts in (("ideal", False), ("realistic", True)):
        robot = robot_in(world)
        for _ in range(200):
            robot.command = still
            robot.step_physics()
        assert bool(robot.imu.gyro_bias_radps.any()) == drifts
        states = [robot.read_state() for _ in range(50)]
        assert (np.ptp([s.q_rad[1] for s in states]) > 0) == drifts  # the ideal encoders are exact
        assert np.ptp([s.gyro_radps[0] for s in states]) > 0  # both gyros are noisy


def test_payload_keeps_the_foot_stiffness():
    """A payload changes body_invweight0; the foot mapping is redone so k stays in N/m."""
    robot = robot_in("realistic")
    foot = robot.world_slot.feet[0]
    before = robot.model.geom_solref[foot].copy()
    robot.set_payload(Payload(8.0))
    after = robot.model.geom_solref[foot]
    body = robot.world_slot.foot_bodies[0]
    stiffness = float(load_world("realistic")["sim.foot_stiffness_n_per_m"])
    assert after[0] == pytest.approx(solref_for(stiffness, 1.0, float(robot.model.body_invweight0[body, 0]))[0])
    assert not np.array_equal(before, after)
