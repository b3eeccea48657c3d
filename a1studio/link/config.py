"""Zenoh session configuration for the A1 link.

Peer mode, multicast scouting off, explicit endpoints (e.g. ``tcp/127.0.0.1:7447``)
so sessions only meet the peers they are told about, and a short transport lease
so a peer that vanishes without closing its link is noticed within ~1 s (a
killed process on loopback closes its TCP link and is noticed at once). Two
processes talk peer to peer; for more, run a router (`a1studio router`, or
zenohd) and connect everyone to it as a client (`mode="client"` plus `connect`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from ipaddress import ip_address
from pathlib import Path

import zenoh

from a1studio.link.acl import AccessControl

LINK_MODES = ("peer", "client", "router")
LOOPBACK_NAMES = ("localhost",)


@dataclass(frozen=True)
class TlsConfig:
    """Mutual TLS: the CA that signs every peer, this session's certificate and key (PEM files), and whether a
    connecting session checks the listener's name or address against its certificate."""

    root_ca_path: Path
    cert_path: Path
    key_path: Path
    role: str
    verify_name_on_connect: bool = True

    def as_json(self) -> dict:
        """Zenoh's ``transport/link/tls`` object."""
        cert, key = str(self.cert_path), str(self.key_path)
        return {
            "root_ca_certificate": str(self.root_ca_path),
            "enable_mtls": True,
            "listen_certificate": cert,
            "listen_private_key": key,
            "connect_certificate": cert,
            "connect_private_key": key,
            "verify_name_on_connect": self.verify_name_on_connect,
        }


def endpoint_host(endpoint: str) -> str:
    """The host of ``proto/host:port`` (brackets of an IPv6 address removed, ``#...`` options dropped)."""
    address = endpoint.split("/", 1)[1].split("#", 1)[0]
    host = address.rsplit(":", 1)[0] if ":" in address else address
    return host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    """Whether `endpoint` stays on this machine (127.0.0.0/8, ::1 or localhost)."""
    host = endpoint_host(endpoint)
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: may be anywhere


@dataclass(frozen=True)
class LinkConfig:
    """A zenoh session: endpoints to connect to and listen on, and the mode (peer, client, router)."""

    connect: list[str] = field(default_factory=list)
    listen: list[str] = field(default_factory=list)
    mode: str = "peer"
    lease_ms: int = 1000
    keep_alive: int = 4  # keep-alive messages per lease
    multicast_scouting: bool = False
    tls: TlsConfig | None = None
    access_control: AccessControl | None = None  # the accepting session's rules (needs `tls`)

    @property
    def security(self) -> str:
        """One of `protocol.LINK_SECURITY`: "mtls" with `tls`; without, "plain" on loopback only, else "insecure"."""
        if self.tls is not None:
            return "mtls"
        return "plain" if all(is_loopback(e) for e in [*self.connect, *self.listen]) else "insecure"

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad endpoint or mode."""
        if self.mode not in LINK_MODES:
            raise ValueError(f"zenoh mode: expected one of {', '.join(LINK_MODES)}, got {self.mode!r}")
        for endpoint in [*self.connect, *self.listen]:
            if "/" not in endpoint:
                raise ValueError(
                    f"zenoh endpoint: expected PROTO/ADDRESS:PORT like tcp/127.0.0.1:7447, got {endpoint!r}"
                )
        if self.tls is not None:
            plain = [e for e in [*self.connect, *self.listen] if not e.startswith("tls/")]
            if plain:
                raise ValueError(f"--secure: only tls/ endpoints (e.g. tls/127.0.0.1:7447), got {', '.join(plain)}")
            for path in (self.tls.root_ca_path, self.tls.cert_path, self.tls.key_path):
                if not Path(path).is_file():
                    raise ValueError(f"--secure: {path} is missing")
        elif self.access_control is not None:
            raise ValueError("access control needs --secure (peers are told apart by their certificates)")
        if self.lease_ms < 100:
            raise ValueError(f"zenoh lease: expected >= 100 ms, got {self.lease_ms}")

    def to_zenoh(self) -> zenoh.Config:
        """The zenoh configuration: these endpoints only, multicast scouting off (TLS only with `tls`)."""
        self.validate()
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps(self.mode))
        config.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        config.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        config.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        config.insert_json5("transport/link/tx/lease", json.dumps(self.lease_ms))
        config.insert_json5("transport/link/tx/keep_alive", json.dumps(self.keep_alive))
        if self.tls is not None:
            config.insert_json5("transport/link/protocols", json.dumps(["tls"]))
            config.insert_json5("transport/link/tls", json.dumps(self.tls.as_json()))
        if self.access_control is not None:
            config.insert_json5("access_control", json.dumps(self.access_control.as_json()))
        return config


def open_session(config: LinkConfig) -> zenoh.Session:
    """Open a zenoh session; raises ValueError with the endpoint on failure."""
    try:
        return zenoh.open(config.to_zenoh())
    except zenoh.ZError as err:
        raise ValueError(
            f"cannot open zenoh session (listen {config.listen}, connect {config.connect}): {err}"
        ) from None
