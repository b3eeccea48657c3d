"""Shared helpers for the test suite."""

from __future__ import annotations

import pytest

from a1studio.scenarios import Scenario, run_scenario, warm_up


@pytest.fixture(scope="session", autouse=True)
def compiled_control_path():
    """Compile the numba control path once, before any test (sub)process needs it."""
    warm_up()


@pytest.fixture(autouse=True)
def user_presets(tmp_path_factory, monkeypatch):
    """Every test saves its presets into a fresh folder of its own, never the user's (A1STUDIO_PRESETS_DIR)."""
    folder = tmp_path_factory.mktemp("user-presets")
    monkeypatch.setenv("A1STUDIO_PRESETS_DIR", str(folder))
    return folder


@pytest.fixture
def scenario():
    """Run a headless scenario (the same path as `a1studio scenario`) and return its JSON dict."""

    def run(**kwargs):
        return run_scenario(Scenario(**kwargs))

    return run
