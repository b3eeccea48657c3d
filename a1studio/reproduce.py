"""`a1studio reproduce`: the paper's comparisons in simulation, baseline vs adaptive.

Runs each case with both controllers (in parallel worker processes), then
writes DIR/report.md (case, the paper's figure, ours), DIR/results.csv and
PNG plots like the paper's figures (z and pitch error over time; theta_hat).
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from a1studio.params import DEFAULT_WORLD
from a1studio.progress import show_progress
from a1studio.provenance import command_line, provenance_line
from a1studio.scenarios import Scenario, Trace, run_scenario
from a1studio.sim.options import add_sim_flags, chosen_world, model_is_an_a1
from a1studio.sim_extras import Push

STAND_LOADS_KG = (0.0, 3.0, 6.0, 9.0, 11.0, 12.0, 14.0)
WALK_LOADS_KG = (0.0, 3.0, 6.0)
DIRECTIONS = {  # name: (vx, vy, wz)
    "forward": (0.1, 0.0, 0.0),
    "backward": (-0.1, 0.0, 0.0),
    "left": (0.0, 0.08, 0.0),
    "right": (0.0, -0.08, 0.0),
    "turning": (0.0, 0.0, 0.3),
}


@dataclass(frozen=True)
class Case:
    """One comparison: its name, group (stand, walk, slope, directions), what the paper reports, and the scenario."""

    name: str
    group: str
    paper: str  # what the paper reports for this case
    scenario: Scenario = field(compare=False)


def cases(quick: bool) -> list[Case]:
    """Every comparison of the paper (`quick`: shorter runs)."""
    stand_s, walk_s, slope_s, direction_s = (3.0, 6.0, 8.0, 4.0) if quick else (6.0, 20.0, 16.0, 10.0)
    out: list[Case] = []
    for load in STAND_LOADS_KG:
        paper = {
            6.0: "hardware: baseline ~20 cm z error; adaptive ~2 cm",
            11.0: "hardware: adaptive < 5 cm z error",
        }.get(load, "")
        out.append(Case(f"stand {load:g} kg", "stand", paper, Scenario(payload_kg=load, duration_s=stand_s)))
    for load in WALK_LOADS_KG:
        paper = {
            6.0: "sim: baseline ~30 deg pitch, ~9 cm z; adaptive < 8 deg, < 3 cm",
            3.0: "hardware: baseline falls within 2 s",
        }.get(load, "")
        out.append(
            Case(
                f"walk forward {load:g} kg",
                "walk",
                paper,
                Scenario(gait="walk", vx_mps=0.1, payload_kg=load, duration_s=walk_s),
            )
        )
    out.append(
        Case(
            "slope 6 kg + varying vertical force",
            "slope",
            "sim: adaptive climbs the uneven slope with 6 kg, pushed by a time-varying vertical force",
            Scenario(
                gait="walk",
                vx_mps=0.15,
                payload_kg=6.0,
                terrain="slope",
                duration_s=slope_s,
                pushes=[Push((0.0, 0.0, -30.0), 2.0, slope_s, wave_hz=0.5)],
            ),
        )
    )
    for name, (vx, vy, wz) in DIRECTIONS.items():
        out.append(
            Case(
                f"all directions: {name} 6 kg",
                "directions",
                "hardware: adaptive walks in all directions with 6 kg",
                Scenario(gait="walk", vx_mps=vx, vy_mps=vy, wz_radps=wz, payload_kg=6.0, duration_s=direction_s),
            )
        )
    return out


def _run(case: Case, controller: str, model_path: str | None, world: str) -> tuple[str, str, dict, np.ndarray]:
    scenario = Scenario(
        **{**case.scenario.__dict__, "controller": controller, "model_path": model_path, "world": world}
    )
    trace = Trace(every=10)
    result = run_scenario(scenario, trace=trace)
    return case.name, controller, result, trace.array()


CSV_COLUMNS = (
    "case",
    "controller",
    "fell",
    "simulated_s",
    "z_err_max_m",
    "z_err_final_m",
    "z_err_rms_m",
    "pitch_err_max_deg",
    "roll_err_max_deg",
    "yaw_err_max_deg",
    "vx_err_rms_mps",
    "vy_err_rms_mps",
    "wz_err_rms_radps",
    "forward_m",
    "lateral_m",
    "yaw_change_deg",
    "torque_saturation_frac",
)


def _fmt(result: dict, group: str) -> str:
    if result["fell"] and result["z_err_max_m"] is None:
        return f"fell at {result['simulated_s']:.1f} s"
    text = (
        f"z max {100 * result['z_err_max_m']:.1f} cm, final {100 * result['z_err_final_m']:.1f} cm; "
        f"pitch max {result['pitch_err_max_deg']:.1f} deg, roll max {result['roll_err_max_deg']:.1f} deg"
    )
    if group != "stand":
        text += (
            f"; moved {result['forward_m']:+.2f} m fwd, {result['lateral_m']:+.2f} m left, "
            f"{result['yaw_change_deg']:+.0f} deg; speed error {100 * result['vx_err_rms_mps']:.1f}, "
            f"{100 * result['vy_err_rms_mps']:.1f} cm/s"
        )
    if result["fell"]:
        text = f"fell at {result['simulated_s']:.1f} s (before: {text})"
    return text


def _csv_value(value: object) -> object:
    return "nan" if value is None else value  # not measured (a fall before the settle time)


def write_report(
    out_dir: Path,
    all_cases: list[Case],
    results: dict,
    command: str,
    provenance: str | None = None,
    model_path: str | None = None,
    world: str = DEFAULT_WORLD,
) -> None:
    """Write `results.csv` (NaN where a fallen run measured nothing) and `report.md`, which names
    the commit and the command it came from (`provenance`, taken now unless given), the robot model
    and the simulated world."""
    with open(out_dir / "results.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for case in all_cases:
            for controller in ("baseline", "adaptive"):
                r = results[(case.name, controller)]
                writer.writerow([case.name, controller] + [_csv_value(r[c]) for c in CSV_COLUMNS[2:]])
    lines = [
        "# Reproduction of the paper's comparisons (simulation)",
        "",
        f"{provenance or provenance_line(command)} Robot model: {model_path or 'models/a1.xml'}; simulated "
        f"world: `{world}` (presets/worlds/). Errors are measured from MuJoCo's true "
        "trunk pose against the desired trajectory over t >= 1 s (height above the terrain; roll and pitch "
        "desired level; speed errors are RMS of the gait-cycle mean velocity against the command). Load on "
        "the back from t = 0, unknown to both controllers; the paper's gains (`presets/iros2021.toml`). A run "
        "that fell before t = 1 s measured nothing (NaN in `results.csv`).",
        "",
        "| case | paper | baseline | adaptive |",
        "|---|---|---|---|",
    ]
    for case in all_cases:
        lines.append(
            f"| {case.name} | {case.paper} | {_fmt(results[(case.name, 'baseline')], case.group)} | "
            f"{_fmt(results[(case.name, 'adaptive')], case.group)} |"
        )
    lines += ["", "Plots:", ""]
    for png in sorted(p.name for p in out_dir.glob("*.png")):
        lines.append(f"![{png}]({png})")
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")


def write_plots(out_dir: Path, traces: dict) -> None:
    """PNG plots like the paper's figures: z and pitch error over time, theta_hat of the adaptive run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for case_name, stem in (
        ("walk forward 6 kg", "walk_6kg"),
        ("stand 11 kg", "stand_11kg"),
        ("slope 6 kg + varying vertical force", "slope_6kg"),
    ):
        if (case_name, "baseline") not in traces:
            continue
        fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        for controller, colour in (("baseline", "tab:red"), ("adaptive", "tab:blue")):
            data = traces[(case_name, controller)]
            if len(data) == 0:
                continue
            t = data[:, 0]
            axes[0].plot(t, 100 * data[:, 1], colour, label=controller)
            axes[1].plot(t, data[:, 2], colour, label=controller)
            if controller == "adaptive":
                for column, label in ((5, "theta_z"), (6, "theta_roll"), (7, "theta_pitch")):
                    axes[2].plot(t, data[:, column], label=label)
        axes[0].set_ylabel("z error [cm]")
        axes[1].set_ylabel("pitch [deg]")
        axes[2].set_ylabel("theta_hat (adaptive)")
        axes[2].set_xlabel("time [s]")
        for ax in axes:
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        fig.suptitle(case_name)
        fig.tight_layout()
        fig.savefig(out_dir / f"{stem}.png", dpi=90)
        plt.close(fig)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio reproduce` to the command line."""
    p = subparsers.add_parser("reproduce", help="run the paper's comparisons and write a report")
    p.add_argument("--out", default="out/reproduction", help="output directory")
    p.add_argument("--quick", action="store_true", help="shorter runs")
    p.add_argument("--workers", type=int, default=max(1, min(2, os.cpu_count() or 1)))
    add_sim_flags(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run every comparison with both controllers in worker processes and write the report."""
    if args.workers < 1:
        sys.stderr.write("a1studio reproduce: --workers must be at least 1\n")
        return 2
    if not model_is_an_a1("reproduce", args.model):
        return 2
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    all_cases = cases(args.quick)
    provenance = provenance_line(command_line())  # the code as it was when the run started
    jobs = [(case, controller) for case in all_cases for controller in ("baseline", "adaptive")]
    results, traces = {}, {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(_run, case, controller, args.model, chosen_world(args)) for case, controller in jobs]
        for done, future in enumerate(as_completed(futures), 1):
            name, controller, result, trace = future.result()
            results[(name, controller)], traces[(name, controller)] = result, trace
            show_progress(done / len(jobs), f"{done}/{len(jobs)} {name} ({controller})")
    sys.stderr.write("\n")
    write_plots(out_dir, traces)
    write_report(out_dir, all_cases, results, command_line(), provenance, args.model, chosen_world(args))
    print(out_dir / "report.md")
    return 0
