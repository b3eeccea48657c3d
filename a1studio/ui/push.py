"""Repeatable push presets: one button per `[[push_presets]]` table of web_panels/push.toml."""

from __future__ import annotations

from dataclasses import dataclass

import viser

from a1studio.params import ParamError, spec
from a1studio.session import Session
from a1studio.sim_extras import Push
from a1studio.ui.widgets import Guard


@dataclass(frozen=True)
class PushPreset:
    """A push button of the Push panel: label, direction, force [N], duration [s], point."""

    label: str
    direction: str
    force_n: float
    duration_s: float
    point: str

    @classmethod
    def from_table(cls, table: dict, where: str) -> PushPreset:
        """A preset from a panel spec table; raises ParamError naming `where`."""
        try:
            return cls(
                str(table["label"]),
                str(spec("push.direction").check(table["direction"])),
                float(spec("push.force_n").check(table["force_n"])),
                float(spec("push.duration_s").check(table["duration_s"])),
                str(spec("push.point").check(table.get("point", "center"))),
            )
        except KeyError as err:
            raise ParamError(f"{where}: push preset needs {err.args[0]!r}") from None
        except ParamError as err:
            raise ParamError(f"{where}: {err}") from None


class PushPresetsBlock:
    """The preset buttons and a line showing the last logged push."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard, tables: list[dict]):
        self.session = session
        presets = [PushPreset.from_table(t, f"push preset {i + 1}") for i, t in enumerate(tables)]
        for preset in presets:
            gui.add_button(
                preset.label,
                icon=viser.Icon.HAND_STOP,
                hint=f"{preset.force_n:g} N {preset.direction} at {preset.point} for {preset.duration_s:g} s",
            ).on_click(
                guard(preset.label, lambda _e, p=preset: session.push(p.direction, p.force_n, p.duration_s, p.point))
            )
        self.log = gui.add_markdown("_No pushes yet._")
        self._seen: Push | None = None

    def update(self) -> None:
        """Show the latest push."""
        pushes = list(self.session.push_log)
        if not pushes or pushes[-1] is self._seen:
            return
        p = self._seen = pushes[-1]
        self.log.content = (
            f"Last push at t = {p.start_s:.2f} s: F = ({p.force_n[0]:.0f}, {p.force_n[1]:.0f}, "
            f"{p.force_n[2]:.0f}) N at {p.point} for {p.duration_s:g} s ({len(pushes)} logged)"
        )
