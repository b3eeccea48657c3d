"""BENCHMARKS.md from one `a1studio bench` run: every figure with what it measures and its goal.

`a1studio bench --markdown` writes `BENCHMARKS.md` and, beside it, the raw
figures as `BENCHMARKS.json`; both name the commit and the command, the
machine (cores, load average) and the library versions.
"""

from __future__ import annotations

import json
import os
import platform
from dataclasses import dataclass
from datetime import date
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from a1studio.provenance import provenance_line, source_commit


@dataclass(frozen=True)
class Figure:
    """One benchmark figure: its section, what it measures, its unit, how to print it, and its goal."""

    section: str
    what: str
    unit: str
    digits: int = 1
    goal: str = "—"


FIGURES: dict[str, Figure] = {
    "qp_solve_us_p50": Figure(
        "controller",
        "one OSQP update + solve of the 12-force balance QP, replayed on the walk's recorded inputs, p50",
        "µs",
    ),
    "qp_solve_us_p99": Figure("controller", "the same, p99", "µs"),
    "baseline_tick_us_p50": Figure(
        "controller", "baseline tick (estimator → gait → trajectory → QP → joint targets), p50", "µs", goal="≤ 100 µs"
    ),
    "baseline_tick_us_p99": Figure("controller", "baseline tick, p99", "µs"),
    "adaptive_tick_us_p50": Figure(
        "controller", "adaptive tick (the same plus the reference QP and the L1 update), p50", "µs", goal="≤ 150 µs"
    ),
    "adaptive_tick_us_p99": Figure("controller", "adaptive tick, p99", "µs", goal="≤ 400 µs"),
    "adaptive_tick_over_two_qp": Figure("controller", "adaptive tick p50 / (2 × QP solve p50)", "", 2, "≤ 3"),
    "closed_loop_rtf": Figure(
        "controller",
        "headless MuJoCo (1 kHz) + baseline controller, walking with 6 kg: real-time factor",
        "×",
        goal="≥ 4",
    ),
    "closed_loop_rtf_adaptive": Figure("controller", "the same with the adaptive controller", "×"),
    "record_overhead_frac": Figure(
        "record",
        "adaptive walk with 6 kg, recorded at the full control rate: median "
        "tick (controller + exchange + capture) with the recorder / without − 1",
        "",
        3,
        "≤ 0.10",
    ),
    "record_overhead_frac_200hz": Figure(
        "record", "the same recorded at the studio's default rate (every 5th tick, 200 Hz)", "", 3
    ),
    "record_tick_us_p50": Figure("record", "the median tick with the recorder", "µs"),
    "record_capture_us_p50": Figure(
        "record",
        "the loop thread's part of it: copying the tick into the shared ring (tick − controller − exchange), median",
        "µs",
    ),
    "record_run_overhead_frac": Figure(
        "record",
        "wall time of the whole run at 1 kHz including the final flush "
        "with / without − 1: the writer, in its own process at a lower priority, "
        "catches up after the loop",
        "",
        3,
    ),
    "record_writer_cpu_us_per_tick": Figure(
        "record", "the writer process's CPU time per recorded tick (encode + MCAP write, 12 tick channels)", "µs"
    ),
    "record_bytes_per_tick": Figure("record", "file size per recorded tick (JSON, zstd chunks)", "B", 0),
    "scene_update_ms_p50": Figure(
        "studio",
        "one pose update of the whole robot (kinematics, every body, overlays, one flushed message window), p50",
        "ms",
        2,
        "≤ 1 ms",
    ),
    "scene_update_with_camera_ms_p50": Figure(
        "studio", "the same plus moving the client's following camera, p50", "ms", 2
    ),
    "studio_rtf": Figure(
        "studio",
        "real-time factor of the unpaced control loop while the scene, plots and status stream to one client",
        "×",
        goal="≥ 2",
    ),
    "zenoh_rtt_us_p50": Figure("zenoh", "200-byte ping-pong between two processes, p50", "µs", 0),
    "zenoh_rtt_us_p99": Figure("zenoh", "the same, p99", "µs", 0),
    "zenoh_rtt_tls_us_p50": Figure(
        "zenoh", "the same ping-pong over the secure link (mutual TLS, the bridge's access control), p50", "µs", 0
    ),
    "zenoh_rtt_tls_us_p99": Figure("zenoh", "the same over the secure link, p99", "µs", 0),
    "zenoh_loop_cmd_age_ms_p99": Figure(
        "zenoh",
        "500 Hz closed loop against `a1studio bridge --sim`: publish a "
        "command → receive the state acknowledging it, p99",
        "ms",
        2,
    ),
    "tune_trial_s": Figure(
        "tune",
        "one full trial of the trot-loaded battery (10 runs of 3.5 s, adaptive, random "
        "realistic worlds), scored, on one core: wall time",
        "s",
    ),
    "tune_trial_cpu_s": Figure("tune", "the same trial's CPU time (what it costs on a core of its own)", "s"),
    "tune_trials_per_min_per_core": Figure(
        "tune", "full trials of trot-loaded per minute per core (pruned trials cost less)", "", 2
    ),
}
SECTION_TITLES = {
    "controller": "Controller (walking with an unknown 6 kg load)",
    "record": "Recorder (a1studio.record: MCAP at 1 kHz)",
    "studio": "Studio (one headless websocket client connected)",
    "zenoh": "Zenoh link (two processes on 127.0.0.1, peer mode, multicast scouting off)",
    "tune": "Tuning (a1studio tune's trials on the trot-loaded battery)",
}
LIBRARIES = ("numpy", "numba", "osqp", "mujoco", "viser", "eclipse-zenoh", "optuna")


def environment() -> dict[str, object]:
    """The machine and library versions the figures come from."""
    versions = {}
    for name in LIBRARIES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return {
        "date": date.today().isoformat(),
        "commit": source_commit(),
        "python": platform.python_version(),
        "cores": os.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "libraries": versions,
    }


def markdown(figures: dict[str, float], command: str, env: dict[str, object]) -> str:
    """BENCHMARKS.md for `figures` from one run of `command`."""
    libraries = env["libraries"]
    assert isinstance(libraries, dict)
    lines = [
        "# Benchmarks",
        "",
        f"{provenance_line(command)} The raw figures are in [BENCHMARKS.json](BENCHMARKS.json).",
        "",
        f"Machine: {env['cores']} cores (shared; 1-minute load average {env['load_average_1min']} at the end "
        f"of the run), Python {env['python']}, {env['date']}; "
        + ", ".join(f"{k} {v}" for k, v in libraries.items())
        + ". Medians and high percentiles of many "
        "samples; ratios are taken within the same run. Unit tests never assert speed.",
        "",
    ]
    for section, title in SECTION_TITLES.items():
        keys = [k for k, f in FIGURES.items() if f.section == section and k in figures]
        if not keys:
            continue
        lines += [f"## {title}", "", "| figure | what | value | goal |", "|---|---|---|---|"]
        for key in keys:
            f = FIGURES[key]
            lines.append(f"| `{key}` | {f.what} | {figures[key]:.{f.digits}f} {f.unit} | {f.goal} |")
        lines.append("")
    unknown = sorted(set(figures) - set(FIGURES))
    if unknown:
        lines += ["## Other figures", "", *[f"- `{k}`: {figures[k]}" for k in unknown], ""]
    return "\n".join(lines)


def write(directory: Path, figures: dict[str, float], command: str) -> Path:
    """Write BENCHMARKS.md and BENCHMARKS.json into `directory`; returns the markdown's path."""
    env = environment()
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "BENCHMARKS.json").write_text(
        json.dumps({"command": command, **env, "figures": figures}, indent=2) + "\n"
    )
    path = directory / "BENCHMARKS.md"
    path.write_text(markdown(figures, command, env))
    return path
