"""Parameter presets (TOML), shipped inside the package as `a1studio.presets`."""
