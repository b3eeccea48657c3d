"""The operator seat beyond loopback (`a1studio.ui.operator`): the gate, the passphrase the command line picks,
and a studio with a passphrase over real websocket clients: a spectator changes nothing, anyone may stop."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from studio_fixture import running_studio, wait_until

from a1studio.processes import free_port
from a1studio.ui.cli import PASSPHRASE_ENV, operator_passphrase
from a1studio.ui.headless import HeadlessClient
from a1studio.ui.operator import OperatorGate, is_loopback

PASSPHRASE = "correct horse"


def test_the_gate_takes_one_operator_with_the_right_passphrase():
    gate = OperatorGate(PASSPHRASE)
    assert gate.required and not gate.may_operate(1) and gate.may_operate(None)  # None: the server itself
    with pytest.raises(PermissionError, match="wrong passphrase"):
        gate.claim(1, "correct horse battery")
    assert gate.operator is None
    gate.claim(1, f" {PASSPHRASE} ")  # pasted with spaces around
    assert gate.may_operate(1) and not gate.may_operate(2)
    with pytest.raises(PermissionError, match="another browser operates"):
        gate.claim(2, PASSPHRASE)
    assert not gate.release(2) and gate.operator == 1  # only the operator frees the seat
    assert gate.release(1) and gate.operator is None
    gate.claim(2, PASSPHRASE)
    assert gate.may_operate(2) and not gate.may_operate(1)


def test_without_a_passphrase_every_browser_operates():
    gate = OperatorGate()
    assert not gate.required and gate.may_operate(1) and gate.may_operate(2)
    with pytest.raises(ValueError, match="non-empty"):
        OperatorGate("  ")


@pytest.mark.parametrize(
    ("host", "loopback"),
    [("127.0.0.1", True), ("127.0.1.1", True), ("::1", True), ("localhost", True), ("0.0.0.0", False)]
    + [("192.168.1.20", False), ("::", False), ("studio.lab", False)],
)
def test_loopback_is_told_apart(host, loopback):
    assert is_loopback(host) is loopback


def test_serving_beyond_loopback_picks_a_passphrase(monkeypatch):
    monkeypatch.delenv(PASSPHRASE_ENV, raising=False)
    assert operator_passphrase("127.0.0.1", None) is None
    with pytest.raises(ValueError, match="loopback"):
        operator_passphrase("127.0.0.1", "x")
    assert operator_passphrase("0.0.0.0", "given") == "given"
    first, second = operator_passphrase("0.0.0.0", None), operator_passphrase("0.0.0.0", None)
    assert first and second and first != second  # generated afresh
    monkeypatch.setenv(PASSPHRASE_ENV, "from the environment")
    assert operator_passphrase("0.0.0.0", None) == "from the environment"
    with pytest.raises(ValueError, match="non-empty"):
        operator_passphrase("0.0.0.0", " ")


def _operator(url: str) -> HeadlessClient:
    """A client that entered the passphrase and took control."""
    client = HeadlessClient(url)
    client.send_gui_value("Operator passphrase", PASSPHRASE)
    time.sleep(0.2)  # the text reaches the server before the click
    client.send_gui_value("Take control", True)
    return client


def test_a_spectator_changes_nothing_and_the_operator_drives():
    with running_studio(passphrase=PASSPHRASE) as studio:
        session, gate = studio.session, studio.gate
        assert not session.arming.armed  # the embedded sim waits for an operator: no deadman holds it yet
        assert "operator" in session.arming.state.reason
        spectator = HeadlessClient(studio.url)
        operator = None
        try:
            wait_until(lambda: session.clients == 1, what="the spectator")
            kp_z, payload_on = float(session.params["pd.kp_z"]), session.payload_on
            spectator.send_gui_value("K_P z [1/s^2]", kp_z + 20.0)
            spectator.send_gui_value("Arm", True)
            spectator.send_gui_value("Forward (W)", True)
            spectator.send_gui_value("Load on the back", not payload_on)
            spectator.send_gui_value("Operator passphrase", "wrong")
            spectator.send_gui_value("Take control", True)
            time.sleep(1.5)  # every refused change has been through the server
            assert session.params["pd.kp_z"] == kp_z and session.controller.config.kp[2] == kp_z
            assert not session.arming.armed and session.params["command.vx_mps"] == 0.0
            assert session.payload_on == payload_on and gate.operator is None
            slider = studio.binder.handles["pd.kp_z"][0]
            wait_until(lambda: slider.value == kp_z, what="the refused slider shown at the session's value")

            operator = _operator(studio.url)
            wait_until(lambda: gate.operator is not None, what="the operator to take control")
            operator_id = gate.operator
            spectator.send_gui_value("Operator passphrase", PASSPHRASE)  # the seat is taken, even with the right one
            time.sleep(0.2)
            spectator.send_gui_value("Take control", True)
            operator.send_gui_value("Arm", True)
            wait_until(lambda: session.arming.armed, what="the operator's Arm")
            operator.send_gui_value("K_P z [1/s^2]", kp_z + 20.0)
            wait_until(lambda: session.params["pd.kp_z"] == kp_z + 20.0, what="the operator's gain")
            assert gate.operator == operator_id

            operator.close()  # the deadman is the operator's browser, and its leaving frees the seat
            wait_until(lambda: not session.arming.armed and gate.operator is None, what="the deadman, a free seat")
            assert "deadman" in session.arming.reason
            spectator.send_gui_value("E-STOP", True)  # anyone may stop the robot
            wait_until(lambda: session.arming.estopped, what="the spectator's e-stop")
        finally:
            spectator.close()
            if operator is not None:
                operator.close()


def test_serve_beyond_loopback_prints_the_passphrase_and_loopback_refuses_one(tmp_path):
    """The command line as a person runs it: `serve --host 0.0.0.0` prints a generated passphrase that a
    browser's Take control accepts; `--passphrase` on loopback is one line and exit 2."""
    refused = subprocess.run(
        [sys.executable, "-m", "a1studio.cli", "serve", "--passphrase", "x"], capture_output=True, text=True, timeout=60
    )
    assert refused.returncode == 2 and "loopback" in refused.stderr and "Traceback" not in refused.stderr
    port = free_port()
    env = os.environ | {"A1STUDIO_PASSPHRASE": ""}  # generated, not taken from the environment
    process = subprocess.Popen(
        [sys.executable, "-m", "a1studio.cli", "serve", "--host", "0.0.0.0", "--port", str(port), "--no-record"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    try:
        assert process.stdout is not None
        passphrase = None
        deadline = time.monotonic() + 180.0
        while passphrase is None and time.monotonic() < deadline:
            line = process.stdout.readline()
            if not line:
                break
            if line.startswith("Operator passphrase: "):
                passphrase = line.split()[2]
        assert passphrase, "serve printed no passphrase"
        client = HeadlessClient(f"http://127.0.0.1:{port}")
        try:
            client.wait_for_label("Operator passphrase", timeout_s=30.0)
            wait_until(lambda: any("Spectator" in t for t in client.texts()), timeout_s=30.0, what="the role")
            client.send_gui_value("Operator passphrase", passphrase)
            time.sleep(0.2)
            client.send_gui_value("Take control", True)
            wait_until(lambda: any("Operator**" in t for t in client.texts()), timeout_s=30.0, what="operating")
        finally:
            client.close()
    finally:
        process.terminate()
        process.wait(30)
