"""The declarative panel specs in web_panels/ against the parameter registry."""

from a1studio.params import REGISTRY
from a1studio.ui.actions import ACTIONS
from a1studio.ui.app import BLOCKS
from a1studio.ui.panel_spec import FolderEntry, ParamEntry, load_panels


def test_every_tunable_parameter_appears_in_a_panel():
    shown = set()
    for panel in load_panels(set(ACTIONS), BLOCKS):
        for entry in panel.entries:
            if isinstance(entry, ParamEntry):
                shown.add(entry.name)
            elif isinstance(entry, FolderEntry):
                shown.update(p.name for p in entry.params)
    missing = [s.name for s in REGISTRY if s.name not in shown]
    assert not missing, f"parameters with no widget: {missing}"
