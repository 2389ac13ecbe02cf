"""TLS, mutual TLS, user/password authentication and roles for the bus, as command options.

Server side (serve, router, replay --publish): a certificate and key for `tls/` listeners, the
CA that signed the clients' certificates (--mtls), a users file (`user:password` a line,
Zenoh's usrpwd dictionary), a roles file (sim_server/access_control.py) from which the
deny-by-default ACL is built. Client side (console, panel; a server connecting to a router):
the CA to trust, a client certificate and key for mutual TLS, a user name and its password from
a file or an environment variable: never from the command line, where `ps` shows it.

Listening beyond loopback needs TLS and authentication, or `--insecure` said on purpose.
"""
from __future__ import annotations

import ipaddress
import os
from dataclasses import dataclass

from sim_server.access_control import IDENTITY_RE, Roles, RolesError, acl, read_roles
from sim_server.bus import BusError

CLIENT_OPEN_TIMEOUT_MS = 3000   # a TLS client at a plain port waits this long, not Zenoh's 10 s


class InsecureListen(BusError):
    """A listener beyond loopback without TLS and authentication (bad input: exit 2)."""
    code = 2


@dataclass
class BusSecurity:
    config_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None
    tls_ca: str | None = None
    mtls: bool = False
    users_file: str | None = None
    roles: Roles | None = None
    user: str | None = None
    password: str | None = None
    insecure: bool = False

    @property
    def identity(self) -> str | None:
        """Who this process is to the other end: its user name, else its certificate's CN."""
        if self.user:
            return self.user
        if self.tls_cert:
            return certificate_cn(self.tls_cert)
        return None

    def config_leaves(self, mode: str) -> dict:
        tls = {}
        if self.tls_ca:
            tls["root_ca_certificate"] = self.tls_ca
        if self.tls_cert:
            tls.update(listen_certificate=self.tls_cert, listen_private_key=self.tls_key,
                       connect_certificate=self.tls_cert, connect_private_key=self.tls_key)
        if self.mtls or (mode == "client" and self.tls_cert):
            tls["enable_mtls"] = True       # a client sends no certificate unless it says so
        usrpwd = {}
        if self.users_file:
            usrpwd["dictionary_file"] = self.users_file
        if self.user:
            usrpwd.update(user=self.user, password=self.password)
        out: dict = {}
        if tls:
            out.setdefault("transport", {}).setdefault("link", {})["tls"] = tls
        if usrpwd:
            out.setdefault("transport", {})["auth"] = {"usrpwd": usrpwd}
        if mode == "client":
            out.setdefault("transport", {})["unicast"] = {"open_timeout": CLIENT_OPEN_TIMEOUT_MS}
        if self.roles is not None:
            out["access_control"] = acl(self.roles)
        return out


def certificate_cn(path: str) -> str | None:
    from cryptography import x509
    from cryptography.x509.oid import NameOID

    try:
        with open(path, "rb") as f:
            cert = x509.load_pem_x509_certificate(f.read())
    except (OSError, ValueError):
        return None
    names = cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    return str(names[0].value) if names else None


# ----- options ------------------------------------------------------------------------------
def add_config_option(p) -> None:
    p.add_argument("--zenoh-config", metavar="FILE",
                   help="a Zenoh configuration (JSON5) merged leaf by leaf over udoftt's own")


def add_client_options(p, outgoing: bool = False) -> None:
    """TLS and credentials for a session that connects (a console, panel; with outgoing=True
    the credentials a server or router presents to the router it connects to)."""
    g = p if outgoing else p.add_argument_group("security (docs/remote-operation.md)")
    if not outgoing:
        add_config_option(g)
        g.add_argument("--tls-ca", metavar="PEM", help="CA certificate to trust for tls/ endpoints")
        g.add_argument("--tls-cert", metavar="PEM", help="client certificate (mutual TLS)")
        g.add_argument("--tls-key", metavar="PEM", help="client private key (mutual TLS)")
    g.add_argument("--user", metavar="NAME", help="user name to authenticate with"
                   + (" to the endpoint(s) of --connect" if outgoing else ""))
    g.add_argument("--password-file", metavar="FILE", help="the user's password: first line of FILE")
    g.add_argument("--password-env", metavar="VAR",
                   help="the user's password: environment variable VAR (never on the command line)")


def add_server_options(p) -> None:
    g = p.add_argument_group("security (docs/remote-operation.md)")
    add_config_option(g)
    g.add_argument("--tls-cert", metavar="PEM", help="certificate for tls/ listeners")
    g.add_argument("--tls-key", metavar="PEM", help="its private key")
    g.add_argument("--tls-ca", metavar="PEM", help="CA certificate: verifies clients' "
                   "certificates (--mtls) and the router this connects to")
    g.add_argument("--mtls", action="store_true",
                   help="mutual TLS: every TLS peer must show a certificate signed by --tls-ca")
    g.add_argument("--users", metavar="FILE",
                   help="users file, `user:password` a line: every session must authenticate")
    g.add_argument("--roles", metavar="FILE", help="roles file (TOML): who is observer, pilot, "
                   "instructor or server; builds a deny-by-default access control")
    g.add_argument("--insecure", action="store_true",
                   help="allow listening beyond loopback without TLS and authentication")
    add_client_options(g, outgoing=True)


def _readable(option: str, path: str | None) -> None:
    if path is not None and not os.path.isfile(path):
        raise BusError(f"{option} {path}: no such file")


def _password(args) -> str | None:
    pf, pe = getattr(args, "password_file", None), getattr(args, "password_env", None)
    if not getattr(args, "user", None):
        if pf or pe:
            raise BusError("--password-file/--password-env need --user NAME")
        return None
    if pf and pe:
        raise BusError("--password-file and --password-env: give one")
    if pf:
        try:
            with open(pf, encoding="utf-8") as f:
                pw = f.readline().rstrip("\r\n")
        except OSError as e:
            raise BusError(f"--password-file {pf}: {e.strerror}") from None
        where = f"--password-file {pf}"
    elif pe:
        pw = os.environ.get(pe)
        if pw is None:
            raise BusError(f"--password-env {pe}: the variable is not set")
        where = f"--password-env {pe}"
    else:
        raise BusError(f"--user {args.user}: needs --password-file FILE or --password-env VAR")
    if not pw:
        raise BusError(f"{where}: the password is empty")
    return pw


def security_from_args(args, server: bool) -> BusSecurity:
    """The options as given, checked (BusError with code 2 on bad input)."""
    try:
        return _security_from_args(args, server)
    except BusError as e:
        e.code = 2
        raise


def _security_from_args(args, server: bool) -> BusSecurity:
    g = lambda name: getattr(args, name, None)   # noqa: E731
    for opt in ("zenoh_config", "tls_cert", "tls_key", "tls_ca", "users", "roles", "password_file"):
        _readable("--" + opt.replace("_", "-"), g(opt))
    if bool(g("tls_cert")) != bool(g("tls_key")):
        raise BusError("--tls-cert and --tls-key go together")
    if g("user") and not IDENTITY_RE.match(g("user")):
        raise BusError(f"--user: expected 1-64 letters, digits or _.:@+-, got {g('user')!r}")
    sec = BusSecurity(config_file=g("zenoh_config"), tls_cert=g("tls_cert"), tls_key=g("tls_key"),
                      tls_ca=g("tls_ca"), user=g("user"), password=_password(args))
    if server:
        sec.mtls, sec.users_file, sec.insecure = bool(g("mtls")), g("users"), bool(g("insecure"))
        if sec.mtls and not (sec.tls_ca and sec.tls_cert):
            raise BusError("--mtls needs --tls-ca (the clients' CA) and --tls-cert/--tls-key")
        if g("roles"):
            try:
                sec.roles = read_roles(g("roles"))
            except RolesError as e:
                raise BusError(str(e)) from None
            if sec.roles.users and not sec.users_file:
                raise BusError(f"--roles {g('roles')}: [users] needs --users FILE (who they are)")
            if sec.roles.certificates and not sec.mtls:
                raise BusError(f"--roles {g('roles')}: [certificates] needs --mtls")
        if sec.users_file:
            _check_users_file(sec.users_file)
    return sec


def _check_users_file(path: str) -> None:
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\r\n")
            if not line:
                continue
            user, sep, pw = line.partition(":")
            if not sep or not IDENTITY_RE.match(user) or not pw:
                raise BusError(f"--users {path}:{n}: expected user:password (a user name is "
                               "1-64 letters, digits or _.:@+-)")


# ----- who can reach a listener -----------------------------------------------------------------
def _host(endpoint: str) -> str:
    addr = endpoint.split("#", 1)[0].split("/", 1)[-1]
    host = addr.rsplit(":", 1)[0] if ":" in addr else addr
    return host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    host = _host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_exposure(conf) -> None:
    """Refuse a session that listens beyond loopback unless each such listener is TLS and
    the session authenticates its clients (a users file or mutual TLS). `conf` is the merged
    zenoh.Config, so settings from --zenoh-config count too."""
    import json

    def get(key):
        try:
            return json.loads(conf.get_json(key))
        except Exception:
            return None

    eps = get("listen/endpoints") or []
    if isinstance(eps, dict):                   # per-mode lists
        eps = [e for v in eps.values() for e in (v or [])]
    tls_cert = get("transport/link/tls/listen_certificate")
    auth = bool(get("transport/auth/usrpwd/dictionary_file")) or bool(
        get("transport/link/tls/enable_mtls"))
    for ep in eps:
        if is_loopback(ep):
            continue
        has_tls = ep.startswith("tls/") and (tls_cert or "listen_certificate" in ep)
        missing = [w for w, ok in (("TLS (a tls/ endpoint and --tls-cert/--tls-key)", has_tls),
                                   ("authentication (--users FILE or --mtls)", auth)) if not ok]
        if missing:
            raise InsecureListen(f"--listen {ep.split('#')[0]}: listening beyond loopback needs "
                                 f"{' and '.join(missing)}; say --insecure to listen there "
                                 "anyway (docs/remote-operation.md)")
