"""The tuning figure of `a1studio bench`: full trials of the `trot-loaded` battery per minute per core.

One trial is every run of the battery with the starting preset, scored, in
this process (one core); pruned trials cost less, so a study does at least
this many per core. The wall time is what the core delivered while shared;
the CPU time (this process's) is what it costs when the core is free. Speed is
measured here only, never in unit tests.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from a1studio.tune.battery import load_battery
from a1studio.tune.evaluate import score_runs

BATTERY = "trot-loaded"


def bench_figures(quick: bool = False, log: Callable[[str], None] = lambda _: None) -> dict:
    """`tune_trial_s` (one full trial of trot-loaded, wall seconds on one core), `tune_trials_per_min_per_core`
    and `tune_trial_cpu_s` (the same trial's CPU seconds); `quick` times the first two runs and scales to the
    whole battery."""
    battery = load_battery(BATTERY)
    runs = battery.runs()
    timed = runs[:2] if quick else runs
    log(f"tune: {len(timed)} of the {len(runs)} runs of one {BATTERY} trial")
    scale = len(runs) / len(timed)
    began, began_cpu = time.perf_counter(), time.process_time()
    score_runs(timed, {}, battery.cost)
    trial_s = (time.perf_counter() - began) * scale
    return {
        "tune_trial_s": trial_s,
        "tune_trials_per_min_per_core": 60.0 / trial_s,
        "tune_trial_cpu_s": (time.process_time() - began_cpu) * scale,
    }
