"""Re-running a recorded studio session: a new embedded simulation, a `Session` on it, the inputs replayed.

The simulation is built from the header's `sim` (terrain, seed, model, every
world value) and the session from `values_at_start`, as the studio built
them; `Session.replay` then takes every recorded input at its tick, from
tick 0 to the last recorded tick. Changes asked for (`--set`, `--controller`)
go into the starting values, and the recorded changes of those parameters
are dropped (the operator's other inputs stay).
"""

from __future__ import annotations

from a1studio.params import ParamStore, Value
from a1studio.record.reader import Recording
from a1studio.record.recorder import RecordConfig
from a1studio.record.resim import ResimRequest


def changed_values(request: ResimRequest) -> dict[str, Value]:
    """The starting values the request changes (the controller is `l1.adaptive`)."""
    values = dict(request.overrides)
    if request.controller is not None:
        values["l1.adaptive"] = request.controller == "adaptive"
    return values


def without(inputs: list[dict], names: set[str]) -> list[dict]:
    """The inputs with the recorded changes of `names` taken out (a change left empty goes)."""
    kept = []
    for entry in inputs:
        if entry["kind"] == "params" and names & entry["data"]["values"].keys():
            values = {k: v for k, v in entry["data"]["values"].items() if k not in names}
            if not values:
                continue
            sources = {k: v for k, v in entry["data"].get("sources", {}).items() if k in values}
            entry = entry | {"data": {"values": values, "sources": sources}}
        kept.append(entry)
    return kept


def last_tick(recording: Recording) -> int:
    """The last tick the recording holds a row of."""
    stats = recording.channels.get("/trunk/pose")
    if stats is None or stats.last_ns is None:
        raise ValueError(f"{recording.path}: no /trunk/pose messages to re-simulate against")
    return int(round(stats.last_ns / (recording.dt_s * 1e9)))


def resim_session(recording: Recording, model_path: str | None, request: ResimRequest, record: RecordConfig) -> dict:
    """Re-run the session (see module docstring); returns what it ran."""
    from dataclasses import replace

    from a1studio.session import Session, SessionConfig
    from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
    from a1studio.sim.world import WorldConfig

    header = recording.header
    sim = header["sim"]
    changes = changed_values(request)
    recorded_world = WorldConfig.from_values({f"sim.{k}": v for k, v in sim["world"].items()})  # ParamError if bad
    config = SimConfig(terrain=sim["terrain"], seed=int(sim["seed"]), model_path=model_path, world=recorded_world)
    robot = MujocoRobot(config)
    values = dict(header["values_at_start"]) | changes
    if any(k.startswith("sim.") for k in changes):  # the world changed from the start
        robot = MujocoRobot(replace(config, world=WorldConfig.from_values(values)))
    session = Session(
        robot, ParamStore(values), SessionConfig(paced=False), robot.facts if header.get("facts") == "model" else None
    )
    ticks = last_tick(recording)
    inputs = without(recording.inputs(), set(changes))
    session.start_recording(record, preset=header.get("preset"), resim_of=str(recording.path))
    try:
        session.replay(inputs, ticks)
    finally:
        summary = session.stop_recording()
        robot.close()
    return {"ticks": ticks, "inputs": len(inputs), "record": summary}
