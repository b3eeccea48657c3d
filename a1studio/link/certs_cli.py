"""`a1studio certs init|add` and the `--secure DIR --as NAME` flags of every zenoh command.

    a1studio certs init DIR [--host 192.168.123.161 ...]
    a1studio certs add  DIR NAME --role operator|viewer [--host ...]

With `--secure DIR --as NAME` a command uses only ``tls/`` endpoints and shows
certificate ``DIR/NAME.pem`` (its role is the certificate's common name); the
bridge and the router default to their own certificates (``--as bridge`` /
``--as router``) and enforce the access control of `acl`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from a1studio.link.certs import HOLDER_ROLES, ROLES, add_cert, init_certs, tls_config
from a1studio.link.config import TlsConfig


def add_secure_flags(parser: argparse.ArgumentParser, default_as: str | None = None) -> None:
    """`--secure DIR` and `--as NAME` (`default_as`: the bridge's or router's own certificate)."""
    parser.add_argument(
        "--secure",
        type=Path,
        metavar="DIR",
        help="mutual TLS with the certificates in DIR (a1studio certs init): tls/ endpoints only",
    )
    parser.add_argument(
        "--as",
        dest="as_name",
        default=default_as,
        metavar="NAME",
        help="with --secure: the certificate DIR/NAME.pem to show, e.g. operator or viewer"
        + (f" (default {default_as})" if default_as else ""),
    )
    parser.set_defaults(as_default=default_as)


def secure_tls(args: argparse.Namespace) -> TlsConfig | None:
    """The TLS settings of `--secure DIR --as NAME`, None without `--secure`; raises ValueError naming the flag."""
    if args.secure is None:
        if args.as_name not in (None, args.as_default):
            raise ValueError("--as: only with --secure DIR")
        return None
    if args.as_name is None:
        raise ValueError(f"--secure: give the certificate to show with --as NAME (e.g. {' or '.join(HOLDER_ROLES)})")
    return tls_config(args.secure, args.as_name)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio certs init|add`."""
    c = subparsers.add_parser("certs", help="a small CA and certificates for the secure zenoh link")
    sub = c.add_subparsers(dest="certs_command", required=True)
    i = sub.add_parser("init", help="create DIR with a CA and certificates for bridge, router, operator, viewer")
    i.add_argument("dir", type=Path)
    i.add_argument(
        "--host",
        action="append",
        default=[],
        help="another name or address the bridge / router is reached at (repeatable; localhost and 127.0.0.1 always)",
    )
    i.set_defaults(func=run_certs)
    a = sub.add_parser("add", help="issue one more certificate from DIR's CA")
    a.add_argument("dir", type=Path)
    a.add_argument("name", help="file name of the new certificate (DIR/NAME.pem, DIR/NAME.key)")
    a.add_argument("--role", required=True, choices=ROLES, help="operator or viewer (bridge / router: robot side)")
    a.add_argument("--host", action="append", default=[], help="with --role bridge or router: names it is reached at")
    a.set_defaults(func=run_certs)


def run_certs(args: argparse.Namespace) -> int:
    """`a1studio certs init|add`: print one line per certificate written."""
    try:
        if args.certs_command == "init":
            holders = init_certs(args.dir, tuple(args.host))
        else:
            holders = [add_cert(args.dir, args.name, args.role, tuple(args.host))]
    except (ValueError, OSError) as err:
        sys.stderr.write(f"a1studio certs: {err}\n")
        return 2
    for h in holders:
        print(f"{h.role:8s} {h.cert_path} {h.key_path}")
    if args.certs_command == "init":
        print(f"CA       {args.dir / 'ca.pem'} (keep {args.dir / 'ca.key'} off the robot)")
    return 0
