"""The committed tuning study (docs/tuning/): its JSON, report, tuned preset and the README's figures agree."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

from a1studio.params import load_preset

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "tuning"


def _summary() -> dict:
    return json.loads((DOCS / "summary.json").read_text())


def test_the_committed_preset_is_the_best_trial_on_the_starting_preset():
    data = _summary()
    path = ROOT / data["preset"]
    assert load_preset(str(path)) == load_preset(data["preset_start"]) | data["best_params"]
    meta = tomllib.loads(path.read_text())["meta"]
    assert (meta["study"], meta["trial"], meta["battery"], meta["commit"]) == (
        data["study"],
        data["best_trial"],
        data["battery"],
        data["commit"],
    )


def test_the_report_and_the_readme_quote_the_committed_figures():
    data = _summary()
    report = (DOCS / "report.md").read_text()
    assert f"`a1studio tune --battery {data['battery']}" in report and data["commit"] in report
    assert f"**{data['trials']} trials** ({data['pruned']} pruned" in report
    assert f"cost **{data['best_cost']:.4g}** against the start's {data['start_cost']:.4g}" in report
    assert f"held out **{data['heldout_best_cost']:.4g}** against {data['heldout_start_cost']:.4g}" in report
    readme = re.sub(r"\s+", " ", (ROOT / "README.md").read_text())
    assert (
        f"cost {data['best_cost']:.3f} against the start's {data['start_cost']:.3f} "
        f"(× {data['best_cost'] / data['start_cost']:.2f})"
    ) in readme
    assert (
        f"held out {data['heldout_best_cost']:.2f} against {data['heldout_start_cost']:.2f} with "
        f"{data['heldout_best_falls']} fall(s) against {data['heldout_start_falls']}"
    ) in readme
