"""Zenoh sessions for every udoftt process (server, router, console, panel, replay).

Defaults are closed (docs/design.md 8): multicast scouting and gossip off, and no
listener unless asked for; a peer that only sets `connect` would otherwise listen on a random
port on all interfaces (docs/design.md 9.1), so `listen.endpoints` is always set explicitly.
"""
from __future__ import annotations

import json

from sim_server.schema import DEFAULT_ENDPOINT


class BusError(Exception):
    """Zenoh could not be opened (port in use, bad endpoint, nothing to connect to)."""


def zenoh_config(listen=(), connect=(), mode: str = "peer", lease_ms: int | None = None):
    import zenoh

    cfg = {
        "mode": mode,
        "listen": {"endpoints": list(listen)},
        "connect": {"endpoints": list(connect)},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    if lease_ms:
        cfg["transport"] = {"link": {"tx": {"lease": lease_ms}}}
    try:
        return zenoh.Config.from_json5(json.dumps(cfg))
    except Exception as e:              # zenoh.ZError: a bad endpoint string
        raise BusError(f"bad endpoint in listen {list(listen)} / connect {list(connect)}: {e}") from None


def open_session(listen=(), connect=(), mode: str = "peer", lease_ms: int | None = None):
    import zenoh

    cfg = zenoh_config(listen, connect, mode, lease_ms)
    try:
        return zenoh.open(cfg)
    except Exception as e:              # zenoh.ZError: address in use, unreachable router
        msg = str(e)
        if "in use" in msg.lower():
            msg = f"{', '.join(listen)} is already in use (another server? choose --listen)"
        raise BusError(msg) from None


def client_session(connect: str | None = None):
    """A console's or panel's session: connect to the server (default loopback), no listener."""
    return open_session(listen=(), connect=(connect or DEFAULT_ENDPOINT,))
