"""`fake-a1` and `bridge --hardware` as real processes on 127.0.0.1 (shared by the hardware tests).

`fake_a1()` starts the fake robot on free UDP ports and yields its control
client; `hardware_bridge()` starts a bridge that talks to it over UDP and
serves zenoh on a free port. `ChainRobot` is the scenario runner's robot for
the whole chain: commands and states go through zenoh and the bridge,
ground truth and the payload through fake-a1's control socket.
"""

from __future__ import annotations

import contextlib
import socket
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from test_link_bridge import READY_TIMEOUT_S, a1studio, real_time_priority

from a1studio.link.client import ZenohRobot
from a1studio.link.fake_a1 import FakeA1Control
from a1studio.processes import free_endpoint, ready_child
from a1studio.robot import JointCommand, RobotState
from a1studio.sim_extras import Payload, Push, TruePose

if TYPE_CHECKING:
    from a1studio.sim.world import WorldConfig


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass(frozen=True)
class FakeRobot:
    control: FakeA1Control
    robot_port: int  # where fake-a1 listens for commands
    pc_port: int  # where it sends its states (the bridge's --local-port)
    proc: subprocess.Popen


@contextlib.contextmanager
def fake_a1(pace: str = "lockstep", robot_port: int | None = None, pc_port: int | None = None) -> Iterator[FakeRobot]:
    robot_port, pc_port, control_port = robot_port or free_udp_port(), pc_port or free_udp_port(), free_udp_port()
    argv = a1studio(
        "fake-a1",
        "--listen",
        f"127.0.0.1:{robot_port}",
        "--pc",
        f"127.0.0.1:{pc_port}",
        "--control",
        f"127.0.0.1:{control_port}",
        "--pace",
        pace,
    )
    with ready_child(argv, "fake-a1 ready", READY_TIMEOUT_S, real_time_priority) as proc:
        control = FakeA1Control(("127.0.0.1", control_port))
        try:
            yield FakeRobot(control, robot_port, pc_port, proc)
        finally:
            control.close()


@contextlib.contextmanager
def hardware_bridge(
    robot_id: str, fake: FakeRobot, *extra: str, live: bool = True, endpoint: str | None = None
) -> Iterator[tuple[str, subprocess.Popen]]:
    """`a1studio bridge --hardware` against `fake`; yields its zenoh endpoint and process."""
    endpoint = endpoint or free_endpoint()
    argv = a1studio(
        "bridge",
        "--hardware",
        "--robot-ip",
        "127.0.0.1",
        "--robot-port",
        str(fake.robot_port),
        "--local-port",
        str(fake.pc_port),
        "--listen",
        endpoint,
        "--robot-id",
        robot_id,
        *(["--live"] if live else []),
        *extra,
    )
    kind = "live" if live else "dry-run"
    with ready_child(argv, f"bridge ready {robot_id} real {kind}", READY_TIMEOUT_S, real_time_priority) as proc:
        yield endpoint, proc


class ChainRobot:
    """controller -> zenoh -> bridge --hardware -> UDP -> fake-a1, with fake-a1's truth for the errors."""

    def __init__(self, link: ZenohRobot, control: FakeA1Control):
        self.link, self.control = link, control
        self.kind = link.kind  # "real": a hardware bridge; the sim extras come from fake-a1 itself
        self.dt_s = link.dt_s

    @property
    def sim_extras(self) -> ChainRobot:
        return self

    def read_state(self) -> RobotState:
        return self.link.read_state()

    def exchange(self, cmd: JointCommand) -> RobotState:
        return self.link.exchange(cmd)

    def close(self) -> None:
        pass  # the link is closed by whoever opened it

    def reset(self, at: tuple[float, float, float] | None = None) -> RobotState:
        raise NotImplementedError("the chain is not reset between runs: start a new fake-a1")

    def set_world(self, world: WorldConfig) -> None:
        raise RuntimeError("fake-a1's world is set where it runs (a1studio fake-a1 --world NAME|PATH)")

    def set_payload(self, payload: Payload) -> None:
        self.control.query("payload", mass_kg=payload.mass_kg, offset_m=list(payload.offset_m))

    def add_push(self, push: Push) -> None:
        raise NotImplementedError("fake-a1 takes no pushes")

    def true_pose(self) -> TruePose:
        t = self.control.query("truth")
        return TruePose(*(np.array(t[k]) for k in ("pos_m", "quat_wxyz", "linvel_mps", "angvel_radps")))

    def true_pose_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = self.true_pose()  # the angular velocity is already in the world frame
        return np.concatenate((t.pos_m, t.quat_wxyz)), np.concatenate((t.linvel_mps, t.angvel_radps)), np.eye(3)

    def ground_height_m(self, point_m: np.ndarray) -> float:
        return 0.0  # fake-a1's default world is the flat scene
