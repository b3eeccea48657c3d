"""The A1 model files the tests load besides models/a1.xml."""

from __future__ import annotations

import re
from pathlib import Path

PUBLIC_STYLE = Path(__file__).parent / "data" / "a1_public_style.xml"


def write_stretched(directory: Path) -> Path:
    """The public-style A1 with a 0.22 m thigh, a 0.23 m calf and 22 mm feet, written into `directory`."""
    text = PUBLIC_STYLE.read_text()
    text = re.sub(r'(<body name="\w\w_calf" pos=")0 0 -0.2"', r'\g<1>0 0 -0.22"', text)
    text = re.sub(r'(<body name="\w\w_foot" pos=")0 0 -0.2"', r'\g<1>0 0 -0.23"', text)
    text = text.replace('<geom type="sphere" size="0.02"', '<geom type="sphere" size="0.022"')
    path = directory / "a1_stretched.xml"
    path.write_text(text)
    return path
