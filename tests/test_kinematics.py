"""Leg kinematics and leg gravity from the derived model facts, against MuJoCo's own computations.

Run on three robots: models/a1.xml, the public-style test A1 (other hip and
thigh offsets, a separate foot body with its own mass) and a stretched
variant of it (longer thigh and calf, bigger feet), so nothing depends on
figures compiled into the controller.
"""

import mujoco
import numpy as np
import pytest
from a1_models import PUBLIC_STYLE, write_stretched

from a1studio.control.kinematics import foot_inverse, foot_jacobian, foot_position, leg_kinematics
from a1studio.control.leg_gravity import leg_gravity_compensation
from a1studio.control.rotation import quat_to_rot
from a1studio.robot import LEG_NAMES
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig


@pytest.fixture(scope="module", params=["models/a1.xml", "public style", "stretched"])
def robot(request, tmp_path_factory):
    path = {"models/a1.xml": None, "public style": str(PUBLIC_STYLE)}.get(request.param)
    if request.param == "stretched":
        path = str(write_stretched(tmp_path_factory.mktemp("models")))
    return MujocoRobot(SimConfig(model_path=path))


def test_the_stretched_robot_is_really_different(tmp_path):
    facts = MujocoRobot(SimConfig(model_path=str(write_stretched(tmp_path)))).facts
    np.testing.assert_allclose(facts.leg_geometry[:, 4:], [[0.22, 0.23]] * 4)
    assert facts.foot_radius_m == pytest.approx(0.022)


def random_pose(rng, robot):
    m, d = robot.model, robot.data
    q = rng.uniform([-0.6, -0.8, -2.6] * 4, [0.6, 2.0, -1.0] * 4)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    d.qpos[:3] = rng.normal(size=3)
    d.qpos[3:7] = quat
    d.qpos[7:19] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    return q, quat


def test_foot_position_and_jacobian_match_mujoco(robot):
    rng = np.random.default_rng(0)
    m, d = robot.model, robot.data
    geometry = robot.facts.leg_geometry
    for _ in range(20):
        q, quat = random_pose(rng, robot)
        rot = quat_to_rot(quat)
        feet, jacobians = leg_kinematics(q, geometry)
        for leg, name in enumerate(LEG_NAMES):
            site = m.site(f"{name}_foot").id
            # MuJoCo gives world-frame quantities: bring them into the trunk frame.
            foot_in_trunk = rot.T @ (d.site_xpos[site] - d.qpos[:3])
            jacp = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jacp, None, site)
            leg_jac_trunk = rot.T @ jacp[:, 6 + 3 * leg : 9 + 3 * leg]
            np.testing.assert_allclose(feet[leg], foot_in_trunk, atol=1e-10)
            np.testing.assert_allclose(jacobians[leg], leg_jac_trunk, atol=1e-10)
            np.testing.assert_allclose(foot_position(leg, q[3 * leg : 3 * leg + 3], geometry), feet[leg])
            np.testing.assert_allclose(foot_jacobian(leg, q[3 * leg : 3 * leg + 3], geometry), jacobians[leg])


def test_inverse_kinematics_round_trip(robot):
    rng = np.random.default_rng(1)
    geometry = robot.facts.leg_geometry
    for _ in range(200):
        leg = int(rng.integers(4))
        q = rng.uniform([-0.6, -0.8, -2.6], [0.6, 2.0, -1.0])
        p = foot_position(leg, q, geometry)
        np.testing.assert_allclose(foot_position(leg, foot_inverse(leg, p, geometry), geometry), p, atol=1e-9)


def test_leg_gravity_equals_mujoco_bias_at_rest(robot):
    rng = np.random.default_rng(2)
    facts = robot.facts
    for _ in range(20):
        q, quat = random_pose(rng, robot)
        gravity_body = quat_to_rot(quat).T @ np.array([0.0, 0.0, -9.81])
        # At zero velocity qfrc_bias of the leg joints is the gravity force on them.
        np.testing.assert_allclose(
            leg_gravity_compensation(q, gravity_body, facts.leg_geometry, facts.leg_links),
            robot.data.qfrc_bias[6:18],
            atol=1e-10,
        )
