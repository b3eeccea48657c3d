"""`a1studio robustness`: the battery in seeded random worlds, the CSV, the JSON and the report agree."""

import csv
import json
import subprocess
import sys
from dataclasses import replace

import pytest

from a1studio.robustness import MAX_TILT_DEG, battery, run_case
from a1studio.sim.randomize import RANGES

A1STUDIO = [sys.executable, "-m", "a1studio.cli"]


def test_the_battery_is_the_issues_list():
    names = [case.name for case in battery(quick=False)]
    assert names == [
        "stand 6 kg",
        "walk forward 6 kg",
        "walk backward 6 kg",
        "walk left 6 kg",
        "walk right 6 kg",
        "trot 0.3 m/s 0 kg",
        "trot 0.3 m/s 6 kg",
        "trot 0.5 m/s 0 kg",
        "trot 0.5 m/s 6 kg",
        "trot 0.3 m/s, 60 N push",
    ]
    push = battery(quick=False)[-1].scenario.pushes[0]
    assert abs(push.force_n[1]) == 60.0 and push.duration_s > 0


def test_a_run_is_determined_by_its_seed():
    case = battery(quick=True)[1]
    case = replace(case, scenario=replace(case.scenario, duration_s=1.5))
    first = run_case(case, "adaptive", "realistic", 11)
    assert run_case(case, "adaptive", "realistic", 11) == first
    other = run_case(case, "adaptive", "realistic", 12)
    assert other["foot_friction"] != first["foot_friction"] and other["z_err_rms_m"] != first["z_err_rms_m"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    p = subprocess.run(
        [
            *A1STUDIO,
            "robustness",
            "--worlds",
            "2",
            "--quick",
            "--json",
            "--workers",
            "2",
            "--world",
            "realistic",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout), p.stderr


def test_quick_run_with_two_worlds_json_matches_the_csv(quick_run):
    out, summary, stderr = quick_run
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert summary["worlds"] == 2 and summary["world"] == "realistic" and summary["runs"] == len(rows) == 2 * 10 * 2
    assert {(r["world_seed"], r["controller"]) for r in rows} == {
        (s, c) for s in ("0", "1") for c in ("baseline", "adaptive")
    }
    for r in rows:
        fell = r["fell"] == "True"
        tilt_ok = float(r["roll_err_max_deg"]) < MAX_TILT_DEG and float(r["pitch_err_max_deg"]) < MAX_TILT_DEG
        assert (r["passed"] == "True") == (not fell and tilt_ok)
        assert RANGES.foot_friction[0] <= float(r["foot_friction"]) <= RANGES.foot_friction[1]
        assert r["terrain"] == "rough" and float(r["latency_ticks"]) in (0.0, 1.0, 2.0, 3.0)
    for controller in ("baseline", "adaptive"):
        mine = [r["passed"] == "True" for r in rows if r["controller"] == controller]
        assert summary[f"{controller}_pass_rate"] == pytest.approx(sum(mine) / len(mine))
    assert [e["scenario"] for e in summary["scenarios"]] == [c.name for c in battery(quick=True)]
    for entry in summary["scenarios"]:
        adaptive = [r for r in rows if r["scenario"] == entry["scenario"] and r["controller"] == "adaptive"]
        assert entry["adaptive_pass_rate"] == pytest.approx(sum(r["passed"] == "True" for r in adaptive) / 2)
        assert entry["adaptive_falls"] == sum(r["fell"] == "True" for r in adaptive)
    # the same world in every scenario of a seed
    assert len({r["foot_friction"] for r in rows if r["world_seed"] == "0"}) == 1
    assert "[" in stderr and "40/40" in stderr  # the progress bar


def test_quick_run_writes_the_report_and_plots(quick_run):
    out, summary, _ = quick_run
    report = (out / "report.md").read_text()
    assert "a1studio robustness --worlds 2 --quick" in report and summary["commit"].split()[0] in report
    assert "`realistic`" in report and "| stand 6 kg |" in report
    for png in ("pass_rate_and_worst_case.png", "error_distributions.png"):
        assert (out / png).stat().st_size > 10_000 and f"({png})" in report


def test_bad_counts_are_refused():
    for flag in ("--worlds", "--workers"):
        p = subprocess.run([*A1STUDIO, "robustness", flag, "0"], capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and flag in p.stderr
