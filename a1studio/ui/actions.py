"""Buttons that panel specs can name (`action = "..."`): label and what they ask the session."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from a1studio.params import spec
from a1studio.session import Session


@dataclass(frozen=True)
class Action:
    """A button: its label, what it asks the session, and its hint."""

    label: str
    run: Callable[[Session], None]
    description: str = ""


def _stop(session: Session) -> None:
    session.update_params({"command.vx_mps": 0.0, "command.vy_mps": 0.0, "command.wz_radps": 0.0}, "page")


def stand_up(session: Session) -> None:
    """Command the standing height."""
    session.set_param("command.height_m", spec("command.height_m").default, "page")


def sit_down(session: Session) -> None:
    """Stand still at the lowest height."""
    session.update_params(
        {
            "command.gait": "stand",
            "command.vx_mps": 0.0,
            "command.vy_mps": 0.0,
            "command.wz_radps": 0.0,
            "command.height_m": spec("command.height_m").lo,
        },
        "page",
    )


ACTIONS: dict[str, Action] = {
    "reset_adaptation": Action(
        "Reset adaptation", Session.reset_adaptation, "Forget theta_hat and the filter state of the L1 adaptation."
    ),
    "reset": Action("Reset robot", Session.reset, "Put the simulated robot back at the start, standing."),
    "recover": Action(
        "Recover",
        Session.recover,
        "After a fall: a simulated robot stands up where it lies; a real one, once you have put it "
        "up, has the fall cleared (then Arm).",
    ),
    "stand_up": Action("Stand up", stand_up, "Back to the default body height."),
    "sit_down": Action("Sit down", sit_down, "Stop and lower the body to the lowest height."),
    "push": Action("Push", lambda s: s.push(), "Push the trunk with the settings above."),
    "stop": Action("Stop", _stop, "Zero the speed command."),
}
