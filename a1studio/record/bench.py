"""`a1studio bench` figures of the recorder: what recording costs the control loop, and the writer.

The same closed loop as the controller section (adaptive, walking with 6 kg,
headless, unpaced) runs alternately without and with a recorder at the full
control rate, `REPEATS` times each, the recorder set up as for the paced
studio (`real_time`: its writer yields the CPU to the loop; a 10 s run fits
the ring, so no tick is dropped). `record_overhead_frac` is the median
tick (controller + exchange + capture, `ClosedLoop.tick_s`) with the
recorder over the median without it, minus one: what the loop thread pays.
`record_capture_us_p50` is the loop thread's own part of it (the tick minus
the controller step and the exchange: the copy into the ring). The writer
runs in its own process (at a lower priority); its CPU time per recorded
tick and the whole run's wall time including the final flush are reported
beside it.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.loop import ClosedLoop
from a1studio.params import load_preset
from a1studio.record.header import run_header
from a1studio.record.recorder import RecordConfig, Recorder
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim_extras import Payload

REPEATS = 3


def _run(duration_s: float, path: Path | None) -> tuple[np.ndarray, np.ndarray, float, dict | None]:
    """Per-tick times [s], the capture's share of each [s] (the tick minus controller and exchange), the wall time
    [s] including the recorder's close, and its summary."""
    values = load_preset("iros2021") | {"l1.adaptive": True}
    robot = MujocoRobot()
    robot.set_payload(Payload(6.0))
    ticks = int(duration_s / robot.dt_s)
    loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(values)), timing_ticks=ticks)
    recorder = None
    if path is not None:
        header = run_header("bench", robot.dt_s, robot.kind, values, sim=robot.config, embedded=True, record_every=1)
        recorder = Recorder(RecordConfig(path, real_time=True), header, robot.dt_s)  # as the paced studio
        loop.recorder = recorder
    command = Command(vx_mps=0.1, gait="walk")
    wall_start = time.perf_counter()
    for _ in range(ticks):
        loop.step(command)
    summary = recorder.close() if recorder is not None else None
    tick_s = loop.tick_s.kept().copy()
    return tick_s, tick_s - loop.controller_s.kept() - loop.exchange_s.kept(), time.perf_counter() - wall_start, summary


def bench_figures(quick: bool = False, log: Callable[[str], None] = lambda _: None) -> dict:
    """The recorder's figures (see module docstring)."""
    duration_s = 2.0 if quick else 10.0
    without, with_recorder, walls_without, walls_with, writer_us, bytes_per_tick, capture = [], [], [], [], [], [], []
    with tempfile.TemporaryDirectory(prefix="a1studio-bench-") as folder:
        for i in range(REPEATS):
            log(f"closed loop without / with the recorder ({i + 1}/{REPEATS})")
            ticks, _, wall, _ = _run(duration_s, None)
            without.append(np.median(ticks))
            walls_without.append(wall)
            path = Path(folder) / f"bench{i}.mcap"
            ticks, captures, wall, summary = _run(duration_s, path)
            with_recorder.append(np.median(ticks))
            capture.append(np.median(captures))
            walls_with.append(wall)
            assert summary is not None
            writer_us.append(1e6 * summary["writer_cpu_s"] / max(summary["ticks"], 1))
            bytes_per_tick.append(path.stat().st_size / max(summary["ticks"], 1))
    return {
        "record_overhead_frac": float(np.median(with_recorder) / np.median(without) - 1.0),
        "record_tick_us_p50": float(np.median(with_recorder) * 1e6),
        "record_capture_us_p50": float(np.median(capture) * 1e6),
        "record_run_overhead_frac": float(np.median(walls_with) / np.median(walls_without) - 1.0),
        "record_writer_cpu_us_per_tick": float(np.median(writer_us)),
        "record_bytes_per_tick": float(np.median(bytes_per_tick)),
    }
