"""The zenoh link's command-line flags, one definition for every command that opens a link.

`add_link_flags` gives `--connect`, `--listen`, `--robot-id`, `--zenoh-mode`
and the `--secure` / `--as` pair (`certs_cli.add_secure_flags`); the link
commands (bridge, status, estop, ...) and `scenario` / `serve --robot zenoh`
all take them. `--listen` has a per-command default (the bridge listens on
the well-known endpoint, a controller on nothing): `listen_endpoints` reads it.
`zenoh_robot` opens the robot those flags name.
"""

from __future__ import annotations

import argparse
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING

from a1studio.link.certs_cli import add_secure_flags, secure_tls

if TYPE_CHECKING:
    from a1studio.link.client import ZenohRobot


def add_link_flags(
    parser: argparse.ArgumentParser, listen_default: list[str] | None = None, default_as: str | None = None
) -> None:
    """Add the link's flags to `parser`; `listen_default`: the endpoints listened on without `--listen`;
    `default_as`: the certificate `--as` picks without the flag."""
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    parser.add_argument(
        "--listen",
        action="append",
        default=None,
        metavar="ENDPOINT",
        help=f"zenoh endpoint to listen on (repeatable; default {' '.join(listen_default or []) or 'none'})",
    )
    parser.add_argument("--robot-id", default="a1", help="robot id in the key expressions a1studio/<id>/...")
    parser.add_argument(
        "--zenoh-mode",
        choices=("peer", "client"),
        default="peer",
        help="peer to peer (two processes), or client of a router (`a1studio router`, for more)",
    )
    add_secure_flags(parser, default_as)
    parser.set_defaults(listen_default=list(listen_default or []))


def listen_endpoints(args: argparse.Namespace) -> list[str]:
    """The endpoints to listen on: `--listen`'s, else the command's default."""
    return list(args.listen if args.listen is not None else args.listen_default)


def zenoh_robot(args: argparse.Namespace, auto_arm: bool) -> AbstractContextManager[ZenohRobot]:
    """The bridge's robot on the flags' endpoints, robot id, mode and certificate (`client.open_zenoh_robot`;
    `auto_arm`: arm on the first command, for scripted runs only)."""
    from a1studio.link.client import open_zenoh_robot  # zenoh's client: only for the commands that open one

    return open_zenoh_robot(
        args.connect,
        listen_endpoints(args),
        args.robot_id,
        auto_arm=auto_arm,
        mode=args.zenoh_mode,
        tls=secure_tls(args),
    )
