"""Three and more processes through a router: the bridge, a controller and a status reader.

Peers do not relay for each other, so beyond two processes everyone connects
to `a1studio router` as a client. Real sessions, separate processes, 127.0.0.1,
multicast scouting off; every wait bounded; every process stopped in `finally`.
"""

from __future__ import annotations

import json
import subprocess

from test_link_bridge import READY_TIMEOUT_S, a1studio, real_time_priority

from a1studio.processes import free_endpoint, ready_child


def test_bridge_controller_and_status_meet_through_a_router():
    router = free_endpoint()
    client = ["--zenoh-mode", "client", "--connect", router]
    with (
        ready_child(a1studio("router", "--listen", router), "router ready"),
        ready_child(
            a1studio(
                "bridge", "--sim", "--pace", "lockstep", "--listen", free_endpoint(), "--robot-id", "routed", *client
            ),
            "bridge ready routed sim",
            READY_TIMEOUT_S,
            real_time_priority,
        ),
    ):
        run = subprocess.run(
            a1studio("scenario", "--robot", "zenoh", "--robot-id", "routed", *client, "--duration", "3", "--json"),
            capture_output=True,
            text=True,
            timeout=120,
            preexec_fn=real_time_priority,
        )
        assert run.returncode == 0, run.stderr
        result = json.loads(run.stdout)
        assert not result["fell"] and result["simulated_s"] == 3.0 and result["z_err_rms_m"] < 0.01
        status = subprocess.run(
            a1studio("status", "--robot-id", "routed", *client, "--json", "--timeout", "10"),
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert status.returncode == 0, status.stderr
        view = json.loads(status.stdout)
        assert view["armed"] is False and view["mode"] in ("damping", "passive")  # the scenario disarmed on exit
        assert sum(view["rejected"].values()) == 0


def test_router_needs_an_endpoint():
    out = subprocess.run(a1studio("router"), capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--listen" in out.stderr
