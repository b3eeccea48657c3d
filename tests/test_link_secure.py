"""The secure link: `a1studio certs`, mutual TLS and the bridge's access control, with real processes.

Every bridge is `a1studio bridge --sim --secure DIR` on a free ``tls/127.0.0.1``
port, in its own process; clients are real zenoh sessions (multicast scouting
off, explicit endpoints). Zenoh's access control drops a denied message
before any callback runs, so "refused" is asserted where it shows: the
client's error and refusal count, and the bridge's counters that do not move.
"""

from __future__ import annotations

import contextlib
import json
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from cryptography import x509
from cryptography.x509.oid import NameOID
from test_link_bridge import (
    READY_TIMEOUT_S,
    Commander,
    Observer,
    a1studio,
    real_time_priority,
    scenario_args,
    stand_command,
)

from a1studio.link import protocol as p
from a1studio.link.certs import add_cert, holder, init_certs, tls_config
from a1studio.link.client import ClientConfig, LinkError, ZenohRobot
from a1studio.link.config import LinkConfig, TlsConfig
from a1studio.processes import free_endpoint, ready_child
from a1studio.scenarios import warm_up
from a1studio.sim_extras import Payload


@pytest.fixture(scope="module")
def certs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("certs") / "a1"
    init_certs(folder)
    add_cert(folder, "alice", "operator")
    return folder


def tls_endpoint() -> str:
    return free_endpoint().replace("tcp/", "tls/", 1)


@contextlib.contextmanager
def secure_bridge(robot_id: str, certs: Path, *extra: str) -> Iterator[str]:
    """A running `a1studio bridge --sim --secure`; yields its tls/ endpoint."""
    endpoint = tls_endpoint()
    argv = a1studio("bridge", "--sim", "--listen", endpoint, "--robot-id", robot_id, "--secure", str(certs), *extra)
    with ready_child(argv, f"bridge ready {robot_id} sim link mtls", READY_TIMEOUT_S, real_time_priority):
        yield endpoint


@contextlib.contextmanager
def secure_observer(endpoint: str, robot_id: str, certs: Path) -> Iterator[Observer]:
    """test_link_bridge's status watcher, over TLS with a viewer's certificate."""
    obs = Observer(endpoint, robot_id, tls_config(certs, "viewer"))
    try:
        yield obs
    finally:
        obs.close()


@contextlib.contextmanager
def client(endpoint: str, robot_id: str, tls: TlsConfig | None, **kw) -> Iterator[ZenohRobot]:
    robot = ZenohRobot(ClientConfig(robot_id=robot_id, link=LinkConfig(connect=[endpoint], tls=tls), **kw))
    try:
        yield robot
    finally:
        robot.close()


def no_counter_moved(before: p.StatusMsg, after: p.StatusMsg) -> None:
    assert (after.accepted, after.last_cmd_seq, after.rejected) == (
        before.accepted,
        before.last_cmd_seq,
        before.rejected,
    ), (before, after)
    assert not after.armed and after.mode != p.MODE_ACTIVE


def test_certs_carry_the_role_in_the_common_name_and_the_bridge_its_addresses(certs):
    roles = {name: holder(certs, name).role for name in ("bridge", "router", "operator", "viewer", "alice")}
    assert roles == {
        "bridge": "bridge",
        "router": "router",
        "operator": "operator",
        "viewer": "viewer",
        "alice": "operator",
    }
    cert = x509.load_pem_x509_certificate((certs / "alice.pem").read_bytes())
    assert cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == "operator"
    assert cert.subject.get_attributes_for_oid(NameOID.ORGANIZATIONAL_UNIT_NAME)[0].value == "alice"
    ca = x509.load_pem_x509_certificate((certs / "ca.pem").read_bytes())
    cert.verify_directly_issued_by(ca)
    san = (
        x509.load_pem_x509_certificate((certs / "bridge.pem").read_bytes())
        .extensions.get_extension_for_class(x509.SubjectAlternativeName)
        .value
    )
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    assert [str(a) for a in san.get_values_for_type(x509.IPAddress)] == ["127.0.0.1"]
    assert (certs / "alice.key").stat().st_mode & 0o077 == 0  # keys readable by their owner only
    with pytest.raises(ValueError, match="exists already"):
        add_cert(certs, "alice", "viewer")
    with pytest.raises(ValueError, match="holds a CA already"):
        init_certs(certs)


def test_certs_command_line(tmp_path):
    out = subprocess.run(
        a1studio("certs", "init", str(tmp_path / "c"), "--host", "192.168.123.161"),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 0, out.stderr
    added = subprocess.run(
        a1studio("certs", "add", str(tmp_path / "c"), "bob", "--role", "viewer"),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert added.returncode == 0 and holder(tmp_path / "c", "bob").role == "viewer", added.stderr
    san = (
        x509.load_pem_x509_certificate((tmp_path / "c" / "bridge.pem").read_bytes())
        .extensions.get_extension_for_class(x509.SubjectAlternativeName)
        .value
    )
    assert "192.168.123.161" in [str(a) for a in san.get_values_for_type(x509.IPAddress)]


def test_secure_link_refuses_plain_endpoints_and_hardware_refuses_plain_beyond_loopback(certs):
    tls = tls_config(certs, "operator")
    with pytest.raises(ValueError, match="only tls/ endpoints"):
        LinkConfig(connect=["tcp/127.0.0.1:7447"], tls=tls).validate()
    assert LinkConfig(listen=["tcp/127.0.0.1:7447"]).security == "plain"
    assert LinkConfig(listen=["tcp/0.0.0.0:7447"]).security == "insecure"
    assert LinkConfig(listen=["tls/0.0.0.0:7447"], tls=tls).security == "mtls"
    out = subprocess.run(
        a1studio("bridge", "--hardware", "--listen", "tcp/0.0.0.0:7447"), capture_output=True, text=True, timeout=180
    )
    assert out.returncode == 2 and "--secure" in out.stderr and "--insecure" in out.stderr, out.stderr


def test_insecure_hardware_bridge_says_so_at_start_and_in_status(tmp_path):
    from hardware_fixture import free_udp_port

    port = free_endpoint().rsplit(":", 1)[1]
    argv = a1studio(
        "bridge",
        "--hardware",
        "--robot-ip",
        "127.0.0.1",
        "--robot-port",
        str(free_udp_port()),
        "--local-port",
        str(free_udp_port()),
        "--listen",
        f"tcp/0.0.0.0:{port}",
        "--robot-id",
        "open",
        "--insecure",
    )
    stderr = tmp_path / "stderr"
    with (
        stderr.open("w") as err,
        ready_child(argv, "bridge ready open real dry-run link insecure", READY_TIMEOUT_S, stderr=err),
    ):
        status = subprocess.run(
            a1studio("status", "--connect", f"tcp/127.0.0.1:{port}", "--robot-id", "open", "--json", "--timeout", "10"),
            capture_output=True,
            text=True,
            timeout=180,
        )
    assert status.returncode == 0, status.stderr
    assert json.loads(status.stdout)["link_security"] == "insecure"
    assert "WARNING: plain zenoh beyond loopback" in stderr.read_text()


def test_a_session_without_a_valid_certificate_cannot_connect(certs, tmp_path):
    rid = "nocert"
    other = tmp_path / "other"
    init_certs(other)  # a CA the bridge does not trust
    with secure_bridge(rid, certs) as endpoint, secure_observer(endpoint, rid, certs) as obs:
        before = obs.wait_status(lambda s: True)
        no_cert = zenoh.Config()  # TLS that trusts the bridge's CA but shows no certificate of its own
        no_cert.insert_json5("scouting/multicast/enabled", "false")
        no_cert.insert_json5("connect/endpoints", json.dumps([endpoint]))
        no_cert.insert_json5("transport/link/tls", json.dumps({"root_ca_certificate": str(certs / "ca.pem")}))
        plain = LinkConfig(connect=[endpoint.replace("tls/", "tcp/", 1)]).to_zenoh()
        stranger = LinkConfig(connect=[endpoint], tls=tls_config(other, "operator")).to_zenoh()
        for config in (no_cert, plain, stranger):
            session = zenoh.open(config)
            try:
                keys = p.keys(rid)
                for seq in range(1, 20):
                    session.put(keys["cmd"], p.pack_cmd(seq, stand_command()))
                session.put(keys["estop"], p.pack_estop(1, "cli"))
                assert list(session.get(keys["arm"], payload=p.pack_arm(1, True), timeout=1.0)) == []
                assert list(session.get(keys["info"], timeout=1.0)) == []
            finally:
                session.close()
        with pytest.raises(LinkError, match="no bridge answered"):
            with client(endpoint, rid, tls_config(other, "operator"), connect_timeout_s=1.0):
                pass
        after = obs.wait_status(lambda s: True)
    no_counter_moved(before, after)
    assert not after.estopped and after.trips["estop"] == 0


def test_a_viewer_cannot_arm_command_or_reset_and_its_estop_latches(certs):
    rid = "viewer"
    with (
        secure_bridge(rid, certs, "--passive-after-ms", "10000") as endpoint,
        secure_observer(endpoint, rid, certs) as obs,
        client(endpoint, rid, tls_config(certs, "viewer")) as viewer,
    ):
        before = obs.wait_status(lambda s: True)
        assert viewer.link_status()["link_security"] == "mtls" and viewer.kind == "sim"  # it may read
        assert viewer.sim_extras is None and not viewer.may_drive  # a studio as viewer offers no sim controls
        with pytest.raises(LinkError, match="refused by the link's access control"):
            viewer.arm()
        with pytest.raises(LinkError, match="refused"):
            viewer.exchange(stand_command())  # never reaches the bridge: no "disarmed" rejection is counted
        with pytest.raises(LinkError, match="refused"):
            viewer.set_payload(Payload(6.0))
        out = subprocess.run(
            a1studio("arm", "--connect", endpoint, "--robot-id", rid, "--secure", str(certs), "--as", "viewer"),
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert out.returncode == 1 and "access control" in out.stderr, out.stderr
        assert viewer.link_status()["refused"] == {"arm": 1, "cmd": 1, "payload": 1}
        no_counter_moved(before, obs.wait_status(lambda s: True))

        with client(endpoint, rid, tls_config(certs, "alice"), auto_arm=True) as operator:
            with Commander(operator, stand_command()) as commander:
                obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 100)
                viewer.estop()
                stopped = obs.wait_status(lambda s: s.estopped)
                commander.thread.join(timeout=5)
            assert isinstance(commander.error, LinkError)
            assert stopped.mode == p.MODE_DAMPING and not stopped.armed and stopped.last_trip == "estop"
            with pytest.raises(LinkError, match="refused"):
                viewer.arm()  # a viewer may stop the robot, never start it again
            assert obs.wait_status(lambda s: True).estopped
            assert operator.arm().armed  # an operator clears the e-stop
            assert not obs.wait_status(lambda s: True).estopped


def walk(endpoint: str, rid: str, obs: Observer, *secure: str) -> dict | None:
    """The 6 kg adaptive walk over the link (lockstep); None when the machine starved the controller for longer
    than the bridge's lockstep wait (its watchdog then tripped stale, as designed: nothing about the link)."""
    out = subprocess.run(
        a1studio(
            "scenario", "--robot", "zenoh", "--connect", endpoint, "--robot-id", rid, *secure, *scenario_args(10.0)
        ),
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=real_time_priority,
    )
    assert out.returncode in (0, 1) and out.stdout, out.stderr  # a crash is a failure, starved or not
    result = json.loads(out.stdout)
    after = obs.wait_status(lambda s: not s.controller_alive)
    if result["stopped_by_robot"] is not None and after.trips["stale"] > 0:
        return None
    assert out.returncode == 0 and result["stopped_by_robot"] is None, out.stderr
    assert after.rejected == dict.fromkeys(p.REJECT_CAUSES, 0) and after.trips["liveliness"] == 0
    return result


def walk_twice(endpoint: str, rid: str, obs: Observer, *secure: str) -> dict:
    """`walk`, once more if the machine starved it; skips when it starved it twice."""
    for _ in range(2):
        result = walk(endpoint, rid, obs, *secure)
        if result is not None:
            return result
    pytest.skip(f"{rid}: the machine starved the controller beyond the bridge's lockstep wait twice")


@pytest.mark.slow
def test_operator_walks_6kg_over_tls_like_over_plain_tcp(certs):
    from test_link_bridge import bridge, observer

    warm_up()
    with bridge("walkplain", "--pace", "lockstep") as (endpoint, _), observer(endpoint, "walkplain") as obs:
        plain = walk_twice(endpoint, "walkplain", obs)
    with (
        secure_bridge("walktls", certs, "--pace", "lockstep") as endpoint,
        secure_observer(endpoint, "walktls", certs) as obs,
    ):
        secure = walk_twice(endpoint, "walktls", obs, "--secure", str(certs), "--as", "alice")
    for run in (plain, secure):
        assert not run["fell"] and run["simulated_s"] == pytest.approx(10.0) and run["forward_m"] > 0.5
    for metric in ("z_err_rms_m", "z_err_max_m", "pitch_err_max_deg", "roll_err_max_deg"):
        assert secure[metric] <= 1.5 * plain[metric], (metric, secure[metric], plain[metric])


def test_insecure_is_for_hardware_only():
    out = subprocess.run(
        a1studio("bridge", "--sim", "--insecure", "--listen", "tcp/127.0.0.1:1"),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 2 and "--insecure: only with --hardware" in out.stderr, out.stderr


def test_through_a_secure_router_a_viewer_is_refused_and_an_operator_drives(certs):
    router = tls_endpoint()
    secure = ["--secure", str(certs)]
    client_flags = ["--zenoh-mode", "client", "--connect", router, "--robot-id", "routedtls"]
    with (
        ready_child(a1studio("router", "--listen", router, *secure), "router ready"),
        ready_child(
            a1studio("bridge", "--sim", "--pace", "lockstep", "--listen", tls_endpoint(), *secure, *client_flags),
            "bridge ready routedtls sim link mtls",
            READY_TIMEOUT_S,
            real_time_priority,
        ),
    ):
        refused = subprocess.run(
            a1studio("arm", *client_flags, *secure, "--as", "viewer", "--timeout", "10"),
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert refused.returncode == 1 and "access control" in refused.stderr, refused.stderr
        run = subprocess.run(
            a1studio(
                "scenario", "--robot", "zenoh", *client_flags, *secure, "--as", "operator", "--duration", "3", "--json"
            ),
            capture_output=True,
            text=True,
            timeout=180,
            preexec_fn=real_time_priority,
        )
        assert run.returncode == 0, run.stderr
        result = json.loads(run.stdout)
        assert not result["fell"] and result["simulated_s"] == 3.0
