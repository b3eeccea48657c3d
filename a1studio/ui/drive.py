"""Drive input: keyboard hotkeys and a hold-able pad that move the velocity command.

Viser reports key-down only (no key-up), so a key-down moves the command one
step and, once no key or pad input has come for `hold_s`, the command decays
linearly back to zero over `decay_s`. A value typed into a slider is not a
drive input and stays where it is put. Axes: vx (forward, heading frame)
[m/s], vy (left) [m/s], wz (yaw rate, counter-clockwise) [rad/s]; their
limits are what the current gait is measured to hold (`a1studio.drive_limits`):
a key step and the pad are fractions of them, no drive input goes beyond them,
and a command beyond them after a gait change (or from any other source) is
brought back inside them with a message (`enforce_limits`, every `tick`).
The controller holds still in `stand`
whatever the speed command, so a drive input given while standing also
switches the gait to `walk` (a person pressing W expects the robot to go).
A robot with its own wireless remote adds a "Drive source" choice (Page /
Remote, `ui/remote_drive.py`); while it is Remote the sticks drive and the
page's keys and pad are ignored.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Literal

import viser

from a1studio.drive_limits import GaitLimits, gait_limits
from a1studio.params import spec
from a1studio.session import Session
from a1studio.ui.remote_drive import SOURCES, RemoteDrive, remote_of
from a1studio.ui.widgets import Guard

AXIS_PARAMS = {"vx": "command.vx_mps", "vy": "command.vy_mps", "wz": "command.wz_radps"}
# (label, hotkey, axis, sign)
KEYS: tuple[tuple[str, Literal["W", "S", "A", "D", "Q", "E"], str, int], ...] = (
    ("Forward", "W", "vx", +1),
    ("Back", "S", "vx", -1),
    ("Left", "A", "vy", +1),
    ("Right", "D", "vy", -1),
    ("Turn left", "Q", "wz", +1),
    ("Turn right", "E", "wz", -1),
)
PAD_ICONS = {
    "Forward": viser.Icon.ARROW_UP,
    "Back": viser.Icon.ARROW_DOWN,
    "Left": viser.Icon.ARROW_LEFT,
    "Right": viser.Icon.ARROW_RIGHT,
    "Turn left": viser.Icon.ROTATE_2,
    "Turn right": viser.Icon.ROTATE_CLOCKWISE_2,
}


@dataclass(frozen=True)
class DriveConfig:
    """How the drive input behaves (see module docstring)."""

    key_step_fraction: float = 0.25  # of the gait's limit, per key-down
    pad_fraction: float = 0.8  # of the gait's limit, while a pad button is held
    hold_s: float = 0.4
    decay_s: float = 0.4  # from the axis limit to zero


class DriveInput:
    """Turns key-downs and pad holds into velocity parameters, with decay."""

    def __init__(self, session: Session, config: DriveConfig = DriveConfig()):
        self.session = session
        self.config = config
        self._last_input_s: dict[str, float] = {}
        self._last_tick_s = time.monotonic()
        self._lock = threading.Lock()
        read = remote_of(session)
        self.remote = RemoteDrive(session, read) if read is not None else None

    @property
    def page_drives(self) -> bool:
        """The page's pad and keys drive (no remote, or the Drive source is Page)."""
        return self.remote is None or self.remote.source == "page"

    def key(self, axis: str, sign: int, now_s: float | None = None) -> None:
        """One key-down: move the axis one step toward `sign`."""
        if not self.page_drives:
            return
        current = float(self.session.params[AXIS_PARAMS[axis]])
        if current * sign < 0:
            current = 0.0
        step = self._limits().scaled(axis, sign * self.config.key_step_fraction)
        self._set(axis, current + step, now_s, "keyboard")

    def pad(self, axis: str, sign: int, now_s: float | None = None) -> None:
        """A pad button is held: command a fixed fraction of the gait's limit."""
        if not self.page_drives:
            return
        self._set(axis, self._limits().scaled(axis, sign * self.config.pad_fraction), now_s, "pad")

    def _limits(self) -> GaitLimits:
        return gait_limits(str(self.session.params["command.gait"]))

    def range(self, axis: str) -> tuple[float, float]:
        """(lowest, highest) command of `axis` the current gait holds."""
        return self._limits().range(axis)

    def bounds(self, name: str) -> tuple[float, float] | None:
        """The range the current gait holds of parameter `name` if it is a drive axis (`command.vx_mps`, ...)."""
        axis = next((a for a, n in AXIS_PARAMS.items() if n == name), None)
        return None if axis is None else self.range(axis)

    def stop(self) -> None:
        """Zero the speed command and drop any held key or button."""
        with self._lock:
            self._last_input_s.clear()
        self.session.update_params({name: 0.0 for name in AXIS_PARAMS.values()}, "page")

    def _set(self, axis: str, value: float, now_s: float | None, source: str) -> None:
        with self._lock:
            self._last_input_s[axis] = time.monotonic() if now_s is None else now_s
        if value != 0.0 and self.session.params["command.gait"] == "stand":
            self.session.set_param("command.gait", "walk", source)
        lo, hi = self.range(axis)
        self.session.set_param(AXIS_PARAMS[axis], min(max(value, lo), hi), source)

    def enforce_limits(self) -> None:
        """Bring a command beyond what the current gait holds back to its limit, with a message (a gait change, a
        value set by a preset or the API)."""
        gait = str(self.session.params["command.gait"])
        for axis, name in AXIS_PARAMS.items():
            current = float(self.session.params[name])
            lo, hi = self.range(axis)
            if not lo <= current <= hi:
                limited = min(max(current, lo), hi)
                self.session.set_param(name, limited, "limit")
                self.session.messages.add(
                    "warning",
                    f"{spec(name).label}: {current:+.2f} {spec(name).unit} is "
                    f"more than {gait} holds; set {limited:+.2f}",
                )

    def tick(self, now_s: float | None = None) -> None:
        """Keep the command inside the gait's limits, decay axes whose last input is older than `hold_s` (or follow
        the remote's sticks); call it 20-60 times a second."""
        self.enforce_limits()
        if self.remote is not None:
            self.remote.tick()
            if not self.page_drives:
                with self._lock:
                    self._last_input_s.clear()  # nothing of the page's to decay: the sticks drive
                return
        now = time.monotonic() if now_s is None else now_s
        dt = max(now - self._last_tick_s, 0.0)
        self._last_tick_s = now
        with self._lock:
            stale = [a for a, t in self._last_input_s.items() if now - t > self.config.hold_s]
        for axis in stale:
            name = AXIS_PARAMS[axis]
            current = float(self.session.params[name])
            drop = spec(name).hi * dt / self.config.decay_s
            value = 0.0 if abs(current) <= drop else current - drop * (1 if current > 0 else -1)
            if value != current:
                self.session.set_param(name, value, "decay")
            if value == 0.0:
                with self._lock:
                    self._last_input_s.pop(axis, None)


def build_joystick(gui: viser.GuiApi, drive: DriveInput, guard: Guard) -> None:
    """Hotkeys W/S, A/D, Q/E and Space (stop), plus hold-able pad buttons."""
    gui.add_markdown(
        "Hold a pad button, or press **W/S** (forward/back), **A/D** (sideways), **Q/E** (turn), **Space** (stop)."
    )
    for label, hotkey, axis, sign in KEYS:
        command = gui.add_command(
            f"Drive: {label.lower()}", hotkey=hotkey, description=f"{axis} {'+' if sign > 0 else '-'} one step"
        )
        command.on_trigger(guard(f"key {hotkey}", lambda _e, a=axis, s=sign: drive.key(a, s)))
    gui.add_command("Drive: stop", hotkey="space", description="zero the speed command").on_trigger(
        guard("key Space", lambda _e: drive.stop())
    )
    for label, hotkey, axis, sign in KEYS:
        button = gui.add_button(f"{label} ({hotkey})", icon=PAD_ICONS[label])
        button.on_hold(guard(f"pad {label}", lambda _e, a=axis, s=sign: drive.pad(a, s)), callback_hz=20.0)
    gui.add_button("Stop (Space)", icon=viser.Icon.PLAYER_STOP, color="red").on_click(
        guard("stop", lambda _e: drive.stop())
    )
    if drive.remote is not None:
        remote = drive.remote
        source = gui.add_dropdown(
            "Drive source",
            tuple(SOURCES),
            initial_value="Page",
            hint="Page: this pad and the keys; Remote: the robot's own wireless remote's sticks",
        )
        source.on_update(
            guard(
                "drive source",
                lambda e: setattr(remote, "source", SOURCES[e.target.value]),
                shown=lambda: next(label for label, s in SOURCES.items() if s == remote.source),
            )
        )
