"""Batteries: named, declarative sets of weighted scenarios that a study scores a setting on.

A battery is a TOML file in presets/batteries/ (shipped in the package as
`a1studio.presets/batteries`), or any path to one:

    [meta]
    description = "..."

    [battery]
    preset = "iros2021"        # the starting setting; tuned values go on top of it
    controller = "adaptive"    # every scenario's, unless it names its own
    world = "realistic"        # the random worlds are drawn around it (presets/worlds/)
    seeds = [0, 1]             # every scenario runs in each of these random worlds (fixed: reproducible)
    heldout_seeds = [100, 101] # worlds the study never sees, for the report
    max_tilt_deg = 10.0        # constraint: roll and pitch below this in every run
    duration_s = 4.0           # every scenario's, unless it names its own

    [cost]                     # optional: a1studio.tune.cost.CostScales
    height_m = 0.02

    [[scenario]]               # the battery (at least one)
    name = "trot 0.3 m/s 6 kg"
    weight = 1.0
    seeds = [3]                # this scenario's own worlds (default: the battery's)
    gait = "trot"
    vx_mps = 0.3
    payload_kg = 6.0
    push = [{ force_n = [0.0, 60.0, 0.0], start_s = 2.0, duration_s = 0.1 }]
    set = { "gait.trot_period_s" = 0.34 }   # parameters of this scenario only

    [[heldout]]                # scenarios the study never sees, for the report (optional)
    ...

A scenario's keys are `Scenario` fields (gait, vx_mps, vy_mps, wz_radps,
height_m, duration_s, payload_kg, payload_offset_m, payload_at_s, terrain,
controller) plus name, weight, seeds, push and set. The held-out set is every
battery and held-out scenario in every held-out world: none of those runs is
evaluated during the study.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from a1studio.params import PRESETS_DIR, ParamError, Value, load_preset, spec, validate
from a1studio.resources import named_toml, toml_names
from a1studio.scenarios import SETTLE_S, Scenario
from a1studio.sim.model_loader import TERRAINS
from a1studio.sim.world import load_world
from a1studio.sim_extras import Push
from a1studio.tune.cost import CostScales

BATTERIES_DIR = PRESETS_DIR / "batteries"
SCENARIO_KEYS = (
    "gait",
    "vx_mps",
    "vy_mps",
    "wz_radps",
    "height_m",
    "duration_s",
    "payload_kg",
    "payload_offset_m",
    "payload_at_s",
    "terrain",
    "controller",
)
PUSH_KEYS = {f.name for f in fields(Push)}
GAITS = spec("command.gait").choices
BATTERY_KEYS = ("preset", "controller", "world", "seeds", "heldout_seeds", "max_tilt_deg", "duration_s")


class BatteryError(ValueError):
    """A battery that cannot be used: unknown, unreadable, malformed or empty (the message names it)."""


@dataclass(frozen=True)
class BatteryScenario:
    """One weighted scenario of a battery; the world, seed and tuned values are set per run."""

    name: str
    scenario: Scenario
    weight: float = 1.0
    seeds: tuple[int, ...] = ()  # its own random worlds (none: the battery's)


@dataclass(frozen=True)
class BatteryRun:
    """One scenario in one random world: what a worker runs."""

    name: str
    scenario: Scenario  # with its world, `randomize` seed and the preset
    weight: float
    seed: int

    def with_values(self, values: dict[str, Value]) -> Scenario:
        """The run's scenario with `values` (tuned parameters) under its own `set` overrides."""
        return replace(self.scenario, overrides=dict(values) | self.scenario.overrides)


@dataclass(frozen=True)
class Battery:
    """A named battery (see the module docstring)."""

    name: str
    description: str
    preset: str
    world: str
    seeds: tuple[int, ...]
    heldout_seeds: tuple[int, ...]
    max_tilt_deg: float
    scenarios: tuple[BatteryScenario, ...]
    heldout: tuple[BatteryScenario, ...] = ()
    cost: CostScales = field(default_factory=CostScales)

    def runs(self) -> list[BatteryRun]:
        """The study's runs, scenario by scenario in file order, each in its seeds (the pruning steps follow
        this order)."""
        return [self._run(s, seed) for s in self.scenarios for seed in s.seeds or self.seeds]

    def runs_of_first(self, scenarios: int) -> int:
        """How many runs the first `scenarios` scenarios make."""
        return sum(len(s.seeds or self.seeds) for s in self.scenarios[:scenarios])

    def heldout_runs(self) -> list[BatteryRun]:
        """Every battery and held-out scenario in every held-out world."""
        return [self._run(s, seed) for s in self.scenarios + self.heldout for seed in self.heldout_seeds]

    def _run(self, s: BatteryScenario, seed: int) -> BatteryRun:
        return BatteryRun(
            s.name, replace(s.scenario, preset=self.preset, world=self.world, randomize=seed), s.weight, seed
        )


def battery_names() -> tuple[str, ...]:
    """The batteries in presets/batteries/, by name."""
    return toml_names(BATTERIES_DIR)


def resolve_battery(name_or_path: str) -> Path:
    """A battery name (presets/batteries/NAME.toml) or a path to a TOML file."""
    candidate = named_toml(name_or_path, BATTERIES_DIR)
    if candidate is None:
        raise BatteryError(
            f"battery {name_or_path!r} not found (known batteries: {', '.join(battery_names())}, "
            "or a path to a .toml file)"
        )
    return candidate


def load_battery(name_or_path: str) -> Battery:
    """Read and check a battery; raises BatteryError naming the file and the problem."""
    path = resolve_battery(name_or_path)
    source = f"battery {path.name}"
    try:
        document = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise BatteryError(f"{source}: not valid TOML ({err})") from None
    try:
        return _battery(path.stem, document, source)
    except (ParamError, ValueError, TypeError) as err:
        message = str(err)
        raise BatteryError(message if message.startswith(source) else f"{source}: {message}") from None


def _battery(name: str, document: dict, source: str) -> Battery:
    stray = sorted(set(document) - {"meta", "battery", "cost", "scenario", "heldout"})
    if stray:
        raise BatteryError(f"{source}: unknown table(s) {', '.join(stray)}")
    head = _table(document.get("battery", {}), "[battery]", BATTERY_KEYS)
    preset = str(head.get("preset", "iros2021"))
    load_preset(preset)  # raises ParamError naming the preset
    world = str(head.get("world", "realistic"))
    load_world(world)
    controller = str(head.get("controller", "adaptive"))
    defaults = Scenario(controller=controller, duration_s=float(head.get("duration_s", 4.0)))
    seeds = _seeds(head.get("seeds", [0]), "[battery] seeds")
    heldout_seeds = _seeds(head.get("heldout_seeds", []), "[battery] heldout_seeds")
    scenarios = tuple(
        _scenario(t, defaults, f"[[scenario]] {i + 1}") for i, t in enumerate(document.get("scenario", []))
    )
    if not scenarios:
        raise BatteryError(f"{source}: the battery is empty (no [[scenario]])")
    if not seeds:
        raise BatteryError(f"{source}: the battery is empty (no seeds)")
    seen = set(seeds).union(*(s.seeds for s in scenarios)) & set(heldout_seeds)
    if seen:
        raise BatteryError(f"{source}: heldout_seeds must not repeat seeds the study runs ({sorted(seen)})")
    heldout = tuple(_scenario(t, defaults, f"[[heldout]] {i + 1}") for i, t in enumerate(document.get("heldout", [])))
    names = [s.name for s in scenarios + heldout]
    if len(set(names)) != len(names):
        raise BatteryError(f"{source}: scenario names must be unique")
    meta = document.get("meta", {})
    return Battery(
        name,
        str(meta.get("description", "")) if isinstance(meta, dict) else "",
        preset,
        world,
        seeds,
        heldout_seeds,
        float(head.get("max_tilt_deg", 10.0)),
        scenarios,
        heldout,
        CostScales.from_table(_table(document.get("cost", {}), "[cost]", tuple(f.name for f in fields(CostScales)))),
    )


def _table(value: object, where: str, allowed: tuple[str, ...]) -> dict:
    if not isinstance(value, dict):
        raise BatteryError(f"{where} must be a table")
    stray = sorted(set(value) - set(allowed))
    if stray:
        raise BatteryError(f"{where}: unknown key(s) {', '.join(stray)} (known: {', '.join(allowed)})")
    return value


def _seeds(value: object, key: str) -> tuple[int, ...]:
    if not isinstance(value, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value):
        raise BatteryError(f"{key}: expected a list of whole numbers >= 0, got {value!r}")
    return tuple(value)


def _scenario(table: object, defaults: Scenario, where: str) -> BatteryScenario:
    table = _table(table, where, ("name", "weight", "seeds", "push", "set", *SCENARIO_KEYS))
    if not isinstance(table.get("name"), str) or not table["name"]:
        raise BatteryError(f"{where}: needs a name")
    where = f"scenario {table['name']!r}"
    weight = table.get("weight", 1.0)
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight > 0:
        raise BatteryError(f"{where}: weight must be a number > 0, got {weight!r}")
    given = {k: table[k] for k in SCENARIO_KEYS if k in table}
    if "payload_offset_m" in given:
        given["payload_offset_m"] = tuple(float(x) for x in given["payload_offset_m"])
    pushes = []
    for push in table.get("push", []):
        push = _table(push, f"{where}: push", tuple(sorted(PUSH_KEYS)))
        force = push.get("force_n")
        if not isinstance(force, list) or len(force) != 3:
            raise BatteryError(f"{where}: push force_n must be [fx, fy, fz] in N, got {force!r}")
        pushes.append(Push(**{**push, "force_n": tuple(float(x) for x in force)}))
    overrides = validate(_table(table.get("set", {}), f"{where}: set", tuple(table.get("set", {}))))
    try:
        scenario = replace(defaults, **given, pushes=pushes, overrides=overrides)
        scenario.validate()
    except (TypeError, ValueError) as err:
        raise BatteryError(f"{where}: {err}") from None
    if scenario.duration_s <= SETTLE_S:
        raise BatteryError(f"{where}: duration_s must be longer than the {SETTLE_S:g} s the metrics wait for")
    if scenario.gait not in GAITS:
        raise BatteryError(f"{where}: gait must be one of {', '.join(GAITS)}, got {scenario.gait!r}")
    if scenario.terrain not in TERRAINS:
        raise BatteryError(f"{where}: terrain must be one of {', '.join(TERRAINS)}, got {scenario.terrain!r}")
    return BatteryScenario(table["name"], scenario, float(weight), _seeds(table.get("seeds", []), f"{where}: seeds"))
