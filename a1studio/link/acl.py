"""Zenoh access control for the secure link: who may do what, by certificate role.

The process that accepts the others' links (the bridge peer to peer, the
router with three or more processes) enforces these rules in its own zenoh
session (``access_control``); peers are matched by their certificate's
common name, which is their role (see `certs`). Default: deny.

* ``bridge``, ``router``, ``operator``: everything under ``a1studio/**``.
* ``viewer``: subscribe (state, status, remote, truth, liveliness), query
  ``info``, and put ``estop`` (anyone may stop the robot); to it flow the
  bridge's publications, replies and declarations. Everything else is denied:
  put on ``cmd``, query ``arm`` (which is how an e-stop is cleared), the sim's
  queryables (payload, push, reset), a controller liveliness token.

Zenoh drops a denied message before any callback of the receiving session
runs and counts or logs nothing the Python API can see: a denied ``cmd``
never reaches the bridge (its counters do not move), and a denied query ends
at once with no reply, which `client.ZenohRobot` reports as refused.
"""

from __future__ import annotations

from dataclasses import dataclass

ALL_MESSAGES = (
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
)
FULL_ROLES = ("bridge", "router", "operator")
VIEWER_ROLES = ("viewer",)
ALL_KEYS = "a1studio/**"


@dataclass(frozen=True)
class AccessRule:
    """Allow `messages` in the direction `flow` (ingress: from the peer, egress: to it) on `key_exprs`."""

    rule_id: str
    flow: str
    messages: tuple[str, ...]
    key_exprs: tuple[str, ...]

    def as_json(self) -> dict:
        """The rule in zenoh's ``access_control/rules`` format."""
        return {
            "id": self.rule_id,
            "permission": "allow",
            "flows": [self.flow],
            "messages": list(self.messages),
            "key_exprs": list(self.key_exprs),
        }


FULL_RULES = (
    AccessRule("full_in", "ingress", ALL_MESSAGES, (ALL_KEYS,)),
    AccessRule("full_out", "egress", ALL_MESSAGES, (ALL_KEYS,)),
)
VIEWER_RULES = (
    AccessRule(
        "viewer_watch",
        "ingress",
        ("declare_subscriber", "declare_liveliness_subscriber", "liveliness_query"),
        (ALL_KEYS,),
    ),
    AccessRule("viewer_info", "ingress", ("query",), ("a1studio/*/info",)),
    AccessRule("viewer_estop", "ingress", ("put",), ("a1studio/*/estop",)),
    AccessRule(
        "viewer_out",
        "egress",
        ("put", "reply", "declare_subscriber", "declare_queryable", "liveliness_token"),
        (ALL_KEYS,),
    ),
)


@dataclass(frozen=True)
class AccessControl:
    """The access-control section of the accepting session: full roles, viewer roles (certificate common names)."""

    full_roles: tuple[str, ...] = FULL_ROLES
    viewer_roles: tuple[str, ...] = VIEWER_ROLES

    def as_json(self) -> dict:
        """Zenoh's ``access_control`` object: default deny, the rules above per role."""
        return {
            "enabled": True,
            "default_permission": "deny",
            "rules": [rule.as_json() for rule in (*FULL_RULES, *VIEWER_RULES)],
            "subjects": [
                {"id": "full", "cert_common_names": list(self.full_roles)},
                {"id": "viewer", "cert_common_names": list(self.viewer_roles)},
            ],
            "policies": [
                {"id": "full", "rules": [r.rule_id for r in FULL_RULES], "subjects": ["full"]},
                {"id": "viewer", "rules": [r.rule_id for r in VIEWER_RULES], "subjects": ["viewer"]},
            ],
        }
