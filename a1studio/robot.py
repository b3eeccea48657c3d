"""The one robot interface shared by the MuJoCo simulation and the real A1.

Order of legs and joints everywhere: FR, FL, RR, RL x (hip abduction, thigh,
calf), indices 0..11 (Unitree's order). Units: rad, rad/s, N m, N, s.

A backend is driven one control tick at a time with `exchange(command)`: the
command is applied by the motor law next to the robot,

    tau = tau_ff + kp (q_des - q) + kd (dq_des - dq), clipped to +-33.5 N m,

the robot advances one tick and the new state is returned.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from a1studio.sim_extras import SimExtras

LEG_NAMES = ("FR", "FL", "RR", "RL")
JOINT_NAMES = tuple(f"{leg}_{part}" for leg in LEG_NAMES for part in ("hip", "thigh", "calf"))
NUM_JOINTS = 12
TORQUE_LIMIT_NM = 33.5
JOINT_LOWER_RAD = np.tile([-0.8029, -1.0472, -2.6965], 4)
JOINT_UPPER_RAD = np.tile([0.8029, 4.1888, -0.9163], 4)
STAND_Q_RAD = np.tile([0.0, 0.9, -1.8], 4)
GRAVITY_MPS2 = 9.81


class RobotUnavailable(Exception):
    """The robot stopped answering or accepting commands (a link's watchdog tripped, the bridge is gone)."""


def _zeros(n: int) -> np.ndarray:
    return np.zeros(n)


@dataclass
class RobotState:
    """What the robot's own sensors report at one tick.

    quat_wxyz: trunk (IMU) orientation, body to world. gyro_radps and
    acc_mps2 are in the body frame (the accelerometer measures specific force,
    so it reads +g upward at rest). foot_force_n: contact force magnitude per
    foot. tau_est_nm: the torque each motor applied.
    """

    time_s: float = 0.0
    tick: int = 0
    q_rad: np.ndarray = field(default_factory=lambda: STAND_Q_RAD.copy())
    dq_radps: np.ndarray = field(default_factory=lambda: _zeros(12))
    tau_est_nm: np.ndarray = field(default_factory=lambda: _zeros(12))
    quat_wxyz: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    gyro_radps: np.ndarray = field(default_factory=lambda: _zeros(3))
    acc_mps2: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, GRAVITY_MPS2]))
    foot_force_n: np.ndarray = field(default_factory=lambda: _zeros(4))


@dataclass
class JointCommand:
    """Per joint targets for the motor law (see module docstring)."""

    q_des_rad: np.ndarray = field(default_factory=lambda: _zeros(12))
    dq_des_radps: np.ndarray = field(default_factory=lambda: _zeros(12))
    kp_nm_per_rad: np.ndarray = field(default_factory=lambda: _zeros(12))
    kd_nms_per_rad: np.ndarray = field(default_factory=lambda: _zeros(12))
    tau_ff_nm: np.ndarray = field(default_factory=lambda: _zeros(12))

    @classmethod
    def damping(cls, q_rad: np.ndarray, kd_nms_per_rad: float = 1.5) -> JointCommand:
        """Hold nothing, damp everything: q_des = q, kp = 0, kd small."""
        return cls(q_des_rad=np.array(q_rad, dtype=float), kd_nms_per_rad=np.full(12, kd_nms_per_rad))


def motor_torque(cmd: JointCommand, q_rad: np.ndarray, dq_radps: np.ndarray) -> np.ndarray:
    """The A1 motor law, clipped to the actuator limit [N m]."""
    tau = cmd.q_des_rad - q_rad
    tau *= cmd.kp_nm_per_rad
    tau += cmd.tau_ff_nm  # tau_ff + kp (q_des - q)
    rate_term = cmd.dq_des_radps - dq_radps
    rate_term *= cmd.kd_nms_per_rad
    tau += rate_term
    np.maximum(tau, -TORQUE_LIMIT_NM, out=tau)
    return np.minimum(tau, TORQUE_LIMIT_NM, out=tau)


class RobotBackend(Protocol):
    """A robot the control loop can drive, simulated or real.

    `sim_extras` is the one way to ask "is this a simulation?": the payload,
    pushes, ground truth and reset of a simulated robot, or None for a real one.
    """

    kind: str  # "sim" or "real"
    dt_s: float

    @property
    def sim_extras(self) -> SimExtras | None:
        """The simulation-only side, or None for a real robot."""
        ...

    def read_state(self) -> RobotState:
        """The latest state, without advancing."""
        ...

    def exchange(self, cmd: JointCommand) -> RobotState:
        """Apply `cmd`, advance one control tick, return the new state."""
        ...

    def close(self) -> None:
        """Release the robot (sockets, sessions); the backend is not used afterwards."""
        ...
