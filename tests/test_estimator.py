"""The state estimator (the robot's own sensors only) against MuJoCo's ground truth, standing and walking."""

from __future__ import annotations

import numpy as np
import pytest

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.rotation import quat_to_rot
from a1studio.params import load_preset
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim.world import WorldConfig, load_world
from a1studio.sim_extras import Payload


@pytest.mark.parametrize("gait, vx, payload_kg, velocity_mps, height_m, drift_m", [
    ("stand", 0.0, 0.0, 0.01, 0.005, 0.01),
    ("walk", 0.1, 6.0, 0.05, 0.02, 0.05),  # quasi-static: three feet down, leg odometry holds
    ("trot", 0.3, 0.0, 0.2, 0.03, 0.25),  # two feet down and foot impacts: the velocity filter lags, odometry drifts
])
def test_the_estimate_follows_the_true_trunk(gait, vx, payload_kg, velocity_mps, height_m, drift_m):
    noisier = {"sim.acc_noise_mps2": 0.3, "sim.gyro_noise_radps": 0.01}  # than the ideal world's sensors
    robot = MujocoRobot(SimConfig(world=WorldConfig.from_values(load_world("ideal") | noisier)))
    robot.set_payload(Payload(payload_kg))
    controller = Controller(ControllerConfig.from_values(load_preset("iros2021")))
    command = Command(vx_mps=vx, gait=gait)
    state = robot.read_state()
    start = robot.true_pose().pos_m.copy()
    velocity_errors, height_errors, rotation_errors, drift = [], [], [], []
    for k in range(3000):
        state = robot.exchange(controller.step(state, command, robot.dt_s))
        if k < 500:
            continue  # let the filters settle
        truth, est = robot.true_pose(), controller.estimator
        velocity_errors.append(est.vel_mps - truth.linvel_mps)
        height_errors.append(est.pos_m[2] - truth.pos_m[2])
        rotation_errors.append(np.abs(quat_to_rot(state.quat_wxyz) - quat_to_rot(truth.quat_wxyz)).max())
        drift.append(np.linalg.norm(est.pos_m[:2] - (truth.pos_m[:2] - start[:2])))  # odometry starts at 0
    velocity_rms = np.sqrt(np.mean(np.square(velocity_errors), axis=0))
    assert np.all(velocity_rms < velocity_mps), velocity_rms  # accelerometer + leg odometry
    assert np.max(np.abs(height_errors)) < height_m  # pinned stance feet
    assert max(rotation_errors) < 5e-3  # the true orientation, read one physics step (1 ms of rotation) earlier
    assert max(drift) < drift_m  # odometry over 2.5 s
