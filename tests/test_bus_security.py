"""The bus's security options on loopback: --zenoh-config merged leaf by leaf, the refusal
to listen beyond loopback without TLS and authentication, `udoftt certs`, roles files, the
status reply without endpoint options or the session's folder, TLS + users end to end."""
from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import time

import pytest

from conftest import REPO, udoftt
from server_harness import ServerProcess, free_port
from sim_server.bus import BusError, client_session, zenoh_config
from sim_server.bus_security import BusSecurity


def test_zenoh_config_file_is_merged_leaf_by_leaf(tmp_path):
    f = tmp_path / "z.json5"
    f.write_text("// a site's settings\n{ transport: { unicast: { open_timeout: 1234 } },\n"
                 "  scouting: { multicast: { ttl: 3 } } }\n")
    conf = zenoh_config(connect=["tcp/127.0.0.1:1"], mode="client",
                        security=BusSecurity(config_file=str(f)))
    assert json.loads(conf.get_json("transport/unicast/open_timeout")) == 1234
    assert json.loads(conf.get_json("scouting/multicast/ttl")) == 3
    # the project's own leaves beside them survive
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    assert json.loads(conf.get_json("scouting/gossip/enabled")) is False
    assert json.loads(conf.get_json("mode")) == "client"


@pytest.mark.parametrize("text, where", [
    ("{ transport: { unicast: { open_timout: 1 } } }", "transport/unicast/open_timout"),
    ("{ mode: 'clint' }", "mode"),
    ("{ not json5", "not JSON5"),
    ("[1, 2]", "expected a map"),
])
def test_bad_zenoh_config_file_is_one_line_exit_2(tmp_path, text, where):
    f = tmp_path / "z.json5"
    f.write_text(text)
    p = udoftt("console", "--zenoh-config", str(f), "--wait", "0", timeout=60)
    assert p.returncode == 2 and where in p.stderr and str(f) in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


@pytest.mark.parametrize("cmd", [
    ["serve", "case3", "--no-record"], ["router"],
    ["replay", os.path.join(REPO, "tests", "sessions", "case3_scripted.msgpack"), "--publish"]])
def test_listening_beyond_loopback_needs_tls_and_auth_or_insecure(cmd, tmp_path):
    port = free_port()
    p = udoftt(*cmd, "--listen", f"tcp/0.0.0.0:{port}", timeout=60, cwd=str(tmp_path))
    assert p.returncode == 2, p.stdout + p.stderr
    assert "listening beyond loopback needs TLS" in p.stderr and "--insecure" in p.stderr
    assert "authentication (--users FILE or --mtls)" in p.stderr
    # TLS without authentication is not enough either
    certs = tmp_path / "c"
    assert udoftt("certs", str(certs), "--server", "s=localhost").returncode == 0
    p = udoftt(*cmd, "--listen", f"tls/0.0.0.0:{port}", "--tls-cert", str(certs / "s.pem"),
               "--tls-key", str(certs / "s-key.pem"), timeout=60, cwd=str(tmp_path))
    assert p.returncode == 2 and "needs authentication" in p.stderr, p.stderr


def test_insecure_says_so_and_listens(tmp_path):
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "router", "--listen",
                             f"tcp/0.0.0.0:{port}", "--insecure"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = proc.stdout.readline()
        assert f"listening on tcp/0.0.0.0:{port}" in line and "--insecure" in line, line
    finally:
        proc.terminate()
        proc.wait(10)


def test_router_default_is_loopback():
    p = udoftt("router", "--help")
    assert "default tcp/127.0.0.1:7448" in p.stdout


def test_certs_make_a_site_with_private_files_600(tmp_path):
    d = tmp_path / "site"
    p = udoftt("certs", str(d), "--server", "router=router.lab,192.0.2.10", "--client", "panel-3",
               "--user", "alice")
    assert p.returncode == 0, p.stderr
    mode = lambda n: stat.S_IMODE(os.stat(d / n).st_mode)   # noqa: E731
    for n in ("ca-key.pem", "router-key.pem", "client-panel-3-key.pem", "users.txt",
              "password-alice.txt"):
        assert mode(n) == 0o600, n
    from cryptography import x509
    cert = x509.load_pem_x509_certificate((d / "router.pem").read_bytes())
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert san.get_values_for_type(x509.DNSName) == ["router.lab"]
    assert [str(a) for a in san.get_values_for_type(x509.IPAddress)] == ["192.0.2.10"]
    from sim_server.bus_security import certificate_cn
    assert certificate_cn(str(d / "client-panel-3.pem")) == "panel-3"
    pw = (d / "password-alice.txt").read_text().strip()
    assert (d / "users.txt").read_text() == f"alice:{pw}\n" and len(pw) >= 20
    # nothing is overwritten; the CA is reused for a later client
    again = udoftt("certs", str(d), "--user", "alice")
    assert again.returncode == 2 and "exists already" in again.stderr
    more = udoftt("certs", str(d), "--client", "bob")
    assert more.returncode == 0 and "using CA" in more.stdout


@pytest.mark.parametrize("text, msg", [
    ('[users]\nalice = "captain"\n', "expected one of observer, pilot, instructor, server"),
    ('[users]\n"a/b" = "pilot"\n', "a name is 1-64"),
    ('[people]\nalice = "pilot"\n', "unknown table 'people'"),
    ('', "names no one"),
])
def test_bad_roles_file_is_one_line_exit_2(tmp_path, text, msg):
    roles = tmp_path / "roles.toml"
    roles.write_text(text)
    users = tmp_path / "users.txt"
    users.write_text("alice:pw\n")
    p = udoftt("router", "--roles", str(roles), "--users", str(users), timeout=60)
    assert p.returncode == 2 and msg in p.stderr and str(roles) in p.stderr, p.stderr


def test_password_never_from_argv_and_must_be_given(tmp_path):
    p = udoftt("console", "--user", "alice", "--wait", "0", timeout=60)
    assert p.returncode == 2 and "needs --password-file FILE or --password-env VAR" in p.stderr
    p = udoftt("console", "--password", "x", timeout=60)
    assert p.returncode == 2
    p = udoftt("console", "--user", "alice", "--password-env", "UDOFTT_NO_SUCH_VAR", timeout=60)
    assert p.returncode == 2 and "UDOFTT_NO_SUCH_VAR: the variable is not set" in p.stderr


def test_status_hides_endpoint_options_and_the_session_folder(tmp_path):
    certs = tmp_path / "c"
    assert udoftt("certs", str(certs), "--server", "s=localhost,127.0.0.1").returncode == 0
    port = free_port()
    opts = (f"#listen_certificate_file={certs / 's.pem'};listen_private_key_file="
            f"{certs / 's-key.pem'}")
    srv = ServerProcess("case3", tmp_path, "--listen", f"tls/127.0.0.1:{port}{opts}")
    try:
        st = srv.wait_status()
        assert st["endpoints"] == [srv.endpoint, f"tls/127.0.0.1:{port}"], st["endpoints"]
        assert "/" not in st["session_file"] and st["session_file"].endswith(".msgpack")
        assert str(certs) not in srv.read_log()
    finally:
        srv.stop()


def test_tls_users_end_to_end_on_loopback(tmp_path):
    """A server with TLS and a users file on loopback: the right user gets status; the
    password from an environment variable works; no credentials are refused at once."""
    certs = tmp_path / "c"
    assert udoftt("certs", str(certs), "--server", "s=localhost,127.0.0.1",
                  "--user", "alice").returncode == 0
    port = free_port()
    ep = f"tls/127.0.0.1:{port}"
    log = open(tmp_path / "serve.log", "w+")
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "serve", "case3", "--no-record",
                             "--set", 'stop.time="200 s"', "--paused", "--speed", "max",
                             "--exit-at-end", "--id", "sec", "--listen", ep, "--tls-cert", str(certs / "s.pem"),
                             "--tls-key", str(certs / "s-key.pem"), "--users",
                             str(certs / "users.txt")], cwd=REPO, stdout=log,
                            stderr=subprocess.STDOUT)
    try:
        pw = (certs / "password-alice.txt").read_text().strip()
        env = dict(os.environ, ALICE_PW=pw)
        # waits while the server starts, then is refused at once
        with pytest.raises(BusError, match="requires credentials"):
            client_session(ep, security=BusSecurity(tls_ca=str(certs / "ca.pem")), wait_s=30)
        end = time.monotonic() + 30
        while True:
            p = udoftt("console", "--connect", ep, "--tls-ca", str(certs / "ca.pem"), "--user",
                       "alice", "--password-env", "ALICE_PW", "--script",
                       os.path.join(REPO, "scenarios", "scripts", "case3.script"), "--resume",
                       "--wait", "5", env=env, timeout=120)
            if "udoftt console: alice on udoftt/sec" in p.stdout or time.monotonic() > end:
                break
        assert "udoftt console: alice on udoftt/sec" in p.stdout, p.stdout + p.stderr
        assert "bank set 45 deg: accepted" in p.stdout and "resume: ok" in p.stdout, p.stdout
        assert p.returncode == 0 and proc.wait(60) == 0, p.stdout + p.stderr
    finally:
        proc.terminate()
        proc.wait(10)
        log.close()


def test_readme_docker_lines_publish_on_loopback_only():
    """An unsecured image's ports are published on the host's loopback (docs/remote-operation.md)."""
    text = open(os.path.join(REPO, "README.md"), encoding="utf-8").read()
    runs = [ln for ln in text.splitlines() if ln.startswith("docker run")]
    assert runs
    for ln in runs:
        ports = [w for w in ln.split() if w.count(":") >= 1 and w[0].isdigit()]
        assert ports and all(p.startswith("127.0.0.1:") for p in ports), ln


def test_console_through_a_router_on_loopback(server_factory, tmp_path):
    """README, "Connecting from another host": a router that connects to the loopback server;
    a client-mode console through it flies a script and sees the server's status."""
    srv = server_factory("case2", "--paused", "--speed", "max", "--exit-at-end",
                         "--set", 'stop.time="200 s"')
    port = free_port()
    router = subprocess.Popen([sys.executable, "-m", "sim_server", "router", "--listen",
                               f"tcp/127.0.0.1:{port}", "--connect", srv.endpoint], cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert "udoftt router: listening on" in router.stdout.readline()
        p = udoftt("console", "--connect", f"tcp/127.0.0.1:{port}", "--script",
                   os.path.join(REPO, "scenarios", "scripts", "case3.script"), "--resume",
                   timeout=120)
        assert p.returncode == 0, p.stdout + p.stderr
        assert "bank set 45 deg: accepted" in p.stdout and "end of scenario" in p.stdout, p.stdout
    finally:
        router.terminate()
        router.wait(10)


def test_mutual_tls_roles_by_certificate_name(tmp_path):
    """A router under --mtls with a role given to a certificate's common name: that client
    watches without a password; a client without a certificate is refused, saying why."""
    certs = tmp_path / "c"
    assert udoftt("certs", str(certs), "--server", "router=localhost,127.0.0.1",
                  "--server", "srv=localhost", "--client", "panel-3").returncode == 0
    (certs / "roles.toml").write_text('[certificates]\npanel-3 = "observer"\nsrv = "server"\n')
    c = lambda n: str(certs / n)      # noqa: E731
    rport, sport = free_port(), free_port()
    rep = f"tls/127.0.0.1:{rport}"
    router = subprocess.Popen([sys.executable, "-m", "sim_server", "router", "--listen", rep,
                               "--tls-cert", c("router.pem"), "--tls-key", c("router-key.pem"),
                               "--tls-ca", c("ca.pem"), "--mtls", "--roles", c("roles.toml")],
                              cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    server = None
    try:
        line = router.stdout.readline()
        assert "mutual TLS, access control for 2 identities" in line, line
        server = subprocess.Popen([sys.executable, "-m", "sim_server", "serve", "case3",
                                   "--no-record", "--id", "m", "--listen",
                                   f"tcp/127.0.0.1:{sport}", "--connect", rep, "--tls-ca",
                                   c("ca.pem"), "--mtls", "--tls-cert", c("srv.pem"),
                                   "--tls-key", c("srv-key.pem")], cwd=REPO,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        assert "udoftt serve: case3 as sim id m" in server.stdout.readline()
        sec = BusSecurity(tls_ca=c("ca.pem"), tls_cert=c("client-panel-3.pem"),
                          tls_key=c("client-panel-3-key.pem"))
        assert sec.identity == "panel-3"
        from instruments.source import ZenohSource
        src = ZenohSource(rep, None, None, security=sec)
        try:
            assert src.sim_id == "m"
            got = []
            end = time.monotonic() + 20
            while len(got) < 50 and time.monotonic() < end:
                got += src.drain()[0]
                time.sleep(0.05)
            assert len(got) >= 50
        finally:
            src.close()
        with pytest.raises(BusError, match="requires a client certificate"):
            client_session(rep, security=BusSecurity(tls_ca=c("ca.pem")), wait_s=5)
    finally:
        for p in (server, router):
            if p is not None:
                p.terminate()
                p.wait(10)
