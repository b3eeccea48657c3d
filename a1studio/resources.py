"""The data folders that ship inside the package (the model, presets, panel specs), found through
`importlib.resources`, so an installed a1studio finds them wherever it runs from; and the user's own data
folder (`user_data_dir`), where what a user makes (recorded sessions, saved presets) goes."""

from __future__ import annotations

import importlib.resources
import os
import sys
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


def user_data_dir(name: str, override_env: str) -> Path:
    """The user's folder `name` of a1studio's data on this platform, `$override_env` when set:
    `%LOCALAPPDATA%\\a1studio\\<name>` on Windows, `~/Library/Application Support/a1studio/<name>` on macOS,
    `$XDG_DATA_HOME/a1studio/<name>` (default `~/.local/share/...`) elsewhere. Not created here."""
    override = os.environ.get(override_env)
    if override:
        return Path(override)
    home = Path.home()
    if sys.platform.startswith("win"):
        base = Path(os.environ.get("LOCALAPPDATA", home / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = home / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or home / ".local" / "share")
    return base / "a1studio" / name
