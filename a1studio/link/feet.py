"""Foot-force calibration of one A1: raw sensor counts -> newtons, and the per-robot TOML file.

The A1's foot sensors report raw counts with a per-foot offset. With the
robot held in the air the mean reading of each foot is its zero; standing
still on all four feet, each foot's scale [N/count] is chosen so that it
reads its share of the weight (the shares come from statics, see
`a1studio.link.calibrate.static_foot_loads_n`).

Newtons = max(raw - zero, 0) * scale (a reading below the zero is 0 N).

File (``--feet FILE``)::

    robot = "a1-lab"                        # free text
    [feet]                                  # order FR, FL, RR, RL
    zero_counts = [135.2, -40.8, 88.1, 12.0]
    newton_per_count = [0.48, 0.56, 0.42, 0.51]
    [provenance]                            # how it was measured (informative)
    zero_samples = 500
    scale_samples = 500
    scale_mass_kg = 12.45
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from a1studio.robot import LEG_NAMES

MAX_NEWTON_PER_COUNT = 100.0
MIN_LOAD_COUNTS = 5.0  # a standing foot must read at least this far above its zero


class CalibrationError(ValueError):
    """A calibration file or measurement that cannot be used (the message says why)."""


@dataclass(frozen=True)
class FootCalibration:
    """Per foot (FR, FL, RR, RL): the zero [counts] and, once scaled, the scale [N/count]."""

    zero_counts: tuple[float, float, float, float]
    newton_per_count: tuple[float, float, float, float] | None = None
    robot: str = ""
    provenance: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """Zeros and scales: readings can be turned into newtons."""
        return self.newton_per_count is not None

    def newtons(self, raw_counts) -> np.ndarray:
        """Foot forces [N] of raw readings (4,); requires a scaled calibration."""
        if self.newton_per_count is None:
            raise CalibrationError("the foot calibration has zeros but no scale yet (run calibrate-feet scale)")
        offset = np.asarray(raw_counts, dtype=float) - np.asarray(self.zero_counts)
        return np.maximum(offset, 0.0) * np.asarray(self.newton_per_count)


def _four_numbers(value, what: str, positive: bool = False) -> tuple[float, float, float, float]:
    if (
        not isinstance(value, list)
        or len(value) != 4
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    ):
        raise CalibrationError(f"{what}: expected 4 finite numbers (FR, FL, RR, RL), got {value!r}")
    if positive and not all(0.0 < v <= MAX_NEWTON_PER_COUNT for v in value):
        raise CalibrationError(f"{what}: expected scales in (0, {MAX_NEWTON_PER_COUNT:g}] N/count, got {value!r}")
    return tuple(float(v) for v in value)  # type: ignore[return-value]


def load_calibration(path: Path | str) -> FootCalibration:
    """Read a calibration file; raises CalibrationError with the file name on anything wrong."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise CalibrationError(f"{path}: cannot read ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise CalibrationError(f"{path}: not valid TOML ({err})") from None
    feet = doc.get("feet")
    if not isinstance(feet, dict) or "zero_counts" not in feet:
        raise CalibrationError(f"{path}: no [feet] table with zero_counts (run calibrate-feet zero)")
    unknown = set(feet) - {"zero_counts", "newton_per_count"}
    if unknown:
        raise CalibrationError(f"{path}: unknown key(s) in [feet]: {', '.join(sorted(unknown))}")
    try:
        zero = _four_numbers(feet["zero_counts"], "zero_counts")
        scale = (
            _four_numbers(feet["newton_per_count"], "newton_per_count", positive=True)
            if "newton_per_count" in feet
            else None
        )
    except CalibrationError as err:
        raise CalibrationError(f"{path}: {err}") from None
    return FootCalibration(zero, scale, str(doc.get("robot", "")), dict(doc.get("provenance", {})))


def save_calibration(calibration: FootCalibration, path: Path | str) -> Path:
    """Write `calibration` as a TOML file (format in the module docstring); returns the path."""
    doc: dict = {"robot": calibration.robot, "feet": {"zero_counts": list(calibration.zero_counts)}}
    if calibration.newton_per_count is not None:
        doc["feet"]["newton_per_count"] = list(calibration.newton_per_count)
    if calibration.provenance:
        doc["provenance"] = dict(calibration.provenance)
    path = Path(path)
    path.write_text("# a1studio foot-force calibration (feet in the order FR, FL, RR, RL)\n" + tomli_w.dumps(doc))
    return path


def zero_from_samples(raw_samples: np.ndarray, robot: str = "") -> FootCalibration:
    """The zero of each foot: the mean of readings (n, 4) taken with the robot in the air."""
    raw = np.asarray(raw_samples, dtype=float)
    if raw.ndim != 2 or raw.shape[1] != 4 or len(raw) == 0:
        raise CalibrationError(f"expected foot readings of shape (n, 4), got {raw.shape}")
    return FootCalibration(tuple(raw.mean(axis=0).tolist()), None, robot, {"zero_samples": len(raw)})


def scale_from_samples(
    zeroed: FootCalibration, raw_samples: np.ndarray, shares_n: np.ndarray, mass_kg: float
) -> FootCalibration:
    """Add per-foot scales from readings (n, 4) taken standing still, so that each foot reads
    its share `shares_n` (4,) [N] of the weight of `mass_kg`."""
    raw = np.asarray(raw_samples, dtype=float)
    load_counts = raw.mean(axis=0) - np.asarray(zeroed.zero_counts)
    for leg, (counts, share) in enumerate(zip(load_counts, shares_n, strict=True)):
        if counts < MIN_LOAD_COUNTS or share <= 0.0:
            raise CalibrationError(
                f"foot {LEG_NAMES[leg]} reads {counts:.1f} counts above its zero (share "
                f"{share:.1f} N): is the robot standing still on all four feet?"
            )
    fr, fl, rr, rl = (float(v) for v in shares_n / load_counts)
    scale = (fr, fl, rr, rl)
    if not all(0.0 < s <= MAX_NEWTON_PER_COUNT for s in scale):
        raise CalibrationError(f"scales {scale} N/count are out of range: check the zero and the stance")
    provenance = dict(zeroed.provenance, scale_samples=len(raw), scale_mass_kg=float(mass_kg))
    return FootCalibration(zeroed.zero_counts, scale, zeroed.robot, provenance)
