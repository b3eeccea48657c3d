"""What a scenario measures: velocity and yaw tracking, and nothing at all for a run that fell before settling."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

from a1studio.reproduce import Case, write_report
from a1studio.scenarios import ERROR_METRICS, SETTLE_S, Scenario, run_scenario
from a1studio.sim_extras import Push


def test_standing_still_tracks_a_zero_command():
    r = run_scenario(Scenario(duration_s=2.0, vx_mps=0.3, wz_radps=0.5))  # standing ignores the speed command
    assert r["vx_err_rms_mps"] < 2e-3 and r["vy_err_rms_mps"] < 2e-3 and r["wz_err_rms_radps"] < 2e-3
    assert r["yaw_err_max_deg"] < 0.1


def test_walking_tracks_the_commanded_velocity_and_yaw():
    forward = run_scenario(Scenario(gait="walk", vx_mps=0.1, duration_s=5.0))
    assert forward["vx_err_rms_mps"] < 0.02 and forward["vy_err_rms_mps"] < 0.02
    assert forward["yaw_err_max_deg"] < 1.0
    turning = run_scenario(Scenario(gait="walk", wz_radps=0.3, duration_s=5.0))
    assert turning["wz_err_rms_radps"] < 0.02 and turning["yaw_err_max_deg"] < 2.0


def test_a_pull_the_walk_cannot_hold_shows_as_velocity_and_yaw_error():
    r = run_scenario(Scenario(gait="walk", vx_mps=0.1, duration_s=5.0, pushes=[Push((-30.0, 0.0, 0.0), 1.0, 4.0)]))
    assert r["fell"] and r["simulated_s"] > SETTLE_S + 0.5  # fell after settling: its errors were measured
    assert r["vx_err_rms_mps"] > 0.1 and r["yaw_err_max_deg"] > 1.0


def test_a_run_that_falls_before_settling_measured_nothing():
    r = run_scenario(Scenario(duration_s=2.0, pushes=[Push((0.0, 600.0, 0.0), 0.3, 0.4, point="top")]))
    assert r["fell"] and r["simulated_s"] < SETTLE_S
    assert all(r[m] is None for m in ERROR_METRICS)


def test_the_cli_prints_null_for_a_fall_before_settling():
    out = subprocess.run(
        [sys.executable, "-m", "a1studio.cli", "scenario", "--duration", "2", "--push", "0,600,0@0.3:0.4", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert '"z_err_max_m": null' in out.stdout
    assert json.loads(out.stdout)["pitch_err_max_deg"] is None


def test_the_reproduction_csv_writes_nan_for_what_was_not_measured(tmp_path):
    fallen = run_scenario(Scenario(duration_s=1.5, pushes=[Push((0.0, 600.0, 0.0), 0.3, 0.4, point="top")]))
    standing = run_scenario(Scenario(duration_s=1.5))
    case = Case("stand 0 kg", "stand", "", Scenario())
    write_report(
        tmp_path,
        [case],
        {("stand 0 kg", "baseline"): fallen, ("stand 0 kg", "adaptive"): standing},
        command="a1studio reproduce --test",
    )
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert math.isnan(float(rows[0]["z_err_max_m"])) and rows[0]["fell"] == "True"
    assert float(rows[1]["z_err_max_m"]) == standing["z_err_max_m"]
    assert "fell at" in (tmp_path / "report.md").read_text()


def test_the_tilt_after_a_switch_counts_from_the_switch_on():
    push = Push((0.0, 30.0, 0.0), 1.2, 0.2)  # rolls the standing robot before the switch
    switched = run_scenario(Scenario(controller="adaptive", adaptive_at_s=2.5, duration_s=3.5, pushes=[push]))
    assert not switched["fell"] and switched["roll_err_max_deg"] > 1.0
    assert 0.0 < switched["roll_err_max_after_switch_deg"] < 0.5 * switched["roll_err_max_deg"]
    assert switched["pitch_err_max_after_switch_deg"] <= switched["pitch_err_max_deg"]
    unswitched = run_scenario(Scenario(controller="adaptive", duration_s=1.5))
    assert unswitched["roll_err_max_after_switch_deg"] is None
