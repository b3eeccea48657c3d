"""The Robot panel: a latching E-STOP, an explicit Arm, Disarm, the link readout, and the deadman.

E-STOP and Disarm act at once (`Session.estop` / `Session.disarm`); Arm is
the only way to let the controller drive the robot again. The browser that
armed the robot holds the deadman (`Session.client_left`, see
`a1studio/arming.py`): when it disconnects, the robot is disarmed (damping)
immediately. Over a link the readout shows its state
(connected / stale / lost), the round trip [ms] and the bridge's command age
[ms], mode and flags.
"""

from __future__ import annotations

from typing import Literal

import viser

from a1studio.session import Session
from a1studio.ui.widgets import Guard


def _ms(value: float | None) -> str:
    return "-" if value is None or value != value or value == float("inf") else f"{value:.1f} ms"


def arming_markdown(session: Session) -> str:
    """The arming readout: armed, e-stopped (latched) or disarmed, and why."""
    a = session.arming
    if a.armed:
        return "🟢 **ARMED**: the controller drives the robot"
    if a.estopped:
        return f"🔴 **E-STOPPED** (latched until Arm): {a.reason}"
    return f"🟡 **DISARMED** (damping): {a.reason}"


def link_markdown(session: Session) -> str:
    """The link readout, or a note that the robot runs in the studio."""
    status = session.link_status()
    if status is None:
        return f"robot **{session.robot.kind}**, embedded (no link)"
    marks = {"connected": "🟢", "stale": "🟡", "lost": "🔴"}
    state = str(status.get("state"))
    lines = [
        f"{marks.get(state, '')} link **{state}** · round trip {_ms(status.get('rtt_ms'))} · "
        f"command age {_ms(status.get('cmd_age_ms'))}",
        f"robot **{status.get('kind')}** · bridge mode **{status.get('mode')}** · armed {status.get('armed')} · "
        f"e-stopped {status.get('estopped')}{'' if state == 'connected' else ' (last known)'}",
    ]
    refused = ", ".join(f"{cause} {n}" for cause, n in (status.get("refused") or {}).items())
    lines.append(
        f"link security **{status.get('link_security')}**"
        + (f" · refused by the access control: {refused}" if refused else "")
    )
    if status.get("robot_lost") or status.get("last_trip") not in (None, "none"):
        lines.append(f"robot lost {status.get('robot_lost')} · last trip **{status.get('last_trip')}**")
    if session.link_error:
        lines.append(f"⛔ {session.link_error} (retrying; {session.link_failures} failure(s))")
    return "  \n".join(lines)


def arm_colors(armed: bool) -> tuple[Literal["green"] | None, Literal["yellow"] | None]:
    """The colours of Arm and Disarm: only the button that changes the state is coloured."""
    return (None, "yellow") if armed else ("green", None)


class RobotLinkBlock:
    """The buttons and readout of the Robot panel (the deadman itself is the session's `ArmingControl`)."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard):
        self.session = session
        gui.add_button(
            "E-STOP",
            color="red",
            icon=viser.Icon.ALERT_OCTAGON,
            hint="Emergency stop: damping at once, latched until Arm",
        ).on_click(guard("E-STOP", lambda _e: session.estop("E-STOP pressed in the page"), anyone=True))
        self.arm_button = gui.add_button(
            "Arm",
            color="green",
            icon=viser.Icon.PLAYER_PLAY,
            hint="Let the controller drive the robot (clears an E-STOP). "
            "This browser then holds the deadman: closing it disarms the robot.",
        )
        self.arm_button.on_click(guard("Arm", self._arm))
        self.disarm_button = gui.add_button(
            "Disarm", icon=viser.Icon.PLAYER_PAUSE, hint="Stop driving the robot: it holds damping"
        )
        self.disarm_button.on_click(guard("Disarm", lambda _e: session.disarm("Disarm pressed in the page")))
        self.arming = gui.add_markdown(arming_markdown(session))
        self.link = gui.add_markdown(link_markdown(session))

    def _arm(self, event: viser.GuiEvent) -> None:
        """Arm on a click; the clicking browser holds the deadman."""
        self.session.arm(holder=event.client.client_id if event.client is not None else None)

    def update(self) -> None:
        """Refresh the arming and link readouts; the button that would change the state is the coloured one
        (Arm green while disarmed, Disarm yellow while armed)."""
        armed = self.session.arming.armed
        arm_color, disarm_color = arm_colors(armed)
        if self.arm_button.color != arm_color:
            self.arm_button.color = arm_color
        if self.disarm_button.color != disarm_color:
            self.disarm_button.color = disarm_color
        self.arming.content = arming_markdown(self.session)
        self.link.content = link_markdown(self.session)
