"""The state estimator (the robot's own sensors only) against MuJoCo's ground truth, standing and walking."""

from __future__ import annotations

import numpy as np
import pytest

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.rotation import quat_to_rot
from a1studio.scenarios import Scenario, parameter_values
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim.world import WorldConfig
from a1studio.sim_extras import Payload


@pytest.mark.parametrize("world", ["ideal", "realistic"])
@pytest.mark.parametrize(
    "gait, vx, payload_kg, velocity_mps, height_m, drift_m",
    [
        ("stand", 0.0, 0.0, 0.01, 0.003, 0.01),
        ("walk", 0.1, 6.0, 0.05, 0.01, 0.05),  # quasi-static: three feet down, leg odometry holds
        (
            "trot",
            0.3,
            0.0,
            0.2,
            0.01,
            0.25,
        ),  # two feet down and foot impacts: the velocity filter lags, odometry drifts
    ],
)
def test_the_estimate_follows_the_true_trunk(world, gait, vx, payload_kg, velocity_mps, height_m, drift_m):
    """In the stiff ideal world and in the realistic one (rubber feet that sink ~1 cm, lossy joints),
    with the controller calibrated for the world as `a1studio scenario` does it."""
    values = parameter_values(Scenario(world=world))
    noisier = {"sim.acc_noise_mps2": 0.3, "sim.gyro_noise_radps": 0.01}  # than the worlds' sensors
    robot = MujocoRobot(SimConfig(world=WorldConfig.from_values(values | noisier)))
    robot.set_payload(Payload(payload_kg))
    controller = Controller(ControllerConfig.from_values(values))
    state = robot.read_state()
    start = robot.true_pose().pos_m.copy()
    velocity_errors, height_errors, rotation_errors, drift = [], [], [], []
    command = Command(vx_mps=vx, gait=gait)
    for k in range(3000):
        state = robot.exchange(controller.step(state, command, robot.dt_s))
        if k < 500:
            continue  # let the filters settle
        truth, est = robot.true_pose(), controller.estimator
        velocity_errors.append(est.vel_mps - truth.linvel_mps)
        # The height above the ground the pinned feet define (what the controller tracks; the flat
        # world's ground is z = 0). Absolute z is odometry like x and y: it drifts with them.
        height_errors.append(est.pos_m[2] - est.ground_height_m() - truth.pos_m[2])
        rotation_errors.append(np.abs(quat_to_rot(state.quat_wxyz) - quat_to_rot(truth.quat_wxyz)).max())
        drift.append(np.linalg.norm(est.pos_m - (truth.pos_m - start * [1, 1, 0])))  # odometry starts at x = y = 0
    velocity_rms = np.sqrt(np.mean(np.square(velocity_errors), axis=0))
    assert np.all(velocity_rms < velocity_mps), velocity_rms  # accelerometer + leg odometry
    assert np.max(np.abs(height_errors)) < height_m  # pinned stance feet, the rubber's sink tracked
    assert max(rotation_errors) < 5e-3  # the true orientation, read one physics step (1 ms of rotation) earlier
    assert max(drift) < drift_m  # 3-D odometry over 2.5 s
