"""A1 Studio: tuning and teleoperation of the Unitree A1 with adaptive force-based control."""

__version__ = "0.1.0"
