"""The run header: everything a recording needs to be read, shown and re-simulated exactly.

Written as the MCAP metadata `a1studio.run` (and the `/run` message). Fields:

- `format` / `version`; `source`: "scenario", "session" or "bridge";
- `created` (wall clock, ISO 8601), `commit`, `command`;
- `dt_s` (the tick), `record_every` (ticks between recorded rows), `start_tick`;
- `robot_kind` ("sim" / "real"), `embedded` (the simulation runs in the process
  that recorded);
- `sim`: the simulated robot as it was built: terrain, seed, model path and
  the SHA-256 of its file (the file itself is attached as `model.xml`), and
  every world value (`a1studio.sim.world.WorldConfig`);
- `values_at_start`: every registry parameter the run started from, and
  `preset` (its name or file);
- `scenario` (source "scenario"): the scenario's fields;
- `inputs_before` (source "session"): the inputs the session took before the
  recording started (a recording started mid-session is still re-simulated
  from the session's start).
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from a1studio.params import Value

if TYPE_CHECKING:
    from a1studio.session import Session
    from a1studio.sim.mujoco_robot import SimConfig

FORMAT = "a1studio-recording"
VERSION = 1
MODEL_ATTACHMENT = "model.xml"


def model_file(model_path: str | None) -> Path:
    """The A1 description a run used (models/a1.xml when None)."""
    from a1studio.sim.model_loader import DEFAULT_MODEL

    return Path(model_path).resolve() if model_path else DEFAULT_MODEL


def sha256_of(path: Path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def sim_fields(config: SimConfig) -> dict:
    """The simulated robot's build: terrain, seed, model path and hash, world values."""
    path = model_file(config.model_path)
    return {
        "terrain": config.terrain,
        "seed": config.seed,
        "model_path": str(path),
        "model_sha256": sha256_of(path),
        "default_model": config.model_path is None,
        "world": dataclasses.asdict(config.world),
    }


def run_header(
    source: str,
    dt_s: float,
    robot_kind: str,
    values: dict[str, Value],
    *,
    sim: SimConfig | None,
    embedded: bool,
    record_every: int,
    preset: str | None = None,
    start_tick: int = 0,
    **extra: Any,
) -> dict:
    """The header of a recording (see module docstring); `extra` adds source-specific fields."""
    from a1studio.provenance import command_line, source_commit

    return {
        "format": FORMAT,
        "version": VERSION,
        "source": source,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "commit": source_commit(),
        "command": command_line(),
        "dt_s": float(dt_s),
        "record_every": int(record_every),
        "start_tick": int(start_tick),
        "robot_kind": robot_kind,
        "embedded": bool(embedded),
        "sim": sim_fields(sim) if sim is not None else None,
        "values_at_start": dict(values),
        "preset": preset,
    } | extra


def model_attachments(sim: SimConfig | None) -> tuple[tuple[str, str, bytes], ...]:
    """The model file itself, attached to the recording (none without a simulation)."""
    if sim is None:
        return ()
    return ((MODEL_ATTACHMENT, "application/xml", model_file(sim.model_path).read_bytes()),)


def session_header(
    session: Session, record_every: int, inputs_before: list[dict], start_tick: int, sim: SimConfig | None, extra: dict
) -> dict:
    """The header of a studio session's recording (source "session")."""
    return run_header(
        "session",
        session.dt_s,
        session.robot.kind,
        session.values_at_start,
        sim=sim,
        embedded=sim is not None,
        record_every=record_every,
        start_tick=start_tick,
        inputs_before=inputs_before,
        facts="model" if session.facts_given else "default",
        **extra,
    )
