"""Roles (observer, pilot, instructor, server) and the deny-by-default Zenoh ACL built from them.

A roles file (TOML) maps identities to roles: user names (checked against a users file) and
certificate common names (checked under mutual TLS):

    [users]
    alice = "pilot"
    ivan = "instructor"
    udoftt-server = "server"     # the server's own identity when it connects to a router

    [certificates]
    panel-3 = "observer"

What each role may do (docs/remote-operation.md): an observer subscribes to and queries
state, events, stats, ack, status and the liveliness tokens, and declares its own token
`alive/client/<name>`; a pilot also sends commands on `cmd/<name>`; an instructor also sends
controls on `control/<name>`; only the server may publish state, events, stats and acks and
answer status, cmd and control. The name in the key is what binds a command's `origin` to the
authenticated identity: the server takes the origin from the key, and the ACL lets an identity
use only its own key. Everything else is denied (an allow-by-default ACL lets an unrelated
allow on an overlapping subject undo a deny).
"""
from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field

ROLES = ("observer", "pilot", "instructor", "server")
IDENTITY_RE = re.compile(r"^[A-Za-z0-9_.:@+-]{1,64}$")   # one key-expression chunk, no wildcards

# what every role may watch (key suffixes under udoftt/<sim-id>/)
WATCHED = ("state", "events", "stats", "ack", "status", "alive/**")
_IN_WATCH = ["declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query"]
_OUT_WATCH = ["put", "delete", "reply", "liveliness_token", "declare_subscriber",
              "declare_queryable", "declare_liveliness_subscriber"]
_ALL = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
        "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"]


class RolesError(ValueError):
    """A roles file that cannot be used; the message names the file and the entry."""


@dataclass
class Roles:
    users: dict = field(default_factory=dict)          # user name -> role
    certificates: dict = field(default_factory=dict)   # certificate CN -> role

    def role_of(self, name: str) -> str | None:
        return self.users.get(name) or self.certificates.get(name)


def read_roles(path: str) -> Roles:
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except OSError as e:
        raise RolesError(f"--roles {path}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise RolesError(f"--roles {path}: not TOML: {e}") from None
    unknown = sorted(set(doc) - {"users", "certificates"})
    if unknown:
        raise RolesError(f"--roles {path}: unknown table {unknown[0]!r} (expected [users] and "
                         "[certificates])")
    roles = Roles()
    for table, target in (("users", roles.users), ("certificates", roles.certificates)):
        entries = doc.get(table, {})
        if not isinstance(entries, dict):
            raise RolesError(f"--roles {path}: {table}: expected a table of name = \"role\"")
        for name, role in entries.items():
            if not IDENTITY_RE.match(name):
                raise RolesError(f"--roles {path}: {table}.{name}: a name is 1-64 letters, "
                                 "digits or _.:@+-")
            if role not in ROLES:
                raise RolesError(f"--roles {path}: {table}.{name} = {role!r}: expected one of "
                                 f"{', '.join(ROLES)}")
            target[name] = role
    if not roles.users and not roles.certificates:
        raise RolesError(f"--roles {path}: names no one (add [users] or [certificates] entries)")
    return roles


def _watch_keys() -> list[str]:
    return [f"udoftt/*/{s}" for s in WATCHED]


def acl(roles: Roles) -> dict:
    """The Zenoh `access_control` tree for these roles: deny by default, allow lists per
    identity. Flows are seen from the node that holds the ACL: ingress is what the identity
    sends, egress is what it receives."""
    rules = [
        {"id": "watch_in", "messages": _IN_WATCH, "flows": ["ingress"], "permission": "allow",
         "key_exprs": _watch_keys()},
        {"id": "watch_out", "messages": _OUT_WATCH, "flows": ["egress"], "permission": "allow",
         "key_exprs": _watch_keys()},
        {"id": "server_all", "messages": _ALL, "flows": ["ingress", "egress"],
         "permission": "allow", "key_exprs": ["udoftt/**"]},
    ]
    subjects, policies = [], []
    identities = ([("usernames", n, r) for n, r in sorted(roles.users.items())]
                  + [("cert_common_names", n, r) for n, r in sorted(roles.certificates.items())])
    for i, (how, name, role) in enumerate(identities):
        sid = f"s{i}"
        subjects.append({"id": sid, how: [name]})
        if role == "server":
            policies.append({"id": f"p{i}", "rules": ["server_all"], "subjects": [sid]})
            continue
        own = [f"udoftt/*/alive/client/{name}"]
        mine = []
        if role in ("pilot", "instructor"):
            mine.append(f"udoftt/*/cmd/{name}")
        if role == "instructor":
            mine.append(f"udoftt/*/control/{name}")
        rules.append({"id": f"own_in{i}", "messages": ["liveliness_token", "put", "query"],
                      "flows": ["ingress"], "permission": "allow", "key_exprs": own + mine}
                     if mine else
                     {"id": f"own_in{i}", "messages": ["liveliness_token"],
                      "flows": ["ingress"], "permission": "allow", "key_exprs": own})
        ids = ["watch_in", "watch_out", f"own_in{i}"]
        if mine:
            rules.append({"id": f"own_out{i}", "messages": ["reply"], "flows": ["egress"],
                          "permission": "allow", "key_exprs": mine})
            ids.append(f"own_out{i}")
        policies.append({"id": f"p{i}", "rules": ids, "subjects": [sid]})
    return {"enabled": True, "default_permission": "deny", "rules": rules,
            "subjects": subjects, "policies": policies}
