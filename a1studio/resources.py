"""The data folders that ship inside the package (the model, presets, panel specs), found through
`importlib.resources`, so an installed a1studio finds them wherever it runs from."""

from __future__ import annotations

import importlib.resources
from pathlib import Path


def data_dir(package: str) -> Path:
    """The folder of a data package (`a1studio.models`, `a1studio.presets`, `a1studio.web_panels`).

    MuJoCo and the preset editor need real files: raises RuntimeError when the
    package is installed somewhere that is not a folder (a zip archive).
    """
    path = Path(str(importlib.resources.files(package)))
    if not path.is_dir():
        raise RuntimeError(f"{package}: installed as {path}, which is not a folder; install a1studio unzipped")
    return path


def toml_names(directory: Path) -> tuple[str, ...]:
    """The names of the TOML files in `directory` (presets, worlds, batteries), sorted."""
    return tuple(sorted(p.stem for p in directory.glob("*.toml")))


def named_toml(name_or_path: str, directory: Path) -> Path | None:
    """A path (a .toml suffix or an existing file) as given, a name as `directory/NAME.toml`; None when that file
    does not exist."""
    path = Path(name_or_path)
    candidate = path if path.suffix == ".toml" or path.exists() else directory / f"{name_or_path}.toml"
    return candidate if candidate.is_file() else None
