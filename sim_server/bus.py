"""Zenoh sessions for every udoftt process (server, router, console, panel, replay).

Defaults are closed (docs/design.md 8): multicast scouting and gossip off, and no
listener unless asked for; a peer that only sets `connect` would otherwise listen on a random
port on all interfaces (docs/design.md 9.1), so `listen.endpoints` is always set explicitly.

Consoles, panels and viewers open in client mode: with gossip off, a peer behind a router
receives nothing, a client receives everything the router routes to it (docs/remote-operation.md).
The security settings (sim_server/bus_security.py) and a user's `--zenoh-config` file are
inserted leaf by leaf on top of these defaults, so the project's own settings survive unless
the file names the same leaf.
"""
from __future__ import annotations

import json

from sim_server.schema import DEFAULT_ENDPOINT


REFUSAL_CONFIRM_S = 1.0     # a client is refused only when a listening endpoint refuses this long


class BusError(Exception):
    """Zenoh could not be opened (port in use, bad endpoint, refused connection, bad config).
    `code` is the exit code it means: 3 a runtime failure, 2 bad input."""
    code = 3


# The server's transmit queue for data: 16 batches (Zenoh's default is 2). State goes out
# with congestion control DROP so that a subscriber that does not read cannot hold the loop;
# the deeper queue lets a subscriber that reads absorb a stall of the machine without a
# dropped frame (with 2 batches of express messages, a 20 ms stall lost frames).
# A put on a queue that stays full waits `wait_before_drop` (Zenoh's default 1 ms) before it
# drops: 100 us keeps a congested link from costing the loop a millisecond a frame.
SERVER_TX_QUEUE = {"size": {"data": 16},
                   "congestion_control": {"drop": {"wait_before_drop": 100}}}


def _leaves(tree, prefix=""):
    """(path, value) for every leaf of a JSON tree: maps are walked, lists and scalars are leaves."""
    if isinstance(tree, dict) and (tree or not prefix):
        for k, v in tree.items():
            yield from _leaves(v, f"{prefix}/{k}" if prefix else str(k))
    else:
        yield prefix, tree


def read_zenoh_config_file(path: str) -> dict:
    """A user's Zenoh configuration (JSON5). BusError names the file and what is wrong."""
    import json5

    try:
        with open(path, encoding="utf-8") as f:
            tree = json5.load(f)
    except OSError as e:
        raise _bad_input(f"--zenoh-config {path}: {e.strerror}") from None
    except ValueError as e:
        raise _bad_input(f"--zenoh-config {path}: not JSON5: {e}") from None
    if not isinstance(tree, dict):
        raise _bad_input(f"--zenoh-config {path}: expected a map at the top")
    return tree


def _bad_input(msg: str) -> BusError:
    e = BusError(msg)
    e.code = 2
    return e


# Zenoh's own endpoint errors name neither the option nor the value ("invalid port value",
# at open time, as a runtime failure): the locators users type are checked here first.
_IP_PROTOCOLS = ("tcp", "udp", "tls", "quic", "ws")


def check_endpoint(endpoint: str, option: str) -> None:
    """`proto/host:port[#options]` as Zenoh takes it; BusError (exit 2) names the option."""
    locator = str(endpoint).split("#", 1)[0]
    proto, sep, address = locator.partition("/")
    if not sep or not proto or not address:
        raise _bad_input(f"{option} {endpoint}: expected PROTOCOL/HOST:PORT, e.g. tcp/127.0.0.1:7447")
    if proto not in _IP_PROTOCOLS:
        return                                  # unix sockets, serial ...: Zenoh's to judge
    host, colon, port = address.rpartition(":")
    if not colon or not host or (host.startswith("[") != host.endswith("]")):
        raise _bad_input(f"{option} {endpoint}: expected {proto}/HOST:PORT (IPv6 in brackets)")
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise _bad_input(f"{option} {endpoint}: the port must be a number 0-65535, got {port!r}")


def zenoh_config(listen=(), connect=(), mode: str = "peer", lease_ms: int | None = None,
                 security=None, tx_queue: dict | None = None):
    """The session's zenoh.Config: the closed defaults, then `security` (a BusSecurity), then
    the user's file, each inserted leaf by leaf."""
    import zenoh

    for ep in listen:
        check_endpoint(ep, "--listen")
    for ep in connect:
        check_endpoint(ep, "--connect")

    cfg = {
        "mode": mode,
        "listen": {"endpoints": list(listen)},
        "connect": {"endpoints": list(connect)},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    tx = {}
    if lease_ms:
        tx["lease"] = lease_ms
    if tx_queue:
        tx["queue"] = tx_queue
    if tx:
        cfg["transport"] = {"link": {"tx": tx}}
    try:
        conf = zenoh.Config.from_json5(json.dumps(cfg))
    except Exception as e:              # zenoh.ZError: a bad endpoint string
        raise _bad_input(f"bad endpoint in listen {list(listen)} / connect {list(connect)}: "
                         f"{_zenoh_reason(e)}") from None
    layers = []
    if security is not None:
        layers.append(("", security.config_leaves(mode)))
    if security is not None and security.config_file:
        layers.append((f"--zenoh-config {security.config_file}: ",
                       read_zenoh_config_file(security.config_file)))
    for where, tree in layers:
        for path, value in _leaves(tree):
            try:
                conf.insert_json5(path, json.dumps(value))
            except Exception as e:      # zenoh.ZError: unknown key, wrong type
                raise _bad_input(f"{where}{path} = {json.dumps(value)}: {_zenoh_reason(e)}") from None
    if mode != "client" and not (security is not None and security.insecure):
        from sim_server.bus_security import check_exposure
        check_exposure(conf)
    return conf


def _zenoh_reason(e: Exception) -> str:
    """Zenoh's message without the Rust source location it appends."""
    msg = str(e)
    for cut in (" at /", " at src/"):
        if cut in msg:
            msg = msg.split(cut)[0]
    return msg.strip().removeprefix('Str("').removesuffix('")')


def open_session(listen=(), connect=(), mode: str = "peer", lease_ms: int | None = None,
                 security=None, tx_queue: dict | None = None):
    import zenoh

    cfg = zenoh_config(listen, connect, mode, lease_ms, security, tx_queue)
    try:
        return zenoh.open(cfg)
    except Exception as e:              # zenoh.ZError: address in use, unreachable router
        msg = _zenoh_reason(e)
        if "in use" in msg.lower():
            msg = f"{', '.join(listen)} is already in use (another server? choose --listen)"
        raise BusError(msg) from None


def public_endpoints(endpoints) -> list[str]:
    """Endpoints as others may see them (a status reply): without the options after `#`,
    which for TLS name certificate and key files."""
    return [str(e).split("#", 1)[0] for e in endpoints]


def client_session(connect: str | None = None, security=None, wait_s: float = 30.0):
    """A console's, panel's or viewer's session: a Zenoh client of the server or a router
    (default the loopback server), no listener. A client cannot open without its server, so
    while nothing listens at the endpoint yet it tries again for up to wait_s; a refusal
    (TLS, credentials) is a BusError at once, saying why (sim_server/bus_diagnose.py)."""
    import time

    from sim_server.bus_diagnose import NOTHING_LISTENS, why_refused

    endpoint = connect or DEFAULT_ENDPOINT
    end = time.monotonic() + wait_s
    refused_since = None
    while True:
        try:
            return open_session(listen=(), connect=(endpoint,), mode="client", security=security)
        except BusError as e:
            if e.code == 2:
                raise
            why = why_refused(endpoint, security)
            now = time.monotonic()
            if why is not None and NOTHING_LISTENS in why:
                refused_since = None
                if now >= end:
                    raise BusError(f"no server answered within {wait_s:g} s: {why}") from None
            else:
                # something listens and refused: a refusal that stays, or a server whose port
                # is open a moment before its session takes clients
                refused_since = refused_since or now
                if now - refused_since >= REFUSAL_CONFIRM_S:
                    raise BusError(why or str(e)) from None
        time.sleep(0.2)


SOURCE_INFO_BATCH = 100     # source infos built at a time (a second of state frames at 100 Hz)


class Sourced:
    """A publisher whose samples carry its source info (its Zenoh session's id and a sequence
    number, one more each sample), so that a panel can tell the watched server's frames from
    another session's (instruments/source.py). What a publisher claims is not proof:
    docs/panel.md.

    The source infos are built SOURCE_INFO_BATCH at a time, in the put that finds none left:
    one built alone right after the server loop's 10 ms wait costs 17-18 us of thread CPU
    (every object cold), taking a built one 12-14 us (clock reads included), and one of a
    batch under a microsecond (docs/kernel.md, Serving a frame at 100 Hz)."""

    def __init__(self, pub):
        import zenoh

        self._pub, self._id, self._sn, self._info = pub, pub.id, 0, zenoh.SourceInfo
        self._infos: list = []          # the next ones, the next at the end

    def put(self, data: bytes) -> None:
        infos = self._infos
        if not infos:
            sn, info, gid = self._sn, self._info, self._id
            infos[:] = [info(gid, n) for n in range(sn + SOURCE_INFO_BATCH, sn, -1)]
            self._sn = sn + SOURCE_INFO_BATCH
        self._pub.put(data, source_info=infos.pop())
