"""The A1 simulated in MuJoCo, behind the one robot interface.

One `exchange` = one control tick of `dt_s` (1 ms): the motor law is applied
to the latest command, physics advances, and the sensors are read (IMU
orientation, gyro and accelerometer in the body frame, joint encoders, motor
torque, foot touch force). The world (`SimConfig.world`, see
`a1studio.sim.world`) sets how far it is from ideal: joint damping and
friction, the feet, latency, sensor noise and drift; `set_world` changes it
live. Sim-only extras live here too: the payload, pushes, and ground truth
(`true_pose`) for measuring errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from a1studio.robot import JOINT_NAMES, LEG_NAMES, JointCommand, RobotState, motor_torque
from a1studio.sim.imperfections import CommandDelay, ImuErrors
from a1studio.sim.model_loader import load_scene
from a1studio.sim.payload import PayloadSlot
from a1studio.sim.push import wrench_at_com
from a1studio.sim.world import WorldConfig, WorldSlot, recompute_constants
from a1studio.sim_extras import PUSH_POINTS, Drag, Payload, Push, TruePose

_DOWN = np.array([0.0, 0.0, -1.0])
_RAY_FROM_M = 10.0  # a reset at a spot looks for the terrain below this height
_TERRAIN_GROUP = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)


@dataclass(frozen=True)
class SimConfig:
    """The simulation: terrain, seed, the A1 description, and the world (joints, feet, latency, sensor noise
    and drift: `a1studio.sim.world`)."""

    terrain: str = "flat"
    seed: int = 0  # sensor noise, and where the bumps of the rough terrain lie
    model_path: str | None = None  # an A1 MJCF (a1studio.sim.model_loader); None: models/a1.xml
    world: WorldConfig = field(default_factory=WorldConfig.default)


class MujocoRobot:
    """An in-process simulated A1."""

    kind = "sim"

    def __init__(self, config: SimConfig = SimConfig()):
        self.config = config
        loaded = load_scene(config.model_path, config.terrain)
        self.model = loaded.model
        self.facts = loaded.facts  # what the robot is, for the controller that drives it
        self.data = mujoco.MjData(self.model)
        self.dt_s = float(self.model.opt.timestep)
        self.payload = PayloadSlot(self.model)
        self.trunk_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        # views into `data` (made once: each attribute access of MjData builds a new array), for the truth
        self._trunk_qpos, self._trunk_qvel = self.data.qpos[0:7], self.data.qvel[0:6]
        self._trunk_xmat = self.data.xmat[self.trunk_id].reshape(3, 3)
        self._push_sites = {
            point: mujoco.mj_name2id(
                self.model, mujoco.mjtObj.mjOBJ_SITE, "imu" if point == "center" else f"push_{point}"
            )
            for point in PUSH_POINTS
        }
        self._sensor = {name: self._sensor_slice(name) for name in ("imu_quat", "imu_gyro", "imu_acc")}
        # sensordata indices of the foot touch sensors (4,) and joint torque sensors (12,): first element each
        self._touch = np.array([self._sensor_slice(f"{leg}_touch").start for leg in LEG_NAMES])
        self._tau = np.array([self._sensor_slice(f"{joint}_tau").start for joint in JOINT_NAMES])
        self._pushed = True  # whether xfrc_applied may hold a push (cleared once no push is left)
        self.pushes: list[Push] = []
        self.drag: Drag | None = None
        self._drag_arrow: tuple[np.ndarray, np.ndarray] | None = None
        self.command = JointCommand()
        self.world_slot = WorldSlot(self.model)
        self.world_slot.lay_out_bumps(config.seed)
        self.world = config.world
        self._write_world(config.world)
        self.reset()

    def _sensor_slice(self, name: str) -> slice:
        sensor = self.model.sensor(name)
        return slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0]))

    # -- the robot interface -------------------------------------------------
    def reset(self, at: tuple[float, float, float] | None = None, keyframe: str = "stand") -> RobotState:
        """Back to the keyframe (standing), clock at zero, no pushes, the payload kept. `at` = (x [m], y [m],
        yaw [rad]), world: stand there instead, turned by yaw, the keyframe's height above the terrain there."""
        ground_z_m = 0.0 if at is None else self.ground_height_m(np.array([at[0], at[1], _RAY_FROM_M]))
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(keyframe).id)
        if at is not None:
            x, y, yaw = at
            qpos = self.data.qpos
            turn = np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])
            quat = np.zeros(4)
            mujoco.mju_mulQuat(quat, turn, qpos[3:7].copy())
            qpos[0:3] = (x, y, qpos[2] + ground_z_m)
            qpos[3:7] = quat
            mujoco.mj_forward(self.model, self.data)
        self.set_payload(self.payload.current)
        self.rng = np.random.default_rng(self.config.seed)
        self.imu = ImuErrors(self.rng)
        self.pushes = []
        self.set_drag(None)
        self.command = JointCommand.damping(self.data.qpos[7:19])
        self.delay = CommandDelay(self.world.latency, self.command)
        self.tick = 0
        return self.read_state()

    def read_state(self) -> RobotState:
        """The sensors now (see module docstring), with the world's noise and bias."""
        d, w = self.data, self.world
        sd = d.sensordata
        gyro = self.imu.gyro(sd[self._sensor["imu_gyro"]], w.gyro_noise_radps)
        acc = self.imu.accelerometer(sd[self._sensor["imu_acc"]], w.acc_noise_mps2)
        q = d.qpos[7:19].copy()
        if w.encoder_noise_rad:
            q += w.encoder_noise_rad * self.rng.standard_normal(12)
        return RobotState(
            time_s=float(d.time),
            tick=self.tick,
            q_rad=q,
            dq_radps=d.qvel[6:18].copy(),
            tau_est_nm=sd[self._tau],
            quat_wxyz=sd[self._sensor["imu_quat"]].copy(),
            gyro_radps=gyro,
            acc_mps2=acc,
            foot_force_n=sd[self._touch],
        )

    def exchange(self, cmd: JointCommand) -> RobotState:
        """Apply `cmd` through the motor law, advance one tick and return the new state."""
        self.command = cmd
        self.step_physics()
        return self.read_state()

    def step_physics(self) -> None:
        """One physics tick under the command the latency lets through and the active pushes."""
        d, w = self.data, self.world
        d.ctrl[:] = motor_torque(self.delay.push(self.command), d.qpos[7:19], d.qvel[6:18])
        self._apply_pushes(float(d.time))
        mujoco.mj_step(self.model, d)
        self.imu.drift(self.dt_s, w.gyro_bias_walk_radps_per_sqrts, w.acc_bias_walk_mps2_per_sqrts)
        self.tick += 1

    def close(self) -> None:
        """Nothing to release: the model and data go with the object."""

    @property
    def sim_extras(self) -> MujocoRobot:
        """This robot is a simulation: it offers the `SimExtras` itself."""
        return self

    # -- sim-only extras -------------------------------------------------------
    def set_payload(self, payload: Payload) -> None:
        """Put `payload` on the trunk (see `sim.payload.PayloadSlot.apply`)."""
        self.payload.apply(self.data, payload)
        self.world_slot.apply_contact(self.world)  # the foot mapping depends on the masses

    def set_world(self, world: WorldConfig) -> None:
        """Change the world live: the model's fields now, the latency from the next tick (a new latency
        starts a new delay line, filled with the latest command)."""
        self._write_world(world)
        if world.latency != self.world.latency:
            self.delay = CommandDelay(world.latency, self.command)
        self.world = world

    def _write_world(self, world: WorldConfig) -> None:
        self.world_slot.apply_bodies(world)
        recompute_constants(self.model, self.data)
        self.world_slot.apply_contact(world)

    def add_push(self, push: Push) -> None:
        """Schedule `push` (its window in simulation time); raises ValueError for an unknown point."""
        if push.point not in self._push_sites:
            raise ValueError(f"unknown push point {push.point!r} (choose from {', '.join(PUSH_POINTS)})")
        self.pushes.append(push)

    def set_drag(self, drag: Drag | None) -> None:
        """Hold the drag-to-push spring `drag` on the trunk from the next tick (None: let go)."""
        self.drag = drag
        if drag is None:
            self._drag_arrow = None

    def drag_arrow(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The spring's grabbed point [m] and force [N] (world) at the last tick, None while nothing is held."""
        return self._drag_arrow

    def _apply_pushes(self, time_s: float) -> None:
        if not self.pushes and not self._pushed and self.drag is None:
            return  # no push now nor at the tick before: the trunk's applied wrench is already zero
        self._pushed = bool(self.pushes) or self.drag is not None
        wrench = np.zeros(6)
        for push in self.pushes:
            if push.active(time_s):
                wrench += wrench_at_com(self.data, self.trunk_id, self._push_sites[push.point], push.force_at(time_s))
        if self.drag is not None:
            point = self.data.xpos[self.trunk_id] + self.data.xmat[self.trunk_id].reshape(3, 3) @ np.asarray(
                self.drag.point_trunk_m, float
            )
            force = self.drag.force_n(point)
            wrench += np.concatenate([force, np.cross(point - self.data.xipos[self.trunk_id], force)])
            self._drag_arrow = (point, force)
        self.data.xfrc_applied[self.trunk_id] = wrench
        self.pushes = [p for p in self.pushes if time_s < p.start_s + p.duration_s]

    def ground_height_m(self, point_m: np.ndarray) -> float:
        """Height of the terrain (geom group 0) below a world point, by a ray cast down."""
        geom_id = np.zeros(1, dtype=np.int32)
        distance = mujoco.mj_ray(
            self.model, self.data, np.asarray(point_m, dtype=float), _DOWN, _TERRAIN_GROUP, 1, -1, geom_id
        )
        return float(point_m[2] - distance) if distance >= 0 else 0.0

    def true_pose(self) -> TruePose:
        """The trunk's true pose and velocity now (angular velocity in the world frame)."""
        qpos, qvel = self._trunk_qpos, self._trunk_qvel
        return TruePose(qpos[0:3].copy(), qpos[3:7].copy(), qvel[0:3].copy(), self._trunk_xmat @ qvel[3:6])

    def true_pose_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The free joint's qpos (7) and qvel (6: angular in the trunk frame) and the trunk's rotation matrix, as
        views of the simulation's state (see `SimExtras.true_pose_views`)."""
        return self._trunk_qpos, self._trunk_qvel, self._trunk_xmat
