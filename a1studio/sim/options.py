"""The simulated A1 on the command line: which world it lives in, and building it from parameter values.

Every command that simulates the robot (scenario, serve, reproduce, bridge
--sim, robustness) takes `--world` from `add_world_flag` and builds its
robot through `sim_config`, so a new flag about the simulated robot (such as
the model file) belongs beside them, here.
"""

from __future__ import annotations

import argparse
from typing import Mapping

from a1studio.params import DEFAULT_WORLD, ParamError, Value
from a1studio.sim.mujoco_robot import SimConfig
from a1studio.sim.world import WorldConfig, load_world, world_names


def world_argument(text: str) -> str:
    """A world name or file, checked now so a bad one is one line at the command line."""
    try:
        load_world(text)
    except ParamError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def whole_number_from(least: int):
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


def add_world_flag(parser: argparse.ArgumentParser, randomize: bool = False) -> None:
    """`--world NAME|PATH` (default: the default world), and `--randomize SEED` when asked."""
    parser.add_argument("--world", type=world_argument, default=None, metavar="NAME|PATH",
                        help=f"the simulated world: {' or '.join(world_names())} (presets/worlds/), or a .toml "
                             f"file with a [sim] table (default {DEFAULT_WORLD})")
    if randomize:
        parser.add_argument("--randomize", type=seed_argument, default=None, metavar="SEED",
                            help="a seeded random world around --world: payload offset, trunk mass, foot "
                                 "friction, joint damping and friction, latency, bumps (a1studio/sim/randomize.py)")


def chosen_world(args: argparse.Namespace) -> str:
    """The world `--world` names, or the default world."""
    return args.world or DEFAULT_WORLD


def sim_config(terrain: str, seed: int, values: Mapping[str, Value]) -> SimConfig:
    """The simulated robot for `terrain`, noise `seed` and the `sim.*` entries of `values`."""
    return SimConfig(terrain=terrain, seed=seed, world=WorldConfig.from_values(values))
