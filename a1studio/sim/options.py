"""The simulated A1 on the command line: which A1 description, which world, and building it from them.

Every command that simulates the robot (scenario, serve, reproduce, robustness,
bridge --sim) takes `--model PATH` and `--world NAME|PATH` from
`add_sim_flags` and builds its robot through `sim_config`, so a new flag
about the simulated robot belongs beside them, here. The flags are checked
when parsed (a missing model file, an unknown or broken world file: one line
naming the flag); the model's content is checked when it is loaded
(a1studio.sim.model_loader).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

from a1studio.params import DEFAULT_WORLD, ParamError, Value
from a1studio.sim.model_loader import robot_facts
from a1studio.sim.mujoco_robot import SimConfig
from a1studio.sim.world import WorldConfig, load_world, world_names


def model_file(text: str) -> str:
    """argparse type: an existing file's path (its content is checked when it is loaded)."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text!r}")
    return text


def world_argument(text: str) -> str:
    """argparse type: a world name or file, checked now so a bad one is one line at the command line."""
    try:
        load_world(text)
    except ParamError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def whole_number_from(least: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= `least`."""

    def parse(text: str) -> int:
        try:
            number = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {least}, got {text!r}") from None
        if number < least:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {least}, got {number}")
        return number

    return parse


seed_argument = whole_number_from(0)


def add_sim_flags(parser: argparse.ArgumentParser, model_help_suffix: str = "", randomize: bool = False) -> None:
    """Add `--model PATH` (the A1 description simulated and driven) and `--world NAME|PATH` (default: the
    default world) to a sub-command, and `--randomize SEED` when asked."""
    parser.add_argument(
        "--model",
        type=model_file,
        default=None,
        metavar="PATH",
        help="an A1 MJCF in the conventions of the public MuJoCo A1 descriptions "
        f"(default: models/a1.xml){model_help_suffix}",
    )
    parser.add_argument(
        "--world",
        type=world_argument,
        default=None,
        metavar="NAME|PATH",
        help=f"the simulated world: {' or '.join(world_names())} (presets/worlds/), or a .toml "
        f"file with a [sim] table (default {DEFAULT_WORLD})",
    )
    if randomize:
        parser.add_argument(
            "--randomize",
            type=seed_argument,
            default=None,
            metavar="SEED",
            help="a seeded random world around --world: payload offset, trunk mass, foot "
            "friction, joint damping and friction, latency, bumps (a1studio/sim/randomize.py)",
        )


def model_is_an_a1(command: str, model_path: str | None) -> bool:
    """Load the facts of `--model` now, so a file that is no A1 fails before any work (or in every worker);
    if it fails, write one line `a1studio COMMAND: --model: ...` and return False."""
    try:
        robot_facts(model_path)
    except ValueError as err:
        sys.stderr.write(f"a1studio {command}: --model: {err}\n")
        return False
    return True


def chosen_world(args: argparse.Namespace) -> str:
    """The world `--world` names, or the default world."""
    return str(args.world or DEFAULT_WORLD)


def sim_config(terrain: str, seed: int, values: Mapping[str, Value], model_path: str | None = None) -> SimConfig:
    """The simulated robot of `model_path` (None: models/a1.xml) on `terrain`, with noise `seed` and the world of
    the `sim.*` entries of `values`."""
    return SimConfig(terrain=terrain, seed=seed, model_path=model_path, world=WorldConfig.from_values(values))
