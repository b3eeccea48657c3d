"""The Tune panel: start a study on the local cores, watch it, stop it, and load its best trial live.

A study runs exactly as `a1studio tune` does (a1studio.tune.study): worker
processes on this machine, driven from a background thread so the page and
the control loop never wait for it, stored in the default SQLite file, so
`a1studio tune` with the same battery and parameters continues it (and a stop
here is a Ctrl-C there). "Load best trial" puts the battery's preset with the
best trial's values into the session through the normal parameter path: the
robot switches to them at the next tick, all or nothing.
"""

from __future__ import annotations

import threading

import numpy as np
import optuna
import viser
from optuna.trial import TrialState
from viser.uplot import Series

from a1studio.params import load_preset
from a1studio.scenarios import Scenario, parameter_values
from a1studio.session import Session
from a1studio.tune.battery import Battery, battery_names, load_battery
from a1studio.tune.cli import default_study_name
from a1studio.tune.space import search_space
from a1studio.tune.study import (
    DEFAULT_STORAGE,
    StudyProgress,
    StudySpec,
    best_trial,
    prepare_study,
    run_workers,
)
from a1studio.ui.number_field import NumberField, NumberRange
from a1studio.ui.widgets import Guard

DEFAULT_PARAMS = "trot.kp_roll,trot.kp_pitch,trot.kd_roll,trot.kd_pitch,kp_z,kd_z,gamma_z"


class TuneBlock:
    """The Tune panel (see the module docstring); `update` refreshes it at the status rate."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard, storage: str = DEFAULT_STORAGE):
        self.session = session
        self.storage = storage
        names = battery_names()
        self.battery_choice = gui.add_dropdown(
            "Battery",
            names,
            initial_value="trot-loaded" if "trot-loaded" in names else names[0],
            hint="presets/batteries/",
        )
        self.params = gui.add_text(
            "Parameters",
            initial_value=DEFAULT_PARAMS,
            hint="comma-separated registry names or keys; NAME=LO:HI for a range",
        )
        refuse = lambda text: session.messages.add("error", text)  # noqa: E731
        self.trials = NumberField(gui, "Trials", 20, NumberRange(1, 1000, integer=True), refuse)
        self.workers = NumberField(
            gui, "Workers", 2, NumberRange(1, 64, integer=True), refuse, hint="worker processes on this machine."
        )
        self.start_button = gui.add_button("Start study", icon=viser.Icon.PLAYER_PLAY)
        self.start_button.on_click(guard("start study", lambda _e: self.start()))
        self.stop_button = gui.add_button("Stop study", icon=viser.Icon.PLAYER_STOP, disabled=True)
        self.stop_button.on_click(guard("stop study", lambda _e: self.stop()))
        self.load_button = gui.add_button(
            "Load best trial",
            icon=viser.Icon.UPLOAD,
            disabled=True,
            hint="the battery's preset with the best values, applied live",
        )
        self.load_button.on_click(guard("load best trial", lambda _e: self.load_best()))
        self.status = gui.add_markdown("No study running.")
        self.history = gui.add_uplot(
            data=(np.zeros(1), np.zeros(1), np.zeros(1)),
            series=(
                Series(label="trial"),
                Series(label="cost", stroke="#4363d8", width=0, points={"show": True, "size": 5}),
                Series(label="best so far", stroke="#e6194b", width=1.5),
            ),
            title="Study history (cost per trial)",
            scales={"x": {"time": False}},
            aspect=1.8,
        )
        self._lock = threading.Lock()
        self._progress: StudyProgress | None = None
        self._message = "No study running."
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.study: optuna.Study | None = None
        self.battery: Battery | None = None
        self._shown: tuple | None = None

    @property
    def running(self) -> bool:
        """Whether a study runs now."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Start a study of the chosen battery and parameters in the background (one at a time)."""
        if self.running:
            self.session.messages.add("warning", "a study is already running")
            return
        chosen = self.battery_choice.value
        battery = load_battery(chosen)
        start = parameter_values(Scenario(preset=battery.preset, world=battery.world))
        space = search_space(self.params.value, start)
        spec = StudySpec(
            default_study_name(chosen, self.params.value), self.storage, chosen, space, int(self.trials.value)
        )
        self.study, self.battery = prepare_study(spec, battery, start), battery
        self._stop.clear()
        self._thread = threading.Thread(
            target=self._run, args=(spec, int(self.workers.value)), name="a1studio-tune", daemon=True
        )
        self._thread.start()
        self._say(
            f"Study **{spec.study}** started: {spec.trials} trials of {len(space)} parameters on `{battery.name}`."
        )

    def _run(self, spec: StudySpec, workers: int) -> None:
        assert self.study is not None
        try:
            stopped = run_workers(spec, self.study, workers, self._on_progress, self._stop)
            self._say(f"Study **{spec.study}** {'stopped (start it again to continue)' if stopped else 'finished'}.")
        except Exception as err:  # shown in the page; the studio goes on
            self._say(f"Study **{spec.study}** failed: {err}")
            self.session.messages.add("error", f"study {spec.study} failed: {err}")

    def _on_progress(self, progress: StudyProgress) -> None:
        with self._lock:
            self._progress = progress

    def _say(self, text: str) -> None:
        with self._lock:
            self._message = text

    def stop(self) -> None:
        """Stop the study's workers (their trials go back into the queue)."""
        self._stop.set()

    def load_best(self) -> None:
        """Apply the battery's preset with the best trial's values to the session (the robot switches live)."""
        if self.study is None or self.battery is None:
            return
        best = best_trial(self.study.get_trials(deepcopy=False))
        if best is None:
            self.session.messages.add("warning", "no complete trial to load yet")
            return
        self.session.update_params(load_preset(self.battery.preset) | {k: float(v) for k, v in best.params.items()})
        self.session.messages.add(
            "info", f"trial {best.number} of study {self.study.study_name} loaded (cost {best.value:.4g})"
        )

    def update(self) -> None:
        """Read typed numbers; refresh the buttons, the status line and the history plot."""
        self.trials.settle()
        self.workers.settle()
        running = self.running
        self.start_button.disabled = running
        self.stop_button.disabled = not running
        with self._lock:
            progress, message = self._progress, self._message
        if progress is not None:
            best = "-" if progress.best_cost is None else f"{progress.best_cost:.4g}"
            start = "-" if progress.start_cost is None else f"{progress.start_cost:.4g}"
            message += (
                f"\n\n{progress.finished} / {progress.trials} trials ({progress.pruned} pruned); best cost "
                f"**{best}** (start {start})."
            )
        self.load_button.disabled = progress is None or progress.best_cost is None
        shown = (message, progress)
        if shown == self._shown:
            return
        self._shown = shown
        self.status.content = message
        if self.study is not None:
            complete = [t for t in self.study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
            if complete:
                costs = np.array([t.value for t in complete], dtype=float)
                self.history.data = (
                    np.array([t.number for t in complete], dtype=float),
                    costs,
                    np.minimum.accumulate(costs),
                )
