"""Seeded random worlds (domain randomisation) around a base world.

`draw_world(seed, base)` draws, from `RANGES` (the one place the ranges are
written): the payload's offset on the back, the trunk's true mass, the foot
friction, the joint damping and friction (as factors of the base world's),
the actuation latency and the height of the bumps of the rough terrain. The
same seed always draws the same world; the seed also seeds the sensor noise
and the bump layout. `randomize_scenario` puts a scenario into its world:
flat ground becomes the `rough` terrain (the slope keeps its own obstacles).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING

import numpy as np

from a1studio.params import Value, spec

if TYPE_CHECKING:
    from a1studio.scenarios import Scenario  # scenarios imports this module

# The base world's joint damping and friction are multiplied by one factor each.
DAMPING_KEYS = ("sim.joint_damping_nms_per_rad", "sim.abduction_damping_nms_per_rad")
FRICTION_KEYS = ("sim.joint_friction_nm",)


@dataclass(frozen=True)
class RandomizationRanges:
    """Draw ranges: uniform in [lo, hi]; the scales log-uniform; the latency a whole number of ticks."""

    payload_offset_x_m: tuple[float, float] = (-0.05, 0.05)  # trunk frame, added to the scenario's offset
    payload_offset_y_m: tuple[float, float] = (-0.03, 0.03)
    payload_offset_z_m: tuple[float, float] = (0.0, 0.03)
    trunk_mass_scale: tuple[float, float] = (0.9, 1.1)  # times the base world's scale: mass +-10 %
    foot_friction: tuple[float, float] = (0.4, 1.0)
    joint_damping_scale: tuple[float, float] = (0.5, 2.0)  # times the base world's damping (every joint)
    joint_friction_scale: tuple[float, float] = (0.5, 2.0)  # times the base world's friction loss
    latency_ticks: tuple[int, int] = (0, 3)  # inclusive
    bump_height_m: tuple[float, float] = (0.0, 0.02)  # the tallest bump of the rough terrain

    def __post_init__(self) -> None:
        for f in fields(self):
            lo, hi = getattr(self, f.name)
            if not lo <= hi:
                raise ValueError(f"randomisation range {f.name}: expected lo <= hi, got ({lo}, {hi})")
        for name in ("joint_damping_scale", "joint_friction_scale"):
            if getattr(self, name)[0] <= 0:
                raise ValueError(f"randomisation range {name}: scales must be positive")


RANGES = RandomizationRanges()


@dataclass(frozen=True)
class RandomWorld:
    """One drawn world: `sim.*` values replacing the base world's, and the payload offset [m, trunk frame]."""

    seed: int
    sim_values: dict[str, Value]
    payload_offset_m: tuple[float, float, float]

    def summary(self) -> dict:
        """The draw as JSON-ready values (the scenario's `random_world`)."""
        return {"seed": self.seed, "payload_offset_m": list(self.payload_offset_m), "sim": dict(self.sim_values)}


def _clamped(name: str, value: float) -> float:
    s = spec(name)
    return float(min(max(value, s.lo), s.hi))


def draw_world(seed: int, base: Mapping[str, Value], ranges: RandomizationRanges = RANGES) -> RandomWorld:
    """The random world of `seed` around the `sim.*` values in `base` (always in the same order)."""
    if seed < 0:
        raise ValueError(f"--randomize: expected a seed >= 0, got {seed}")
    rng = np.random.default_rng([int(seed), 0x5EED])
    uniform = lambda bounds: float(rng.uniform(*bounds))  # noqa: E731
    log_uniform = lambda bounds: math.exp(rng.uniform(math.log(bounds[0]), math.log(bounds[1])))  # noqa: E731
    offset = (
        uniform(ranges.payload_offset_x_m),
        uniform(ranges.payload_offset_y_m),
        uniform(ranges.payload_offset_z_m),
    )
    mass_scale = uniform(ranges.trunk_mass_scale) * float(base["sim.trunk_mass_scale"])
    foot_friction = uniform(ranges.foot_friction)
    damping_scale = log_uniform(ranges.joint_damping_scale)
    friction_scale = log_uniform(ranges.joint_friction_scale)
    latency = int(rng.integers(ranges.latency_ticks[0], ranges.latency_ticks[1] + 1))
    bump_height = uniform(ranges.bump_height_m)
    values: dict[str, Value] = {
        "sim.trunk_mass_scale": _clamped("sim.trunk_mass_scale", mass_scale),
        "sim.foot_friction": _clamped("sim.foot_friction", foot_friction),
        "sim.latency_ticks": float(latency),
        "sim.bump_height_m": _clamped("sim.bump_height_m", bump_height),
    }
    values |= {k: _clamped(k, float(base[k]) * damping_scale) for k in DAMPING_KEYS}
    values |= {k: _clamped(k, float(base[k]) * friction_scale) for k in FRICTION_KEYS}
    return RandomWorld(int(seed), values, offset)


def randomize_scenario(scenario: Scenario, base: Mapping[str, Value]) -> tuple[Scenario, RandomWorld]:
    """`scenario` (with `randomize` set) in its random world: the drawn values under its own `--set`
    overrides, the drawn payload offset added to its own, flat ground made rough, and the world's seed for
    the sensor noise and the bumps."""
    if scenario.randomize is None:
        raise ValueError("randomize_scenario: the scenario has no --randomize seed")
    world = draw_world(scenario.randomize, base)
    x, y, z = (float(a + b) for a, b in zip(scenario.payload_offset_m, world.payload_offset_m, strict=True))
    terrain = "rough" if scenario.terrain == "flat" else scenario.terrain
    return replace(
        scenario,
        randomize=None,
        overrides=world.sim_values | dict(scenario.overrides),
        payload_offset_m=(x, y, z),
        terrain=terrain,
        seed=world.seed,
    ), world
