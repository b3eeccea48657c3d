"""Declarative panel specs of the studio page (TOML), shipped inside the package as `a1studio.web_panels`."""
