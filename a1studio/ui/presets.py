"""The Presets panel: list, load, save as a new name, show what differs from the loaded one, and put values back.

Every value that differs from the loaded preset is listed, and can be put
back to the preset's value one at a time (choose it under `Changed value`,
then `Reset to preset value`) or all at once (`Reset all to preset`).

The list holds the package's presets and the user's (`params.user_presets_dir`,
the platform's user-data folder, shown in the panel); a preset is saved into the
user's folder, never into the package, under a name neither folder has yet.
A preset that fails to load (bad TOML, unknown key, value out of range)
shows the registry's message in the page and changes nothing.
"""

from __future__ import annotations

from pathlib import Path

import viser

from a1studio.params import ParamError, Value, load_preset, preset_names, save_preset, spec
from a1studio.session import Session
from a1studio.ui.widgets import Guard, widget_label

MAX_DIFF_LINES = 12
NONE_CHANGED = "(none changed)"


def changed_label(name: str) -> str:
    """A changed value's entry under `Changed value`: its widget label and key (labels repeat across gaits)."""
    return f"{widget_label(spec(name))} · {name}"


class PresetsBlock:
    """The Presets panel: load, save under a new name, and what differs from the loaded preset."""

    def __init__(
        self,
        gui: viser.GuiApi,
        session: Session,
        guard: Guard,
        directory: Path,
        user_dir: Path,
        loaded: str | None,
        loaded_values: dict[str, Value] | None,
    ):
        self.session = session
        self.guard = guard
        self.directory = directory  # the package's presets (read only)
        self.user_dir = user_dir  # where saved presets go
        self.loaded = loaded or "defaults"
        self.reference: dict[str, Value] = session.base | dict(loaded_values or {})
        names = self.names() or ("(none)",)
        self.choice = gui.add_dropdown("Preset", names, initial_value=loaded if loaded in names else names[0])
        gui.add_button("Load preset", icon=viser.Icon.UPLOAD).on_click(guard("load preset", lambda _e: self.load()))
        self.new_name = gui.add_text("New preset name", initial_value="", hint="letters, digits, _ or -")
        gui.add_button("Save as new preset", icon=viser.Icon.DEVICE_FLOPPY).on_click(
            guard("save preset", lambda _e: self.save())
        )
        self.folder = gui.add_markdown(f"Saved presets go to `{user_dir}`")
        self.diff = gui.add_markdown(self._diff_text())
        self.changed = gui.add_dropdown(
            "Changed value", (NONE_CHANGED,), hint="A value that differs from the loaded preset"
        )
        gui.add_button("Reset to preset value", icon=viser.Icon.ARROW_BACK_UP).on_click(
            guard("reset to preset value", lambda _e: self.reset(self._chosen_changed()))
        )
        gui.add_button("Reset all to preset", icon=viser.Icon.RESTORE).on_click(
            guard("reset all to preset", lambda _e: self.reset(list(self._differences())))
        )
        self._seen_version: tuple[int, str] | None = None

    def load(self, name: str | None = None) -> None:
        """Load preset `name` (the dropdown's by default) into the session; a bad file changes nothing."""
        name = name or self.choice.value
        try:
            values = load_preset(name, self.directory, self.user_dir)
        except ParamError as err:
            self.session.messages.add("error", f"preset not loaded, nothing changed: {err}")
            return
        self.loaded, self.reference = name, self.session.load_setting(values, "preset")
        self.session.messages.add("info", f"preset {name!r} loaded ({len(values)} values)")

    def save(self, name: str | None = None) -> None:
        """Save the current setting as preset `name` (the text field's by default)."""
        name = (name if name is not None else self.new_name.value).strip()
        try:
            if name in self.names():
                raise ParamError(f"preset {name!r} already exists")
            path = save_preset(
                name,
                self.session.params.snapshot(),
                self.user_dir,
                description=f"saved from the studio, based on {self.loaded}",
            )
        except ParamError as err:
            self.session.messages.add("error", f"preset not saved: {err}")
            return
        self.guard.on_page(lambda: self._choose(name))
        self.loaded, self.reference = name, self.session.base | load_preset(str(path))
        self.session.messages.add("info", f"preset saved as {path}")

    def reset(self, names: list[str]) -> None:
        """Put the values `names` back to the loaded preset's."""
        if not names:
            self.session.messages.add("info", f"nothing to reset: the values are {self.loaded}'s")
            return
        differences = self._differences()
        self.session.update_params({n: differences[n][0] for n in names if n in differences}, "preset reset")
        shown = ", ".join(widget_label(spec(n)) for n in names[:3]) + (" …" if len(names) > 3 else "")
        self.session.messages.add("info", f"{len(names)} value(s) back to {self.loaded}'s: {shown}")

    def _differences(self) -> dict[str, tuple[Value, Value]]:
        return self.session.params.differences(self.reference)

    def _chosen_changed(self) -> list[str]:
        """The parameter chosen under `Changed value` (none when it no longer differs)."""
        return [n for n in self._differences() if changed_label(n) == self.changed.value]

    def names(self) -> tuple[str, ...]:
        """The presets to choose from: the package's and the user's."""
        return preset_names(self.directory, self.user_dir)

    def _choose(self, name: str) -> None:
        self.choice.options = self.names()
        self.choice.value = name  # type: ignore[misc]  # viser's value setter is not next to its getter: mypy reads it read-only

    def _diff_text(self) -> str:
        differences = self._differences()
        if not differences:
            return f"Same as **{self.loaded}**."
        lines = [f"{len(differences)} value(s) differ from **{self.loaded}**:"]
        for name, (before, now) in list(differences.items())[:MAX_DIFF_LINES]:
            lines.append(f"- {widget_label(spec(name))}: {before} → **{now}**")
        if len(differences) > MAX_DIFF_LINES:
            lines.append(f"- … and {len(differences) - MAX_DIFF_LINES} more")
        return "\n".join(lines)

    def update(self) -> None:
        """Refresh the differences readout when the values or the loaded preset changed."""
        version = (self.session.params.version, self.loaded)
        if version != self._seen_version:
            self._seen_version = version
            self.diff.content = self._diff_text()
            options = tuple(changed_label(n) for n in self._differences()) or (NONE_CHANGED,)
            if tuple(self.changed.options) != options:
                keep = self.changed.value if self.changed.value in options else options[0]
                self.changed.options = options
                self.changed.value = keep  # type: ignore[misc]  # viser's value setter is not next to its getter
