"""Studio benchmarks, called by `a1studio bench`: scene update cost and the loop's reach with streaming on.

Speed numbers live here only (never in unit tests). Both run an in-process
Viser server on a free port with one headless websocket client connected.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Callable, Iterator

import numpy as np

from a1studio.params import ParamStore, load_preset
from a1studio.processes import free_port
from a1studio.session import Session, SessionConfig
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.headless import HeadlessClient


@contextlib.contextmanager
def _studio(paced: bool) -> Iterator[Studio]:
    values = load_preset("iros2021")
    session = Session(MujocoRobot(SimConfig()), ParamStore(values), SessionConfig(paced=paced))
    studio = Studio(session, load_scene().model, StudioConfig(port=free_port(), preset="iros2021"), values)
    client = None
    try:
        client = HeadlessClient(studio.url)
        yield studio
    finally:
        session.stop()
        if client is not None:
            client.close()
        studio.close()


def scene_update_ms(updates: int = 300) -> tuple[float, float]:
    """Median wall time [ms] of one pose update of the whole robot (kinematics, every body
    pose, overlays, one flushed window) and of one whole scene update including the
    camera following the robot for the connected client; the robot moves 5 mm a frame."""
    with _studio(paced=True) as studio:
        base = studio.session.frame
        pose_s, whole_s = np.zeros(updates), np.zeros(updates)
        for k in range(2 * updates):
            qpos = base.qpos.copy()
            qpos[0] += 0.005 * k
            qpos[7:19] += 0.05 * np.sin(0.1 * k + np.arange(12))
            frame = dataclasses.replace(base, qpos=qpos, tick=k)
            t0 = time.perf_counter()
            if k % 2:
                studio.scene.update(frame)
                whole_s[k // 2] = time.perf_counter() - t0
            else:
                studio.scene.pose(frame)
                pose_s[k // 2] = time.perf_counter() - t0
        return float(np.median(pose_s) * 1e3), float(np.median(whole_s) * 1e3)


def studio_rtf(duration_s: float = 4.0) -> float:
    """Real-time factor the unpaced control loop reaches while the studio streams the scene,
    plots and status to one connected headless client."""
    with _studio(paced=False) as studio:
        session = studio.session
        session.start()
        time.sleep(0.5)  # warm up
        sim0, wall0 = session.stats().sim_time_s, time.perf_counter()
        time.sleep(duration_s)
        return (session.stats().sim_time_s - sim0) / (time.perf_counter() - wall0)


def bench_figures(quick: bool = False, log: Callable[[str], None] = lambda _: None) -> dict:
    """The studio section of `a1studio bench` (`quick`: short runs for a smoke test)."""
    log("studio: scene update of the whole robot")
    pose_ms, whole_ms = scene_update_ms(updates=100 if quick else 300)
    log("studio: unpaced loop with one headless client connected")
    return {
        "scene_update_ms_p50": pose_ms,
        "scene_update_with_camera_ms_p50": whole_ms,
        "studio_rtf": studio_rtf(duration_s=2.0 if quick else 4.0),
    }


if __name__ == "__main__":
    print(bench_figures())
