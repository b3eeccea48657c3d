"""The command line, as a user runs it."""

import json
import subprocess
import sys

import pytest

A1STUDIO = [sys.executable, "-m", "a1studio.cli"]


def run(*args):
    return subprocess.run([*A1STUDIO, *args], capture_output=True, text=True, timeout=120)


def test_scenario_prints_one_json_object_with_every_key():
    p = run("scenario", "--duration", "1.5", "--json")
    assert p.returncode == 0, p.stderr
    result = json.loads(p.stdout)
    for key in (
        "controller",
        "gait",
        "payload_kg",
        "duration_s",
        "fell",
        "z_err_rms_m",
        "z_err_max_m",
        "z_err_final_m",
        "pitch_err_max_deg",
        "roll_err_max_deg",
        "forward_m",
        "lateral_m",
        "yaw_change_deg",
        "torque_saturation_frac",
        "tick_us_p50",
        "tick_us_p99",
        "real_time_factor",
        "theta_hat_final",
        "u2_final",
    ):
        assert key in result, key
    assert result["controller"] == "baseline" and result["fell"] is False


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--gait", "gallop"], "--gait"),
        (["--controller", "mpc"], "--controller"),
        (["--payload-offset", "1,2"], "--payload-offset"),
        (["--push", "0,60,0@x:1"], "--push"),
        (["--duration", "nan"], "--duration"),
        (["--set", "qp.mu=7"], "qp.mu"),
        (["--payload", "40"], "--payload"),
        (["--preset", "no_such_preset"], "no_such_preset"),
        (["--goal", "1"], "--goal"),
        (["--goal", "1,0.5,x"], "--goal"),
        (["--goal", "1,0.5", "--vx", "0.1"], "--goal"),
    ],
)
def test_bad_flag_values_exit_nonzero_with_one_line_naming_the_flag(args, flag):
    p = run("scenario", "--duration", "0.5", *args)
    assert p.returncode == 2
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and flag in lines[0], p.stderr


def test_scenario_with_a_goal_reports_how_far_from_it_the_robot_ended():
    p = run("scenario", "--goal=0.1,-0.05,-5", "--duration", "1.0", "--json")
    assert p.returncode == 0, p.stderr
    result = json.loads(p.stdout)
    assert result["goal"] == [0.1, -0.05, -5.0]
    assert 0.0 < result["goal_err_m"] <= 0.12 and 0.0 <= result["goal_yaw_err_deg"] <= 6.0
    assert result["goal_reached"] in (True, False) and result["vx_err_rms_mps"] is None


def test_bench_prints_every_controller_figure_as_json():
    p = run("bench", "--only", "controller", "--quick", "--json")
    assert p.returncode == 0, p.stderr
    figures = json.loads(p.stdout)
    for key in (
        "qp_solve_us_p50",
        "baseline_tick_us_p50",
        "baseline_tick_us_p99",
        "adaptive_tick_us_p50",
        "adaptive_tick_us_p99",
        "closed_loop_rtf",
    ):
        assert figures[key] > 0, key


def test_bench_markdown_writes_the_report_and_the_raw_json_beside_it(tmp_path):
    p = run("bench", "--only", "controller", "--quick", "--markdown", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    raw = json.loads((tmp_path / "BENCHMARKS.json").read_text())
    report = (tmp_path / "BENCHMARKS.md").read_text()
    assert raw["command"].startswith("a1studio bench") and "--markdown" in raw["command"]
    assert f"`{raw['command']}`" in report and raw["commit"] in report  # provenance: commit and command
    for key in raw["figures"]:
        assert f"| `{key}` |" in report, key
    assert f"{raw['figures']['closed_loop_rtf']:.1f} ×" in report  # the table is the JSON's, not typed
