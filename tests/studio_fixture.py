"""A studio served in-process on a free port, torn down in `finally` (shared by the UI tests)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

from a1studio.params import ParamStore, load_preset
from a1studio.processes import free_port
from a1studio.robot import RobotBackend
from a1studio.session import Session
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.ui.app import Studio, StudioConfig


def wait_until(predicate, timeout_s: float = 10.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


@contextlib.contextmanager
def studio_on(robot: RobotBackend, presets_dir: Path | None = None, passphrase: str | None = None) -> Iterator[Studio]:
    """A running studio (session started) on `robot` with the paper's preset (`passphrase`: browsers must enter
    it to operate, as beyond loopback)."""
    values = load_preset("iros2021")
    session = Session(robot, ParamStore(values))
    config = StudioConfig(port=free_port(), preset="iros2021", passphrase=passphrase)
    if presets_dir is not None:
        config = replace(config, presets_dir=presets_dir)
    studio = None
    try:
        studio = Studio(session, load_scene().model, config, values)
        session.start()
        yield studio
    finally:
        session.stop()
        if studio is not None:
            studio.close()


def running_studio(
    presets_dir: Path | None = None, passphrase: str | None = None
) -> contextlib.AbstractContextManager[Studio]:
    """A running studio on the embedded simulation."""
    return studio_on(MujocoRobot(SimConfig()), presets_dir, passphrase)
