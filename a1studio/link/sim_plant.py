"""The MuJoCo A1 as a bridge plant, with the sim-only extras (payload, push, reset, ground, truth).

A reset pauses the sim clock until the gate accepts a command sent after it
(not the one it was driving with before: the robot stands still at tick 0
until the controller has seen the reset state), so a scenario starts from
the same state as an in-process run; pushes are windows in the
sim's time (seconds since the last reset).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from a1studio.link.plant import LinkCounters, Sensed
from a1studio.params import spec
from a1studio.robot import JointCommand
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim_extras import Payload, Push


class SimPlant:
    """A MuJoCo A1 stepped by the bridge, one physics tick per `step`; `config` (terrain, seed, the A1
    description, the world) as `a1studio.sim.options.sim_config` builds it."""

    kind = "sim"
    supports_lockstep = True

    def __init__(self, config: SimConfig):
        self.robot = MujocoRobot(config)
        self.dt_s = self.robot.dt_s
        self.paused = False

    @property
    def tick(self) -> int:
        """Physics steps since start (or the last reset)."""
        return self.robot.tick

    def sense(self) -> Sensed:
        """The simulated sensors now (always fresh, feet in newtons)."""
        return Sensed(self.robot.read_state())

    def describe(self) -> dict:
        """The terrain, for `info`."""
        return {"terrain": self.robot.config.terrain}

    def counters(self) -> LinkCounters:
        """No robot link: all zero."""
        return LinkCounters()

    def step(self, cmd: JointCommand, mode: int) -> None:
        """One physics tick under `cmd` (a reset sim waits for the first command after the reset)."""
        if self.paused:
            return
        self.robot.command = cmd
        self.robot.step_physics()

    def close(self) -> None:
        """Release the simulation."""
        self.robot.close()

    # -- the sim-only channel -----------------------------------------------------------
    def command_accepted(self) -> None:
        """A new command: a reset sim's clock runs again."""
        self.paused = False

    def truth(self) -> tuple:
        """The trunk's true pose and the terrain height below it (see `SimulatedPlant`)."""
        pose = self.robot.true_pose()
        return (pose.pos_m, pose.quat_wxyz, pose.linvel_mps, pose.angvel_radps, self.robot.ground_height_m(pose.pos_m))

    def sim_actions(self) -> dict[str, Callable[[dict], dict]]:
        """payload, push, reset and ground (see docs/zenoh_protocol.md)."""
        return {"payload": self._payload, "push": self._push, "reset": self._reset, "ground": self._ground}

    def _payload(self, r: dict) -> dict:
        payload = Payload(
            float(r["mass_kg"]), tuple(r.get("offset_m", (0.0, 0.0, 0.0))), tuple(r.get("size_m", Payload().size_m))
        )
        mass = spec("payload.mass_kg")
        if not (mass.lo <= payload.mass_kg <= mass.hi) or not np.all(np.isfinite(payload.offset_m)):
            raise ValueError(f"payload: expected {mass.lo:g} to {mass.hi:g} kg and a finite offset, got {r}")
        self.robot.set_payload(payload)
        return {"mass_kg": payload.mass_kg}

    def _push(self, r: dict) -> dict:
        fx, fy, fz = (float(f) for f in r["force_n"])
        push = Push(
            (fx, fy, fz),
            float(r["start_s"]),
            float(r["duration_s"]),
            str(r.get("point", "center")),
            float(r.get("wave_hz", 0.0)),
        )
        if not np.all(np.isfinite([*push.force_n, push.start_s, push.duration_s, push.wave_hz])):
            raise ValueError(f"push: expected finite numbers, got {r}")
        self.robot.add_push(push)
        return {"start_s": push.start_s}

    def _reset(self, r: dict) -> dict:
        at = r.get("at")
        if at is not None and (len(at) != 3 or not np.all(np.isfinite([float(v) for v in at]))):
            raise ValueError(f"reset: expected at = [x, y, yaw], finite, got {r}")
        self.robot.set_payload(Payload())
        self.robot.reset(at=None if at is None else (float(at[0]), float(at[1]), float(at[2])))
        self.paused = True
        return {"tick": self.tick}

    def _ground(self, r: dict) -> dict:
        point = np.array([float(x) for x in r["point_m"]])
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"ground: expected a finite point_m [x, y, z], got {r}")
        return {"height_m": self.robot.ground_height_m(point)}
