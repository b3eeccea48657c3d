"""Scoring a setting on a battery with the product's own closed loop (`run_scenario`).

`score_runs` runs a battery's runs one after the other with a setting and
scores each (a1studio.tune.cost); `after_run` sees the scores so far after
each run, which is where a study reports its intermediate cost and prunes. A
setting the controller refuses (no Lyapunov P, an adaptation loop that would
diverge: `run_scenario` raises ValueError) scores as falls at once in every run.
`score_job` is the same for a single run in a worker process (the held-out
set).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from a1studio.params import Value
from a1studio.scenarios import FALL_TILT_DEG, Scenario, run_scenario
from a1studio.tune.battery import BatteryRun
from a1studio.tune.cost import CostScales, RunScore, score_run

RunFunction = Callable[[Scenario], dict]


class SettingRefused(ValueError):
    """The controller refused the setting; the message says why."""


def refused_scores(runs: Sequence[BatteryRun], scales: CostScales) -> list[RunScore]:
    """Every run scored as a fall (a refused setting)."""
    return [RunScore(r.name, r.seed, r.weight, 2.0 * scales.fall, True, FALL_TILT_DEG) for r in runs]


def score_runs(
    runs: Sequence[BatteryRun],
    values: Mapping[str, Value],
    scales: CostScales,
    run: RunFunction = run_scenario,
    after_run: Callable[[list[RunScore]], None] | None = None,
) -> list[RunScore]:
    """Each run with `values` on top of its preset, scored; raises SettingRefused for a refused setting."""
    scores: list[RunScore] = []
    for battery_run in runs:
        try:
            result = run(battery_run.with_values(dict(values)))
        except ValueError as err:
            raise SettingRefused(str(err)) from None
        scores.append(score_run(battery_run.name, battery_run.seed, battery_run.weight, result, scales))
        if after_run is not None:
            after_run(scores)
    return scores


def score_job(battery_run: BatteryRun, values: Mapping[str, Value], scales: CostScales) -> dict:
    """One run's score as a dict, for a worker process (a refused setting scores as a fall)."""
    try:
        return score_runs([battery_run], values, scales)[0].as_dict()
    except SettingRefused:
        return refused_scores([battery_run], scales)[0].as_dict()
