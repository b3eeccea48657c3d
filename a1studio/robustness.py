"""`a1studio robustness`: both controllers in N seeded random worlds, one battery of scenarios each.

World k (seeds FIRST .. FIRST+N-1) is `--randomize k` around `--world`
(a1studio/sim/randomize.py: payload offset, trunk mass, foot friction,
joint damping and friction, latency, bumps). In every world the battery
runs with the baseline and the adaptive controller: stand with 6 kg, walk
with 6 kg forward, backward, left and right, trot at 0.3 and 0.5 m/s with
0 and 6 kg, and a 60 N sideways push while trotting. A run passes when the
robot has not fallen and its roll and pitch stay below 10 deg (measured from
MuJoCo's true pose over t >= 1 s, as every scenario).

The runs go to worker processes on the local cores, with a progress bar on
stderr. DIR receives results.csv (one row per world, scenario and
controller, with the drawn world), report.md (stating the world, the commit
and the command) and plots: pass rate per scenario, worst case per scenario,
distributions of the errors. `--json` prints one object with the pass rates
and a per-scenario table.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from a1studio.pool import run_jobs
from a1studio.provenance import command_line, source_commit
from a1studio.scenarios import CONTROLLERS, FALL_TILT_DEG, Scenario, run_scenario
from a1studio.sim.options import add_sim_flags, chosen_world, model_is_an_a1, seed_argument, whole_number_from
from a1studio.sim_extras import Push

MAX_TILT_DEG = 10.0  # pass: not fallen, roll and pitch below this
WALKS = {"forward": (0.1, 0.0), "backward": (-0.1, 0.0), "left": (0.0, 0.08), "right": (0.0, -0.08)}
TROTS = ((0.3, 0.0), (0.3, 6.0), (0.5, 0.0), (0.5, 6.0))  # (speed m/s, load kg)
PUSH_N = 60.0
METRICS = (
    "fell",
    "simulated_s",
    "roll_err_max_deg",
    "pitch_err_max_deg",
    "z_err_rms_m",
    "z_err_max_m",
    "forward_m",
    "lateral_m",
    "yaw_change_deg",
    "torque_saturation_frac",
)
WORLD_COLUMNS = (
    "terrain",
    "payload_offset_x_m",
    "payload_offset_y_m",
    "payload_offset_z_m",
    "trunk_mass_scale",
    "foot_friction",
    "joint_damping_nms_per_rad",
    "abduction_damping_nms_per_rad",
    "joint_friction_nm",
    "latency_ticks",
    "bump_height_m",
)
COLUMNS = ("world_seed", "scenario", "controller", "passed") + METRICS + WORLD_COLUMNS


@dataclass(frozen=True)
class BatteryCase:
    """One scenario of the battery: its name in the report, the scenario, and whether it carries a load."""

    name: str
    scenario: Scenario  # the controller, world and seed are set per run
    loaded: bool


def battery(quick: bool) -> list[BatteryCase]:
    """The scenarios every world runs; `quick` shortens them."""
    stand_s, walk_s, trot_s = (3.0, 5.0, 4.0) if quick else (6.0, 10.0, 8.0)
    cases = [BatteryCase("stand 6 kg", Scenario(payload_kg=6.0, duration_s=stand_s), True)]
    for name, (vx, vy) in WALKS.items():
        cases.append(
            BatteryCase(
                f"walk {name} 6 kg",
                Scenario(gait="walk", vx_mps=vx, vy_mps=vy, payload_kg=6.0, duration_s=walk_s),
                True,
            )
        )
    for speed, load in TROTS:
        cases.append(
            BatteryCase(
                f"trot {speed:g} m/s {load:g} kg",
                Scenario(gait="trot", vx_mps=speed, payload_kg=load, duration_s=trot_s),
                load > 0,
            )
        )
    push = Push((0.0, PUSH_N, 0.0), trot_s / 2.0, 0.1)
    cases.append(
        BatteryCase(
            f"trot 0.3 m/s, {PUSH_N:g} N push",
            Scenario(gait="trot", vx_mps=0.3, duration_s=trot_s, pushes=[push]),
            False,
        )
    )
    return cases


def passed(result: dict) -> bool:
    """A run passes: not fallen, roll and pitch max below MAX_TILT_DEG."""
    return (
        not result["fell"] and result["roll_err_max_deg"] < MAX_TILT_DEG and result["pitch_err_max_deg"] < MAX_TILT_DEG
    )


def tilt_deg(row: dict) -> float:
    """The larger of roll and pitch max; a fall counts as the fall threshold (it may come before t = 1 s)."""
    return FALL_TILT_DEG if row["fell"] else max(row["roll_err_max_deg"], row["pitch_err_max_deg"])


def run_case(case: BatteryCase, controller: str, world: str, world_seed: int, model_path: str | None = None) -> dict:
    """One run: the CSV row (deterministic: the same arguments give the same row)."""
    result = run_scenario(
        replace(case.scenario, controller=controller, world=world, randomize=world_seed, model_path=model_path)
    )
    drawn = result["random_world"]
    sim = {k.split(".", 1)[1]: v for k, v in drawn["sim"].items()}
    offset = dict(
        zip(("payload_offset_x_m", "payload_offset_y_m", "payload_offset_z_m"), drawn["payload_offset_m"], strict=True)
    )
    row = {"world_seed": world_seed, "scenario": case.name, "controller": controller, "passed": passed(result)}
    row |= {k: result[k] for k in METRICS}
    row |= {"terrain": result["terrain"]} | offset
    row |= {k: sim[k] for k in WORLD_COLUMNS if k in sim}
    return row


def run_all(
    cases: list[BatteryCase], world: str, seeds: list[int], workers: int, model_path: str | None = None
) -> list[dict]:
    """Every (world, case, controller) run in `workers` processes, with a progress bar; rows in job order."""
    jobs = [
        (case, controller, world, seed, model_path) for seed in seeds for case in cases for controller in CONTROLLERS
    ]
    return run_jobs(run_case, jobs, workers, lambda job: f"world {job[3]}: {job[0].name} ({job[1]})")


def summarize(
    rows: list[dict], cases: list[BatteryCase], world: str, seeds: list[int], commit: str, model_path: str | None = None
) -> dict:
    """The JSON object: overall and per-scenario pass rates, worst tilts and falls."""

    def rate(selected: list[dict]) -> float:
        return float(np.mean([r["passed"] for r in selected])) if selected else 0.0

    table = []
    for case in cases:
        entry: dict = {"scenario": case.name, "loaded": case.loaded}
        for controller in CONTROLLERS:
            mine = [r for r in rows if r["scenario"] == case.name and r["controller"] == controller]
            worst = max(mine, key=tilt_deg)
            standing = [r["z_err_rms_m"] for r in mine if not r["fell"]]
            entry |= {
                f"{controller}_pass_rate": rate(mine),
                f"{controller}_falls": sum(r["fell"] for r in mine),
                f"{controller}_worst_tilt_deg": tilt_deg(worst),
                f"{controller}_worst_world": worst["world_seed"],
                f"{controller}_z_err_rms_median_m": float(np.median(standing)) if standing else None,
            }
        table.append(entry)
    return {
        "worlds": len(seeds),
        "seeds": seeds,
        "world": world,
        "model": model_path or "models/a1.xml",
        "commit": commit,
        "runs": len(rows),
        "adaptive_pass_rate": rate([r for r in rows if r["controller"] == "adaptive"]),
        "baseline_pass_rate": rate([r for r in rows if r["controller"] == "baseline"]),
        "adaptive_above_baseline_on_loaded": all(
            e["adaptive_pass_rate"] > e["baseline_pass_rate"] for e in table if e["loaded"]
        ),
        "scenarios": table,
    }


def write_csv(path: Path, rows: list[dict]) -> None:
    """Every run, one row each (COLUMNS: the metrics and the drawn world)."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def write_report(out_dir: Path, summary: dict, quick: bool) -> None:
    """report.md: where it came from, the pass rates, the per-scenario table and the plots in `out_dir`."""
    lines = [
        "# Robustness in randomised worlds",
        "",
        f"Produced by `{command_line()}` from commit {summary['commit']}: {summary['worlds']} worlds (seeds "
        f"{summary['seeds'][0]}..{summary['seeds'][-1]}) drawn around the world `{summary['world']}` "
        f"(presets/worlds/; ranges in a1studio/sim/randomize.py), robot model {summary['model']}, each running "
        "the battery with both controllers"
        f"{' (quick: shortened runs)' if quick else ''}. Pass: not fallen, roll and pitch below "
        f"{MAX_TILT_DEG:g} deg (MuJoCo's true pose, t >= 1 s).",
        "",
        f"**Pass rate: adaptive {100 * summary['adaptive_pass_rate']:.0f} %, baseline "
        f"{100 * summary['baseline_pass_rate']:.0f} %** ({summary['runs']} runs). Adaptive above the baseline on "
        f"every loaded scenario: {'yes' if summary['adaptive_above_baseline_on_loaded'] else 'no'}.",
        "",
        "| scenario | baseline pass | adaptive pass | baseline falls | adaptive falls | baseline worst tilt "
        "| adaptive worst tilt | median z RMS (baseline / adaptive) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in summary["scenarios"]:
        lines.append(
            f"| {e['scenario']} | {100 * e['baseline_pass_rate']:.0f} % | {100 * e['adaptive_pass_rate']:.0f} % | "
            f"{e['baseline_falls']} | {e['adaptive_falls']} | {e['baseline_worst_tilt_deg']:.1f} deg (world "
            f"{e['baseline_worst_world']}) | {e['adaptive_worst_tilt_deg']:.1f} deg (world "
            f"{e['adaptive_worst_world']}) | {_cm(e['baseline_z_err_rms_median_m'])} / "
            f"{_cm(e['adaptive_z_err_rms_median_m'])} cm |"
        )
    lines += ["", "Every run, with the drawn world: [results.csv](results.csv).", ""]
    lines += [f"![{png.stem}]({png.name})" for png in sorted(out_dir.glob("*.png"))]
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")


def _cm(metres: float | None) -> str:
    return "-" if metres is None else f"{100 * metres:.1f}"


def write_plots(out_dir: Path, rows: list[dict], summary: dict) -> None:
    """PNG plots: pass rate and worst tilt per scenario; error distributions over the worlds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [e["scenario"] for e in summary["scenarios"]]
    y = np.arange(len(names))
    colours = {"baseline": "tab:red", "adaptive": "tab:blue"}
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for i, controller in enumerate(CONTROLLERS):
        offset = (i - 0.5) * 0.4
        axes[0].barh(
            y + offset,
            [100 * e[f"{controller}_pass_rate"] for e in summary["scenarios"]],
            0.4,
            color=colours[controller],
            label=controller,
        )
        axes[1].barh(
            y + offset,
            [e[f"{controller}_worst_tilt_deg"] for e in summary["scenarios"]],
            0.4,
            color=colours[controller],
            label=controller,
        )
    axes[0].set_xlabel("pass rate [%]")
    axes[0].set_xlim(0, 100)
    axes[1].set_xlabel("worst roll / pitch [deg] (60: fell)")
    axes[1].axvline(MAX_TILT_DEG, color="k", lw=0.8, ls="--")
    axes[0].set_yticks(y, names)
    axes[0].invert_yaxis()
    for ax in axes:
        ax.grid(True, axis="x", alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"{summary['worlds']} random worlds around '{summary['world']}'")
    fig.tight_layout()
    fig.savefig(out_dir / "pass_rate_and_worst_case.png", dpi=90)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, measure, label in (
        (axes[0], tilt_deg, "max roll / pitch [deg] (60: fell)"),
        (axes[1], lambda r: 100 * r["z_err_rms_m"], "height error RMS [cm] (runs not fallen)"),
    ):
        for i, controller in enumerate(CONTROLLERS):
            data = []
            for name in names:
                mine = [r for r in rows if r["scenario"] == name and r["controller"] == controller]
                data.append([measure(r) for r in mine if measure is tilt_deg or not r["fell"]] or [np.nan])
            parts = ax.boxplot(
                data, positions=y + (i - 0.5) * 0.4, widths=0.35, vert=False, patch_artist=True, manage_ticks=False
            )
            for box in parts["boxes"]:
                box.set_facecolor(colours[controller])
                box.set_alpha(0.6)
        ax.set_xlabel(label)
        ax.grid(True, axis="x", alpha=0.3)
    axes[0].axvline(MAX_TILT_DEG, color="k", lw=0.8, ls="--")
    axes[0].set_yticks(y, names)
    axes[0].invert_yaxis()
    fig.suptitle("error distributions over the worlds (red: baseline, blue: adaptive)")
    fig.tight_layout()
    fig.savefig(out_dir / "error_distributions.png", dpi=90)
    plt.close(fig)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio robustness` to the command line."""
    p = subparsers.add_parser("robustness", help="both controllers in N seeded random worlds; report and plots")
    p.add_argument("--worlds", type=whole_number_from(1), default=20, help="number of random worlds (default 20)")
    p.add_argument("--first-seed", type=seed_argument, default=0, help="seed of the first world (default 0)")
    p.add_argument("--out", default="out/robustness", help="output directory")
    p.add_argument("--quick", action="store_true", help="shorter runs")
    p.add_argument("--json", action="store_true", help="print one JSON object with the pass rates")
    p.add_argument(
        "--workers",
        type=whole_number_from(1),
        default=os.cpu_count() or 1,
        help="worker processes (default: the cores)",
    )
    add_sim_flags(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the battery in every world with both controllers and write the report (and the JSON)."""
    if not model_is_an_a1("robustness", args.model):
        return 2
    out_dir = Path(args.out)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        sys.stderr.write(f"a1studio robustness: --out: {err}\n")
        return 2
    world, commit = chosen_world(args), source_commit()  # the code as the run starts
    seeds = list(range(args.first_seed, args.first_seed + args.worlds))
    cases = battery(args.quick)
    rows = run_all(cases, world, seeds, args.workers, args.model)
    summary = summarize(rows, cases, world, seeds, commit, args.model)
    write_csv(out_dir / "results.csv", rows)
    write_plots(out_dir, rows, summary)
    write_report(out_dir, summary, args.quick)
    if args.json:
        print(json.dumps(summary | {"out": str(out_dir)}))
    else:
        print(
            f"{out_dir / 'report.md'}: adaptive pass rate {100 * summary['adaptive_pass_rate']:.0f} %, "
            f"baseline {100 * summary['baseline_pass_rate']:.0f} %"
        )
    return 0
