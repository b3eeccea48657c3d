"""A study shared through a real PostgreSQL server: two `a1studio tune` processes (two "machines") started at the
same moment on one study finish N trials in total, none lost, none run twice."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import optuna
import pytest
from optuna.trial import TrialState
from postgres_server import postgres_server, server_binaries
from tune_fixtures import tiny_battery

A1STUDIO = [sys.executable, "-m", "a1studio.cli"]
TRIALS = 6


@pytest.fixture(scope="module")
def postgres_url():
    if server_binaries() is None:  # a loud failure, never a skip: `make test` installs Debian's postgresql
        pytest.fail("PostgreSQL server binaries (initdb, pg_ctl, postgres) not found: apt-get install -y postgresql")
    with postgres_server() as url:
        yield url


def test_two_processes_share_one_study_on_a_real_server(tmp_path, postgres_url):
    battery = tiny_battery(tmp_path)
    command = [
        *A1STUDIO,
        "tune",
        "--battery",
        str(battery),
        "--params",
        "kp_z,kd_z",
        "--trials",
        str(TRIALS),
        "--workers",
        "1",
        "--storage",
        postgres_url,
        "--study",
        "shared",
        "--json",
    ]
    machines = [
        subprocess.Popen(
            [*command, "--out", str(tmp_path / f"out{i}")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        for i in range(2)
    ]
    try:
        outputs = [m.communicate(timeout=900) for m in machines]
    finally:  # no "machine" (nor its workers) outlives the test
        for machine in machines:
            if machine.poll() is None:
                os.killpg(machine.pid, signal.SIGKILL)
    for machine, (_, stderr) in zip(machines, outputs, strict=True):
        assert machine.returncode == 0, stderr
    trials = optuna.load_study(study_name="shared", storage=postgres_url).get_trials()
    assert len(trials) == TRIALS and sorted(t.number for t in trials) == list(range(TRIALS))
    assert all(t.state in (TrialState.COMPLETE, TrialState.PRUNED) for t in trials)
    assert len({tuple(sorted(t.params.items())) for t in trials}) == TRIALS  # no trial ran twice
    assert sum(bool(t.user_attrs.get("start")) for t in trials) == 1
    workers = {t.user_attrs["worker"] for t in trials}
    assert len(workers) == 2  # both processes ran trials of the one study
    results = [json.loads(stdout) for stdout, _ in outputs]
    assert all(r["trials"] == TRIALS and r["storage"].startswith("postgresql://") for r in results)
