"""Write a session file while a simulation flies: header, commands, states, events, trailer."""
from __future__ import annotations

import datetime as _dt
import os
import time
from dataclasses import asdict

import msgpack

from sim_server.plain import plain as _plain
from sim_server.session import archive
from sim_server.session.format import FORMAT_VERSION
from sim_server.version import __version__


class SessionWriter:
    """Append-only writer; flushed to disk at least once per `flush_every_s` of wall time.

    A write error (a full disk, an I/O error) never raises into the flight: the writer stops,
    `failed` says why, and what reached the disk is a readable prefix (a torn last record is
    ignored by the reader)."""

    def __init__(self, path: str, fh, state_every_frames: int, flush_every_s: float = 1.0,
                 snapshot_every_frames: int = 0):
        self.path = path
        self._fh = fh
        self._pk = msgpack.Packer(use_bin_type=True)
        self.state_every_frames = max(1, state_every_frames)
        self.flush_every_s = flush_every_s
        self._last_flush = time.monotonic()
        self._n_commands = 0
        self._n_events = 0
        self._last_state_key = None
        self.snapshot_every_frames = snapshot_every_frames
        self._last_snapshot_key = None
        self.records = 0
        self.failed = ""               # why writing stopped, once it has
        self.errno = 0

    @classmethod
    def create(cls, path, scenario, sim, driver: str, doc: dict | None = None,
               sim_id: str | None = None, state_rate_hz: float = 10.0, parent: str | None = None,
               extra: dict | None = None,
               snapshot_every_s: float | None = archive.DEFAULT_EVERY_S) -> "SessionWriter":
        """`snapshot_every_s`: sim seconds between archive records (None or 0: none)."""
        d = os.path.dirname(os.path.abspath(path))
        os.makedirs(d, exist_ok=True)
        fh = open(path, "wb")
        frame_dt = sim.frame_time(1)
        every = max(1, round(1.0 / (state_rate_hz * frame_dt))) if state_rate_hz > 0 else 1
        w = cls(str(path), fh, every,
                snapshot_every_frames=archive.every_frames(snapshot_every_s, frame_dt))
        w.write({
            "type": "header", "format_version": FORMAT_VERSION, "software_version": __version__,
            "driver": driver, "sim_id": sim_id or scenario.name, "scenario_name": scenario.name,
            "scenario_text": scenario.source_text, "scenario_path": scenario.source_path,
            "scenario_doc": _plain(doc) if doc is not None else None,
            "model_options": _plain(asdict(scenario.model)),
            "dt_s": scenario.integration.dt_s, "frame_rate_hz": scenario.integration.frame_rate_hz,
            "steps_per_frame": sim.steps_per_frame, "state_every_frames": every,
            "snapshot_every_frames": w.snapshot_every_frames,
            "start_wall_time_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(),
            "parent": parent,
            # which kernel stepped it (docs/kernel.md); files without these came from python
            "kernel": getattr(sim, "kernel", "python"),
            "numba_version": _numba_version() if getattr(sim, "kernel", "") == "numba" else None,
            **(extra or {}),
        })
        w.write_state(sim)
        w.flush()
        if w.failed:                   # nothing was flown: leave no empty or headless file
            try:
                os.remove(path)
            except OSError:
                pass
            raise OSError(w.errno, w.failed.split(": ", 1)[-1])
        return w

    def _fail(self, e: OSError) -> None:
        self.errno = e.errno
        self.failed = f"{self.path}: {e.strerror or e} after {self.records} records"
        try:
            self._fh.close()
        except OSError:
            pass

    def write(self, rec: dict) -> None:
        self.write_bytes(self._pk.pack(rec))

    def write_bytes(self, data: bytes) -> None:
        """One record already packed (the server's state frame)."""
        if self.failed:
            return
        try:
            self._fh.write(data)
        except OSError as e:
            self._fail(e)
            return
        self.records += 1

    def flush(self) -> None:
        if self.failed:
            return
        try:
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as e:
            self._fail(e)
        self._last_flush = time.monotonic()

    def wants_state(self, sim) -> bool:
        """Whether `after_frame` will record this frame's state."""
        return ((sim.frame % self.state_every_frames == 0 or sim.ended)
                and (sim.epoch, sim.frame) != self._last_state_key)

    def write_state(self, sim, extra: dict | None = None, out: dict | None = None,
                    packed: bytes | None = None) -> None:
        """`out`: this frame's sim.outputs() when the driver already has them; `packed`: the
        state record already encoded by the driver (the server's Zenoh frame, type first)."""
        key = (sim.epoch, sim.frame)
        if key == self._last_state_key:
            return
        self._last_state_key = key
        if packed is not None:
            self.write_bytes(packed)
            return
        rec = {"type": "state", **_plain(sim.outputs() if out is None else out)}
        if extra:
            rec.update(extra)
        # the driver's run_state is from before this frame's step; the core knows if it ended
        rec["run_state"] = "ended" if sim.ended else rec.get("run_state", "running")
        self.write(rec)

    def write_snapshot(self, sim) -> None:
        """An archive record of this frame boundary (once per frame and epoch), after the
        frame's commands and events: sim_server/session/archive.py."""
        key = (sim.epoch, sim.frame)
        if key == self._last_snapshot_key:
            return
        self._last_snapshot_key = key
        self.write({"type": "snapshot", "epoch": sim.epoch, "frame": sim.frame, "t_s": sim.t_s,
                    "state": archive.archive_state(sim)})

    def write_control(self, action: str, frame: int, epoch: int, data: dict | None = None) -> None:
        self.write({"type": "control", "action": action, "frame": frame, "epoch": epoch,
                    "data": _plain(data or {})})

    def after_frame(self, sim, extra: dict | None = None, out: dict | None = None,
                    packed: bytes | None = None) -> None:
        """Record what the frame produced: applied commands, events, and the state at its rate."""
        applied = sim.applied
        while self._n_commands < len(applied):
            c = applied[self._n_commands]
            self.write({"type": "command", "epoch": sim.epoch, **c.to_record()})
            self._n_commands += 1
        events = sim.events
        if self._n_events > len(events):        # reset or restore replaced the list
            self._n_events = 0
        while self._n_events < len(events):
            e = events[self._n_events]
            self.write({"type": "event", "epoch": sim.epoch, **_plain(e.to_record())})
            self._n_events += 1
        if sim.frame % self.state_every_frames == 0 or sim.ended:
            self.write_state(sim, extra, out, packed)
        n = self.snapshot_every_frames
        if n and sim.frame % n == 0 and sim.frame > 0 and not sim.ended:
            self.write_snapshot(sim)
        if time.monotonic() - self._last_flush >= self.flush_every_s:
            self.flush()

    def sync_after_reset(self, sim) -> None:
        """After reset/restore the core's lists start anew."""
        self._n_commands = len(sim.applied)
        self._n_events = len(sim.events)

    def close(self, sim, summary: dict | None = None) -> None:
        end = sim.outputs()
        self.write({"type": "trailer", "frames": sim.frame, "epoch": sim.epoch,
                    "end_reason": sim.end_reason, "end_state": _plain(end),
                    "events": len(sim.events), "commands": len(sim.applied),
                    **_plain(summary or {})})
        self.flush()
        if not self.failed:
            try:
                self._fh.close()
            except OSError as e:
                self._fail(e)


def _numba_version() -> str | None:
    from sim_server import kernel
    return kernel.numba_version()
