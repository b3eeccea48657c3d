"""`a1studio serve`: the browser studio on the embedded simulation or a robot over zenoh."""

from __future__ import annotations

import argparse
import contextlib
import copy
import sys
import threading
from collections.abc import Iterator

from a1studio.params import ParamError, ParamStore, Value, load_preset
from a1studio.robot import RobotBackend
from a1studio.scenario_cli import add_robot_flags, finite_float
from a1studio.scenarios import warm_up
from a1studio.session import SPEED_MAX, SPEED_MIN, Session, SessionConfig
from a1studio.sim.model_loader import TERRAINS, load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import add_sim_flags, chosen_world, model_is_an_a1, sim_config
from a1studio.sim.world import load_world, robot_calibration
from a1studio.ui.app import Studio, StudioConfig


def port_number(text: str) -> int:
    """argparse type: a TCP port 1..65535."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"expected a port in 1..65535, got {port}")
    return port


def speed_factor(text: str) -> float:
    """argparse type: a simulation speed factor within the session's range."""
    speed = finite_float(text)
    if not SPEED_MIN <= speed <= SPEED_MAX:
        raise argparse.ArgumentTypeError(f"expected {SPEED_MIN:g} to {SPEED_MAX:g}, got {speed:g}")
    return speed


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio serve` to the command line."""
    p = subparsers.add_parser("serve", help="start the browser studio")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=port_number, default=8080, help="port; a taken port moves on to the next")
    p.add_argument("--terrain", choices=tuple(TERRAINS), default="flat")
    add_sim_flags(p, "; with --robot zenoh, what the controller drives and the page draws")
    p.add_argument("--preset", default="iros2021", help="preset name in presets/ or a path to a .toml file")
    p.add_argument("--speed", type=speed_factor, default=1.0, help="simulated seconds per second, 0.25 to 4")
    p.add_argument("--seed", type=int, default=0)
    add_robot_flags(p)
    p.set_defaults(func=run)


@contextlib.contextmanager
def open_robot(args: argparse.Namespace, values: dict[str, Value]) -> Iterator[RobotBackend]:
    """The robot the flags name: the embedded simulation (in the world of the `sim.*` entries of `values`) or a
    bridge over zenoh (never armed here)."""
    if args.robot == "zenoh":
        from a1studio.link.client import open_zenoh_robot

        # The studio arms on an explicit click in the page, never on its own.
        with open_zenoh_robot(args.connect, args.listen, args.robot_id, auto_arm=False,
                              mode=args.zenoh_mode) as robot:
            yield robot
    else:
        sim_robot = MujocoRobot(sim_config(args.terrain, args.seed, values, args.model))
        try:
            yield sim_robot
        finally:
            sim_robot.close()


def scene_terrain(args: argparse.Namespace, robot: RobotBackend) -> str:
    """The terrain to draw: the sim bridge's own (from its `info`), flat for a real robot."""
    from a1studio.link.client import ZenohRobot

    if not isinstance(robot, ZenohRobot):
        return str(args.terrain)
    return str(robot.info.get("terrain", "flat"))


def run(args: argparse.Namespace) -> int:
    """Run `a1studio serve` until Ctrl-C."""
    try:
        preset_values = load_preset(args.preset)
    except ParamError as err:
        sys.stderr.write(f"a1studio serve: --preset: {err}\n")
        return 2
    if not model_is_an_a1("serve", args.model):  # before the warm-up
        return 2
    if args.robot == "zenoh" and args.world is not None:
        sys.stderr.write("a1studio serve: --world: a robot over zenoh lives in the bridge's world "
                         "(a1studio bridge --sim --world ...)\n")
        return 2
    world_values = load_world(chosen_world(args))
    sys.stderr.write("a1studio serve: preparing the 1 kHz control path (a first run compiles it, ~20 s)\n")
    warm_up()
    try:
        with open_robot(args, world_values | preset_values) as robot:
            # The page draws the robot from its own copy of the model (the bumps of a rough terrain included);
            # the facts tell the controller what it drives.
            if isinstance(robot, MujocoRobot):
                model, facts = copy.deepcopy(robot.model), robot.facts
            else:
                scene = load_scene(args.model, scene_terrain(args, robot))
                model, facts = scene.model, scene.facts
            # also the reference for "differs from the preset" in the page
            start_values = (world_values | robot_calibration(world_values, facts.mass_kg) | facts.nominal_values()
                            | preset_values)
            session = Session(robot, ParamStore(start_values), SessionConfig(speed=args.speed), facts)
            studio = Studio(session, model, StudioConfig(host=args.host, port=args.port, preset=args.preset),
                            start_values)
            session.start()
            try:
                print(f"A1 Studio on {studio.url}  (robot: {robot.kind}; Ctrl-C to stop)", flush=True)
                threading.Event().wait()
            finally:
                session.stop()
                studio.close()
    except (OSError, ValueError) as err:
        sys.stderr.write(f"a1studio serve: {err}\n")
        return 2
    return 0
