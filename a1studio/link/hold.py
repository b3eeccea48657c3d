"""`a1studio hold`: hold the joints at a pose with low gains through a bridge (bring-up tests).

    a1studio hold --connect tcp/127.0.0.1:7447 [--pose current|stand] [--kp 5] [--kd 0.5]
                  [--seconds 5] [--offset FR_calf=0.2 ...] [--json]

It arms the bridge, sends q_des = pose + offsets with the given kp, kd (no
feed-forward torque) at the control rate for `--seconds`, disarms, and
prints per joint the target, where the joint ended (mean of the last 20 %),
the tracking error and how far it moved [rad]. A joint given an offset
"follows" when it moved in the offset's direction by at least half of it:
with the robot hanging this is the per-joint sign check (a motor whose sign
is wrong pushes away from its target, and the bridge's velocity limit trips).
Everything the bridge enforces still holds (ramp, clipping, limits, e-stop).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from a1studio.link.certs_cli import add_secure_flags, secure_tls
from a1studio.link.client import LinkError, open_zenoh_robot
from a1studio.robot import JOINT_NAMES, STAND_Q_RAD, JointCommand

POSES = ("current", "stand")


def parse_offsets(items: list[str]) -> dict[int, float]:
    """["FR_calf=0.2"] -> {2: 0.2}; raises ValueError naming the bad item."""
    offsets = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            offset = float(value)
        except ValueError:
            offset = float("nan")
        if not sep or name not in JOINT_NAMES or not abs(offset) <= 0.5:
            raise ValueError(
                f"--offset: expected JOINT=RAD with a joint of {', '.join(JOINT_NAMES)} and |RAD| <= 0.5, got {item!r}"
            )
        offsets[JOINT_NAMES.index(name)] = offset
    return offsets


def hold(robot, pose: str, kp: float, kd: float, seconds: float, offsets: dict[int, float]) -> dict:
    """Run the hold on a connected robot backend; returns the JSON report."""
    start = robot.read_state().q_rad.copy()
    target = (start if pose == "current" else STAND_Q_RAD).copy()
    for joint, offset in offsets.items():
        target[joint] += offset
    cmd = JointCommand(q_des_rad=target, kp_nm_per_rad=np.full(12, kp), kd_nms_per_rad=np.full(12, kd))
    ticks = max(int(round(seconds / robot.dt_s)), 1)
    q = np.array([robot.exchange(cmd).q_rad for _ in range(ticks)])
    end = q[-max(ticks // 5, 1) :].mean(axis=0)
    joints = {}
    for i, name in enumerate(JOINT_NAMES):
        entry = {
            "target_rad": float(target[i]),
            "end_rad": float(end[i]),
            "error_rad": float(end[i] - target[i]),
            "moved_rad": float(end[i] - start[i]),
        }
        if i in offsets:
            entry["follows"] = bool(
                np.sign(end[i] - start[i]) == np.sign(offsets[i]) and abs(end[i] - start[i]) >= abs(offsets[i]) / 2
            )
        joints[name] = entry
    return {
        "pose": pose,
        "kp": kp,
        "kd": kd,
        "seconds": ticks * robot.dt_s,
        "joints": joints,
        "max_error_rad": float(np.abs(end - target).max()),
    }


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hold` to the command line."""
    h = subparsers.add_parser(
        "hold", help="hold the joints with low gains through a bridge (hanging test, per-joint sign check)"
    )
    h.add_argument("--connect", action="append", default=[], metavar="ENDPOINT", help="the bridge, e.g. tcp/...:7447")
    h.add_argument("--robot-id", default="a1")
    h.add_argument("--zenoh-mode", choices=("peer", "client"), default="peer")
    h.add_argument("--pose", choices=POSES, default="current", help="hold where the joints are, or the stand pose")
    h.add_argument("--kp", type=float, default=5.0, help="stiffness [N m/rad], 0 to 60")
    h.add_argument("--kd", type=float, default=0.5, help="damping [N m s/rad], 0 to 5")
    h.add_argument("--seconds", type=float, default=5.0, help="how long [s], 0.1 to 120")
    h.add_argument(
        "--offset",
        action="append",
        default=[],
        metavar="JOINT=RAD",
        help="move one joint from the pose, e.g. FR_calf=0.2 (repeatable)",
    )
    h.add_argument("--json", action="store_true", help="print one JSON object")
    add_secure_flags(h)
    h.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """`a1studio hold`: hold, disarm, print the per-joint report."""
    try:
        offsets = parse_offsets(args.offset)
        for flag, value, hi in (("--kp", args.kp, 60.0), ("--kd", args.kd, 5.0), ("--seconds", args.seconds, 120.0)):
            if not 0.0 <= value <= hi or (flag == "--seconds" and value < 0.1):
                raise ValueError(f"{flag}: expected 0 to {hi:g} (--seconds at least 0.1), got {value:g}")
        with open_zenoh_robot(
            args.connect, [], args.robot_id, reset_sim=False, auto_arm=True, mode=args.zenoh_mode, tls=secure_tls(args)
        ) as robot:
            report = hold(robot, args.pose, args.kp, args.kd, args.seconds, offsets)
    except LinkError as err:
        sys.stderr.write(f"a1studio hold: {err}\n")
        return 1
    except ValueError as err:
        sys.stderr.write(f"a1studio hold: {err}\n")
        return 2
    if args.json:
        print(json.dumps(report))
    else:
        for name, j in report["joints"].items():
            follows = {True: "  follows", False: "  DOES NOT FOLLOW"}.get(j.get("follows"), "")
            print(
                f"{name:9s} target {j['target_rad']:+.3f}  end {j['end_rad']:+.3f}  error {j['error_rad']:+.3f}  "
                f"moved {j['moved_rad']:+.3f} rad{follows}"
            )
    return 0
