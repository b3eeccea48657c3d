"""A stop from this client ends an exchange in flight at once (the first half of the re-arm flake, issue 10).

Before, an exchange whose command the bridge refused (it was e-stopped
meanwhile) waited out the whole state timeout; the studio's loop sat in it
while the bridge's one-second wait for a first command after a re-arm ran out.
Here the state timeout is 60 s: only the stop can end the wait.
"""

from __future__ import annotations

import threading

import pytest
from test_link_bridge import bridge, observer, stand_command

from a1studio.link import protocol as p
from a1studio.link.client import ClientConfig, LinkError, ZenohRobot
from a1studio.link.config import LinkConfig


@pytest.mark.parametrize("stop", ["disarm", "estop"])
def test_disarm_or_estop_ends_an_exchange_in_flight(stop):
    rid = f"stop{stop}"
    with bridge(rid, "--pace", "lockstep") as (endpoint, _), observer(endpoint, rid) as obs:
        config = ClientConfig(robot_id=rid, link=LinkConfig(connect=[endpoint]), state_timeout_s=60.0)
        robot = ZenohRobot(config)
        try:
            robot.arm()
            for _ in range(50):
                robot.exchange(stand_command())
            obs.put("estop", p.pack_estop(1, "cli"))  # the bridge now refuses every command
            obs.wait_status(lambda s: s.estopped)
            errors: list[Exception] = []

            def exchange() -> None:
                try:
                    robot.exchange(stand_command())
                except LinkError as err:
                    errors.append(err)

            in_flight = threading.Thread(target=exchange, daemon=True)
            in_flight.start()
            in_flight.join(0.5)
            assert in_flight.is_alive()  # waiting for an acknowledgement that will not come
            getattr(robot, stop)()
            in_flight.join(10.0)
            assert not in_flight.is_alive(), "the exchange waited on after the stop"
            assert len(errors) == 1 and "disarmed or e-stopped" in str(errors[0])
        finally:
            robot.close()
