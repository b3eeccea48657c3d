"""The A1 model and scenes (MJCF), shipped inside the package as `a1studio.models`."""
