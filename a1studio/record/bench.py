"""`a1studio bench` figures of the recorder: what recording costs the control loop, and the writer.

The same closed loop as the controller section (adaptive, walking with 6 kg,
headless, unpaced) runs alternately without and with a recorder at the full
control rate, `REPEATS` times each, the recorder set up as for the paced
studio (`real_time`: its writer yields the CPU to the loop; a 10 s run fits
the ring, so no tick is dropped), and once more at the studio's default rate
(every 5th tick, `record_overhead_frac_200hz`). `record_overhead_frac` is the median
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


STUDIO_EVERY_TICKS = 5  # the studio's default rate (200 Hz)


def _run(
    duration_s: float, path: Path | None, every_ticks: int = 1
) -> tuple[np.ndarray, np.ndarray, float, dict | None]:
    """Per-tick times [s], the capture's share of each [s] (the tick minus controller and exchange), the wall time
    [s] including the recorder's close, and its summary."""
    values = load_preset("iros2021") | {"l1.adaptive": True}
    robot = MujocoRobot()
    robot.set_payload(Payload(6.0))
    ticks = int(duration_s / robot.dt_s)
    loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(values)), timing_ticks=ticks)
    recorder = None
    if path is not None:
        header = run_header(
            "bench", robot.dt_s, robot.kind, values, sim=robot.config, embedded=True, record_every=every_ticks
        )
        recorder = Recorder(RecordConfig(path, every_ticks=every_ticks, real_time=True), header, robot.dt_s)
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
    runs: dict[str, list[float]] = {
        k: [] for k in ("tick", "tick_full", "tick_studio", "wall", "wall_full", "capture", "writer_us", "bytes")
    }
    with tempfile.TemporaryDirectory(prefix="a1studio-bench-") as folder:
        for i in range(REPEATS):
            log(f"closed loop without / with the recorder at 1 kHz / at 200 Hz ({i + 1}/{REPEATS})")
            ticks, _, wall, _ = _run(duration_s, None)
            runs["tick"].append(float(np.median(ticks)))
            runs["wall"].append(wall)
            path = Path(folder) / f"bench{i}.mcap"
            ticks, captures, wall, summary = _run(duration_s, path)
            assert summary is not None
            runs["tick_full"].append(float(np.median(ticks)))
            runs["capture"].append(float(np.median(captures)))
            runs["wall_full"].append(wall)
            runs["writer_us"].append(1e6 * summary["writer_cpu_s"] / max(summary["ticks"], 1))
            runs["bytes"].append(path.stat().st_size / max(summary["ticks"], 1))
            ticks, _, _, _ = _run(duration_s, Path(folder) / f"studio{i}.mcap", STUDIO_EVERY_TICKS)
            runs["tick_studio"].append(float(np.median(ticks)))
    median = {k: float(np.median(v)) for k, v in runs.items()}
    return {
        "record_overhead_frac": median["tick_full"] / median["tick"] - 1.0,
        "record_overhead_frac_200hz": median["tick_studio"] / median["tick"] - 1.0,
        "record_tick_us_p50": median["tick_full"] * 1e6,
        "record_capture_us_p50": median["capture"] * 1e6,
        "record_run_overhead_frac": median["wall_full"] / median["wall"] - 1.0,
        "record_writer_cpu_us_per_tick": median["writer_us"],
        "record_bytes_per_tick": median["bytes"],
    }
