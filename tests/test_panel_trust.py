"""The panel treats the bus as untrusted: malformed frames and well-formed forgeries from
another Zenoh session on an unsecured loopback bus are dropped and counted, none is drawn,
the panel keeps running; a path heard on the network (the status's session_file) is never
opened. Real parts: a real server, the real panel CLI, a real forging Zenoh client."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time

import msgpack
import pytest

from conftest import REPO
from server_harness import Collector, ServerProcess

pytestmark = pytest.mark.slow


def _malformed(real: dict):
    yield msgpack.packb({"v": 1})                             # killed every panel (KeyError t_s)
    yield b"\xc1\xc1"                                         # not msgpack
    yield msgpack.packb([1, 2, 3])                            # not a map
    yield msgpack.packb({**real, "t_s": "soon"})              # wrong type
    yield msgpack.packb({**real, "alt_ft": None})
    yield msgpack.packb({**real, "quat_body_from_ned": [1, 0]})
    yield msgpack.packb({**real, "run_state": {"x": 1}})
    yield msgpack.packb({**real, "v": 99})
    yield msgpack.packb({**real, "frame": 1.5})


def test_panel_drops_malformed_and_forged_frames(tmp_path):
    import zenoh

    srv = ServerProcess("case2", tmp_path, "--speed", "1", sim_id="watched")
    rrd = tmp_path / "live.rrd"
    sent = {"states": 0, "events": 0}
    try:
        col = Collector(srv.z, srv.key("state"))
        real = col.wait_for(lambda m: True, 10)
        col.sub.undeclare()                    # it would choke on the forged garbage below
        forged_ok = {**real, "alt_ft": 1.0e9, "t_s": 99_999.0}      # well-formed, other session
        f0 = srv.wait_status()["frame"]
        panel = subprocess.Popen([sys.executable, "-m", "sim_server", "panel", "--connect",
                                  srv.endpoint, "--save", str(rrd), "--duration", "12",
                                  "--no-predict"], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, cwd=REPO)

        head = []
        for line in panel.stdout:              # forge once the panel drains what it hears
            head.append(line)
            if "panel: drawing" in line:
                break

        def forge():
            # BLOCK: every forged frame reaches the panel, so the count of drops is exact.
            # Half carry the forger's own source info, half none; zenoh-python cannot make a
            # source info naming another session's zid (what it cannot tell: docs/panel.md)
            block = zenoh.CongestionControl.BLOCK
            pub = srv.z.declare_publisher(srv.key("state"), congestion_control=block)
            ev = srv.z.declare_publisher(srv.key("events"), congestion_control=block)
            msgs = list(_malformed(real)) + [msgpack.packb(forged_ok)]
            for i in range(200):               # 50 a second for 4 s, bounded
                if i % 2:
                    pub.put(msgs[i % len(msgs)], source_info=zenoh.SourceInfo(pub.id, i))
                else:
                    pub.put(msgs[i % len(msgs)])
                sent["states"] += 1
                if i % 10 == 0:
                    ev.put(msgpack.packb({"v": 1, "kind": ["end"], "t_s": "x"}))
                    sent["events"] += 1
                time.sleep(0.02)

        t = threading.Thread(target=forge)
        t.start()
        out, _ = panel.communicate(timeout=90)
        out = "".join(head) + out
        t.join()
        f1 = srv.wait_status()["frame"]
    finally:
        srv.stop()
    assert panel.returncode == 0, out
    assert "Traceback" not in out
    m = re.search(r"dropped (\d+) frames \((.*)\)", out)
    assert m, out
    # a sample is either drawn or dropped and counted: every forged one counted means none drawn
    assert int(m.group(1)) == sent["states"] + sent["events"], out
    reasons = m.group(2)
    assert f"no source info: {sent['states'] // 2 + sent['events']}" in reasons, out
    assert f"another zenoh session: {sent['states'] // 2}" in reasons, out
    st = re.search(r"panel: (\d+) states", out)
    # the server's frames only: no more than it stepped while the panel ran
    assert st and 0 < int(st.group(1)) <= f1 - f0 + 1, (f0, f1, out)


def test_panel_never_opens_the_status_session_file(tmp_path):
    """A status whose session_file is a FIFO (opening it would hang) or /dev/zero: the panel
    starts, watches and exits on time."""
    fifo = tmp_path / "trap.fifo"
    os.mkfifo(fifo)
    fake = tmp_path / "fake_server.py"
    fake.write_text(f"""
import sys, time, msgpack
from sim_server.bus import Sourced, open_session
z = open_session([sys.argv[1]])
st = {{"v": 1, "sim_id": "trap", "scenario": "case2", "vehicle": "navtradevcen_1962",
      "session_file": {str(fifo)!r}, "run_state": "running"}}
z.declare_queryable("udoftt/trap/status", lambda q: q.reply(q.key_expr, msgpack.packb(st)))
print("up", flush=True)
time.sleep(30)
""")
    from server_harness import free_port
    ep = f"tcp/127.0.0.1:{free_port()}"
    srv = subprocess.Popen([sys.executable, str(fake), ep], stdout=subprocess.PIPE, text=True,
                           cwd=REPO)
    try:
        assert srv.stdout.readline().strip() == "up"
        t0 = time.monotonic()
        p = subprocess.run([sys.executable, "-m", "sim_server", "panel", "--connect", ep,
                            "--save", str(tmp_path / "t.rrd"), "--duration", "2",
                            "--no-predict"], capture_output=True, text=True, timeout=60, cwd=REPO)
        assert time.monotonic() - t0 < 40
        assert p.returncode == 0, p.stdout + p.stderr
        assert "watching udoftt/trap (case2)" in p.stdout
    finally:
        srv.kill()
        srv.wait()
