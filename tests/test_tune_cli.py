"""`a1studio tune` end to end: a short study with two workers, its results, Ctrl-C and resume, one-line errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable

import optuna
import pytest
from optuna.trial import TrialState
from tune_fixtures import tiny_battery

from a1studio.params import load_preset
from a1studio.processes import free_port

A1STUDIO = [sys.executable, "-m", "a1studio.cli"]
TIMEOUT_S = 900


def tune(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*A1STUDIO, "tune", *args], capture_output=True, text=True, timeout=TIMEOUT_S, **kwargs)


def trials_of(storage: str, study: str) -> list:
    return optuna.load_study(study_name=study, storage=storage).get_trials()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--params", "kp_z,kp_zz"], "unknown parameter 'kp_zz'"),
        (["--params", "foot_friction"], "'sim.foot_friction' is not a controller parameter"),
        (["--params", "kp_z", "--battery", "nope"], "battery 'nope' not found"),
        (
            ["--params", "kp_z", "--storage", "postgresql://tuner:secret@127.0.0.1:{port}/studies"],
            "--storage postgresql://tuner:***@127.0.0.1:{port}/studies: cannot open the storage",
        ),
        (["--params", "kp_z", "--storage", "nosuchdb://x"], "--storage nosuchdb://x: cannot open the storage"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_it(tmp_path, args, message):
    port = str(free_port())
    args = [a.replace("{port}", port) for a in args]
    battery = [] if "--battery" in args else ["--battery", str(tiny_battery(tmp_path))]
    p = tune(*battery, "--trials", "2", "--storage", f"sqlite:///{tmp_path}/s.db", *args)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("a1studio tune: ") and message.replace("{port}", port) in lines[0]
    assert "secret" not in p.stderr


def test_an_empty_battery_exits_2_with_one_line(tmp_path):
    path = tiny_battery(tmp_path)
    path.write_text(path.read_text().split("[[scenario]]")[0])
    p = tune("--battery", str(path), "--params", "kp_z", "--trials", "2")
    assert (
        p.returncode == 2
        and p.stderr.strip() == "a1studio tune: battery tiny.toml: the battery is empty (no [[scenario]])"
    )


def test_a_study_of_another_battery_or_parameters_is_not_continued(tmp_path):
    storage = f"sqlite:///{tmp_path}/s.db"
    study = optuna.create_study(study_name="taken", storage=storage)
    study.set_user_attr("params", ["something else"])
    p = tune(
        "--battery",
        str(tiny_battery(tmp_path)),
        "--params",
        "kp_z",
        "--trials",
        "2",
        "--storage",
        storage,
        "--study",
        "taken",
    )
    assert p.returncode == 2 and "--study taken: the study in" in p.stderr and "give another --study" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def short_study(tmp_path_factory):
    """Five trials of kp_z, kd_z on the tiny battery with two worker processes."""
    tmp = tmp_path_factory.mktemp("tune")
    storage, out = f"sqlite:///{tmp}/studies.db", tmp / "out"
    p = tune(
        "--battery",
        str(tiny_battery(tmp)),
        "--params",
        "kp_z,pd.kd_z",
        "--trials",
        "5",
        "--workers",
        "2",
        "--storage",
        storage,
        "--study",
        "short",
        "--out",
        str(out),
        "--json",
    )
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), storage, out, p.stderr


def test_the_json_has_the_issues_keys_and_matches_the_study(short_study):
    data, storage, out, stderr = short_study
    for key in (
        "trials",
        "best_cost",
        "start_cost",
        "heldout_best_cost",
        "heldout_start_cost",
        "heldout_best_falls",
        "heldout_start_falls",
        "preset",
        "trials_per_min_per_core",
    ):
        assert key in data
    trials = trials_of(storage, "short")
    assert data["trials"] == len(trials) == 5 and [t.number for t in trials] == list(range(5))
    assert all(t.state in (TrialState.COMPLETE, TrialState.PRUNED) for t in trials)
    assert len({t.user_attrs["worker"] for t in trials}) == 2  # both worker processes ran trials
    start = trials[0]
    assert start.user_attrs["start"] and start.params == {"pd.kp_z": 50.0, "pd.kd_z": 10.0}
    assert data["start_cost"] == start.value and data["start_params"] == start.params
    complete = [t for t in trials if t.state == TrialState.COMPLETE and all(c <= 0 for c in t.constraints.values())]
    assert data["best_cost"] == min(t.value for t in complete) <= data["start_cost"]
    assert data["heldout_runs"] == 3 and data["heldout_start_falls"] == 0 and data["heldout_best_cost"] > 0
    assert "5/5 trials" in stderr  # the progress bar


def test_the_tuned_preset_loads_as_a_preset_and_drives_a_scenario(short_study):
    data, _, out, _ = short_study
    path = out / "presets" / "tuned-short.toml"
    assert data["preset"] == str(path)
    meta = tomllib.loads(path.read_text())["meta"]
    assert meta["study"] == "short" and meta["trial"] == data["best_trial"] and meta["battery"] == "tiny"
    assert meta["commit"] == data["commit"] and meta["date"][:4].isdigit()
    values = load_preset(str(path))
    assert values == load_preset("iros2021") | data["best_params"]
    p = subprocess.run(
        [*A1STUDIO, "scenario", "--preset", str(path), "--duration", "0.2", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0 and json.loads(p.stdout)["fell"] is False


def test_the_report_and_optunas_plots(short_study):
    data, _, out, _ = short_study
    report = (out / "report.md").read_text()
    assert "a1studio tune --battery" in report and data["commit"] in report
    assert "## On the battery" in report and "## Held out" in report and "| stand 4 kg | 7 |" in report
    assert f"{data['best_cost']:.4g}" in report and f"{data['heldout_start_cost']:.4g}" in report
    for png in ("history.png", "importance.png", "parallel_coordinate.png"):
        assert (out / png).stat().st_size > 10_000 and f"({png})" in report


# Scenario length of the studies that are stopped mid-trial: a trial (two stands) lasts seconds even on a quiet
# machine, so the trial seen running is still running when the signal arrives (with 1.3 s it could end first).
STOPPED_TRIAL_S = 8.0


def stop_while_running(
    command: list[str], storage: str, study: str, complete: int, stop: Callable[[subprocess.Popen], None]
) -> tuple[subprocess.Popen, str]:
    """Start `command` in a session of its own, `stop` it once `complete` trials are done and the next one runs;
    returns the process (ended) and its stderr."""
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline:
            time.sleep(0.5)
            try:
                states = [t.state for t in trials_of(storage, study)]
            except KeyError:
                continue
            if states.count(TrialState.COMPLETE) >= complete and TrialState.RUNNING in states:
                break
        time.sleep(0.3)
        stop(process)
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    return process, stderr


def test_ctrl_c_stops_the_study_and_the_same_command_continues_it(tmp_path):
    storage = f"sqlite:///{tmp_path}/studies.db"
    command = [
        *A1STUDIO,
        "tune",
        "--battery",
        str(tiny_battery(tmp_path, duration_s=STOPPED_TRIAL_S)),
        "--params",
        "kp_z,kd_z",
        "--trials",
        "6",
        "--workers",
        "1",
        "--prune-after",
        "0",
        "--storage",
        storage,
        "--study",
        "resumed",
        "--out",
        str(tmp_path / "out"),
        "--json",
    ]
    # Ctrl-C: the whole foreground group
    first, stderr = stop_while_running(command, storage, "resumed", 2, lambda p: os.killpg(p.pid, signal.SIGINT))
    assert first.returncode == 130, stderr
    assert "run the same command to continue the study" in stderr.strip().splitlines()[-1]
    before = {t.number: t for t in trials_of(storage, "resumed")}
    done = {n: t for n, t in before.items() if t.state == TrialState.COMPLETE}
    failed = [t for t in before.values() if t.state == TrialState.FAIL]
    assert 2 <= len(done) < 6 and not [t for t in before.values() if t.state == TrialState.RUNNING]
    assert len(failed) == 1  # the trial that was running

    again = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert again.returncode == 0, again.stderr
    after = trials_of(storage, "resumed")
    finished = [t for t in after if t.state == TrialState.COMPLETE]
    assert json.loads(again.stdout)["trials"] == len(finished) == 6  # not 6 more: the study went on
    for number, trial in done.items():  # what was done stays done, untouched
        assert after[number].state == TrialState.COMPLETE and after[number].value == trial.value
    retried = [t for t in finished if t.params == failed[0].params]
    assert len(retried) == 1 and retried[0].number > failed[0].number  # the interrupted trial ran again, once
    assert len(after) == 6 + 1  # six trials and the failed record, nothing lost, nothing twice


def test_a_kill_of_the_command_alone_stops_its_workers_and_requeues_the_running_trial(tmp_path):
    storage = f"sqlite:///{tmp_path}/studies.db"
    command = [
        *A1STUDIO,
        "tune",
        "--battery",
        str(tiny_battery(tmp_path, duration_s=STOPPED_TRIAL_S)),
        "--params",
        "kp_z",
        "--trials",
        "6",
        "--workers",
        "1",
        "--prune-after",
        "0",
        "--storage",
        storage,
        "--study",
        "killed",
    ]
    process, stderr = stop_while_running(command, storage, "killed", 1, lambda p: p.send_signal(signal.SIGTERM))
    assert process.returncode == 130, stderr
    assert "run the same command to continue the study" in stderr.strip().splitlines()[-1]
    trials = trials_of(storage, "killed")
    states = [t.state for t in trials]
    assert TrialState.RUNNING not in states and states.count(TrialState.FAIL) == 1  # the worker stopped its trial
    failed = next(t for t in trials if t.state == TrialState.FAIL)
    assert failed.params in [t.params for t in trials if t.state == TrialState.WAITING]  # queued again
    worker_pid = int(failed.user_attrs["worker"].rsplit(":", 1)[1])
    with pytest.raises(ProcessLookupError):  # no worker left behind
        os.kill(worker_pid, 0)


def test_the_bench_reports_trials_per_minute_per_core():
    p = subprocess.run(
        [*A1STUDIO, "bench", "--only", "tune", "--quick", "--json"], capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert p.returncode == 0, p.stderr
    figures = json.loads(p.stdout)
    assert figures["tune_trial_s"] > 0 and figures["tune_trial_cpu_s"] > 0
    assert figures["tune_trials_per_min_per_core"] == pytest.approx(60.0 / figures["tune_trial_s"])


def test_the_tuned_preset_is_the_batterys_preset_with_the_best_values(tmp_path):
    from optuna.distributions import FloatDistribution

    from a1studio.tune.battery import load_battery
    from a1studio.tune.report import Setting, write_preset

    battery = load_battery("trot-loaded")
    best = optuna.trial.create_trial(
        params={"trot.kp_roll": 210.0, "l1.gamma_z": 7000.0},
        value=3.5,
        distributions={
            "trot.kp_roll": FloatDistribution(60, 500, log=True),
            "l1.gamma_z": FloatDistribution(1250, 20000, log=True),
        },
    )
    best.number = 17
    path = write_preset(tmp_path, "s1", battery, Setting("best", best, [], []), "abc123")
    assert path == tmp_path / "presets" / "tuned-s1.toml"
    assert load_preset(str(path)) == load_preset("iros2021") | {"trot.kp_roll": 210.0, "l1.gamma_z": 7000.0}
    meta = tomllib.loads(path.read_text())["meta"]
    assert (meta["study"], meta["trial"], meta["battery"], meta["commit"], meta["based_on"]) == (
        "s1",
        17,
        "trot-loaded",
        "abc123",
        "iros2021",
    )
