"""`udoftt serve`: the wall-clock driver of the stepping core, on Zenoh, recording a session.

Threads: Zenoh delivers `cmd`, `control` and `status` on its own threads. Those callbacks only
decode, validate and enqueue (bounded), or answer from the latest published status, so
nothing a client does can stall a frame; each answers whatever it is sent (an unexpected error
is answered and counted, never raised into Zenoh). The main thread owns the Simulation: at each
frame boundary it handles what was queued before that boundary (not what arrives meanwhile),
applies what is due, publishes and records. State is published with congestion control DROP;
events, acks and replies go through a bounded outbox thread (sim_server.server.outbox), so a
subscriber that does not read never blocks the loop. The bounds are schema.LIMITS.

A session file that cannot be written (a full disk) turns recording off with a
`recording_failed` event and one line on stderr; the flight goes on (the pilot is not cut off
mid-flight) and the server exits 3 when it stops, since the recording is incomplete.
"""
from __future__ import annotations

import collections
import math
import os
import signal
import sys
import threading
import time
from dataclasses import asdict

import msgpack

from sim_server import schema, vehicles
from sim_server.bus import SERVER_TX_QUEUE, Sourced, open_session, public_endpoints
from sim_server.commands import PendingCommand
from sim_server.core import Core
from sim_server.outputs import OBSERVED_OFFSET
from sim_server.server.frame_codec import StateFrameCodec
from sim_server.server.outbox import Outbox
from sim_server.server.pacing import Pacer
from sim_server.server.validate import (Rejected, bind_origin, bound_name, parse_command,
                                        parse_control)
from sim_server.session import archive
from sim_server.session.writer import SessionWriter, _plain
from sim_server.simulation import Simulation
from sim_server.version import __version__

MAX_PUBLISH_FPS = 1000.0        # publish every frame up to this many frames per wall second
MAX_SPEED_GUESS_FPS = 20_000.0  # `every` at speed max until the achieved rate is measured
EVERY_REMEASURE_S = 0.25        # at speed max: wall seconds between two measurements of the rate


def _salvage_ids(payload) -> tuple[str, str]:
    """id and origin of a rejected command, when they are harmless strings, for the ack."""
    if len(payload) > schema.MAX_PAYLOAD_BYTES:
        return "", ""
    try:
        d = msgpack.unpackb(bytes(payload), raw=False, max_str_len=256, max_bin_len=0,
                            max_array_len=64, max_map_len=32, max_ext_len=0)
    except Exception:
        return "", ""
    if not isinstance(d, dict):
        return "", ""
    out = []
    for k in ("id", "origin"):
        v = d.get(k)
        out.append(v[:128] if isinstance(v, str) and v.isprintable() else "")
    return out[0], out[1]


# the refusal counters of `stats` besides commands_rejected and controls_rejected
_REFUSAL_COUNTERS = ("queue_rejected", "pending_rejected", "horizon_rejected",
                     "control_queue_rejected", "snapshots_rejected", "callback_errors",
                     "publish_dropped")


# the h-V diagram's limits (docs/model/reentry.md 11.1): event, output field, limit
_LIMIT_KINDS = ("limit_heating", "limit_qbar", "limit_load_factor")
_LIMIT_FIELDS = ("heat_btu_ft2_s", "qbar_psf", "load_factor_g")
_LIMIT_VALUES = (schema.HEATING_LIMIT_BTU_FT2_S, schema.QBAR_LIMIT_PSF, schema.LOAD_FACTOR_LIMIT_G)


def _pct(xs, p):
    if not xs:
        return 0.0
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))]


class Server:
    def __init__(self, scenario, doc: dict | None, *, sim_id: str | None = None,
                 speed: float | None = 1.0, listen=(schema.DEFAULT_ENDPOINT,), connect=(),
                 sessions_dir: str = "sessions", state_rate_hz: float = 10.0,
                 exit_at_end: bool = False, record: bool = True, parent: str | None = None,
                 start_paused: bool = False, log=print, stats_dump: str | None = None,
                 sim: Core | None = None, header_extra: dict | None = None,
                 snapshot_every_s: float | None = archive.DEFAULT_EVERY_S, security=None,
                 on_event=None):
        self.scenario = scenario
        self.on_event = on_event        # called with each event message (serve's terminal)
        self.doc = doc
        self.sim: Core = sim if sim is not None else Simulation(scenario)
        self.sim_id = sim_id or scenario.name
        self.rate_hz = 1.0 / self.sim.frame_time(1)
        self.pacer = Pacer(self.rate_hz, speed)
        self.listen, self.connect = tuple(listen), tuple(connect)
        self.security = security                # sim_server.bus_security.BusSecurity or None
        self.exit_at_end = exit_at_end
        self.vehicle = (header_extra or {}).get("vehicle", schema.VEHICLE_GLIDER)
        self._glider_limits = vehicles.by_id(self.vehicle).glider_limits
        self.log = log
        self.run_state = "paused" if start_paused else "running"
        self._stop = threading.Event()
        self._cmds: collections.deque = collections.deque()
        self._ctls: collections.deque = collections.deque()
        self._lock = threading.Lock()
        self.counters = collections.Counter()
        self._snapshots: dict = {}
        self._snap_seq = 0
        self._stepping = None           # a `step` in progress: [control, query, n_done]
        self._waiting = collections.Counter()   # commands waiting for a later frame, by origin
        self._waiting_key = None
        self._status_bytes = None       # the packed status, made once per change, on demand
        self.recording_error = ""
        self.outbox = None
        self._clients: set = set()
        self._status_now: tuple = ()     # (t_s, frame, _status_slow): see _publish_status
        self._status_slow: tuple = ()
        self._lateness: list = []
        self._cpu: list = []
        self.stats_dump = stats_dump            # benchmarks: every frame's lateness and CPU
        self._all_lateness: list = []
        self._all_cpu: list = []
        self._frames_stepped = 0
        self._events_sent = 0
        self._above = (False, False, False)     # each of _LIMIT_KINDS: above its limit now
        self._above_bits = 0                    # the same as the served frame's bits
        self.every = 1
        self._every_mark = (0.0, 0)
        self.writer = None
        self.session_path = None
        if record:
            stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
            self.session_path = os.path.join(sessions_dir, f"{self.sim_id}_{stamp}Z.msgpack")
            n = 1
            while os.path.exists(self.session_path):
                self.session_path = os.path.join(sessions_dir, f"{self.sim_id}_{stamp}Z-{n}.msgpack")
                n += 1
            os.makedirs(sessions_dir, exist_ok=True)
            self.writer = SessionWriter.create(self.session_path, scenario, self.sim, "serve",
                                               doc=doc, sim_id=self.sim_id,
                                               state_rate_hz=state_rate_hz, parent=parent,
                                               extra=header_extra,
                                               snapshot_every_s=snapshot_every_s)
            if parent is not None:
                # a resumed core's history is in the parent's file, not this one
                self.writer.sync_after_reset(self.sim)
        self._update_every()
        self._packer = msgpack.Packer(use_bin_type=True)
        self._codec = None
        self._fused = False
        fields = getattr(self.sim, "observed_fields", None)
        if fields is not None and getattr(self.sim, "kernel", "") == "numba":
            # the state frame's head, then the observed fields (sim_server.outputs), then the
            # tail _observe_and_pack adds: the order of _pack_state's dict
            self._codec = StateFrameCodec({"type": "state", "v": schema.SCHEMA_VERSION,
                                           "sim_id": self.sim_id, "scenario": scenario.name},
                                          fields)
            self._limit_index = tuple(OBSERVED_OFFSET[k] for k in _LIMIT_FIELDS)
            # every frame observed, its bytes written and the limits compared inside the
            # compiled served frame (sim_server/kernel/served_frame.py): per frame Python takes
            # the bytes and the limits' bits; the tail's slow fields are stored once per change
            self._fused = self.sim.attach_frame_buffer(*self._codec.float_layout(),
                                                       limits=(self._limit_index, _LIMIT_VALUES))
            if self._fused:
                self._wall_slot = self.sim.wall_time_slot()
        self._status_static = {
            "v": schema.SCHEMA_VERSION, "sim_id": self.sim_id, "scenario": scenario.name,
            "title": scenario.title, "vehicle": self.vehicle,
            "model_options": _plain(asdict(scenario.model)), "rate_hz": self.rate_hz,
            "dt_s": scenario.integration.dt_s,
            # the file's name only: a client must not learn (or be sent to) a local path
            "session_file": os.path.basename(self.session_path or ""),
            "software_version": __version__, "endpoints": public_endpoints(self.listen),
        }

    # ----- Zenoh -------------------------------------------------------------------------
    def open(self) -> None:
        import zenoh

        self.z = open_session(self.listen, self.connect, security=self.security,
                              tx_queue=SERVER_TX_QUEUE)
        k = lambda s: schema.key(self.sim_id, s)   # noqa: E731
        block, drop = zenoh.CongestionControl.BLOCK, zenoh.CongestionControl.DROP
        # state from the loop itself: DROP, so a subscriber that does not read misses frames
        # instead of holding the loop (BLOCK waited up to Zenoh's 5 s close timeout); not
        # express, so frames share batches and the queue holds seconds of them, not two
        self.pub_state = Sourced(self.z.declare_publisher(k("state"), congestion_control=drop))
        self.pub_stats = self.z.declare_publisher(k("stats"), congestion_control=drop)
        # every message counts: BLOCK, but sent from the outbox thread
        self.pub_events = Sourced(self.z.declare_publisher(k("events"), congestion_control=block))
        self.pub_ack = self.z.declare_publisher(k("ack"), congestion_control=block)
        self.outbox = Outbox(schema.OUTBOX, lambda: self._count("publish_dropped"))
        # cmd/<name> and control/<name>: the name is the sender's authenticated identity
        # where an ACL binds it (sim_server/access_control.py); plain cmd and control carry a
        # self-declared origin (loopback, no ACL)
        for key in (k("cmd"), k("cmd/*")):
            self.z.declare_subscriber(key, self._guarded(self._on_cmd_put))
            self.z.declare_queryable(key, self._guarded(self._on_cmd_query))
        for key in (k("control"), k("control/*")):
            self.z.declare_queryable(key, self._guarded(self._on_control))
        self.z.declare_queryable(k("status"), self._guarded(self._on_status))
        self._token = self.z.liveliness().declare_token(k("alive/server"))
        self.z.liveliness().declare_subscriber(k("alive/client/**"),
                                               self._guarded(self._on_liveliness), history=True)
        self._publish_status()

    def _guarded(self, fn):
        """A Zenoh callback that answers whatever it is sent: an unexpected error is counted
        and, for a query, answered with a rejection; it never reaches Zenoh as a traceback."""
        def cb(arg):
            try:
                fn(arg)
            except Exception as e:          # noqa: BLE001 - a client must not crash a callback
                self._count("callback_errors")
                if hasattr(arg, "reply"):
                    self._reply(arg, {"v": schema.SCHEMA_VERSION, "ok": False, "accepted": False,
                                      "reason": f"internal: {type(e).__name__} (counted)"},
                                direct=True)
        return cb

    def _on_liveliness(self, sample) -> None:
        import zenoh
        name = str(sample.key_expr)
        with self._lock:
            if sample.kind == zenoh.SampleKind.DELETE:
                self._clients.discard(name)
            else:
                self._clients.add(name)

    def _reject_ack(self, cid: str, origin: str, reason: str) -> dict:
        return {"v": schema.SCHEMA_VERSION, "id": cid, "origin": origin, "accepted": False,
                "reason": reason}

    def _intake(self, payload, query, key_expr) -> None:
        """Validate on the Zenoh thread; enqueue what is valid, answer what is not."""
        try:
            cmd = bind_origin(parse_command(payload), key_expr)
        except Rejected as e:
            with self._lock:
                self.counters["commands_rejected"] += 1
            cid, origin = _salvage_ids(payload)
            origin = bound_name(key_expr) or origin
            self._reply(query, self._reject_ack(cid, origin, str(e)), direct=True)
            return
        if len(self._cmds) >= schema.MAX_QUEUED_COMMANDS:
            with self._lock:
                self.counters["commands_rejected"] += 1
                self.counters["queue_rejected"] += 1
            self._reply(query, self._reject_ack(
                cmd.id, cmd.origin, f"queue full ({schema.MAX_QUEUED_COMMANDS} commands waiting)"),
                direct=True)
            return
        self._cmds.append((cmd, query))

    def _on_cmd_put(self, sample) -> None:
        self._intake(sample.payload.to_bytes(), None, sample.key_expr)

    def _on_cmd_query(self, query) -> None:
        self._intake(query.payload.to_bytes() if query.payload is not None else b"", query,
                     query.key_expr)

    def _on_control(self, query) -> None:
        try:
            ctl = bind_origin(parse_control(query.payload.to_bytes() if query.payload is not None
                                            else b""), query.key_expr)
        except Rejected as e:
            with self._lock:
                self.counters["controls_rejected"] += 1
            self._reply(query, {"v": schema.SCHEMA_VERSION, "ok": False, "reason": str(e)},
                        direct=True)
            return
        if len(self._ctls) >= schema.MAX_QUEUED_CONTROLS:
            with self._lock:
                self.counters["controls_rejected"] += 1
                self.counters["control_queue_rejected"] += 1
            self._reply(query, {"v": schema.SCHEMA_VERSION, "ok": False, "reason":
                                f"control queue full ({schema.MAX_QUEUED_CONTROLS} waiting)"},
                        direct=True)
            return
        self._ctls.append((ctl, query))

    def _on_status(self, query) -> None:
        data = self._status_bytes
        if data is None:        # packed once per change, however many ask
            t_s, frame, (epoch, speed, run_state, every, snapshots,
                         recording) = self._status_now
            data = self._status_bytes = msgpack.packb({
                **self._status_static, "t_s": t_s, "frame": frame, "epoch": epoch,
                "speed": speed, "run_state": run_state, "every": every,
                "snapshots": snapshots, "recording": recording}, use_bin_type=True)
        self._send(query, data)

    def _reply(self, query, msg: dict, direct: bool = False) -> None:
        """Answer a query (or, for a put, publish the ack). From a Zenoh callback (`direct`)
        at once; from the loop through the outbox, so a congested asker cannot hold a frame."""
        data = msgpack.packb(msg, use_bin_type=True)
        if direct or self.outbox is None:
            self._send(query, data)
        else:
            self.outbox.send(self._send, query, data)

    def _send(self, query, data: bytes) -> None:
        try:
            if query is None:
                self.pub_ack.put(data)
            else:
                query.reply(query.key_expr, data, encoding="application/msgpack")
        except Exception:       # the asker went away: nothing to do
            pass
        finally:
            if query is not None:
                try:
                    query.drop()
                except Exception:
                    pass

    # ----- the loop ------------------------------------------------------------------------
    def request_stop(self, *_a) -> None:
        self._stop.set()

    def on_signal(self, *_a) -> None:
        """SIGTERM / SIGINT: stop cleanly; if closing is held up (a blocked link, a disk that
        hangs), leave anyway within 2 s: the session file is flushed every second."""
        self._stop.set()
        t = threading.Timer(1.8, _hard_exit, args=(self.session_path,))
        t.daemon = True
        t.start()

    def _update_every(self, fps: float | None = None) -> None:
        """Publish every frame up to MAX_PUBLISH_FPS frames per wall second, every n-th above.
        At speed max the rate is what the loop achieves: measured (`fps`) every
        EVERY_REMEASURE_S by `_remeasure_every`, guessed before the first measurement."""
        self._speed_label = self._speed_value()      # the state frame's `speed`, per frame
        if self.pacer.speed is not None:
            fps = self.rate_hz * self.pacer.speed
        elif fps is None:
            fps = MAX_SPEED_GUESS_FPS
        self.every = max(1, math.ceil(fps / MAX_PUBLISH_FPS))
        self._every_mark = (time.monotonic(), self._frames_stepped)

    def _remeasure_every(self) -> None:
        t0, n0 = self._every_mark
        now = time.monotonic()
        if now - t0 >= EVERY_REMEASURE_S:
            every = self.every
            self._update_every((self._frames_stepped - n0) / (now - t0))
            if self.every != every:
                self._publish_status()

    def _batch_frames(self) -> int:
        """At speed max, how many frames to step in one go (Simulation.step_frames, which
        stops early where Python has work: a command due, an event, the end, guidance): up to
        the next frame that is published, recorded or archived, so every frame a subscriber
        or the session sees is the one it would see frame by frame. Commands that arrive
        meanwhile take effect at the batch's last boundary, as at any boundary."""
        frame = self.sim.frame
        nxt = frame + self.every - frame % self.every
        w = self.writer
        if w is not None:
            for n in (w.state_every_frames, w.snapshot_every_frames):
                if n:
                    nxt = min(nxt, frame + n - frame % n)
        return max(1, nxt - frame)

    def _speed_value(self):
        return "max" if self.pacer.speed is None else self.pacer.speed

    def serve_forever(self) -> int:
        """At each frame boundary k: apply the commands that arrived (they are in force from k,
        so state k shows them), publish and record state k; then wait for frame k+1's
        deadline and step."""
        sim = self.sim
        # the loop thread waits for the GIL at every wake-up; with Zenoh's threads running
        # callbacks (a burst of queries) the default 5 ms switch interval held each frame
        sys.setswitchinterval(0.0002)
        self._drain_commands()
        self._events_sent = len(sim.events)        # a resumed core's history is not news
        self._publish_frame(force=True)
        self._process_cpu0 = time.process_time()    # stats_dump: every thread's CPU, the spin too
        last_stats = last_idle_pub = time.monotonic()
        # bound once: the paced frame's Python runs right after the pacer's wait, when every
        # object it touches is cold (docs/kernel.md, Serving a frame at 100 Hz)
        thread_time = time.thread_time
        pacer, cpu = self.pacer, self._cpu
        try:
            while not self._stop.is_set():
                self._drain_controls()
                if self._stop.is_set():
                    break
                if self._stepping is not None:
                    self._step_slice()
                elif self.run_state == "running" and not sim.ended:
                    due = pacer.wait_for_next(self._interrupted)
                    if due is None:             # a control or stop arrived: serve it first
                        continue
                    lateness, slipped = due
                    c0 = thread_time()
                    stamped = False
                    if pacer.speed is None:        # as fast as possible: in batches
                        n = sim.step_frames(self._batch_frames())
                        self._remeasure_every()
                    else:
                        stamped = self._step_paced_frame()
                        n = 1
                    self._frames_stepped += n
                    if self._cmds:
                        self._drain_commands()
                    self._after_frame(stamped)
                    # CPU per frame: a batch's share per frame it stepped
                    cpu.append((thread_time() - c0) / max(1, n))
                    if pacer.speed is not None:
                        self._lateness.append(lateness)
                    if slipped:
                        self._emit_event("clock_slip", {"slips": self.pacer.slips,
                                                        "lateness_s": lateness})
                    if sim.ended:
                        self.run_state = "ended"
                        self._publish_frame(force=True)
                        if self.exit_at_end:
                            break
                else:
                    if self._drain_commands():
                        self._publish_frame(force=True)     # paused: show what was applied
                        self._publish_core_events()         # and who applied it
                    time.sleep(0.005)
                    now = time.monotonic()
                    if now - last_idle_pub >= 1.0:
                        self._publish_frame(force=True)
                        last_idle_pub = now
                    if self.writer is not None:
                        self.writer.after_frame(sim, self._state_extra())
                        self._check_writer()
                now = time.monotonic()
                if now - last_stats >= 1.0:
                    self._publish_stats()
                    last_stats = now
        finally:
            self.close()
        return 3 if self.recording_error else 0

    def _check_writer(self) -> None:
        """After a write: a failed writer (a full disk) is dropped, said once, and the
        flight goes on unrecorded."""
        w = self.writer
        if w is None or not w.failed:
            return
        self.writer = None
        self.recording_error = w.failed
        print(f"udoftt serve: recording stopped: {w.failed}; the flight goes on unrecorded, "
              f"{w.path} replays up to its last complete record", file=sys.stderr, flush=True)
        self._emit_event("recording_failed", {"error": w.failed, "path": w.path,
                                              "records": w.records})
        self._publish_status()

    def _interrupted(self) -> bool:
        return bool(self._ctls) or self._stop.is_set()

    def _state_extra(self) -> dict:
        return {"run_state": self.run_state, "speed": self._speed_value(), "every": self.every}

    def _step_paced_frame(self) -> bool:
        """One frame at a pace. Under the compiled served frame its wall time is written
        first, for the tail the frame's own bytes carry; returns whether it was (`stamped`,
        for _after_frame and _observe_and_pack)."""
        stamped = self._fused
        if stamped:
            self._wall_slot[0] = time.time()
        self.sim.step_frame()
        return stamped

    def _after_frame(self, stamped: bool = False) -> None:
        """Observe once, encode once: a frame that is published or recorded (or both) gets
        its outputs computed once and packed once; the session record is the same bytes as
        the Zenoh state frame. `stamped`: the frame's wall time was set before its step."""
        sim = self.sim
        w = self.writer
        publish = sim.frame % self.every == 0 or sim.ended
        record = w is not None and w.wants_state(sim)
        packed = None
        if publish or record:
            limits, packed = self._observe_and_pack(stamped)
            if publish:
                self._put_state(limits, packed)
                self._status_now = (sim.t_s, sim.frame, self._status_slow)   # a frame moved on
                self._status_bytes = None
        if w is not None:
            # no `extra`: a state this frame records is `packed`; a frame it does not record
            # needs none (the state_extra dict per frame was built for nothing)
            w.after_frame(sim, None, packed=packed if record else None)
            if w.failed:
                self._check_writer()
        if self._events_sent != len(sim.events):
            self._publish_core_events()

    def _observe_and_pack(self, stamped: bool = False) -> tuple:
        """This frame boundary's (limits, packed state frame): the limits as the values of
        _LIMIT_FIELDS, or under the compiled served frame as its bits (bit i: limit i above).
        A core with an observe vector (the production glider) is observed in one call and
        packed by the codec or by its served frame, with no dict; the others through their
        outputs dict. The same bytes every way. `stamped`: see _after_frame."""
        sim = self.sim
        if self._codec is None:
            out = sim.outputs()
            return tuple(out.get(k) for k in _LIMIT_FIELDS), self._pack_state(out)
        # the tail's fields that change only at a command or a control (frame_codec.TAIL_KEYS)
        slow = (sim.epoch, sim.cmd.guidance_mode, self._speed_label, self.every,
                "ended" if sim.ended else self.run_state, sim.last_command)
        if self._fused:
            store = self._codec.tail_store(slow)
            if store is not None:
                sim.set_frame_tail(*store)
            packed, bits = sim.served_state(None if stamped else time.time())
            return bits, packed
        values = sim.observe()
        return (tuple(values[i] for i in self._limit_index),
                self._codec.pack(values, sim.frame, time.time(), slow))

    def _pack_state(self, out: dict) -> bytes:
        """The one encoding of a state frame: what `state` carries and what the session
        records (its `type` first, as every session record; docs/protocol.md)."""
        sim = self.sim
        # the core knows when it ended, before the loop's run_state catches up
        run_state = "ended" if sim.ended else self.run_state
        return self._packer.pack({"type": "state", "v": schema.SCHEMA_VERSION,
                                  "sim_id": self.sim_id, "scenario": self.scenario.name, **out,
                                  "wall_time_s": time.time(), "speed": self._speed_value(),
                                  "every": self.every, "run_state": run_state,
                                  "last_command": sim.last_command})

    def _put_state(self, limits, packed: bytes) -> None:
        if limits != self._above_bits:      # the served frame's bits unchanged: nothing to check
            self._check_limits(limits)
        try:
            self.pub_state.put(packed)
        except Exception:           # the session is closing
            pass

    def _publish_frame(self, force: bool = False) -> None:
        """Publish the state of this frame boundary (after a control, a pause, the end: the
        status is built afresh too)."""
        self._put_state(*self._observe_and_pack())
        self._publish_status()

    def _publish_status(self) -> None:
        """The status: what never changes during a session is built once (`_status_static`);
        what changes only at a control, a command or the end (`_status_slow`) here, called at
        each of those; per frame only (t_s, frame) move (`_after_frame`). One tuple, read whole
        by the Zenoh thread; the map is built and packed when someone asks (`_on_status`)."""
        sim = self.sim
        self._status_slow = (sim.epoch, self._speed_value(), self.run_state, self.every,
                             list(self._snapshots), self.writer is not None)
        self._status_now = (sim.t_s, sim.frame, self._status_slow)
        self._status_bytes = None

    def _publish_stats(self) -> None:
        lat = self._lateness[-5000:]
        cpu = self._cpu[-5000:]
        if self.stats_dump:
            self._all_lateness += self._lateness
            self._all_cpu += self._cpu
        self._lateness = []
        del self._cpu[:]            # emptied in place: serve_forever holds it
        with self._lock:
            clients = len(self._clients)
            c = dict(self.counters)
        stats = {"v": schema.SCHEMA_VERSION, "frames": self._frames_stepped, "frame": self.sim.frame,
                 "epoch": self.sim.epoch, "overruns_total": self.pacer.overruns_total,
                 "overruns_consecutive": self.pacer.overruns_consecutive, "slips": self.pacer.slips,
                 "jitter_p50_ms": 1e3 * _pct(lat, 0.5), "jitter_p99_ms": 1e3 * _pct(lat, 0.99),
                 "jitter_max_ms": 1e3 * max(lat, default=0.0),
                 "cpu_per_frame_p50_ms": 1e3 * _pct(cpu, 0.5),
                 "cpu_per_frame_p99_ms": 1e3 * _pct(cpu, 0.99), "clients": clients,
                 "commands_accepted": c.get("commands_accepted", 0),
                 "commands_rejected": c.get("commands_rejected", 0),
                 "controls_rejected": c.get("controls_rejected", 0),
                 "speed": self._speed_value(), "every": self.every}
        for key in _REFUSAL_COUNTERS:
            stats[key] = c.get(key, 0)
        try:
            self.pub_stats.put(msgpack.packb(stats, use_bin_type=True))
        except Exception:
            pass
        self.last_stats = stats

    def _emit_event(self, kind: str, data: dict | None = None) -> None:
        sim = self.sim
        msg = {"v": schema.SCHEMA_VERSION, "kind": kind, "epoch": sim.epoch, "frame": sim.frame,
               "t_s": sim.t_s, "data": _plain(data or {})}
        self._put_event(msgpack.packb(msg, use_bin_type=True))
        if self.writer is not None:
            self.writer.write({"type": "event", "server": True, **msg})
            self._check_writer()
        if self.on_event is not None:
            self.on_event(msg)

    def _put_event(self, data: bytes) -> None:
        if self.outbox is not None:
            self.outbox.send(self.pub_events.put, data)

    def _publish_core_events(self) -> None:
        events = self.sim.events
        if self._events_sent > len(events):
            self._events_sent = 0
        while self._events_sent < len(events):
            e = events[self._events_sent]
            msg = {"v": schema.SCHEMA_VERSION, "epoch": self.sim.epoch, **_plain(e.to_record())}
            self._put_event(msgpack.packb(msg, use_bin_type=True))
            self._events_sent += 1
            if self.on_event is not None:
                self.on_event(msg)

    def _check_limits(self, values) -> None:
        """values: this frame's (heating, qbar, load factor), each None where absent; or,
        from the compiled served frame, an int of bits (bit i: limit i above), the values
        read only when a bit changed."""
        if not (self._glider_limits or getattr(self.sim, "glider_limits_now", False)):
            return                # the h-V diagram's limits (docs/model/reentry.md 11.1) are the glider's
        if values.__class__ is int:
            if values == self._above_bits:
                return
            self._above_bits = values
            values = tuple(map(self.sim.observed_values().item, self._limit_index))
        h, q, n = values
        was = self._above
        # an absent value (None) leaves its side as it was; per frame one tuple, one compare
        now = (was[0] if h is None else h > _LIMIT_VALUES[0],
               was[1] if q is None else q > _LIMIT_VALUES[1],
               was[2] if n is None else n > _LIMIT_VALUES[2])
        if now == was:
            return
        self._above = now
        for kind, value, limit, above, before in zip(_LIMIT_KINDS, values, _LIMIT_VALUES, now, was):
            if above != before:
                self._emit_event(kind, {"above": above, "value": value, "limit": limit})
        # the Mach-2 floor's event comes from the core (the frame kernels' Mach floor test), so fast
        # time and verify raise it too

    # ----- commands and controls at the frame boundary ---------------------------------------
    def _drain_commands(self) -> int:
        """Schedule what arrived before this boundary (what arrives meanwhile waits for the
        next one, so a flood cannot hold a frame); untagged commands take effect at this
        boundary. Returns how many were accepted."""
        sim = self.sim
        accepted = 0
        n = len(self._cmds)
        if not n:
            return 0
        # who waits: counted afresh only when the schedule changed other than by this drain
        # (a command applied, a reset or restore), else carried over: a flood of far-future
        # commands costs no scan of the schedule per frame
        if self._waiting_key != self._schedule_key():
            self._waiting = sim.pending_by_origin()
        waiting = self._waiting
        total = sum(waiting.values())
        for _ in range(n):
            cmd, query = self._cmds.popleft()
            if sim.ended:
                self._count("commands_rejected")
                self._reply(query, self._reject_ack(cmd.id, cmd.origin, "the scenario has ended"))
                continue
            modes = sim.GUIDANCE_MODES
            if cmd.kind == "mode" and cmd.mode not in modes:
                self._count("commands_rejected")
                self._reply(query, self._reject_ack(cmd.id, cmd.origin,
                                                    f"mode.mode: this vehicle flies "
                                                    f"{', '.join(modes)}, not {cmd.mode!r}"))
                continue
            if cmd.kind == "burn":
                why = (sim.burn_refusal() if getattr(sim, "TAKES_BURNS", False) else
                       "burn: this vehicle has no retro-rockets (a mission's glider phases do)")
                later = (cmd.at_event is not None or (cmd.at_frame or 0) > sim.frame
                         or (cmd.at_sim_time_s is not None
                             and sim.frame_at_or_after(cmd.at_sim_time_s) > sim.frame))
                if why is not None and (not getattr(sim, "TAKES_BURNS", False) or not later):
                    self._count("commands_rejected")
                    self._reply(query, self._reject_ack(cmd.id, cmd.origin, why))
                    continue
            origin = cmd.origin or "anonymous"
            frame = sim.frame
            if cmd.at_event is None:
                end_s = sim.end_time_s()
                if cmd.at_sim_time_s is not None and cmd.at_sim_time_s > end_s:
                    self._refuse_beyond(cmd, query, f"at_sim_time_s {cmd.at_sim_time_s:g} s", end_s)
                    continue
                if cmd.at_frame is not None:
                    frame = cmd.at_frame
                elif cmd.at_sim_time_s is not None:
                    frame = sim.frame_at_or_after(cmd.at_sim_time_s)
                if frame < sim.frame:
                    self._count("commands_rejected")
                    self._reply(query, self._reject_ack(cmd.id, cmd.origin,
                                                        f"{cmd.kind}: frame {frame} is in the past "
                                                        f"(now {sim.frame})"))
                    continue
                if frame > sim.horizon_frame():
                    self._refuse_beyond(cmd, query, f"at_frame {frame}", end_s)
                    continue
            later = cmd.at_event is not None or frame > sim.frame
            if later and (waiting[origin] >= schema.MAX_PENDING_PER_ORIGIN
                          or total >= schema.MAX_PENDING_TOTAL):
                self._count("commands_rejected")
                self._count("pending_rejected")
                which = (f"origin {origin!r} has {waiting[origin]}"
                         if waiting[origin] >= schema.MAX_PENDING_PER_ORIGIN
                         else f"{total} commands of all origins")
                self._reply(query, self._reject_ack(
                    cmd.id, cmd.origin, f"{cmd.kind}: {which} waiting for a later frame (at most "
                    f"{schema.MAX_PENDING_PER_ORIGIN} per origin, {schema.MAX_PENDING_TOTAL} in all)"))
                continue
            if later:
                waiting[origin] += 1
                total += 1
            if cmd.at_event is not None:
                self._schedule_on_event(cmd, query)
                continue
            pc = PendingCommand(cmd.kind, cmd.op, math.radians(cmd.value_deg),
                                math.radians(cmd.rate_deg_s), cmd.mode, cmd.id,
                                cmd.origin or "anonymous")
            sim.schedule_command(frame, pc)
            accepted += 1
            self._count("commands_accepted")
            self._reply(query, {"v": schema.SCHEMA_VERSION, "id": cmd.id, "origin": cmd.origin,
                                "accepted": True, "frame": frame, "epoch": sim.epoch})
            if sim.ended:             # an abort
                self.run_state = "ended"
        self._waiting_key = self._schedule_key()
        return accepted

    def _schedule_key(self) -> tuple:
        sim = self.sim
        return (sim.epoch, len(sim.applied), len(sim.pending),
                len(getattr(sim, "event_pending", ())))

    def _refuse_beyond(self, cmd, query, what: str, end_s: float) -> None:
        self._count("commands_rejected")
        self._count("horizon_rejected")
        self._reply(query, self._reject_ack(
            cmd.id, cmd.origin, f"{cmd.kind}: {what} is beyond the scenario's end "
            f"(t = {end_s:g} s, frame {self.sim.horizon_frame()})"))

    def _schedule_on_event(self, cmd, query) -> None:
        """An event-relative command (a script's `at first altitude minimum ...`): into the
        core's event schedule, so it takes effect at the boundary after the detection, the
        same frame as in `run --script` or a scenario's at_event command."""
        pc = PendingCommand(cmd.kind, cmd.op, math.radians(cmd.value_deg),
                            math.radians(cmd.rate_deg_s), cmd.mode, cmd.id,
                            cmd.origin or "anonymous")
        try:
            self.sim.schedule_on_event(cmd.at_event, pc)
        except ValueError as e:
            self._count("commands_rejected")
            self._reply(query, self._reject_ack(cmd.id, cmd.origin, f"{cmd.kind}.at_event: {e}"))
            return
        self._count("commands_accepted")
        self._reply(query, {"v": schema.SCHEMA_VERSION, "id": cmd.id, "origin": cmd.origin,
                            "accepted": True, "at_event": cmd.at_event, "epoch": self.sim.epoch})

    def _count(self, key: str) -> None:
        with self._lock:
            self.counters[key] += 1

    def _drain_controls(self) -> None:
        for _ in range(len(self._ctls)):        # what was queued before this boundary
            ctl, query = self._ctls.popleft()
            if self._stepping is not None:      # any control ends a step in progress
                self._end_step(interrupted_by=ctl.op)
            if ctl.op == "step" and self.run_state == "paused":
                self._stepping = [ctl, query, 0]
                continue
            self._reply(query, self._do_control(ctl))

    def _step_slice(self) -> None:
        """Step a `step` control for at most STEP_SLICE_S of wall time, then let the loop
        serve controls, commands and status again."""
        ctl, _query, done = self._stepping
        sim = self.sim
        t_end = time.monotonic() + schema.STEP_SLICE_S
        alive = True
        while done < ctl.n and alive:
            alive = sim.step_frame()
            done += 1
            self._frames_stepped += 1
            self._drain_commands()
            self._after_frame()
            if time.monotonic() >= t_end:
                break
        self._stepping[2] = done
        if done >= ctl.n or not alive or sim.ended:
            self._end_step()

    def _end_step(self, interrupted_by: str | None = None) -> None:
        ctl, query, done = self._stepping
        self._stepping = None
        sim = self.sim
        self._record_control("step", {"n": done})
        self._publish_frame(force=True)
        if sim.ended:
            self.run_state = "ended"
        ok = {"v": schema.SCHEMA_VERSION, "ok": True, "op": "step", "stepped": done}
        if interrupted_by is not None:
            ok["interrupted_by"] = interrupted_by
        ok.update(frame=sim.frame, epoch=sim.epoch, t_s=sim.t_s, run_state=self.run_state)
        self._publish_status()
        self._reply(query, ok)

    def _record_control(self, action: str, data: dict | None = None) -> None:
        if self.writer is not None:
            self.writer.write_control(action, self.sim.frame, self.sim.epoch, data)
            self._check_writer()

    def _do_control(self, ctl) -> dict:
        sim = self.sim
        ok = {"v": schema.SCHEMA_VERSION, "ok": True, "op": ctl.op}
        if ctl.op in ("pause", "resume", "step") and self.run_state == "ended":
            # nothing is flying: an "ok" would say something happened
            return {**ok, "ok": False, "reason": f"{ctl.op}: the run has ended (reset or "
                    "restore a snapshot to fly again)"}
        if ctl.op == "pause":
            if self.run_state == "running":
                self.run_state = "paused"
                self._record_control("pause")
                self._emit_event("paused", {"origin": ctl.origin})
                self._publish_frame(force=True)
        elif ctl.op == "resume":
            if self.run_state == "paused":
                self.run_state = "running"
                self.pacer.resume()
                self._update_every()        # at speed max: measure afresh from here
                self._record_control("resume")
                self._emit_event("resumed", {"origin": ctl.origin})
        elif ctl.op == "step":          # paused: started by _drain_controls
            return {**ok, "ok": False, "reason": "step: pause first"}
        elif ctl.op == "speed":
            self.pacer.set_speed(ctl.speed)
            self._update_every()
            self._record_control("speed", {"value": self._speed_value()})
            self._emit_event("speed", {"value": self._speed_value(), "origin": ctl.origin})
        elif ctl.op == "reset":
            sim.reset()
            self._after_reset("reset", {})
        elif ctl.op == "snapshot":
            if len(self._snapshots) >= schema.MAX_SNAPSHOTS:
                self._count("snapshots_rejected")
                return {**ok, "ok": False, "reason": f"snapshot: {schema.MAX_SNAPSHOTS} are held "
                        f"(the limit); delete one first ({', '.join(self._snapshots)})"}
            self._snap_seq += 1
            sid = f"snap-{self._snap_seq}"
            self._snapshots[sid] = (sim.snapshot(), self.run_state)
            self._record_control("snapshot", {"snapshot_id": sid})
            ok["snapshot_id"] = sid
            self._publish_status()
        elif ctl.op == "restore":
            held = self._snapshots.get(ctl.snapshot_id)
            if held is None:
                return {**ok, "ok": False, "reason": f"restore.snapshot_id: no snapshot "
                        f"{ctl.snapshot_id!r} (have {', '.join(self._snapshots) or 'none'})"}
            sim.restore(held[0])
            self._after_reset("restored", {"snapshot_id": ctl.snapshot_id})
        elif ctl.op == "delete":
            if self._snapshots.pop(ctl.snapshot_id, None) is None:
                return {**ok, "ok": False, "reason": f"delete.snapshot_id: no snapshot "
                        f"{ctl.snapshot_id!r} (have {', '.join(self._snapshots) or 'none'})"}
            self._record_control("delete", {"snapshot_id": ctl.snapshot_id})
        elif ctl.op == "stop":
            self._stop.set()
        elif ctl.op == "seek":
            return {**ok, "ok": False, "reason": "seek: only a replay (udoftt replay --publish) seeks"}
        ok.update(frame=sim.frame, epoch=sim.epoch, t_s=sim.t_s, run_state=self.run_state)
        self._publish_status()
        return ok

    def _after_reset(self, kind: str, data: dict) -> None:
        sim = self.sim
        self._events_sent = len(sim.events)
        if self.writer is not None:
            self.writer.sync_after_reset(sim)
        self._record_control("reset" if kind == "reset" else "restore",
                             {**data, "new_epoch": sim.epoch})
        if self.run_state == "ended":
            self.run_state = "running"
        self.pacer.resume()
        self._emit_event(kind, {**data, "epoch": sim.epoch})
        self._publish_frame(force=True)

    def close(self) -> None:
        if self.stats_dump:
            import json
            self._all_lateness += self._lateness
            self._all_cpu += self._cpu
            with open(self.stats_dump, "w") as f:
                json.dump({"lateness_s": self._all_lateness, "cpu_s": self._all_cpu,
                           "process_cpu_s": time.process_time() - getattr(self, "_process_cpu0",
                                                                          time.process_time()),
                           "overruns_total": self.pacer.overruns_total, "slips": self.pacer.slips,
                           "frames": self._frames_stepped}, f)
            self.stats_dump = None
        if self._stepping is not None:
            self._end_step(interrupted_by="stop")
        if self.writer is not None:
            stats = getattr(self, "last_stats", {})
            w, self.writer = self.writer, None
            w.close(self.sim, {"overruns_total": self.pacer.overruns_total,
                               "slips": self.pacer.slips, "last_stats": stats})
            if w.failed and not self.recording_error:
                self.recording_error = w.failed
                print(f"udoftt serve: recording stopped: {w.failed} (the trailer was not "
                      f"written; {w.path} replays up to its last complete record)",
                      file=sys.stderr, flush=True)
        if self.outbox is not None:
            self.outbox.close(0.5)          # the last replies (e.g. to `stop`), if they can go
            self.outbox = None
        z = getattr(self, "z", None)
        if z is not None:
            try:
                z.close()
            except Exception:
                pass
            self.z = None


def _hard_exit(path) -> None:
    print("udoftt serve: closing took longer than 2 s after the signal; exiting now "
          f"({path or 'no session'} is flushed up to the last second)", file=sys.stderr, flush=True)
    os._exit(3)


def install_signal_handlers(server: Server) -> None:
    signal.signal(signal.SIGTERM, server.on_signal)
    signal.signal(signal.SIGINT, server.on_signal)
