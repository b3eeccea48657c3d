"""Parameter changes between UI threads and the control loop, applied at tick boundaries, all or nothing.

UI threads write into the `ParamStore` (`set`, `update`), each change with
its source (who: "page", "keyboard", "preset", ...); the loop calls
`take_change` at a tick boundary and `apply` with what it got: one version
of the values at once (`taken_sources` says who set each value since the
previous take). The controller's part of a change is all or nothing:
when the controller refuses it (ValueError), its parameters are put back in
the store (so the page shows what runs), the refusal is reported, and the
live groups (operator command, payload, push, simulated world, fall limits) of the same
change still apply.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Set

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.params import ParamStore, Value, spec

LIVE_GROUPS = ("command", "payload", "push", "sim", "fall")  # read every change; never reconfigure the controller


def command_from(values: dict[str, Value]) -> Command:
    """The operator command in a set of parameter values."""
    return Command(
        float(values["command.vx_mps"]),
        float(values["command.vy_mps"]),
        float(values["command.wz_radps"]),
        float(values["command.height_m"]),
        str(values["command.gait"]),
    )


class LiveParams:
    """The store, the values the loop applied, and the latency of the latest change [ticks]."""

    def __init__(self, store: ParamStore, report: Callable[[str, str], None]):
        self.store = store
        self._report = report
        self._lock = threading.Lock()
        self.applied: dict[str, Value] = store.snapshot()
        self._seen_version = store.version
        self._set_tick = 0
        self._sources: dict[str, str] = {}  # who set each value since the last take
        self.taken_sources: dict[str, str] = {}  # ... as of the last take
        self.apply_ticks = 0  # control ticks from the latest change to its application

    def set(self, name: str, value: object, tick: int, source: str = "api") -> tuple[Value, bool]:
        """Change one parameter (numbers clamped into range, and said so); raises ParamError."""
        with self._lock:
            accepted, clamped = self.store.set(name, value)
            self._set_tick = tick
            self._sources[spec(name).name] = source
        if clamped:
            s = spec(name)
            self._report("warning", f"{s.label or s.name}: {value} is outside {s.range_text()}; set to {accepted:g}")
        return accepted, clamped

    def update(self, values: dict[str, Value], tick: int, source: str = "api") -> None:
        """Change several validated parameters in one step (e.g. a preset)."""
        with self._lock:
            self.store.update(values)
            self._set_tick = tick
            self._sources |= dict.fromkeys(values, source)

    def update_if(self, values: dict[str, Value], expected: Mapping[str, Value], tick: int, source: str) -> bool:
        """Like `update`, but only while every parameter in `expected` still holds its value there (a drive
        source that must never overwrite another input's); returns whether it changed them."""
        with self._lock:
            if any(self.store[name] != value for name, value in expected.items()):
                return False
            self.store.update(values)
            self._set_tick = tick
            self._sources |= dict.fromkeys(values, source)
        return True

    def take_change(self, tick: int) -> dict[str, Value] | None:
        """The values of a new version since the last call, or None (loop thread)."""
        with self._lock:
            version, values = self.store.snapshot_if_changed(self._seen_version)
            set_tick = self._set_tick
            if values is not None:
                self.taken_sources, self._sources = self._sources, {}
        if values is None:
            return None
        self._seen_version = version
        self.apply_ticks = tick - set_tick
        return values

    def apply(self, values: dict[str, Value], controller: Controller) -> Set[str]:
        """Apply `values` to `controller` (all or nothing) and return the names that changed."""
        changed = {k for k, v in values.items() if self.applied.get(k) != v}
        controller_keys = {k for k in changed if not k.startswith(LIVE_GROUPS)}
        if controller_keys:
            try:
                controller.configure(ControllerConfig.from_values(values))
            except ValueError as err:
                kept = {k: self.applied[k] for k in controller_keys}
                values = values | kept
                changed -= controller_keys
                self.store.update(kept)
                self._report("error", f"change of {', '.join(sorted(controller_keys))} refused, nothing changed: {err}")
        self.applied = values
        return changed
