"""The one closed-loop stepper: controller -> robot exchange, timed and counted, one tick per call.

`run_scenario`, the studio `Session`, `a1studio bench` and the zenoh link
benchmark all drive a robot through `ClosedLoop`, so a tick is stepped,
timed and counted in exactly one place:

- `step(command)`: the controller computes the joint command from the
  latest state, the robot applies it and advances one tick;
- `hold(kd)`: no controller, the robot holds damping for one tick (an
  embedded simulation while disarmed, or after a fall);
- `poll()`: read the latest state without advancing (a linked robot while
  disarmed).

Timing: `controller_s` (the controller's step), `exchange_s` (the robot
exchange: physics in process, or the round trip to a bridge) and `tick_s`
(both, plus the recorder's capture) keep the last `timing_ticks` ticks [s].
Counters: ticks advanced, QP failures and ticks with a saturated joint
(controller ticks only).

A `recorder` (a1studio.record.recorder.Recorder, None by default) takes
every tick right after the exchange, at the tick boundary: the loop keeps
the last operator `command` and the `joint_command` it sent for it.

`Pacer` maps wall time to the simulated time a paced loop should have reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from a1studio.control.controller import Command, Controller
from a1studio.robot import JointCommand, RobotBackend, RobotState


class TickSink(Protocol):
    """What takes every tick of a loop (the recorder)."""

    def tick(self, loop: ClosedLoop, armed: bool) -> None:
        """Capture the tick the loop just advanced (`armed`: the controller drove it, else damping)."""
        ...


class TimingRing:
    """The last `capacity` durations [s], for percentiles."""

    def __init__(self, capacity: int):
        self._values = np.zeros(max(int(capacity), 1))
        self.count = 0

    def add(self, seconds: float) -> None:
        """Record one duration [s]."""
        self._values[self.count % len(self._values)] = seconds
        self.count += 1

    def kept(self) -> np.ndarray:
        """The recorded durations [s] still kept (unordered once the ring has wrapped)."""
        return self._values[: min(self.count, len(self._values))]

    @property
    def last_us(self) -> float:
        """The latest duration [us] (0 before any)."""
        return float(self._values[(self.count - 1) % len(self._values)] * 1e6) if self.count else 0.0

    def percentile_us(self, q: float) -> float:
        """The q-th percentile [us] of the kept durations (0 before any)."""
        kept = self.kept()
        return float(np.percentile(kept, q) * 1e6) if kept.size else 0.0

    def clear(self) -> None:
        """Forget every duration."""
        self.count = 0


@dataclass
class LoopCounters:
    """Ticks advanced (controller or damping), QP failures and ticks with a saturated joint."""

    ticks: int = 0
    controller_ticks: int = 0
    qp_failures: int = 0
    saturation_ticks: int = 0


class ClosedLoop:
    """One controller driving one robot backend (see module docstring)."""

    def __init__(self, robot: RobotBackend, controller: Controller, timing_ticks: int = 2000):
        self.robot = robot
        self.controller = controller
        self.dt_s = float(robot.dt_s)
        self.state: RobotState = robot.read_state()
        self.command = Command()
        self.joint_command = JointCommand.damping(self.state.q_rad)
        self.recorder: TickSink | None = None
        self.counters = LoopCounters()
        self.controller_s = TimingRing(timing_ticks)
        self.exchange_s = TimingRing(timing_ticks)
        self.tick_s = TimingRing(timing_ticks)
        self.last_controller_s = 0.0  # the latest tick's controller step [s] (0 while holding), for the recorder
        self.last_exchange_s = 0.0  # the latest tick's exchange [s]

    def step(self, command: Command) -> RobotState:
        """One controller tick: step the controller on the latest state, exchange, return the new state."""
        t0 = time.perf_counter()
        self.command = command
        self.joint_command = self.controller.step(self.state, command, self.dt_s)
        t1 = time.perf_counter()
        self.state = self.robot.exchange(self.joint_command)
        t2 = time.perf_counter()
        self.last_controller_s, self.last_exchange_s = t1 - t0, t2 - t1
        self.controller_s.add(self.last_controller_s)
        self.exchange_s.add(self.last_exchange_s)
        out = self.controller.output
        c = self.counters
        c.ticks += 1
        c.controller_ticks += 1
        c.qp_failures += not out.qp_solved
        c.saturation_ticks += out.saturated_joints > 0
        if self.recorder is not None:
            self.recorder.tick(self, True)
        self.tick_s.add(time.perf_counter() - t0)
        return self.state

    def hold(self, kd_nms_per_rad: float | None = None) -> RobotState:
        """One tick of damping without the controller (q_des = q, kp = 0, no feed-forward), as the bridge holds;
        `kd_nms_per_rad` [N m s/rad], None: `JointCommand.damping`'s small default."""
        t0 = time.perf_counter()
        q_rad = self.state.q_rad
        self.joint_command = (
            JointCommand.damping(q_rad) if kd_nms_per_rad is None else JointCommand.damping(q_rad, kd_nms_per_rad)
        )
        self.state = self.robot.exchange(self.joint_command)
        self.last_controller_s, self.last_exchange_s = 0.0, time.perf_counter() - t0
        self.exchange_s.add(self.last_exchange_s)
        self.counters.ticks += 1
        if self.recorder is not None:
            self.recorder.tick(self, False)
        self.tick_s.add(time.perf_counter() - t0)
        return self.state

    def poll(self) -> RobotState:
        """Read the latest state without advancing the robot."""
        self.state = self.robot.read_state()
        return self.state


@dataclass
class Pacer:
    """Maps wall time to the simulated time [s] a loop running at `speed` x real time should have reached."""

    speed: float
    wall_anchor_s: float = 0.0
    sim_anchor_s: float = 0.0

    def rebase(self, sim_time_s: float) -> None:
        """Start pacing afresh from `sim_time_s` now (after a pause, a lag, a speed change)."""
        self.wall_anchor_s = time.perf_counter()
        self.sim_anchor_s = sim_time_s

    def due_s(self) -> float:
        """The simulated time the loop should be at now."""
        return self.sim_anchor_s + self.speed * (time.perf_counter() - self.wall_anchor_s)
