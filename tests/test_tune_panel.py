"""The studio's Tune panel: a study started from the page runs off the UI thread, and its best trial is loaded
into the running robot through the normal parameter path."""

from __future__ import annotations

import optuna
from studio_fixture import studio_on, wait_until
from tune_fixtures import tiny_battery

from a1studio.params import load_preset
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.ui.tune import TuneBlock


def test_a_study_from_the_page_and_its_best_trial_loaded_live(tmp_path):
    battery = str(tiny_battery(tmp_path))
    with studio_on(MujocoRobot(SimConfig())) as studio:
        block = next(b for b in studio._status if isinstance(b, TuneBlock))
        block.storage = f"sqlite:///{tmp_path}/studies.db"
        block.battery_choice.options = (*block.battery_choice.options, battery)
        block.battery_choice.value = battery  # type: ignore[misc]  # viser's value setter
        block.params.value = "kp_z"  # type: ignore[misc]
        block.trials.show(3)
        block.workers.show(1)
        tick_before = studio.session.tick
        block.start()
        assert block.running and studio.session.tick >= tick_before  # the page returned at once
        wait_until(lambda: not block.running, timeout_s=600, what="the study to finish")
        block.update()
        assert "finished" in block.status.content and "3 / 3 trials" in block.status.content
        assert not block.load_button.disabled and len(block.history.data[0]) >= 1
        assert block.study is not None
        study = optuna.load_study(study_name=block.study.study_name, storage=block.storage)
        best = min((t for t in study.get_trials() if t.value is not None), key=lambda t: float(t.value or 0.0))
        block.load_best()
        expected = load_preset("iros2021") | best.params
        wait_until(
            lambda: all(studio.session.live.applied[k] == v for k, v in expected.items()),
            timeout_s=10,
            what="the control loop to run the best trial's values",
        )
        assert studio.session.params["pd.kp_z"] == best.params["pd.kp_z"]
