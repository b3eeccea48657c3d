"""`a1studio tune`: an Optuna study of controller parameters over a battery, on the local cores or many machines.

    a1studio tune --battery trot-loaded \
        --params trot.kp_roll,trot.kp_pitch,trot.kd_roll,trot.kd_pitch,kp_z,kd_z,gamma_z \
        --trials 40 --workers 2 [--storage URL] [--study NAME] [--out DIR] [--json]

Runs K worker processes here until the study has N trials (a1studio.tune.study),
then the held-out check and the results (a1studio.tune.report). Ctrl-C stops
it; the same command continues the study. With `--storage
postgresql://user:password@host:5432/db` every machine that runs the same
command joins the same study. Bad input (an unknown parameter, an empty or
unknown battery, an unreachable storage) exits 2 with one line.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path

from a1studio.params import PRESET_NAME, ParamError
from a1studio.progress import show_progress
from a1studio.provenance import source_commit
from a1studio.scenarios import Scenario, parameter_values
from a1studio.sim.options import whole_number_from
from a1studio.tune.battery import BatteryError, battery_names, load_battery
from a1studio.tune.space import DEFAULT_SPAN, search_space
from a1studio.tune.study import (
    DEFAULT_STORAGE,
    FINISHED_STATES,
    StudyError,
    StudyProgress,
    StudySpec,
    best_trial,
    display_url,
    prepare_study,
    run_workers,
    start_trial,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio tune` to the command line."""
    p = subparsers.add_parser("tune", help="auto-tune controller parameters over a battery of scenarios (Optuna)")
    p.add_argument(
        "--battery",
        required=True,
        help=f"a battery: {', '.join(battery_names())} (presets/batteries/), or a .toml file",
    )
    p.add_argument(
        "--params",
        required=True,
        help="comma-separated parameters to tune, by registry name (pd.kp_z) or key (kp_z); "
        "NAME=LO:HI sets the range (default: the registry's range within x/÷ --span of the start)",
    )
    p.add_argument("--trials", type=whole_number_from(1), required=True, help="trials of the study in all")
    p.add_argument(
        "--workers",
        type=whole_number_from(1),
        default=os.cpu_count() or 1,
        help="worker processes on this machine (default: the cores)",
    )
    p.add_argument(
        "--storage",
        default=DEFAULT_STORAGE,
        help=f"Optuna RDB storage URL (default {DEFAULT_STORAGE}); postgresql://user:password@host:port/db "
        "for a study several machines share",
    )
    p.add_argument("--study", default=None, help="study name (default: the battery and a hash of the parameters)")
    p.add_argument("--out", default=None, help="output directory (default out/tune/STUDY)")
    p.add_argument("--span", type=float, default=DEFAULT_SPAN, help=f"search window x/÷ (default {DEFAULT_SPAN:g})")
    p.add_argument(
        "--prune-after",
        type=whole_number_from(0),
        default=2,
        help="scenarios a trial runs before it may be pruned (0: never prune; default 2)",
    )
    p.add_argument("--seed", type=whole_number_from(0), default=None, help="seed of the samplers (default: random)")
    p.add_argument("--json", action="store_true", help="print one JSON object with the results")
    p.set_defaults(func=run)


def default_study_name(battery: str, params: str) -> str:
    """`<battery>-<6 hex of the parameter list>`: the same command names the same study."""
    digest = hashlib.sha1(",".join(sorted(p.strip() for p in params.split(","))).encode()).hexdigest()[:6]
    return f"{Path(battery).stem}-{digest}"


def _fail(message: str) -> int:
    sys.stderr.write(f"a1studio tune: {message}\n")
    return 2


def _show(progress: StudyProgress) -> None:
    best = "-" if progress.best_cost is None else f"{progress.best_cost:.4g}"
    start = "-" if progress.start_cost is None else f"{progress.start_cost:.4g}"
    show_progress(
        progress.finished / progress.trials,
        f"{progress.finished}/{progress.trials} trials ({progress.pruned} pruned), best {best} (start {start})",
    )


def run(args: argparse.Namespace) -> int:
    """Run or continue the study, then check held out and write the results."""
    from a1studio.tune import report

    try:
        battery = load_battery(args.battery)
        start = parameter_values(Scenario(preset=battery.preset, world=battery.world))
        space = search_space(args.params, start, args.span)
    except (BatteryError, ParamError) as err:
        return _fail(str(err).replace("\n", " "))
    if not args.span > 1:
        return _fail(f"--span: expected a factor > 1, got {args.span:g}")
    name = args.study or default_study_name(args.battery, args.params)
    if not PRESET_NAME.match(name):
        return _fail(f"--study {name!r}: use 1-64 letters, digits, '_' or '-'")
    spec = StudySpec(name, args.storage, args.battery, space, args.trials, args.prune_after, args.seed)
    commit = source_commit()  # the code as the run starts
    try:
        study = prepare_study(spec, battery, start)
    except StudyError as err:
        return _fail(str(err))
    out = Path(args.out or f"out/tune/{name}")
    finished_before = sum(t.state in FINISHED_STATES for t in study.get_trials(deepcopy=False))
    began = time.perf_counter()
    stopped = run_workers(spec, study, args.workers, _show)
    sys.stderr.write("\n")
    trials = study.get_trials(deepcopy=False)
    finished = sum(t.state in FINISHED_STATES for t in trials)
    if stopped:
        sys.stderr.write(
            f"a1studio tune: stopped with {finished} of {args.trials} trials; run the same command to "
            "continue the study\n"
        )
        return 130
    best, first = best_trial(trials), start_trial(trials)
    if best is None or first is None:
        return _fail(f"study {name}: no complete trial to report")
    minutes = (time.perf_counter() - began) / 60.0
    per_core = (
        (finished - finished_before) / minutes / min(args.workers, os.cpu_count() or 1)
        if finished > finished_before
        else None
    )
    heldout = report.heldout_scores(battery, {"best": best.params, "start": first.params}, args.workers)
    best_setting = report.Setting("best", best, report.trial_scores(best), heldout["best"])
    start_setting = report.Setting("start", first, report.trial_scores(first), heldout["start"])
    out.mkdir(parents=True, exist_ok=True)
    preset = report.write_preset(out, name, battery, best_setting, commit)
    data = report.summary(
        study, battery, best_setting, start_setting, display_url(args.storage), preset, per_core, commit
    )
    plots = report.write_plots(out, study)
    path = report.write_report(out, data | {"out": str(out)}, battery, space, best_setting, start_setting, plots)
    if args.json:
        print(json.dumps(data | {"out": str(out), "report": str(path)}))
    else:
        print(
            f"{path}: best {data['best_cost']:.4g} (start {data['start_cost']:.4g}), held out "
            f"{data['heldout_best_cost']:.4g} (start {data['heldout_start_cost']:.4g}); preset {preset}"
        )
    return 0
