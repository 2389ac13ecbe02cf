"""Observe once, encode once: a state frame is packed once, and the session file's state
record is the same bytes that went out on Zenoh (docs/protocol.md, Changes)."""
import io
import threading

import msgpack

from server_harness import ServerProcess


def _raw_records(path):
    data = open(path, "rb").read()
    u = msgpack.Unpacker(io.BytesIO(data), raw=False)
    out, start = [], 0
    for rec in u:
        end = u.tell()
        out.append((rec, data[start:end]))
        start = end
    return out


def test_the_session_records_the_bytes_that_zenoh_carried(tmp_path):
    srv = ServerProcess("case3", tmp_path, "--paused", "--state-rate", "100", sim_id="once")
    got, lock = [], threading.Lock()

    def on_state(sample):
        with lock:
            got.append(sample.payload.to_bytes())

    sub = srv.z.declare_subscriber(srv.key("state"), on_state)   # noqa: F841
    try:
        assert srv.control("step", n=40)["frame"] == 40
        st = srv.get("status")[0]
        assert st["frame"] == 40 and st["model_options"]["formulation"] == "production"
        srv.control("stop")
        srv.proc.wait(30)
    finally:
        srv.stop()
    with lock:
        published = set(got)
    states = [(r, b) for r, b in _raw_records(str(srv.session_files()[0])) if r["type"] == "state"]
    stepped = [(r, b) for r, b in states if 1 <= r["frame"] <= 40]
    assert [r["frame"] for r, _ in stepped] == list(range(1, 41))
    for rec, raw in stepped:
        assert raw in published, f"frame {rec['frame']}: the recorded bytes were not published"
        assert next(iter(msgpack.unpackb(raw))) == "type"
