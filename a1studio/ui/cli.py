"""`a1studio serve`: the browser studio on the embedded simulation or a robot over zenoh."""

from __future__ import annotations

import argparse
import contextlib
import copy
import os
import socket
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

from a1studio.heap import limit_arenas
from a1studio.link.flags import zenoh_robot
from a1studio.params import ParamError, ParamStore, Value, load_preset
from a1studio.record.recorder import RecordConfig, RecordError
from a1studio.record.sessions import MIB, SessionsFolder, default_sessions_dir
from a1studio.robot import RobotBackend
from a1studio.scenario_cli import add_robot_flags, finite_float
from a1studio.scenarios import warm_up
from a1studio.session import SPEED_MAX, SPEED_MIN, Session, SessionConfig
from a1studio.sim.model_loader import TERRAINS, load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import add_sim_flags, chosen_world, model_is_an_a1, sim_config
from a1studio.sim.world import load_world, robot_calibration
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.operator import is_loopback, new_passphrase
from a1studio.ui.record_panel import RecordingSettings, start_session_recording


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


PASSPHRASE_ENV = "A1STUDIO_PASSPHRASE"


def operator_passphrase(host: str, given: str | None) -> str | None:
    """The operator passphrase for serving on `host` (`ui.operator`): None on loopback (every browser operates,
    and a given one is refused as meaningless), else `given`, `$A1STUDIO_PASSPHRASE` or a new one."""
    if is_loopback(host):
        if given is not None:
            raise ValueError(f"--passphrase: {host} is loopback, where every browser operates; serve beyond it")
        return None
    chosen = given if given is not None else os.environ.get(PASSPHRASE_ENV) or new_passphrase()
    if not chosen.strip():
        raise ValueError("--passphrase: give a non-empty passphrase")
    return chosen


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio serve` to the command line."""
    p = subparsers.add_parser("serve", help="start the browser studio")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=port_number, default=8080, help="port; a taken port moves on to the next")
    p.add_argument(
        "--passphrase",
        default=None,
        help="the operator passphrase a browser enters to operate when --host is beyond loopback (default: "
        "$A1STUDIO_PASSPHRASE, else one generated and printed at start); other browsers only watch",
    )
    p.add_argument("--terrain", choices=tuple(TERRAINS), default="flat")
    add_sim_flags(p, "; with --robot zenoh, what the controller drives and the page draws")
    p.add_argument("--preset", default="iros2021", help="preset name in presets/ or a path to a .toml file")
    p.add_argument("--speed", type=speed_factor, default=1.0, help="simulated seconds per second, 0.25 to 4")
    p.add_argument("--seed", type=int, default=0)
    add_robot_flags(p)
    add_studio_record_flags(p)
    p.set_defaults(func=run)


def add_studio_record_flags(parser: argparse.ArgumentParser) -> None:
    """Recording on by default into the sessions folder; the live Foxglove websocket."""
    from a1studio.record.sessions import default_sessions_dir
    from a1studio.sim.options import whole_number_from

    parser.add_argument(
        "--no-record",
        action="store_true",
        help="do not record the session (the page's Record button is then not offered)",
    )
    parser.add_argument(
        "--sessions-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"where sessions are recorded (default {default_sessions_dir()})",
    )
    parser.add_argument(
        "--sessions-cap-mb",
        type=float,
        default=2048.0,
        metavar="MB",
        help="the folder's size cap: the oldest recordings go first (default 2048)",
    )
    parser.add_argument(
        "--sessions-file-mb",
        type=float,
        default=256.0,
        metavar="MB",
        help="a recording rotates into its next part at this size (default 256)",
    )
    parser.add_argument(
        "--record-every",
        type=whole_number_from(1),
        default=5,
        metavar="N",
        help="record every N-th control tick (default 5: 200 Hz; 1: the full rate)",
    )
    parser.add_argument(
        "--foxglove",
        type=port_number,
        nargs="?",
        const=8765,
        default=None,
        metavar="PORT",
        help="stream the recorded channels live to Foxglove on ws://HOST:PORT (default 8765)",
    )


@contextlib.contextmanager
def open_robot(args: argparse.Namespace, values: dict[str, Value]) -> Iterator[RobotBackend]:
    """The robot the flags name: the embedded simulation (in the world of the `sim.*` entries of `values`) or a
    bridge over zenoh (never armed here)."""
    if args.robot == "zenoh":
        # The studio arms on an explicit click in the page, never on its own.
        with zenoh_robot(args, auto_arm=False) as robot:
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


def studio_recording(args: argparse.Namespace) -> RecordingSettings | None:
    """The sessions folder and rate the flags ask for (None with --no-record); ValueError for bad sizes."""
    if args.no_record:
        return None
    folder = SessionsFolder(
        args.sessions_dir or default_sessions_dir(), int(args.sessions_cap_mb * MIB), int(args.sessions_file_mb * MIB)
    )
    folder.validate()
    return RecordingSettings(folder, args.record_every, header={"preset": args.preset})


def start_recordings(session: Session, recording: RecordingSettings | None, args: argparse.Namespace) -> None:
    """Record the session from its start (unless --no-record) and serve it live to Foxglove (--foxglove)."""
    if recording is not None:
        recording.folder.enforce_cap()
        path = start_session_recording(session, recording)
        print(f"Recording this session to {path}", flush=True)
    if args.foxglove is not None:
        live = session.start_recording(
            RecordConfig(None, every_ticks=args.record_every, foxglove_port=args.foxglove, foxglove_host=args.host),
            name="live",
            preset=args.preset,
        )
        print(f"Foxglove: open ws://{args.host}:{live.foxglove_port}", flush=True)


def run(args: argparse.Namespace) -> int:
    """Run `a1studio serve` until Ctrl-C."""
    limit_arenas()  # a studio runs for hours while browsers come and go
    try:
        preset_values = load_preset(args.preset)
    except ParamError as err:
        sys.stderr.write(f"a1studio serve: --preset: {err}\n")
        return 2
    try:
        passphrase = operator_passphrase(args.host, args.passphrase)
    except ValueError as err:
        sys.stderr.write(f"a1studio serve: {err}\n")
        return 2
    if not model_is_an_a1("serve", args.model):  # before the warm-up
        return 2
    if args.robot == "zenoh" and args.world is not None:
        sys.stderr.write(
            "a1studio serve: --world: a robot over zenoh lives in the bridge's world "
            "(a1studio bridge --sim --world ...)\n"
        )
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
            # the base setting: what a preset loaded in the page leaves out goes back to
            base = world_values | robot_calibration(world_values, facts.mass_kg) | facts.nominal_values()
            start_values = base | preset_values  # also the reference for "differs from the preset" in the page
            session = Session(robot, ParamStore(start_values), SessionConfig(speed=args.speed), facts, base)
            recording = studio_recording(args)
            studio = Studio(
                session,
                model,
                StudioConfig(
                    host=args.host, port=args.port, preset=args.preset, recording=recording, passphrase=passphrase
                ),
                start_values,
            )
            try:
                start_recordings(session, recording, args)
                session.start()
                print(f"A1 Studio on {studio.url}  (robot: {robot.kind}; Ctrl-C to stop)", flush=True)
                if args.host in ("0.0.0.0", "::"):  # every interface: the address a browser elsewhere opens
                    print(f"  from another machine: http://{socket.gethostname()}:{studio.port}", flush=True)
                if passphrase is not None:
                    print(
                        f"Operator passphrase: {passphrase}  (browsers that have not entered it only watch)",
                        flush=True,
                    )
                threading.Event().wait()
            finally:
                session.stop()
                studio.close()
    except (OSError, ValueError, RecordError) as err:
        sys.stderr.write(f"a1studio serve: {err}\n")
        return 2
    return 0
