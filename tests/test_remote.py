"""A training room across network namespaces: server, router and consoles each in a namespace
this test makes (and removes), with no route between the server's and the consoles' but the
router; TLS on the router's listener, users and roles, the access control on the router.

Everything is real: `udoftt certs`, `udoftt router`, `udoftt serve`, `udoftt console`,
`udoftt panel`, and a probe (tests/remote_probe.py) that uses the panel's and console's own
connection code. Where namespaces cannot be made (not root), the same room is set up on
loopback addresses and the output says so.
"""
from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import time

import pytest

from conftest import REPO, udoftt
from server_harness import ServerProcess, free_port
from sim_server.session.reader import read_session
from test_console import CASE3_SCRIPT, _assert_same_states, _states

pytestmark = pytest.mark.slow

PROBE = os.path.join(REPO, "tests", "remote_probe.py")
ROLES = """\
[users]
alice = "pilot"
ivan = "instructor"
olga = "observer"
srv = "server"
"""
SHORT = 'stop.time="300 s"'       # case3.script's bank command is at 185 s


def _ip(*args):
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)


class Room:
    """Three namespaces S (server), R (router), C (consoles): veth S-R and R-C, link-local
    addresses that exist only inside them; R does not forward, so C cannot reach S."""

    def __init__(self, tmp):
        self.tag = "u" + secrets.token_hex(3)          # unique per run: others test too
        self.ns = {k: f"{self.tag}{k}" for k in "SRC"}
        self.procs: list[subprocess.Popen] = []
        self.tmp = tmp
        net = 1 + secrets.randbelow(250)
        self.addr = {"S": f"169.254.{net}.1", "RS": f"169.254.{net}.2",
                     "RC": f"169.254.{net}.5", "C": f"169.254.{net}.6"}
        self.namespaces = self._make()
        if not self.namespaces:
            print("test_remote: network namespaces not permitted here (not root?); the room "
                  "runs on loopback addresses instead")
            self.addr = {"S": "127.0.0.1", "RS": "127.0.0.1", "RC": "127.0.0.1", "C": "127.0.0.1"}
        self.router_port = 7448 if self.namespaces else free_port()
        self.router_ep = f"tls/{self.addr['RC']}:{self.router_port}"       # consoles' side
        self.router_ep_s = f"tls/{self.addr['RS']}:{self.router_port}"     # server's side

    def _make(self) -> bool:
        if os.geteuid() != 0 or shutil.which("ip") is None:
            return False
        made = []
        try:
            for k, name in self.ns.items():
                r = _ip("netns", "add", name)
                if r.returncode:
                    raise OSError(r.stderr)
                made.append(name)
            for a, b, la, lb in (("S", "R", "S", "RS"), ("R", "C", "RC", "C")):
                va, vb = f"{self.tag}{a}{b}", f"{self.tag}{b}{a}"
                for cmd in (["link", "add", va, "type", "veth", "peer", "name", vb],
                            ["link", "set", va, "netns", self.ns[a]],
                            ["link", "set", vb, "netns", self.ns[b]],
                            ["-n", self.ns[a], "addr", "add", f"{self.addr[la]}/30", "dev", va],
                            ["-n", self.ns[b], "addr", "add", f"{self.addr[lb]}/30", "dev", vb],
                            ["-n", self.ns[a], "link", "set", va, "up"],
                            ["-n", self.ns[b], "link", "set", vb, "up"]):
                    r = _ip(*cmd)
                    if r.returncode:
                        raise OSError(f"ip {' '.join(cmd)}: {r.stderr}")
            for name in self.ns.values():
                _ip("-n", name, "link", "set", "lo", "up")
            return True
        except OSError as e:
            print(f"test_remote: could not make namespaces ({e})")
            for name in made:
                _ip("netns", "del", name)
            return False

    def cmd(self, where: str, argv: list[str]) -> list[str]:
        return (["ip", "netns", "exec", self.ns[where]] if self.namespaces else []) + argv

    def start(self, where: str, argv: list[str], log: str) -> subprocess.Popen:
        f = open(os.path.join(self.tmp, log), "w+")
        p = subprocess.Popen(self.cmd(where, argv), stdout=f, stderr=subprocess.STDOUT, cwd=REPO,
                             stdin=subprocess.DEVNULL)
        p.logfile = f
        self.procs.append(p)
        return p

    def run(self, where: str, argv: list[str], timeout=120, env=None):
        return subprocess.run(self.cmd(where, argv), capture_output=True, text=True,
                              timeout=timeout, cwd=REPO, env=env, stdin=subprocess.DEVNULL)

    def close(self):
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            p.logfile.close()
        if self.namespaces:
            for name in self.ns.values():
                _ip("netns", "del", name)


def _log(p) -> str:
    p.logfile.flush()
    p.logfile.seek(0)
    return p.logfile.read()


def _wait_log(p, text, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in _log(p):
            return
        if p.poll() is not None:
            break
        time.sleep(0.1)
    raise AssertionError(f"{text!r} not in:\n{_log(p)}")


UDOFTT = [sys.executable, "-m", "sim_server"]


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    tmp = str(tmp_path_factory.mktemp("room"))
    r = Room(tmp)
    try:
        certs = os.path.join(tmp, "certs")
        names = ",".join(sorted({r.addr["RS"], r.addr["RC"]}))
        p = udoftt("certs", certs, "--server", f"router={names}", "--user", "alice",
                   "--user", "ivan", "--user", "olga", "--user", "srv")
        assert p.returncode == 0, p.stderr
        other = os.path.join(tmp, "other-site")         # a CA that signed nothing of ours
        assert udoftt("certs", other).returncode == 0
        with open(os.path.join(certs, "roles.toml"), "w") as f:
            f.write(ROLES)
        r.certs, r.other_ca = certs, os.path.join(other, "ca.pem")
        c = lambda n: os.path.join(certs, n)      # noqa: E731
        r.c = c
        r.router = r.start("R", UDOFTT + [
            "router", "--listen", f"tls/0.0.0.0:{r.router_port}" if r.namespaces else r.router_ep,
            "--tls-cert", c("router.pem"), "--tls-key", c("router-key.pem"),
            "--tls-ca", c("ca.pem"), "--users", c("users.txt"), "--roles", c("roles.toml")],
            "router.log")
        _wait_log(r.router, "udoftt router: listening on")
        yield r
    finally:
        r.close()


def _creds(room, user):
    return ["--tls-ca", room.c("ca.pem"), "--user", user,
            "--password-file", room.c(f"password-{user}.txt")]


def _serve(room, sim_id, *args):
    """`udoftt serve` in S: loopback listener only, connected to the router as user srv."""
    sessions = os.path.join(room.tmp, f"sessions-{sim_id}")
    p = room.start("S", UDOFTT + ["serve", *args, "--id", sim_id, "--sessions-dir", sessions,
                                  "--listen", f"tcp/127.0.0.1:{free_port()}",
                                  "--connect", room.router_ep_s, *_creds(room, "srv")],
                   f"serve-{sim_id}.log")
    _wait_log(p, "udoftt serve:")
    p.sessions = sessions
    return p


def _probe(room, what, arg, user, *extra, timeout=60):
    r = room.run("C", [sys.executable, PROBE, what, room.router_ep, arg, *extra,
                       *_creds(room, user)], timeout=timeout)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_no_route_between_the_consoles_and_the_server(room):
    if not room.namespaces:
        pytest.skip("no namespaces: everything is on loopback")
    r = room.run("C", [sys.executable, "-c", "import socket; socket.create_connection("
                       f"('{room.addr['S']}', 9), timeout=2)"])
    assert r.returncode != 0 and ("unreachable" in r.stderr or "timed out" in r.stderr), r.stderr


def test_roles_through_the_router_over_tls(room):
    """Instructor pauses and resumes; the observer's panel gets state; the observer's cmd and
    control (own keys, others' keys, plain keys) are dropped and the recorded session has
    nothing of them; a forged state publisher never reaches the panel."""
    srv = _serve(room, "roles", "case3", "--speed", "1")
    forger = room.start("C", [sys.executable, PROBE, "forge", room.router_ep, "12", "roles",
                              *_creds(room, "olga")], "forger.log")
    watched = _probe(room, "watch", "6", "olga")
    assert watched["sim_id"] == "roles"
    assert watched["states"] > 100, watched           # 1x, 100 Hz, 6 s
    assert watched["forged"] == 0 and watched["forged_events"] == 0, watched
    assert forger.wait(60) == 0, _log(forger)
    assert '"sent":' in _log(forger)

    obs = _probe(room, "ask", "pause,cmd,raw-cmd-as-alice,raw-control", "olga")["results"]
    assert [(x["op"], x["reply"]) for x in obs] == [
        ("pause", None), ("cmd", None), ("raw-cmd-as-alice", None), ("raw-control", None)], obs
    assert "olga may not have the instructor role" in obs[0]["why"], obs
    assert "olga may not have the pilot role" in obs[1]["why"], obs
    assert all(x["s"] < 5.0 for x in obs), obs

    ins = _probe(room, "ask", "pause,resume,cmd", "ivan")["results"]
    assert ins[0]["reply"]["ok"] and ins[0]["reply"]["run_state"] == "paused", ins
    assert ins[1]["reply"]["ok"] and ins[1]["reply"]["run_state"] == "running", ins
    assert ins[2]["reply"]["accepted"] and ins[2]["reply"]["origin"] == "ivan", ins

    # the observer's console: told it is not permitted (the server is alive), exit 3
    con = room.run("C", UDOFTT + ["console", "--connect", room.router_ep, "--script",
                                  CASE3_SCRIPT, *_creds(room, "olga")], timeout=60)
    assert con.returncode == 3, con.stdout + con.stderr
    assert "the server is alive but did not answer: user olga may not have the pilot role" \
        in con.stdout, con.stdout

    srv.terminate()
    assert srv.wait(30) == 0, _log(srv)
    (path,) = [os.path.join(srv.sessions, n) for n in os.listdir(srv.sessions)]
    s = read_session(path)
    cmds = [(c["origin"], c["kind"], round(c["value_deg"], 9)) for c in s.of_type("command")]
    assert cmds == [("ivan", "bank", 30.0)], cmds        # nothing from olga, nothing "forged"
    events = [e for e in s.of_type("event") if e.get("kind") in ("paused", "resumed", "pause", "resume")]
    assert events and {e.get("data", {}).get("origin") for e in events} <= {"ivan"}, events
    assert "olga" not in json.dumps([r for r in s.records if r.get("type") != "state"])
    frames = [r["frame"] for r in s.of_type("state") if r["epoch"] == 0]
    assert frames == sorted(frames) and all(r.get("t_s") != -12345.0 for r in s.of_type("state"))


def _timed_console(room, *args):
    t0 = time.monotonic()
    r = room.run("C", UDOFTT + ["console", "--connect", *args, "--wait", "2"], timeout=60)
    return r, time.monotonic() - t0


def test_refusals_each_say_why_in_one_line(room):
    ep, port = room.router_ep, room.router_port
    cases = {
        "wrong CA": ([ep, "--tls-ca", room.other_ca, "--user", "alice", "--password-file",
                      room.c("password-alice.txt")], "the server's certificate is not trusted"),
        "no credentials": ([ep, "--tls-ca", room.c("ca.pem")], "the server requires credentials"),
        "wrong password": ([ep, "--tls-ca", room.c("ca.pem"), "--user", "alice",
                            "--password-file", room.c("password-olga.txt")],
                           "user alice was refused: wrong password"),
        "plain TCP to TLS": ([f"tcp/{room.addr['RC']}:{port}", "--user", "alice",
                              "--password-file", room.c("password-alice.txt")],
                             "speaks TLS: connect with tls/"),
    }
    for what, (args, text) in cases.items():
        r, took = _timed_console(room, *args)
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert r.returncode == 3, (what, r.stdout, r.stderr)
        assert len(lines) == 1 and text in lines[0] and "Traceback" not in r.stderr, (what, lines)
        # start-up of a Python process on a shared machine included
        assert took < 15.0, (what, took)
        print(f"{what}: {took:.1f} s: {lines[0]}")


def test_scripted_flight_through_router_tls_acl_has_the_loopback_bits(room, tmp_path):
    """The same script, the same scenario: through router + TLS + ACL as user alice, and on
    loopback (console --origin alice); replay --verify both; the same state frames and
    commands, bit for bit."""
    srv = _serve(room, "flight", "case2", "--set", SHORT, "--paused", "--speed", "max",
                 "--exit-at-end")
    # the pilot sends the script; a pilot may not resume (control is the instructor's)
    con = room.start("C", UDOFTT + ["console", "--connect", room.router_ep, "--script",
                                    CASE3_SCRIPT, "--resume", *_creds(room, "alice")],
                     "pilot.log")
    _wait_log(con, "all 1 command line sent")
    assert "resume: the server is alive but did not answer: user alice may not have the " \
        "instructor role" in _log(con), _log(con)
    ins = _probe(room, "ask", "resume", "ivan")["results"]
    assert ins[0]["reply"]["ok"], ins
    assert con.wait(240) == 0, _log(con)
    out = _log(con)
    assert "udoftt console: alice on udoftt/flight" in out
    assert "bank set 45 deg by alice" in out, out
    assert srv.wait(120) == 0, _log(srv)
    (routed,) = [os.path.join(srv.sessions, n) for n in os.listdir(srv.sessions)]

    loop = ServerProcess("case2", tmp_path, "--set", SHORT, "--paused", "--speed", "max",
                         "--exit-at-end", sim_id="flight")
    try:
        c2 = udoftt("console", "--connect", loop.endpoint, "--script", CASE3_SCRIPT, "--resume",
                    "--origin", "alice", timeout=240)
        assert c2.returncode == 0, c2.stdout + c2.stderr
        assert loop.proc.wait(120) == 0
        local = str(loop.session_files()[0])
    finally:
        loop.stop()
    for path in (routed, local):
        v = udoftt("replay", path, "--verify")
        assert v.returncode == 0, v.stdout + v.stderr
    a, b = _states(routed), _states(local)
    assert max(a) >= 29_000
    _assert_same_states(a, b, "router+TLS+ACL vs loopback")
    cmd = lambda p: [{k: v for k, v in c.items() if k != "wall_time_utc"}   # noqa: E731
                     for c in read_session(p).of_type("command")]
    assert cmd(routed) == cmd(local) and [c["origin"] for c in cmd(routed)] == ["alice"]
