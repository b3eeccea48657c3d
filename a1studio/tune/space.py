"""Search spaces from the parameter registry.

`--params kp_z,kd_z,gamma_z,...` names controller parameters by their full
registry name (`pd.kp_z`) or by their key alone (`kp_z`) when only one group
has it. `NAME=LO:HI` gives the range; otherwise it is the registry's range cut
to a window of ×/÷ `span` around the starting value (a given range must hold it), searched on a log scale
when the range is positive (gains act multiplicatively), linearly otherwise
(a start of 0, or a range through 0). Only controller numbers can be tuned:
not switches or choices, not the operator command, the payload, the pushes or
the simulated world.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from a1studio.live_params import LIVE_GROUPS
from a1studio.params import REGISTRY, SPECS, ParamError, ParamSpec, Value

DEFAULT_SPAN = 2.0  # the start is a hand-tuned setting: refine it (x/÷ 4 in nine gains draws mostly falls)


@dataclass(frozen=True)
class SearchDimension:
    """One tuned parameter: its registry name, the range searched (in its unit), log or linear."""

    name: str
    lo: float
    hi: float
    log: bool

    def contains(self, value: float) -> bool:
        """Whether `value` lies in the searched range."""
        return self.lo <= value <= self.hi

    def describe(self) -> str:
        """`pd.kp_z in [12.5, 200] 1/s^2 (log)`."""
        unit = f" {SPECS[self.name].unit}" if SPECS[self.name].unit else ""
        return f"{self.name} in [{self.lo:.4g}, {self.hi:.4g}]{unit} ({'log' if self.log else 'linear'})"


def _refusal(s: ParamSpec) -> str | None:
    """Why `s` cannot be tuned, or None."""
    if s.group in LIVE_GROUPS:
        return f"parameter {s.name!r} is not a controller parameter (group {s.group!r})"
    if s.kind != "float":
        return f"parameter {s.name!r} is a {s.kind}, only numbers can be tuned"
    return None


def resolve_name(text: str) -> ParamSpec:
    """The spec of a tunable parameter named in full or by its key (the one tunable parameter with that key);
    ParamError names the problem."""
    matches = [SPECS[text]] if text in SPECS else [s for s in REGISTRY if s.key == text]
    if not matches:
        raise ParamError(f"unknown parameter {text!r} (not in the registry; e.g. kp_z or pd.kp_z)")
    tunable = [s for s in matches if _refusal(s) is None]
    if len(tunable) > 1:
        raise ParamError(f"parameter {text!r} is ambiguous: {', '.join(s.name for s in tunable)}")
    if not tunable:
        raise ParamError(str(_refusal(matches[0])))
    return tunable[0]


def _range(text: str, s: ParamSpec) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise ParamError(f"{s.name}: expected a range LO:HI, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and s.lo <= lo < hi <= s.hi):
        raise ParamError(f"{s.name}: range {text} must lie within {s.range_text()} with LO < HI")
    return lo, hi


def search_space(text: str, start: Mapping[str, Value], span: float = DEFAULT_SPAN) -> tuple[SearchDimension, ...]:
    """Parse `--params` (comma-separated, `NAME` or `NAME=LO:HI`) around the starting values."""
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise ParamError("no parameters named (e.g. --params kp_z,kd_z,gamma_z)")
    dimensions: list[SearchDimension] = []
    for item in items:
        name, _, given = item.partition("=")
        s = resolve_name(name.strip())
        if any(d.name == s.name for d in dimensions):
            raise ParamError(f"parameter {s.name!r} is named twice")
        value = float(start[s.name])
        if given:
            lo, hi = _range(given, s)
            if not lo <= value <= hi:
                raise ParamError(f"{s.name}: range {given} must contain the starting value {value:g}")
        else:
            lo, hi = (max(s.lo, value / span), min(s.hi, value * span)) if value > 0 else (s.lo, s.hi)
            if not lo < hi:
                raise ParamError(f"{s.name}: no range to search around {value:g} (give one: {s.name}=LO:HI)")
        dimensions.append(SearchDimension(s.name, lo, hi, lo > 0))
    return tuple(dimensions)
