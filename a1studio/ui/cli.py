"""`a1studio serve`: the browser studio on the embedded simulation or a robot over zenoh."""

from __future__ import annotations

import argparse
import contextlib
import copy
import sys
import threading
from typing import Iterator

import mujoco

from a1studio.params import ParamError, ParamStore, load_preset
from a1studio.robot import RobotBackend
from a1studio.scenario_cli import add_robot_flags, finite_float
from a1studio.scenarios import warm_up
from a1studio.session import SPEED_MAX, SPEED_MIN, Session, SessionConfig
from a1studio.sim.mujoco_robot import TERRAINS, MujocoRobot, scene_path
from a1studio.sim.options import add_world_flag, chosen_world, sim_config
from a1studio.sim.world import load_world
from a1studio.ui.app import Studio, StudioConfig


def port_number(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"expected a port in 1..65535, got {port}")
    return port


def speed_factor(text: str) -> float:
    speed = finite_float(text)
    if not SPEED_MIN <= speed <= SPEED_MAX:
        raise argparse.ArgumentTypeError(f"expected {SPEED_MIN:g} to {SPEED_MAX:g}, got {speed:g}")
    return speed


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("serve", help="start the browser studio")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=port_number, default=8080, help="port; a taken port moves on to the next")
    p.add_argument("--terrain", choices=tuple(TERRAINS), default="flat")
    p.add_argument("--preset", default="iros2021", help="preset name in presets/ or a path to a .toml file")
    p.add_argument("--speed", type=speed_factor, default=1.0, help="simulated seconds per second, 0.25 to 4")
    p.add_argument("--seed", type=int, default=0)
    add_world_flag(p)
    add_robot_flags(p)
    p.set_defaults(func=run)


@contextlib.contextmanager
def open_robot(args: argparse.Namespace, values: dict) -> Iterator[RobotBackend]:
    if args.robot == "zenoh":
        from a1studio.link.client import open_zenoh_robot

        # The studio arms on an explicit click in the page, never on its own.
        with open_zenoh_robot(args.connect, args.listen, args.robot_id, auto_arm=False,
                              mode=args.zenoh_mode) as robot:
            yield robot
    else:
        robot = MujocoRobot(sim_config(args.terrain, args.seed, values))
        try:
            yield robot
        finally:
            robot.close()


def scene_model(args: argparse.Namespace, robot: RobotBackend) -> mujoco.MjModel:
    """The model to draw: a copy of the embedded simulation's (its bumps included), else the scene of
    the sim bridge's terrain (from its `info`), flat for a real robot."""
    if isinstance(robot, MujocoRobot):
        return copy.copy(robot.model)
    terrain = str(robot.info.get("terrain", "flat"))  # type: ignore[attr-defined]
    return mujoco.MjModel.from_xml_path(str(scene_path(terrain)))


def run(args: argparse.Namespace) -> int:
    try:
        preset_values = load_preset(args.preset)
    except ParamError as err:
        sys.stderr.write(f"a1studio serve: --preset: {err}\n")
        return 2
    if args.robot == "zenoh" and args.world is not None:
        sys.stderr.write("a1studio serve: --world: a robot over zenoh lives in the bridge's world "
                         "(a1studio bridge --sim --world ...)\n")
        return 2
    setting = load_world(chosen_world(args)) | preset_values  # the reference for "differs from the preset"
    sys.stderr.write("a1studio serve: preparing the 1 kHz control path (a first run compiles it, ~20 s)\n")
    warm_up()
    try:
        with open_robot(args, setting) as robot:
            session = Session(robot, ParamStore(setting), SessionConfig(speed=args.speed))
            studio = Studio(session, scene_model(args, robot),
                            StudioConfig(host=args.host, port=args.port, preset=args.preset), setting)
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
