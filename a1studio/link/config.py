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

import zenoh

LINK_MODES = ("peer", "client", "router")


@dataclass(frozen=True)
class LinkConfig:
    """A zenoh session: endpoints to connect to and listen on, and the mode (peer, client, router)."""
    connect: list[str] = field(default_factory=list)
    listen: list[str] = field(default_factory=list)
    mode: str = "peer"
    lease_ms: int = 1000
    keep_alive: int = 4  # keep-alive messages per lease
    multicast_scouting: bool = False

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad endpoint or mode."""
        if self.mode not in LINK_MODES:
            raise ValueError(f"zenoh mode: expected one of {', '.join(LINK_MODES)}, got {self.mode!r}")
        for endpoint in [*self.connect, *self.listen]:
            if "/" not in endpoint:
                raise ValueError(f"zenoh endpoint: expected PROTO/ADDRESS:PORT like tcp/127.0.0.1:7447, "
                                 f"got {endpoint!r}")
        if self.lease_ms < 100:
            raise ValueError(f"zenoh lease: expected >= 100 ms, got {self.lease_ms}")

    def to_zenoh(self) -> zenoh.Config:
        """The zenoh configuration: these endpoints only, multicast scouting off."""
        self.validate()
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps(self.mode))
        config.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        config.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        config.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        config.insert_json5("transport/link/tx/lease", json.dumps(self.lease_ms))
        config.insert_json5("transport/link/tx/keep_alive", json.dumps(self.keep_alive))
        return config


def open_session(config: LinkConfig) -> zenoh.Session:
    """Open a zenoh session; raises ValueError with the endpoint on failure."""
    try:
        return zenoh.open(config.to_zenoh())
    except zenoh.ZError as err:
        raise ValueError(f"cannot open zenoh session (listen {config.listen}, connect {config.connect}): {err}") \
            from None
