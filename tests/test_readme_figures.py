"""The README's result figures are the committed reproduction's (docs/reproduction/results.csv), not typed by hand."""

from __future__ import annotations

import csv
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _results() -> dict[tuple[str, str], dict[str, str]]:
    with (ROOT / "docs" / "reproduction" / "results.csv").open() as f:
        return {(row["case"], row["controller"]): row for row in csv.DictReader(f)}


def _summary() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("Results in short")
    end = text.find("\n\n", start)
    return re.sub(r"\s+", " ", text[start : end if end >= 0 else len(text)])


def cm(row: dict[str, str], column: str) -> str:
    return f"{100 * float(row[column]):.1f} cm"


def test_the_readme_summary_quotes_the_committed_csv():
    r, summary = _results(), _summary()
    assert f"baseline sags {cm(r['stand 6 kg', 'baseline'], 'z_err_final_m')}" in summary
    assert f"the adaptive controller {cm(r['stand 6 kg', 'adaptive'], 'z_err_final_m')}" in summary
    heavy = [f"stand {kg} kg" for kg in (11, 12, 14)]
    assert all(r[case, "baseline"]["fell"] == "True" for case in heavy)  # "the baseline collapses"
    assert max(float(r[case, "adaptive"]["z_err_max_m"]) for case in heavy) < 0.01  # "within 1 cm"
    walk_b, walk_a = r["walk forward 6 kg", "baseline"], r["walk forward 6 kg", "adaptive"]
    assert f"baseline {cm(walk_b, 'z_err_max_m')} height error" in summary
    assert f"adaptive {cm(walk_a, 'z_err_max_m')} and {float(walk_a['pitch_err_max_deg']):.1f}° pitch" in summary
    for case in (
        "all directions: forward 6 kg",
        "all directions: backward 6 kg",
        "all directions: left 6 kg",
        "all directions: right 6 kg",
        "all directions: turning 6 kg",
        "slope 6 kg + varying vertical force",
    ):
        assert r[case, "adaptive"]["fell"] == "False", case  # "walks ... and climbs the slope"
    assert r["slope 6 kg + varying vertical force", "baseline"]["fell"] == "True"  # "where the baseline falls"


def test_the_committed_report_names_its_commit_and_command():
    report = (ROOT / "docs" / "reproduction" / "report.md").read_text()
    assert re.search(r"Generated from commit `[0-9a-f]{40}(-dirty)?` by `a1studio reproduce[^`]*`", report)
