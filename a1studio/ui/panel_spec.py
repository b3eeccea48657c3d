"""Declarative panel specs: which parameter appears in which panel, in which order, with which widget.

A spec is a TOML file in `web_panels/`:

    title = "Controller"      # folder title in the page
    order = 30                # panels are shown by increasing order
    expanded = true

    [[entries]]
    param = "l1.adaptive"     # a registry parameter; the widget follows its kind
    [[entries]]
    action = "reset_adaptation"   # a button bound to a session action (see ui/actions.py)
    [[entries]]
    block = "joystick"        # a custom block built in Python (see ui/app.py)
    [[entries]]
    folder = "K_P"            # a sub-folder of parameters
    params = ["pd.kp_x", "pd.kp_y"]
    widget = "slider"         # optional, for param and folder entries
    requires = ["sim"]        # optional, on a panel or an entry: shown only for such a robot

`requires` names robot capabilities (`CAPABILITIES`, see
`a1studio.session.robot_capabilities`); `visible_panels` drops what the
session's robot cannot do, so a real robot never shows a payload slider.

Ranges, units, labels and defaults are never written here: they come from
the parameter registry (`a1studio.params`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from a1studio.params import SPECS, ParamError
from a1studio.resources import data_dir

PANELS_DIR = data_dir("a1studio.web_panels")
WIDGETS_BY_KIND = {
    "float": ("slider", "number"),
    "bool": ("checkbox",),
    "choice": ("dropdown", "buttons"),
}
CAPABILITIES = {
    "sim": "a simulated robot (payload, pushes, reset of the physics), embedded or behind a bridge",
    "embedded": "the simulation runs in the studio (speed, pause, single step)",
}


@dataclass(frozen=True)
class ParamEntry:
    """A registry parameter shown with a widget (slider, number, checkbox, dropdown, buttons)."""

    name: str
    widget: str
    requires: frozenset[str] = frozenset()


@dataclass(frozen=True)
class ActionEntry:
    """A button that runs one of `ui.actions.ACTIONS`."""

    action: str
    requires: frozenset[str] = frozenset()


@dataclass(frozen=True)
class BlockEntry:
    """A block built in code (status, plots, joystick, ...)."""

    block: str
    requires: frozenset[str] = frozenset()


@dataclass(frozen=True)
class FolderEntry:
    """A sub-folder of parameters."""

    title: str
    params: tuple[ParamEntry, ...]
    expanded: bool = False
    requires: frozenset[str] = frozenset()


Entry = ParamEntry | ActionEntry | BlockEntry | FolderEntry


@dataclass(frozen=True)
class PanelSpec:
    """One panel of the page: title, order, what the robot must offer (`requires`), entries and extra tables."""

    title: str
    order: float
    expanded: bool
    entries: tuple[Entry, ...] = field(default_factory=tuple)
    source: str = ""
    extra: dict = field(default_factory=dict)  # panel-specific tables (e.g. push presets)
    requires: frozenset[str] = frozenset()


def _requires(table: dict, where: str) -> frozenset[str]:
    names = table.get("requires", [])
    if not isinstance(names, list) or not all(isinstance(n, str) and n in CAPABILITIES for n in names):
        raise ParamError(f"{where}: requires must be a list of {', '.join(sorted(CAPABILITIES))}, got {names!r}")
    return frozenset(names)


def _param_entry(name: object, widget: object, where: str) -> ParamEntry:
    if not isinstance(name, str) or name not in SPECS:
        raise ParamError(f"{where}: unknown parameter {name!r}")
    kind = SPECS[name].kind
    allowed = WIDGETS_BY_KIND[kind]
    chosen = allowed[0] if widget is None else widget
    if chosen not in allowed:
        raise ParamError(f"{where}: widget {chosen!r} does not fit {name} ({kind}); use one of {', '.join(allowed)}")
    return ParamEntry(name, str(chosen))


def _entry(table: dict, where: str, actions: set[str], blocks: set[str]) -> Entry:
    keys = {"param", "action", "block", "folder"} & table.keys()
    if len(keys) != 1:
        raise ParamError(f"{where}: an entry needs exactly one of param, action, block or folder")
    requires = _requires(table, where)
    if "param" in table:
        return replace(_param_entry(table["param"], table.get("widget"), where), requires=requires)
    if "action" in table:
        if table["action"] not in actions:
            raise ParamError(f"{where}: unknown action {table['action']!r} (known: {', '.join(sorted(actions))})")
        return ActionEntry(table["action"], requires)
    if "block" in table:
        if table["block"] not in blocks:
            raise ParamError(f"{where}: unknown block {table['block']!r} (known: {', '.join(sorted(blocks))})")
        return BlockEntry(table["block"], requires)
    params = table.get("params")
    if not isinstance(params, list) or not params:
        raise ParamError(f"{where}: folder {table['folder']!r} needs a non-empty params list")
    return FolderEntry(
        str(table["folder"]),
        tuple(_param_entry(p, table.get("widget"), where) for p in params),
        bool(table.get("expanded", False)),
        requires,
    )


def parse_panel(text: str, source: str, actions: set[str], blocks: set[str]) -> PanelSpec:
    """Parse one panel spec (TOML text); raises ParamError naming `source` and the bad entry."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParamError(f"{source}: not valid TOML ({err})") from None
    if not isinstance(doc.get("title"), str):
        raise ParamError(f"{source}: needs a title")
    entries = doc.get("entries", [])
    if not isinstance(entries, list):
        raise ParamError(f"{source}: entries must be an array of tables [[entries]]")
    parsed = tuple(_entry(e, f"{source} entry {i + 1}", actions, blocks) for i, e in enumerate(entries))
    extra = {k: v for k, v in doc.items() if k not in ("title", "order", "expanded", "entries", "requires")}
    return PanelSpec(
        doc["title"],
        float(doc.get("order", 100)),
        bool(doc.get("expanded", True)),
        parsed,
        source,
        extra,
        _requires(doc, source),
    )


def load_panels(actions: set[str], blocks: set[str], directory: Path = PANELS_DIR) -> list[PanelSpec]:
    """Every `*.toml` in `directory`, validated, sorted by order."""
    panels = [parse_panel(p.read_text(), p.name, actions, blocks) for p in sorted(directory.glob("*.toml"))]
    return sorted(panels, key=lambda p: (p.order, p.title))


def visible_panels(panels: list[PanelSpec], capabilities: frozenset[str]) -> list[PanelSpec]:
    """The panels and entries whose `requires` the robot's capabilities satisfy."""
    return [
        replace(panel, entries=tuple(e for e in panel.entries if e.requires <= capabilities))
        for panel in panels
        if panel.requires <= capabilities
    ]
