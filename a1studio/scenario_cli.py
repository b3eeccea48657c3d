"""`a1studio scenario`: one headless closed-loop run, printed as one JSON object."""

from __future__ import annotations

import argparse
import json
import math
import sys

from a1studio.control.gait import GAITS
from a1studio.goal import Goal
from a1studio.link.flags import add_link_flags, zenoh_robot
from a1studio.params import ParamError, spec
from a1studio.progress import show_progress
from a1studio.record.cli import add_record_flags
from a1studio.scenarios import CONTROLLERS, STAND_HEIGHT_M, Scenario, run_scenario
from a1studio.sim.model_loader import TERRAINS
from a1studio.sim.options import add_sim_flags, chosen_world
from a1studio.sim_extras import Push


def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def vector3(text: str) -> tuple[float, float, float]:
    """argparse type: X,Y,Z, three finite numbers."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z, got {text!r}")
    x, y, z = (finite_float(p) for p in parts)
    return (x, y, z)


def push_spec(text: str) -> Push:
    """argparse type: a push `FX,FY,FZ@T:DUR[~HZ]`."""
    try:
        return Push.parse(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def goal_spec(text: str) -> Goal:
    """argparse type: a goal `X,Y[,YAW]` (world frame; metres, degrees)."""
    try:
        return Goal.parse(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def override(text: str) -> tuple[str, object]:
    """KEY=VALUE for any registry parameter, checked against its range."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, raw = text.split("=", 1)
    try:
        s = spec(key.strip())
        value: object = raw.strip()
        if s.kind == "float":
            value = finite_float(raw)
        elif s.kind == "bool":
            if raw.strip().lower() not in ("true", "false"):
                raise ParamError(f"{s.name}: expected true or false, got {raw!r}")
            value = raw.strip().lower() == "true"
        return s.name, s.check(value)
    except ParamError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def add_robot_flags(parser: argparse.ArgumentParser) -> None:
    """--robot sim|zenoh and the zenoh endpoint flags, shared by scenario and serve."""
    parser.add_argument(
        "--robot", choices=("sim", "zenoh"), default="sim", help="embedded MuJoCo simulation, or a bridge over zenoh"
    )
    add_link_flags(parser)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio scenario` to the command line."""
    p = subparsers.add_parser("scenario", help="run one headless closed-loop scenario")
    p.add_argument("--controller", choices=CONTROLLERS, default="baseline")
    p.add_argument("--gait", choices=GAITS, default="stand")
    p.add_argument("--vx", type=finite_float, default=0.0, help="forward speed [m/s]")
    p.add_argument("--vy", type=finite_float, default=0.0, help="lateral speed [m/s]")
    p.add_argument("--wz", type=finite_float, default=0.0, help="yaw rate [rad/s]")
    p.add_argument("--height", type=finite_float, default=STAND_HEIGHT_M, help="body height above the feet [m]")
    p.add_argument("--duration", type=finite_float, default=5.0, help="simulated time [s]")
    p.add_argument("--payload", type=finite_float, default=0.0, help="load on the back [kg], 0-15")
    p.add_argument(
        "--payload-offset",
        type=vector3,
        default=(0.0, 0.0, 0.0),
        metavar="X,Y,Z",
        help="load offset from the default spot, trunk frame [m]",
    )
    p.add_argument("--payload-at", type=finite_float, default=0.0, help="when the load is put on [s]")
    p.add_argument(
        "--push",
        type=push_spec,
        action="append",
        default=[],
        metavar="FX,FY,FZ@T:DUR[~HZ]",
        help="force on the trunk, world frame [N], from T for DUR seconds; ~HZ modulates it (repeatable)",
    )
    p.add_argument(
        "--adaptive-at",
        type=finite_float,
        default=None,
        metavar="T",
        help="start with the baseline and switch the adaptive controller on at T [s]",
    )
    p.add_argument(
        "--goal",
        type=goal_spec,
        default=None,
        metavar="X,Y[,YAW]",
        help="walk to this point (world frame [m]) and optionally face YAW [deg] there, with the "
        "goal-seeking law in place of --vx/--vy/--wz (--goal=-1,0 for a negative X); the JSON gains "
        "goal_err_m",
    )
    p.add_argument("--terrain", choices=tuple(TERRAINS), default="flat")
    add_sim_flags(p, "; with --robot zenoh, what the controller drives", randomize=True)
    p.add_argument("--preset", default="iros2021", help="preset name in presets/ or a path to a .toml file")
    p.add_argument(
        "--set",
        type=override,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one parameter, e.g. pd.kp_z=60 (repeatable)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print only the JSON object (default prints it too)")
    add_record_flags(p)
    add_robot_flags(p)
    p.set_defaults(func=run)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario the flags describe."""
    return Scenario(
        controller=args.controller,
        gait=args.gait,
        vx_mps=args.vx,
        vy_mps=args.vy,
        wz_radps=args.wz,
        height_m=args.height,
        duration_s=args.duration,
        payload_kg=args.payload,
        payload_offset_m=args.payload_offset,
        payload_at_s=args.payload_at,
        pushes=list(args.push),
        terrain=args.terrain,
        preset=args.preset,
        seed=args.seed,
        adaptive_at_s=args.adaptive_at,
        overrides=dict(args.set),
        model_path=args.model,
        world=chosen_world(args),
        randomize=args.randomize,
        goal=args.goal,
    )


def run(args: argparse.Namespace) -> int:
    """Run `a1studio scenario` and print its JSON; bad values exit with 2 and one line."""
    from a1studio.record.recorder import RecordConfig, RecordError

    scenario = scenario_from_args(args)
    record = RecordConfig(args.record, every_ticks=args.record_every) if args.record is not None else None
    try:
        scenario.validate()
        if args.robot == "zenoh":
            if args.world is not None or args.randomize is not None:
                raise ValueError(
                    "--world/--randomize: a robot over zenoh lives in the bridge's world "
                    "(a1studio bridge --sim --world ...)"
                )

            with zenoh_robot(args, auto_arm=True) as robot:
                result = run_scenario(scenario, progress=None if args.json else _progress, robot=robot, record=record)
        else:
            result = run_scenario(scenario, progress=None if args.json else _progress, record=record)
    except (ValueError, ParamError, RecordError) as err:
        sys.stderr.write(f"a1studio scenario: {err}\n")
        return 2
    if not args.json:
        sys.stderr.write("\n")
    print(json.dumps(result))
    if result["stopped_by_robot"]:
        sys.stderr.write(
            f"a1studio scenario: the robot ended the run at {result['simulated_s']:g} s: {result['stopped_by_robot']}\n"
        )
        return 1
    return 0


def _progress(fraction: float) -> None:
    show_progress(fraction, f"{100 * fraction:5.1f} %")
