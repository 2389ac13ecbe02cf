"""The panel's rerun sinks, several at once: file, live viewer, gRPC server + web viewer.

- `--save F.rrd`: a FileSink.
- `--spawn`: start a native viewer (`rerun`, needs a display) listening on the gRPC port and
  push to it.
- `--viewer URL`: push to a running viewer or proxy (rerun+http://host:9876/proxy).
- `--web`: host a gRPC server in the panel (GrpcServerSink bound to `--web-bind`, loopback by
  default, port 9876) and serve the web viewer with the rerun CLI as a child process,
  `rerun --serve-web --bind ADDR --web-viewer-port 9090 <grpc url>`: given a URL, the CLI only
  hosts the viewer's files, on the bind address (rr.serve_web_viewer would bind 0.0.0.0).
"""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.parse

import rerun as rr

from sim_server.cli.errors import UserError

GRPC_PORT = 9876
WEB_PORT = 9090


def rerun_cli() -> str:
    """The `rerun` executable of this environment (the one that ships with rerun-sdk)."""
    here = os.path.join(os.path.dirname(sys.executable), "rerun")
    if os.path.exists(here):
        return here
    found = shutil.which("rerun")
    if not found:
        raise UserError("the rerun CLI is not on PATH (pip install rerun-sdk)", 3)
    return found


def port_free(host: str, port: int) -> bool:
    s = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((host, port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def wait_port(host: str, port: int, timeout: float, proc=None) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc is not None and proc.poll() is not None:
            return False
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
            s.settimeout(0.5)
            if s.connect_ex((host, port)) == 0:
                return True
        time.sleep(0.1)
    return False


def web_url(host: str, web_port: int, grpc_url: str) -> str:
    h = f"[{host}]" if ":" in host else host
    if host in ("0.0.0.0", "::"):
        h = "127.0.0.1"
    return f"http://{h}:{web_port}/?url={urllib.parse.quote(grpc_url, safe='')}"


class Sinks:
    """Opens the sinks the flags ask for; `close()` ends the web viewer process."""

    def __init__(self, *, save: str | None = None, spawn: bool = False, viewer: str | None = None,
                 web: bool = False, web_bind: str = "127.0.0.1", grpc_port: int = GRPC_PORT,
                 web_port: int = WEB_PORT, compact: bool = False, log=print):
        self.log = log
        self.save = save
        self.compact = compact
        self.web_proc = None
        self.web_url = None
        self.grpc_url = None
        sinks = []
        if save:
            d = os.path.dirname(os.path.abspath(save))
            if not os.path.isdir(d):
                raise UserError(f"--save {save}: folder {d} does not exist", 2)
            sinks.append(rr.FileSink(save))
        if spawn:
            if not port_free("127.0.0.1", grpc_port):
                self.log(f"panel: a viewer already listens on port {grpc_port}; connecting to it")
            else:
                rr.spawn(port=grpc_port, connect=False, executable_path=rerun_cli())
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{grpc_port}/proxy"))
        if viewer:
            if not viewer.startswith(("rerun://", "rerun+http://", "rerun+https://")):
                raise UserError(f"--viewer {viewer}: expected rerun+http://HOST:PORT/proxy", 2)
            sinks.append(rr.GrpcSink(viewer))
        if web:
            if not port_free(web_bind, grpc_port):
                raise UserError(f"--web: port {grpc_port} on {web_bind} is already in use", 3)
            if not port_free(web_bind, web_port):
                raise UserError(f"--web: web viewer port {web_port} on {web_bind} is already in use", 3)
            srv = rr.GrpcServerSink(bind_ip=web_bind, port=grpc_port)
            sinks.append(srv)
            host = "127.0.0.1" if web_bind in ("0.0.0.0", "::") else web_bind
            self.grpc_url = f"rerun+http://{'[' + host + ']' if ':' in host else host}:{grpc_port}/proxy"
            self.web_proc = subprocess.Popen(
                [rerun_cli(), "--serve-web", "--bind", web_bind, "--web-viewer-port",
                 str(web_port), self.grpc_url],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True)
            if not wait_port(host, web_port, 20.0, self.web_proc):
                self.close()
                raise UserError(f"--web: the web viewer did not start on {web_bind}:{web_port}", 3)
            self.web_url = web_url(host, web_port, self.grpc_url)
        if not sinks:
            raise UserError("no output: give --save, --spawn, --viewer or --web", 2)
        self.sinks = sinks

    def attach(self, blueprint) -> None:
        """The sinks on the current recording; only now does the GrpcServerSink listen, so only
        now is the web viewer's URL printed: a page opened before it (the live panel first
        computes its corridor and starts its predictor, seconds on a loaded machine) had its
        connection refused and stayed on rerun's welcome screen for good."""
        rr.set_sinks(*self.sinks, default_blueprint=blueprint)
        if self.web_url:
            self.log(f"panel: web viewer at {self.web_url}")

    def close(self) -> None:
        """End the web viewer; with `compact`, compact the saved .rrd (call after
        rr.disconnect(), which writes its footer)."""
        self._stop_web()
        if self.compact and self.save and os.path.exists(self.save):
            compact_rrd(self.save, self.log)

    def _stop_web(self) -> None:
        p = self.web_proc
        if p is not None and p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        self.web_proc = None


def compact_rrd(path: str, log=print) -> None:
    """`rerun rrd optimize` in place: a live recording is written a chunk per entity and
    batcher tick (thousands over a flight), which the viewer loads slowly and `rerun rrd stats`
    calls unoptimized; compaction merges them (about a second for 10 MB). On failure the
    file is kept as it was."""
    tmp = path + ".compacting"
    try:
        r = subprocess.run([rerun_cli(), "rrd", "optimize", path, "-o", tmp],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired, UserError) as e:
        log(f"panel: {path} kept uncompacted: {e}")
        return
    if r.returncode == 0 and os.path.exists(tmp) and os.path.getsize(tmp) > 0:
        os.replace(tmp, path)
    else:
        last = (r.stderr or "").strip().splitlines()[-1:] or ["no output"]
        log(f"panel: {path} kept uncompacted: rerun rrd optimize: {last[0]}")
        if os.path.exists(tmp):
            os.remove(tmp)
