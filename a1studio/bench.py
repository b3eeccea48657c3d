"""`a1studio bench`: controller, closed-loop, recorder, studio, link and tuning figures measured in one run.

Speed is measured here and written into BENCHMARKS.md, never asserted in
unit tests. The machine is small and noisy: every figure is a median (or a
high percentile) of many samples, and ratios are taken within one run.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.qp import BalanceQP
from a1studio.heap import limit_arenas
from a1studio.loop import ClosedLoop
from a1studio.params import load_preset
from a1studio.scenarios import warm_up
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim_extras import Payload

SECTIONS = ("controller", "record", "studio", "zenoh", "tune")


def _closed_loop(adaptive: bool, duration_s: float, record_qp: list | None = None) -> tuple[np.ndarray, float]:
    """Walk with 6 kg for `duration_s`; return per-tick controller times [s] and the real-time factor."""
    values = load_preset("iros2021") | {"l1.adaptive": adaptive}
    robot = MujocoRobot()
    robot.set_payload(Payload(6.0))
    ticks = int(duration_s / robot.dt_s)
    loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(values)), timing_ticks=ticks)
    command = Command(vx_mps=0.1, gait="walk")
    wall_start = time.perf_counter()
    for _ in range(ticks):
        loop.step(command)
        if record_qp is not None:
            out = loop.controller.output
            record_qp.append((out.feet_from_com_m.copy(), out.contact.copy(), out.b_desired.copy()))
    rtf = ticks * robot.dt_s / (time.perf_counter() - wall_start)
    return loop.controller_s.kept().copy(), rtf


def qp_solve_us(samples: list, weights) -> np.ndarray:
    """Time one BalanceQP update+solve on recorded (feet, contact, b_desired) inputs [us]."""
    qp = BalanceQP()
    times = np.zeros(len(samples))
    for i, (feet, contact, b_desired) in enumerate(samples):
        t0 = time.perf_counter()
        qp.solve(feet, contact, b_desired, weights)
        times[i] = time.perf_counter() - t0
    return times * 1e6


def controller_figures(duration_s: float, log: Callable[[str], None]) -> dict:
    """Closed-loop walks (baseline, adaptive) and the QP alone on their recorded inputs: tick times [us] and real-
    time factors."""
    log("baseline closed loop (walk, 6 kg)")
    samples: list = []
    baseline_s, rtf = _closed_loop(False, duration_s, samples)
    log("adaptive closed loop (walk, 6 kg)")
    adaptive_s, adaptive_rtf = _closed_loop(True, duration_s)
    log("QP alone on the recorded inputs")
    weights = ControllerConfig.from_values(load_preset("iros2021")).qp
    qp_us = qp_solve_us(samples, weights)
    qp_p50 = float(np.percentile(qp_us, 50))
    adaptive_p50 = float(np.percentile(adaptive_s, 50) * 1e6)
    return {
        "qp_solve_us_p50": qp_p50,
        "qp_solve_us_p99": float(np.percentile(qp_us, 99)),
        "baseline_tick_us_p50": float(np.percentile(baseline_s, 50) * 1e6),
        "baseline_tick_us_p99": float(np.percentile(baseline_s, 99) * 1e6),
        "adaptive_tick_us_p50": adaptive_p50,
        "adaptive_tick_us_p99": float(np.percentile(adaptive_s, 99) * 1e6),
        "adaptive_tick_over_two_qp": adaptive_p50 / (2 * qp_p50),
        "closed_loop_rtf": rtf,
        "closed_loop_rtf_adaptive": adaptive_rtf,
    }


def _section(module_name: str, log: Callable[[str], None], quick: bool) -> dict:
    """One section's figures; whatever its servers print goes to stderr, keeping stdout for the JSON."""
    module = importlib.import_module(module_name)
    with contextlib.redirect_stdout(sys.stderr):
        return module.bench_figures(quick=quick, log=log)


def run_bench(
    sections: tuple[str, ...] = SECTIONS, quick: bool = False, log: Callable[[str], None] = lambda _: None
) -> dict:
    """Warm up, then measure `sections` (controller, record, studio, zenoh, tune); returns {figure: value}."""
    log("warming up (numba compiles the control path on a first run)")
    warm_up()
    figures: dict = {}
    if "controller" in sections:
        figures |= controller_figures(2.0 if quick else 10.0, log)
    if "record" in sections:
        figures |= _section("a1studio.record.bench", log, quick)
    if "studio" in sections:
        figures |= _section("a1studio.ui.bench", log, quick)
    if "zenoh" in sections:
        figures |= _section("a1studio.link.bench", log, quick)
    if "tune" in sections:
        figures |= _section("a1studio.tune.bench", log, quick)
    return figures


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio bench` to the command line."""
    p = subparsers.add_parser("bench", help="measure controller, closed-loop, studio, zenoh and tuning speed")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--markdown", action="store_true", help="write BENCHMARKS.md and the raw BENCHMARKS.json (into --out)"
    )
    p.add_argument("--out", default=".", help="with --markdown: the folder to write into (default: here)")
    p.add_argument("--quick", action="store_true", help="short runs (for a smoke test)")
    p.add_argument(
        "--only", action="append", choices=SECTIONS, default=None, help="measure only this section (repeatable)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run `a1studio bench`: figures as JSON, a table, or BENCHMARKS.md (`--markdown`)."""
    sections = tuple(args.only) if args.only else SECTIONS
    limit_arenas()  # measured with the allocator `serve` and `bridge` run with

    def log(text: str) -> None:
        sys.stderr.write(f"bench: {text}\n")

    figures = run_bench(sections, args.quick, log=log)
    if args.markdown:
        from a1studio.bench_report import write
        from a1studio.provenance import command_line

        log(f"wrote {write(Path(args.out), figures, command_line())}")
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:32s} {value:12.3f}")
    return 0
