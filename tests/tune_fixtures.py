"""A tiny battery for the tune tests: two short stands in random worlds around `ideal` (a trial takes seconds)."""

from __future__ import annotations

from pathlib import Path

TINY_BATTERY = """
[battery]
preset = "iros2021"
controller = "adaptive"
world = "ideal"
seeds = [1]
heldout_seeds = [7]
duration_s = 1.3

[[scenario]]
name = "stand 6 kg"
payload_kg = 6.0

[[scenario]]
name = "stand 3 kg"
payload_kg = 3.0

[[heldout]]
name = "stand 4 kg"
payload_kg = 4.0
"""


def tiny_battery(directory: Path, duration_s: float = 1.3) -> Path:
    """Write the tiny battery, its scenarios `duration_s` long, into `directory`; returns its path."""
    path = directory / "tiny.toml"
    path.write_text(TINY_BATTERY.replace("duration_s = 1.3", f"duration_s = {duration_s}"))
    return path
