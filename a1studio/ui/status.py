"""The Status panel: loop readout, messages for the page, and the simulation controls (the link's
readout is in the Robot panel, `ui/robot_link.py`)."""

from __future__ import annotations

import re
import time

import viser

from a1studio.session import SPEEDS, Session
from a1studio.ui.widgets import Guard

SPEED_LABELS = {f"{s:g}x": s for s in SPEEDS}
MARKDOWN_SPECIAL = re.compile(r"([\\`*_{}\[\]()<>#+\-.!|~])")


def escape_markdown(text: str) -> str:
    """`text` shown as it is in a markdown element (every markdown character backslash-escaped)."""
    return MARKDOWN_SPECIAL.sub(r"\\\1", text)


def rate_text(real_time_factor: float, speed: float, paused: bool) -> str:
    """The loop's rate for the status line: `paused` while paused (no real-time factor then)."""
    if paused:
        return f"**paused** (speed {speed:g}x)"
    return f"RTF **{real_time_factor:4.2f}** (speed {speed:g}x)"


def status_markdown(session: Session) -> str:
    """The status readout: a latched fall first, then controller, time, real-time factor, tick times, QP, payload,
    command."""
    s = session.stats()
    gait = session.command.gait
    lines = ["⛔ **robot fell** · holding damping · click **Recover**"] if s.fallen else []
    lines += [
        f"**{s.controller}** · {s.robot_kind} · gait **{gait}** · {s.clients} client(s)",
        f"sim time **{s.sim_time_s * 1000.0:.0f} ms** · tick {s.tick} · "
        f"{rate_text(s.real_time_factor, s.speed, s.paused)}",
        f"tick p50 {s.tick_ms_p50:.3f} ms · p99 {s.tick_ms_p99:.3f} ms · overruns {s.overruns} · "
        f"last change applied after {s.param_apply_ticks} tick(s)",
        f"QP **{s.qp_status or '-'}** (failures {s.qp_failures}) · torque saturation ticks {s.saturation_ticks}",
        f"payload {s.payload_kg:.1f} kg ({'on' if s.payload_on else 'off'}) · "
        f"command vx {session.command.vx_mps:+.2f} m/s, vy {session.command.vy_mps:+.2f} m/s, "
        f"wz {session.command.wz_radps:+.2f} rad/s",
    ]
    return "  \n".join(lines)


def messages_markdown(session: Session) -> str:
    """The latest messages, newest first, each with its wall-clock time (local, HH:MM:SS) and its text shown as
    it is (markdown escaped)."""
    latest = session.messages.latest(4)
    if not latest:
        return "_No messages._"
    marks = {"error": "⛔", "warning": "⚠️", "info": "ℹ️"}
    return "  \n".join(
        f"{marks.get(m.level, '')} `{time.strftime('%H:%M:%S', time.localtime(m.wall_time_s))}` "
        f"{escape_markdown(m.text)}"
        for m in reversed(latest)
    )


class StatusBlock:
    """The status readout of the page."""

    def __init__(self, gui: viser.GuiApi, session: Session):
        self.session = session
        self.handle = gui.add_markdown(status_markdown(session))

    def update(self) -> None:
        """Refresh the readout."""
        self.handle.content = status_markdown(self.session)


class MessagesBlock:
    """The messages of the page."""

    def __init__(self, gui: viser.GuiApi, session: Session):
        self.session = session
        self.handle = gui.add_markdown(messages_markdown(session))
        self._seen = session.messages.count

    def update(self) -> None:
        """Refresh when a message came in."""
        if self.session.messages.count != self._seen:
            self._seen = self.session.messages.count
            self.handle.content = messages_markdown(self.session)


def build_simulation(gui: viser.GuiApi, session: Session, guard: Guard) -> None:
    """Speed 1/4x..4x, pause and single step."""
    current = next((label for label, s in SPEED_LABELS.items() if s == session.config.speed), "1x")
    speed = gui.add_dropdown(
        "Speed", tuple(SPEED_LABELS), initial_value=current, hint="Simulated seconds per wall-clock second"
    )
    speed.on_update(
        guard(
            "speed",
            lambda e: session.set_speed(SPEED_LABELS[e.target.value]),
            shown=lambda: next(label for label, s in SPEED_LABELS.items() if s == session.config.speed),
        )
    )
    pause = gui.add_checkbox("Pause", initial_value=session.paused)
    pause.on_update(guard("pause", lambda e: session.pause(e.target.value), shown=lambda: session.paused))
    gui.add_button(
        "Step 1 tick", icon=viser.Icon.PLAYER_TRACK_NEXT, hint="While paused: advance one control tick"
    ).on_click(guard("step", lambda _e: session.step(1)))
