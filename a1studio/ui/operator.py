"""Who may operate the studio: every browser on loopback; beyond it, the one that entered the passphrase.

`a1studio serve --host` other than loopback needs an operator passphrase
(`--passphrase`, or one generated and printed at start). A browser that has
not entered it is a spectator: it sees the robot, the plots and the panels
move, but its clicks, keys, drags and widget changes change nothing (every
page callback goes through `widgets.Guard`, which asks `OperatorGate` and
puts a refused widget back). Anyone may press E-STOP (as on the link:
anyone may stop the robot, only an operator may start it).

One operator at a time: the passphrase is refused while another browser
operates, until that one gives up control or leaves. Arming is an
operator's act, so the deadman (`Session.client_left`) is the operator's
browser: when it leaves, the robot is disarmed and the seat is free. With
no passphrase (loopback) every browser operates, as before.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
import threading

LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """Whether serving on `host` reaches this machine only (127.0.0.0/8, ::1, localhost)."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may be reachable from elsewhere


def new_passphrase() -> str:
    """A random passphrase to print at start (about 60 bits, easy to type)."""
    return secrets.token_urlsafe(8)


class OperatorGate:
    """The operator seat (see module docstring); `passphrase` None: every browser operates."""

    def __init__(self, passphrase: str | None = None):
        if passphrase is not None and not passphrase.strip():
            raise ValueError("--passphrase: give a non-empty passphrase")
        self.passphrase = passphrase
        self._operator: int | None = None
        self._lock = threading.Lock()

    @property
    def required(self) -> bool:
        """Whether browsers need the passphrase to operate."""
        return self.passphrase is not None

    @property
    def operator(self) -> int | None:
        """The operating browser's client id (None: the seat is free, or no passphrase is needed)."""
        return self._operator

    def may_operate(self, client_id: int | None) -> bool:
        """Whether a change from browser `client_id` is taken (None: the server itself, always)."""
        return self.passphrase is None or client_id is None or client_id == self._operator

    def claim(self, client_id: int, passphrase: str) -> str:
        """Make `client_id` the operator; returns what to tell it. Raises PermissionError with the reason (a wrong
        passphrase, or another browser operating)."""
        if self.passphrase is None:
            return "every browser operates here (loopback): no passphrase needed"
        if not hmac.compare_digest(passphrase.strip().encode(), self.passphrase.encode()):
            raise PermissionError("wrong passphrase")
        with self._lock:
            if self._operator not in (None, client_id):
                raise PermissionError("another browser operates the robot; it must give up control or leave first")
            self._operator = client_id
        return "you operate the robot: this browser holds the deadman once it arms"

    def release(self, client_id: int) -> bool:
        """`client_id` gives up control or left; returns whether it was the operator."""
        with self._lock:
            if self._operator != client_id:
                return False
            self._operator = None
            return True
