"""A real server in a subprocess and a real Zenoh client on loopback, for the server tests."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time

import msgpack

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class ServerProcess:
    def __init__(self, scenario, tmp_path, *args, sim_id="t"):
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.sim_id = sim_id
        self.sessions = tmp_path / "sessions"
        self.log = open(tmp_path / f"serve-{self.port}.log", "w+")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sim_server", "serve", str(scenario), "--listen", self.endpoint,
             "--id", sim_id, "--sessions-dir", str(self.sessions), *args],
            stdout=self.log, stderr=subprocess.STDOUT, cwd=REPO)
        from sim_server.bus import client_session
        try:
            self.z = client_session(self.endpoint)
            self.wait_status()
        except Exception:
            # a server too slow to answer (a kernel compiling on a loaded machine) is not left
            # running after the test gave up on it
            self.proc.kill()
            self.proc.wait()
            raise

    def key(self, suffix):
        return f"udoftt/{self.sim_id}/{suffix}"

    def get(self, suffix, payload=None, timeout=5.0):
        out = []
        for r in self.z.get(self.key(suffix), payload=None if payload is None else msgpack.packb(payload),
                            timeout=timeout):
            if r.ok is not None:
                out.append(msgpack.unpackb(r.ok.payload.to_bytes()))
        return out

    def get_raw(self, suffix, raw: bytes, timeout=5.0):
        return [msgpack.unpackb(r.ok.payload.to_bytes())
                for r in self.z.get(self.key(suffix), payload=raw, timeout=timeout) if r.ok is not None]

    def wait_status(self, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError("server exited: " + self.read_log())
            st = self.get("status", timeout=1.0)
            if st:
                return st[0]
            time.sleep(0.1)
        raise TimeoutError("server did not answer status: " + self.read_log())

    def control(self, op, **kw):
        r = self.get("control", {"v": 1, "op": op, **kw})
        assert r, f"no reply to control {op}"
        return r[0]

    def command(self, **kw):
        r = self.get("cmd", {"v": 1, **kw})
        assert r, "no ack"
        return r[0]

    def read_log(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def session_files(self):
        return sorted(self.sessions.glob("*.msgpack"))

    def stop(self):
        try:
            self.z.close()
        except Exception:
            pass
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


class Collector:
    """Subscribe to a key and keep every decoded message (callback only appends)."""

    def __init__(self, z, key):
        self.items = []
        self._lock = threading.Lock()
        self.sub = z.declare_subscriber(key, self._cb)

    def _cb(self, sample):
        m = msgpack.unpackb(sample.payload.to_bytes())
        with self._lock:
            self.items.append(m)

    def snapshot(self):
        with self._lock:
            return list(self.items)

    def wait_for(self, pred, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for m in self.snapshot():
                if pred(m):
                    return m
            time.sleep(0.02)
        raise TimeoutError("condition not seen")
