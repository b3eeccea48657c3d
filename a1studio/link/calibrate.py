"""`a1studio calibrate-feet`: measure the foot sensors' zeros and scales into a per-robot TOML file.

    a1studio calibrate-feet zero  --out FILE  [--robot NAME]   (robot held in the air)
    a1studio calibrate-feet scale --feet FILE [--mass-kg 12.45] (robot standing still on all four feet)

Readings come straight from the robot over UDP (`--robot-ip`, with no
bridge running: nothing is sent, as in a dry run) or through a running
hardware bridge (`--connect ENDPOINT`, e.g. while the studio holds the robot
standing). `--samples` readings (default 500, about 0.5 s) are averaged; see
`a1studio.link.feet` for the file format.

Each foot's share of the weight comes from statics (`static_foot_loads_n`):
the vertical forces f_i (FR, FL, RR, RL) with sum m g and no moment about
the centre of mass in the horizontal plane, the least-norm such forces (four
feet, three equations). The feet positions come from the mean joint angles
(leg kinematics of the default A1, models/a1.xml, trunk frame) turned level
with the mean IMU orientation; the COM and the default mass are the
controller's nominal ones (`model.*`).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zenoh

from a1studio.control.kinematics import leg_kinematics
from a1studio.control.model_facts import default_facts
from a1studio.control.rotation import quat_to_rot
from a1studio.link import protocol as p
from a1studio.link.certs_cli import add_secure_flags, secure_tls
from a1studio.link.config import LinkConfig, open_session
from a1studio.link.feet import (
    CalibrationError,
    load_calibration,
    save_calibration,
    scale_from_samples,
    zero_from_samples,
)
from a1studio.link.hardware import HardwarePlant, UdpConfig
from a1studio.params import spec
from a1studio.robot import GRAVITY_MPS2

STILL_DQ_RADPS = 0.3  # standing still: no joint faster than this during the scale readings


@dataclass(frozen=True)
class Samples:
    """Readings of one calibration phase: raw foot counts (n, 4), joint angles (n, 12) [rad],
    joint speeds (n, 12) [rad/s], IMU quaternions (n, 4)."""

    foot_raw: np.ndarray
    q_rad: np.ndarray
    dq_radps: np.ndarray
    quat_wxyz: np.ndarray


def static_foot_loads_n(
    q_rad: np.ndarray, quat_wxyz: np.ndarray, mass_kg: float, com_body_m: np.ndarray, leg_geometry: np.ndarray
) -> np.ndarray:
    """Vertical forces [N] (FR, FL, RR, RL) that hold a robot of `mass_kg` still on all four feet:
    sum m g, no moment about the COM in the horizontal plane, least norm among those. `leg_geometry`
    is `RobotFacts.leg_geometry` of the robot's model."""
    feet_body, _ = leg_kinematics(np.asarray(q_rad, dtype=float), leg_geometry)
    rot = quat_to_rot(np.asarray(quat_wxyz, dtype=float))
    lever = (feet_body - np.asarray(com_body_m)) @ rot.T  # foot relative to the COM, world-aligned
    a = np.vstack([np.ones(4), lever[:, 0], lever[:, 1]])
    b = np.array([mass_kg * GRAVITY_MPS2, 0.0, 0.0])
    return a.T @ np.linalg.solve(a @ a.T, b)


def _samples(rows: list[tuple]) -> Samples:
    raw, q, dq, quat = (np.array(column, dtype=float) for column in zip(*rows, strict=True))
    return Samples(raw, q, dq, quat)


def read_udp(config: UdpConfig, count: int, timeout_s: float) -> Samples:
    """`count` fresh readings straight from the robot (dry: nothing is sent)."""
    plant = HardwarePlant(config)
    rows: list[tuple] = []
    try:
        deadline = time.monotonic() + timeout_s
        while len(rows) < count and time.monotonic() < deadline:
            sensed = plant.sense()
            if sensed.fresh:
                s = sensed.state
                rows.append((sensed.foot_raw, s.q_rad, s.dq_radps, s.quat_wxyz))
            time.sleep(plant.dt_s / 2)
    finally:
        plant.close()
    if len(rows) < count:
        raise CalibrationError(
            f"{len(rows)} of {count} readings from {config.robot_ip}:{config.robot_port} on local "
            f"port {config.local_port} within {timeout_s:g} s (robot on? bridge stopped?)"
        )
    return _samples(rows)


def read_zenoh(link: LinkConfig, robot_id: str, count: int, timeout_s: float) -> Samples:
    """`count` states from a running hardware bridge."""
    rows: list[tuple] = []
    cond = threading.Condition()
    simulated: list[bool] = []

    def on_state(sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_state(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with cond:
            if msg.robot_tick == 0 and msg.foot_raw == (0, 0, 0, 0):
                simulated.append(True)
            elif len(rows) < count:
                s = msg.state
                rows.append((msg.foot_raw, s.q_rad, s.dq_radps, s.quat_wxyz))
            cond.notify_all()

    session = open_session(link)
    try:
        subscriber = session.declare_subscriber(p.keys(robot_id)["state"], on_state)
        with cond:
            cond.wait_for(lambda: len(rows) >= count or len(simulated) > 10, timeout_s)
        subscriber.undeclare()
    finally:
        session.close()
    if simulated and not rows:
        raise CalibrationError("the bridge publishes no raw foot counts: it is a simulation (bridge --sim)")
    if len(rows) < count:
        raise CalibrationError(
            f"{len(rows)} of {count} states from {p.keys(robot_id)['state']} within {timeout_s:g} s "
            f"(connect {link.connect}; is a hardware bridge running and the robot answering?)"
        )
    return _samples(rows)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `calibrate-feet` to the command line."""
    c = subparsers.add_parser("calibrate-feet", help="calibrate the foot force sensors into a per-robot TOML file")
    c.add_argument(
        "phase",
        choices=("zero", "scale"),
        help="zero: robot held in the air; scale: robot standing still on all four feet",
    )
    c.add_argument("--out", type=Path, help="zero: the file to write")
    c.add_argument("--feet", type=Path, help="scale: the file written by the zero phase (updated in place)")
    c.add_argument("--robot", default="", help="zero: a name for this robot, kept in the file")
    c.add_argument(
        "--mass-kg",
        type=float,
        default=float(spec("model.mass_kg").default),
        help="scale: the robot's mass with everything it carries [kg]",
    )
    c.add_argument("--samples", type=int, default=500, help="readings to average (1 kHz)")
    c.add_argument("--timeout", type=float, default=10.0, help="give up after this long [s]")
    source = c.add_mutually_exclusive_group(required=True)
    source.add_argument("--robot-ip", help="read the robot directly over UDP (no bridge running), e.g. 192.168.123.10")
    source.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help="read through a running hardware bridge, e.g. tcp/127.0.0.1:7447",
    )
    c.add_argument("--robot-port", type=int, default=UdpConfig.robot_port, help="with --robot-ip")
    c.add_argument("--local-port", type=int, default=UdpConfig.local_port, help="with --robot-ip")
    c.add_argument("--robot-id", default="a1", help="with --connect")
    c.add_argument("--zenoh-mode", choices=("peer", "client"), default="peer", help="with --connect")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    add_secure_flags(c)
    c.set_defaults(func=run)


def _measure(args: argparse.Namespace) -> Samples:
    if not 1 <= args.samples <= 100000:
        raise ValueError(f"--samples: expected 1 to 100000, got {args.samples}")
    if args.robot_ip:
        config = UdpConfig(robot_ip=args.robot_ip, robot_port=args.robot_port, local_port=args.local_port)
        return read_udp(config, args.samples, args.timeout)
    return read_zenoh(
        LinkConfig(connect=list(args.connect), mode=args.zenoh_mode, tls=secure_tls(args)),
        args.robot_id,
        args.samples,
        args.timeout,
    )


def calibrate(args: argparse.Namespace) -> dict:
    """Run one phase; returns the JSON report. Raises ValueError for bad flags, CalibrationError
    (a ValueError too) when the file or the measurement cannot be used."""
    if args.phase == "zero":
        if args.out is None:
            raise ValueError("zero: give the file to write with --out FILE")
        calibration = zero_from_samples(_measure(args).foot_raw, args.robot)
        path = save_calibration(calibration, args.out)
        return {
            "phase": "zero",
            "file": str(path),
            "zero_counts": list(calibration.zero_counts),
            "samples": args.samples,
        }
    if args.feet is None:
        raise ValueError("scale: give the file of the zero phase with --feet FILE")
    if not 1.0 <= args.mass_kg <= 100.0:
        raise ValueError(f"--mass-kg: expected 1 to 100 kg, got {args.mass_kg:g}")
    zeroed = load_calibration(args.feet)
    samples = _measure(args)
    fastest = float(np.abs(samples.dq_radps).max())
    if fastest > STILL_DQ_RADPS:
        raise CalibrationError(f"the robot is not standing still (a joint moved at {fastest:.2f} rad/s)")
    q, quat = samples.q_rad.mean(axis=0), samples.quat_wxyz.mean(axis=0)
    com = np.array([float(spec(f"model.com_{axis}_m").default) for axis in "xyz"])
    shares_n = static_foot_loads_n(q, quat, args.mass_kg, com, default_facts().leg_geometry)
    calibration = scale_from_samples(zeroed, samples.foot_raw, shares_n, args.mass_kg)
    save_calibration(calibration, args.feet)
    return {
        "phase": "scale",
        "file": str(args.feet),
        "zero_counts": list(calibration.zero_counts),
        "newton_per_count": list(calibration.newton_per_count or ()),
        "mass_kg": args.mass_kg,
        "shares_n": shares_n.tolist(),
        "samples": args.samples,
    }


def run(args: argparse.Namespace) -> int:
    """`a1studio calibrate-feet`: one phase, a one-line summary or `--json`."""
    try:
        report = calibrate(args)
    except ValueError as err:
        sys.stderr.write(f"a1studio calibrate-feet: {err}\n")
        return 1 if isinstance(err, CalibrationError) else 2
    if args.json:
        print(json.dumps(report))
    else:
        scale = report.get("newton_per_count")
        print(
            f"{report['phase']}: {report['file']}: zero {report['zero_counts']}"
            + (f", N/count {scale}" if scale else " (next: calibrate-feet scale with the robot standing)")
        )
    return 0
