"""`a1studio resim`: re-run a recorded simulated run headless, unchanged or with changed parameters.

The run is built again from the header (`header`): the same A1 description
(the file if its SHA-256 matches, else the copy attached to the recording),
world, terrain, seed and starting values, and its timed inputs are taken at
the same ticks through the same path:

- a scenario recording re-runs `scenarios.run_scenario` on the recorded
  scenario (its payload, pushes and adaptive switch are part of it);
- a studio-session recording builds a `Session` on a new embedded
  simulation and replays the recorded inputs (`/inputs`) tick by tick
  (`Session.replay`), from the session's start.

Unchanged, the trunk's trajectory is reproduced exactly (same MuJoCo, same
code — the JSON gives the recorded and the current `commit` —, same
numbers: `max_deviation_m` is the largest distance between the recorded and
the re-simulated trunk positions over the ticks both have). `--set KEY=VALUE`
changes a parameter from the start (and drops the recorded changes of that
key); `--controller` starts with baseline or adaptive (and drops the recorded
switches). The re-run is recorded to `out` for an A/B comparison.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from a1studio.params import Value
from a1studio.record.export import resimulable
from a1studio.record.header import MODEL_ATTACHMENT, model_file, sha256_of
from a1studio.record.reader import Recording, read_recording
from a1studio.record.recorder import RecordConfig


@dataclass(frozen=True)
class ResimRequest:
    """What to change in the re-run: parameter values from the start, the controller, where to record."""

    out: Path
    overrides: dict[str, Value] = field(default_factory=dict)
    controller: str | None = None  # "baseline" / "adaptive"; None: as recorded


def default_out(path: Path, changed: bool) -> Path:
    """`NAME.resim.mcap` (or `NAME.resim-changed.mcap` for a changed run) beside the recording."""
    return path.with_name(f"{path.stem}.{'resim-changed' if changed else 'resim'}.mcap")


def recorded_model(recording: Recording, workdir: Path) -> tuple[str | None, bool]:
    """The model path to re-run with (None: models/a1.xml) and whether it is the very file recorded (its hash
    matches, or the attached copy stands in)."""
    sim = recording.header["sim"]
    expected = sim["model_sha256"]
    candidate = None if sim.get("default_model") else sim["model_path"]
    path = model_file(candidate)
    if path.is_file() and sha256_of(path) == expected:
        return candidate, True
    attached = recording.attachments.get(MODEL_ATTACHMENT)
    if attached is None:
        return candidate, False
    copy = workdir / Path(sim["model_path"]).name
    copy.write_bytes(attached)
    return str(copy), True


def trunk_positions(recording: Recording) -> dict[int, np.ndarray]:
    """{log time [ns]: trunk position [m]} of `/trunk/pose`."""
    table = recording.table("/trunk/pose")
    xyz = np.column_stack([table["true_pos_x_m"], table["true_pos_y_m"], table["true_pos_z_m"]])
    return {int(t): p for t, p in zip(np.round(table.log_time_s * 1e9).astype(np.int64), xyz, strict=True)}


def deviation(recorded: Recording, rerun: Recording) -> tuple[float, int]:
    """(largest distance between the two trunk trajectories [m], ticks compared) over their common times."""
    a, b = trunk_positions(recorded), trunk_positions(rerun)
    common = sorted(a.keys() & b.keys())
    if not common:
        return float("nan"), 0
    distances = [float(np.linalg.norm(a[t] - b[t])) for t in common]
    return max(distances), len(common)


def resim(path: Path, request: ResimRequest) -> dict:
    """Re-run the recording at `path` (see module docstring); returns the JSON result. Raises RecordingError for
    an unreadable file, ValueError for one that cannot be re-simulated."""
    recording = read_recording(path, ["/trunk/pose", "/inputs"])
    ok, why = resimulable(recording)
    if not ok:
        raise ValueError(f"{path}: cannot re-simulate {why}")
    header = recording.header
    record = RecordConfig(request.out, every_ticks=int(header["record_every"]))
    with tempfile.TemporaryDirectory(prefix="a1studio-resim-") as workdir:
        model_path, same_model = recorded_model(recording, Path(workdir))
        if header["source"] == "scenario":
            run = _resim_scenario(header, model_path, request, record)
        else:
            from a1studio.record.session_resim import resim_session

            run = resim_session(recording, model_path, request, record)
    rerun = read_recording(request.out, ["/trunk/pose"])
    max_deviation, compared = deviation(recording, rerun)
    return {
        "max_deviation_m": max_deviation,
        "out": str(request.out),
        "ticks_compared": compared,
        "source": header["source"],
        "same_model": same_model,
        "overrides": dict(request.overrides),
        "controller": request.controller,
        "recorded_commit": header.get("commit"),
        "commit": rerun.header.get("commit"),
        "run": run,
    }


def _resim_scenario(header: dict, model_path: str | None, request: ResimRequest, record: RecordConfig) -> dict:
    """The recorded scenario again, with the very values it started from (so a preset or world file edited since
    changes nothing), then the request's changes."""
    from a1studio.scenarios import Scenario, run_scenario

    scenario = Scenario.from_dict(header["scenario"])
    started = {k: v for k, v in header["values_at_start"].items() if k != "l1.adaptive"}  # set by the controller
    scenario = replace(scenario, model_path=model_path, overrides=started | request.overrides)
    if request.controller is not None:
        scenario = replace(scenario, controller=request.controller, adaptive_at_s=None)
    result = run_scenario(scenario, record=record)
    return {
        k: result[k]
        for k in ("fell", "simulated_s", "z_err_rms_m", "z_err_max_m", "pitch_err_max_deg", "forward_m")
        if k in result
    }
