"""Why a client's Zenoh session was refused, in one line the user can act on.

Zenoh says only "Unable to connect"; the reason is found by probing the endpoint the way the
session did, with Python's own socket and TLS: nothing listening, a TLS port reached with
tcp/ (or the reverse), a server certificate the given CA did not sign or that does not name
the host, a client certificate missing or refused, and otherwise the credentials. Each probe
is bounded by PROBE_TIMEOUT_S.
"""
from __future__ import annotations

import socket
import ssl

PROBE_TIMEOUT_S = 2.0
NOTHING_LISTENS = "nothing listens at"


def _split(endpoint: str):
    proto, _, addr = endpoint.split("#", 1)[0].partition("/")
    host, _, port = addr.rpartition(":")
    return proto, host.strip("[]"), int(port)


def _credentials(security) -> str:
    user = getattr(security, "user", None)
    if not user:
        return ("the server requires credentials: give --user NAME with --password-file FILE "
                "or --password-env VAR")
    return f"user {user} was refused: wrong password, or no such user in the server's users file"


def why_refused(endpoint: str, security=None) -> str | None:
    """One line saying why the session with `endpoint` could not open, or None when the
    endpoint cannot be probed (not tcp/ or tls/, no port)."""
    try:
        proto, host, port = _split(endpoint)
    except ValueError:
        return None
    if proto not in ("tcp", "tls"):
        return None
    where = f"{host}:{port}"
    try:
        raw = socket.create_connection((host, port), timeout=PROBE_TIMEOUT_S)
    except ConnectionRefusedError:
        return f"{endpoint}: {NOTHING_LISTENS} {where} (is the server or router running?)"
    except OSError as e:
        return f"{endpoint}: {where} cannot be reached: {e.strerror or e}"
    if proto == "tcp":
        ctx = ssl.create_default_context()
        ctx.check_hostname, ctx.verify_mode = False, ssl.CERT_NONE
        try:
            with ctx.wrap_socket(raw, server_hostname=host):
                pass
            return (f"{endpoint}: {where} speaks TLS: connect with tls/{where} and --tls-ca "
                    "(plain TCP is refused there)")
        except (ssl.SSLError, OSError):
            return f"{endpoint}: {_credentials(security)}"
    ca = getattr(security, "tls_ca", None)
    ctx = ssl.create_default_context(cafile=ca) if ca else ssl.create_default_context()
    cert, key = getattr(security, "tls_cert", None), getattr(security, "tls_key", None)
    if cert and key:
        ctx.load_cert_chain(cert, key)
    try:
        with ctx.wrap_socket(raw, server_hostname=host) as s:
            s.settimeout(0.5)                   # TLS 1.3: a refused client certificate comes
            try:                                # as an alert after the handshake
                s.recv(1)
            except (TimeoutError, socket.timeout):
                pass
    except ssl.SSLCertVerificationError as e:
        return (f"{endpoint}: the server's certificate is not trusted: {e.verify_message} "
                f"(--tls-ca {ca or '(none given)'} must be the CA that signed it, and {host} "
                "a name or address in it)")
    except ssl.SSLError as e:
        reason = (e.reason or str(e)).lower()
        if "certificate_required" in reason or "certificate required" in reason:
            return (f"{endpoint}: the server requires a client certificate (mutual TLS): give "
                    "--tls-cert and --tls-key")
        if "unknown_ca" in reason or "bad_certificate" in reason or "decrypt" in reason:
            return (f"{endpoint}: the server refused our client certificate {cert} (not signed "
                    "by the CA it trusts)")
        if "wrong_version" in reason or "record" in reason or "packet" in reason:
            return f"{endpoint}: {where} does not speak TLS (a tcp/ port? connect with tcp/{where})"
        return f"{endpoint}: TLS failed: {e.reason or e}"
    except (TimeoutError, socket.timeout):
        return (f"{endpoint}: no TLS answer from {where} within {PROBE_TIMEOUT_S:g} s (a tcp/ "
                f"port? connect with tcp/{where})")
    except OSError as e:
        return f"{endpoint}: {where}: {e.strerror or e}"
    return f"{endpoint}: {_credentials(security)}"
