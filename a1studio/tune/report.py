"""What a finished study hands back: the held-out check, the JSON, report.md, Optuna's plots and the tuned preset.

The held-out check runs the starting values and the best trial's on every
battery and held-out scenario in the held-out worlds (none of those runs was
seen by the study), in worker processes. `--out DIR` receives report.md
(best vs start on the battery and held out, per scenario), Optuna's
optimisation history, parameter importances and parallel coordinates as PNG
(matplotlib), and presets/tuned-<study>.toml: the battery's preset with the
best values, its [meta] table naming the study, trial, battery, commit and
date (a normal preset: `--preset DIR/presets/tuned-<study>.toml`, or copy it
into presets/).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import optuna
import tomli_w
from optuna.trial import FrozenTrial, TrialState

from a1studio.params import Value, load_preset, preset_document
from a1studio.pool import run_jobs
from a1studio.provenance import command_line
from a1studio.tune.battery import Battery
from a1studio.tune.cost import RunScore, battery_cost, constraints
from a1studio.tune.evaluate import score_job
from a1studio.tune.space import SearchDimension

PLOTS = {
    "history.png": "plot_optimization_history",
    "importance.png": "plot_param_importances",
    "parallel_coordinate.png": "plot_parallel_coordinate",
}


@dataclass(frozen=True)
class Setting:
    """A setting the report compares: its label, its tuned values, its scores on the battery and held out."""

    label: str
    trial: FrozenTrial
    battery: list[RunScore]
    heldout: list[RunScore]

    @property
    def values(self) -> dict[str, float]:
        """The tuned parameters' values."""
        return {k: float(v) for k, v in self.trial.params.items()}


def trial_scores(trial: FrozenTrial) -> list[RunScore]:
    """The battery runs a worker stored with the trial."""
    return [RunScore(**r) for r in trial.user_attrs.get("runs", [])]


def heldout_scores(battery: Battery, settings: Mapping[str, Mapping[str, Value]], workers: int) -> dict[str, list]:
    """Every held-out run of each setting (label: values), in `workers` processes."""
    runs = battery.heldout_runs()
    jobs = [(run, dict(values), battery.cost) for values in settings.values() for run in runs]
    labels = [label for label in settings for _ in runs]
    scores = [
        RunScore(**d)
        for d in run_jobs(score_job, jobs, workers, lambda job: f"held out: {job[0].name}, world {job[0].seed}")
    ]
    return {label: [s for s, mine in zip(scores, labels, strict=True) if mine == label] for label in settings}


def _falls(scores: Sequence[RunScore]) -> int:
    return sum(s.fell for s in scores)


def summary(
    study: optuna.Study,
    battery: Battery,
    best: Setting,
    start: Setting,
    storage: str,
    preset_path: Path | None,
    trials_per_min_per_core: float | None,
    commit: str,
) -> dict:
    """The `--json` object."""
    trials = study.get_trials(deepcopy=False)
    return {
        "study": study.study_name,
        "storage": storage,
        "battery": battery.name,
        "world": battery.world,
        "preset_start": battery.preset,
        "commit": commit,
        "trials": sum(t.state in (TrialState.COMPLETE, TrialState.PRUNED) for t in trials),
        "pruned": sum(t.state == TrialState.PRUNED for t in trials),
        "failed": sum(t.state == TrialState.FAIL for t in trials),
        "best_trial": best.trial.number,
        "best_params": best.values,
        "start_params": start.values,
        "best_cost": battery_cost(best.battery),
        "start_cost": battery_cost(start.battery),
        "best_constraints": list(constraints(best.battery, battery.max_tilt_deg)),
        "start_constraints": list(constraints(start.battery, battery.max_tilt_deg)),
        "best_falls": _falls(best.battery),
        "start_falls": _falls(start.battery),
        "heldout_runs": len(best.heldout),
        "heldout_best_cost": battery_cost(best.heldout),
        "heldout_start_cost": battery_cost(start.heldout),
        "heldout_best_falls": _falls(best.heldout),
        "heldout_start_falls": _falls(start.heldout),
        "heldout_best_worst_tilt_deg": max(s.tilt_deg for s in best.heldout),
        "heldout_start_worst_tilt_deg": max(s.tilt_deg for s in start.heldout),
        "trials_per_min_per_core": trials_per_min_per_core,
        "preset": str(preset_path) if preset_path else None,
    }


def write_preset(directory: Path, study_name: str, battery: Battery, best: Setting, commit: str) -> Path:
    """presets/tuned-<study>.toml in `directory`: the battery's preset with the best values, and provenance."""
    values = load_preset(battery.preset) | best.values
    document: dict = preset_document(
        values,
        f"Tuned by study {study_name} on battery {battery.name} "
        f"(trial {best.trial.number}, cost {best.trial.value:.4g})",
    )
    document["meta"] |= {
        "study": study_name,
        "trial": best.trial.number,
        "battery": battery.name,
        "world": battery.world,
        "based_on": battery.preset,
        "commit": commit,
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    path = directory / "presets" / f"tuned-{study_name}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(tomli_w.dumps(document))
    load_preset(str(path))  # what is written loads as any preset
    return path


def write_plots(directory: Path, study: optuna.Study) -> list[str]:
    """Optuna's history, importance and parallel-coordinate plots as PNG; the names of those it could draw."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as optuna_plots

    drawn = []
    for name, function in PLOTS.items():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                axes = getattr(optuna_plots, function)(study)
        except (ValueError, RuntimeError, ZeroDivisionError):  # too few finished trials for this plot
            continue
        figure = (axes.flat[0] if hasattr(axes, "flat") else axes).figure
        figure.set_size_inches(9, 5)
        figure.tight_layout()
        figure.savefig(directory / name, dpi=90)
        plt.close(figure)
        drawn.append(name)
    return drawn


def _table(rows: list[list[str]]) -> list[str]:
    head, *body = rows
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *("| " + " | ".join(r) + " |" for r in body)]


def _per_scenario(best: Sequence[RunScore], start: Sequence[RunScore]) -> list[str]:
    names = list(dict.fromkeys(s.name for s in start))
    rows = [
        [
            "scenario",
            "worlds",
            "start cost",
            "best cost",
            "start falls",
            "best falls",
            "start worst tilt",
            "best worst tilt",
        ]
    ]
    for name in names:
        mine_s, mine_b = [s for s in start if s.name == name], [s for s in best if s.name == name]
        rows.append(
            [
                name,
                ", ".join(str(s.seed) for s in mine_s),
                f"{battery_cost(mine_s):.3f}",
                f"{battery_cost(mine_b):.3f}",
                str(_falls(mine_s)),
                str(_falls(mine_b)),
                f"{max(s.tilt_deg for s in mine_s):.1f} deg",
                f"{max(s.tilt_deg for s in mine_b):.1f} deg",
            ]
        )
    return _table(rows)


def write_report(
    directory: Path,
    data: dict,
    battery: Battery,
    space: Sequence[SearchDimension],
    best: Setting,
    start: Setting,
    plots: list[str],
) -> Path:
    """report.md: provenance, the parameters, best vs start on the battery and held out, the plots."""
    better = data["best_cost"] / data["start_cost"] if data["start_cost"] > 0 else math.nan
    heldout = data["heldout_best_cost"] / data["heldout_start_cost"] if data["heldout_start_cost"] > 0 else math.nan
    worlds = ", ".join(map(str, sorted({r.seed for r in battery.runs()})))  # the scenarios' own and the battery's
    lines = [
        f"# Tuning study `{data['study']}` on battery `{battery.name}`",
        "",
        f"Produced by `{command_line()}` from commit {data['commit']} "
        f"({datetime.now(UTC).date().isoformat()}); storage {data['storage']}. "
        f"{battery.description or ''}",
        "",
        f"Starting preset `{battery.preset}`, {battery.scenarios[0].scenario.controller} controller, random worlds "
        f"around `{battery.world}`: the battery runs in worlds {worlds}; held out: {len(best.heldout)} runs "
        f"(every battery and held-out scenario in worlds "
        f"{', '.join(map(str, battery.heldout_seeds))}), none of them seen by the study. Cost: a1studio/tune/cost.py "
        f"(a fall costs {battery.cost.fall:g}); constraints: no fall, roll and pitch below "
        f"{battery.max_tilt_deg:g} deg.",
        "",
        f"**{data['trials']} trials** ({data['pruned']} pruned, {data['failed']} failed and retried). Best: trial "
        f"{data['best_trial']}, cost **{data['best_cost']:.4g}** against the start's {data['start_cost']:.4g} "
        f"(× {better:.2f}); held out **{data['heldout_best_cost']:.4g}** against {data['heldout_start_cost']:.4g} "
        f"(× {heldout:.2f}), falls {data['heldout_best_falls']} against {data['heldout_start_falls']}.",
        "",
        "## Parameters",
        "",
        *_table(
            [["parameter", "searched", "start", "best"]]
            + [
                [d.name, d.describe().split(" in ", 1)[1], f"{start.values[d.name]:.4g}", f"{best.values[d.name]:.4g}"]
                for d in space
            ]
        ),
        "",
        "## On the battery",
        "",
        *_per_scenario(best.battery, start.battery),
        "",
        "## Held out (worlds and scenarios the study never saw)",
        "",
        *_per_scenario(best.heldout, start.heldout),
        "",
        f"Tuned preset: `{data['preset']}` (load it with `--preset` or copy it into presets/).",
        "",
        *[f"![{Path(p).stem}]({p})" for p in plots],
    ]
    path = directory / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
