"""Run inside the built image by .ci/docker.py: start one of the README's `docker run` commands,
wait until its server answers `udoftt/*/status` on the container's loopback and every port the
README publishes has a listener, print what answered, then stop the command.

    python /ci/docker_probe.py --zenoh tcp/127.0.0.1:7447 --port 7447 --port 9090 -- CMD...

Exit 0 when all answered within --timeout, 1 otherwise (with the tail of the command's output).
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

import msgpack

TCP_LISTEN = "0A"   # the LISTEN state in /proc/net/tcp{,6}


def listeners() -> dict[int, set[str]]:
    """Listening TCP ports of this network namespace -> the addresses they are bound to."""
    out: dict[int, set[str]] = {}
    for name, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        try:
            lines = open(name).read().splitlines()[1:]
        except FileNotFoundError:
            continue
        for line in lines:
            fields = line.split()
            addr_hex, port_hex = fields[1].split(":")
            if fields[3] != TCP_LISTEN:
                continue
            out.setdefault(int(port_hex, 16), set()).add(_address(addr_hex, width))
    return out


def _address(addr_hex: str, width: int) -> str:
    raw = bytes.fromhex(addr_hex)
    if width == 8:                       # IPv4, little-endian
        return ".".join(str(b) for b in reversed(raw))
    words = [raw[i:i + 4][::-1].hex() for i in range(0, 16, 4)]
    return "[" + ":".join(w[j:j + 4] for w in words for j in (0, 4)) + "]"


def status_replies(session) -> list[dict]:
    return [msgpack.unpackb(r.ok.payload.to_bytes())
            for r in session.get("udoftt/*/status", timeout=1.0) if r.ok is not None]


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--zenoh", help="the endpoint to ask for status (default: udoftt's own)")
    p.add_argument("--port", type=int, action="append", default=[],
                   help="a published container port that must have a listener")
    p.add_argument("--timeout", type=float, default=120.0)
    p.add_argument("cmd", nargs=argparse.REMAINDER)
    args = p.parse_args()
    cmd = args.cmd[1:] if args.cmd[:1] == ["--"] else args.cmd

    from sim_server.bus import client_session
    from sim_server.schema import DEFAULT_ENDPOINT

    args.zenoh = args.zenoh or DEFAULT_ENDPOINT

    log = tempfile.NamedTemporaryFile("w+", prefix="probe-", suffix=".log", delete=False)
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    z = client_session(args.zenoh)
    ok, status, listening, why = False, [], {}, "timed out"
    end = time.monotonic() + args.timeout
    try:
        while time.monotonic() < end:
            if proc.poll() is not None:
                why = f"the command exited with {proc.returncode}"
                break
            status = status or status_replies(z)
            listening = listeners()
            if status and all(port in listening for port in args.port):
                ok = True
                break
            time.sleep(0.5)
    finally:
        z.close()
        _stop(proc)
    print(f"  command: {' '.join(cmd)}")
    for s in status:
        print(f"  status on {args.zenoh}: sim {s.get('sim_id')!r} scenario {s.get('scenario')!r} "
              f"vehicle {s.get('vehicle')!r} {s.get('run_state')} at t {s.get('t_s')} s")
    for port in sorted(listening):
        print(f"  listening: {', '.join(sorted(listening[port]))} port {port}")
    if not ok:
        missing = [port for port in args.port if port not in listening]
        print(f"  FAILED: {why}; status answered: {bool(status)}; ports without a listener: "
              f"{missing}", file=sys.stderr)
        log.seek(0)
        print("  " + "\n  ".join(log.read().splitlines()[-30:]), file=sys.stderr)
    os.unlink(log.name)
    return 0 if ok else 1


def _stop(proc: subprocess.Popen) -> None:
    """Ctrl-C to the command's process group (servers save their session on it), then kill
    whatever of the group is left (a demo's panel or console)."""
    for sig, wait_s in ((signal.SIGINT, 20.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            pass


if __name__ == "__main__":
    raise SystemExit(main())
