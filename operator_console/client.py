"""The console's connection to one server: discovery, liveliness, state, acks, commands.

Zenoh delivers on its own threads; the callbacks here only store (the newest state as bytes,
events and acks into bounded deques), and the console's main loop takes them at its tick
(docs/design.md 9.1: callbacks must be short). Commands and controls are queries, so every one
gets its ack or result back, or no reply at all when the server is gone.
"""
from __future__ import annotations

import collections
import threading
import time

import msgpack

from sim_server import schema

_UNPACK = dict(raw=False, max_str_len=1 << 16, max_bin_len=0, max_array_len=4096,
               max_map_len=4096, max_ext_len=0)


class ConsoleError(Exception):
    """A problem the user can act on; `code` is the exit code (2 bad input, 3 runtime)."""

    def __init__(self, message: str, code: int = 3):
        super().__init__(message)
        self.code = code


def _decode(payload) -> dict | None:
    try:
        d = msgpack.unpackb(payload, **_UNPACK)
    except Exception:
        return None
    return d if isinstance(d, dict) else None


def discover(z, sim_id: str | None, wait_s: float) -> dict:
    """The status of the server to talk to: `--id`'s, or the only one answering
    `udoftt/*/status`. Several and no id: ConsoleError listing them (exit 2); none within
    wait_s: ConsoleError (exit 3)."""
    selector = schema.key(sim_id or "*", "status")
    end = time.monotonic() + wait_s
    while True:
        found = {}
        for r in z.get(selector, timeout=2.0):
            if r.ok is None:
                continue
            st = _decode(r.ok.payload.to_bytes())
            if st and isinstance(st.get("sim_id"), str):
                found[st["sim_id"]] = st
        if len(found) == 1:
            return next(iter(found.values()))
        if len(found) > 1:
            listing = "; ".join(f"{k} ({v.get('scenario', '?')}, {v.get('run_state', '?')}, "
                                f"t {float(v.get('t_s', 0.0)):.1f} s)" for k, v in sorted(found.items()))
            raise ConsoleError(f"{len(found)} servers answer: {listing}; choose one with --id", 2)
        if time.monotonic() >= end:
            what = f"server {sim_id!r}" if sim_id else "server"
            raise ConsoleError(f"no {what} answered {selector} within {wait_s:g} s "
                               "(is `udoftt serve` running? --connect EP?)", 3)
        time.sleep(0.2)


class ServerLink:
    """Subscriptions and requests for one sim id on an open Zenoh session."""

    def __init__(self, z, sim_id: str, origin: str, request_timeout_s: float = 3.0,
                 authenticated: bool = False):
        import zenoh

        self.z = z
        self.sim_id = sim_id
        self.origin = origin
        # authenticated: commands and controls go on cmd/<origin> and control/<origin>, the
        # keys the access control lets this identity use (sim_server/access_control.py)
        self.authenticated = authenticated
        self._own = f"/{origin}" if authenticated else ""
        self.timeout = request_timeout_s
        self._lock = threading.Lock()
        self._state_raw = None
        self._state_count = 0
        self.state: dict | None = None
        self.events: collections.deque = collections.deque(maxlen=1000)
        self.acks: collections.deque = collections.deque(maxlen=1000)
        self.presence: collections.deque = collections.deque(maxlen=100)   # True/False changes
        self.server_alive: bool | None = None
        self._zenoh = zenoh
        k = lambda s: schema.key(sim_id, s)   # noqa: E731
        self._subs = [
            z.declare_subscriber(k("state"), self._on_state),
            z.declare_subscriber(k("events"), self._on_event),
            z.declare_subscriber(k("ack"), self._on_ack),
            z.liveliness().declare_subscriber(k("alive/server"), self._on_alive, history=True),
        ]
        self._token = z.liveliness().declare_token(k(f"alive/client/{origin}"))

    # ----- Zenoh threads: store only ---------------------------------------------------------
    def _on_state(self, sample) -> None:
        raw = sample.payload.to_bytes()
        with self._lock:
            self._state_raw = raw
            self._state_count += 1

    def _on_event(self, sample) -> None:
        d = _decode(sample.payload.to_bytes())
        if d is not None:
            self.events.append(d)

    def _on_ack(self, sample) -> None:
        d = _decode(sample.payload.to_bytes())
        if d is not None:
            self.acks.append(d)

    def _on_alive(self, sample) -> None:
        alive = sample.kind != self._zenoh.SampleKind.DELETE
        with self._lock:
            if alive != self.server_alive:
                self.server_alive = alive
                self.presence.append(alive)

    # ----- main loop ---------------------------------------------------------------------------
    def poll_state(self) -> dict | None:
        """Decode the newest state frame, if a new one arrived; returns it (or None)."""
        with self._lock:
            raw, self._state_raw = self._state_raw, None
        if raw is None:
            return None
        d = _decode(raw)
        if d is not None:
            self.state = d
        return d

    @property
    def states_received(self) -> int:
        with self._lock:
            return self._state_count

    def _request(self, suffix: str, msg: dict) -> dict | None:
        data = msgpack.packb(msg, use_bin_type=True)
        try:
            replies = self.z.get(schema.key(self.sim_id, suffix), payload=data,
                                 timeout=self.timeout)
            for r in replies:
                if r.ok is not None:
                    return _decode(r.ok.payload.to_bytes())
        except Exception:                   # session closed, or the server vanished mid-way
            return None
        return None

    def command(self, payload: dict) -> dict | None:
        """Send a command (a `cmd` query); the ack, or None when no server answered."""
        return self._request("cmd" + self._own, payload)

    def control(self, op: str, **fields) -> dict | None:
        """A control request (pause, resume, speed, reset, ...); the result or None."""
        return self._request("control" + self._own, {"v": schema.SCHEMA_VERSION, "op": op,
                                                     "origin": self.origin, **fields})

    def why_no_reply(self, what: str) -> str | None:
        """Why a `cmd` or `control` got no reply, when it was not the server going away: its
        liveliness token says it is alive, so the access control dropped the request.
        None when the server is gone (or never seen)."""
        if not self.server_alive or not self.authenticated:
            return None                 # without an identity no ACL admits us: a slow server
        role = "instructor" if what == "control" else "pilot"
        who = f"user {self.origin}" if self.authenticated else "this console"
        return (f"the server is alive but did not answer: {who} may not have the {role} role "
                "(the roles file of the server or router; docs/remote-operation.md)")

    def status(self) -> dict | None:
        try:
            for r in self.z.get(schema.key(self.sim_id, "status"), timeout=self.timeout):
                if r.ok is not None:
                    return _decode(r.ok.payload.to_bytes())
        except Exception:
            return None
        return None

    def close(self) -> None:
        for s in self._subs:
            try:
                s.undeclare()
            except Exception:
                pass
        try:
            self._token.undeclare()
        except Exception:
            pass


def connect(endpoint: str | None, sim_id: str | None, origin: str, wait_s: float = 5.0,
            security=None):
    """Open the session, find the server, declare our liveliness token. (session, link, status)
    With an identity (a user name or a client certificate), the origin is that identity."""
    from sim_server.bus import BusError, client_session

    try:
        z = client_session(endpoint, security=security, wait_s=wait_s)
    except BusError as e:
        if e.code == 2:                 # bad input: the message names the option or not
            msg = str(e) if str(e).startswith("--") else f"--connect {endpoint}: {e}"
            raise ConsoleError(msg, 2) from None
        raise ConsoleError(f"zenoh: {e}", 3) from None
    identity = security.identity if security is not None else None
    try:
        st = discover(z, sim_id, wait_s)
        link = ServerLink(z, st["sim_id"], identity or origin, authenticated=identity is not None)
    except BaseException:
        z.close()
        raise
    return z, link, st
