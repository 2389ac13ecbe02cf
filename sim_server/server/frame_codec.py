"""The state frame's bytes from an observe vector, with no dict per frame.

A state frame is a msgpack map: a head that never changes during a session (type, v, sim_id,
scenario), the observed quantities in their declared order (sim_server.outputs.OBSERVED_FIELDS,
every value a float64: msgpack's 0xcb and 8 big-endian bytes, lists as fixed arrays of them),
then the few fields that are not numbers of the state (frame, epoch, guidance mode, wall time,
speed, every, run state, last command: TAIL_KEYS). The map header, the head and every key are
packed once; per frame the floats go into one precompiled struct with the keys, the frame number
and the wall time are packed, and the tail's other fields, which change only at a command or a
control, are packed once per change. Under the compiled kernel the served frame writes all of
it, floats and tail, into one buffer (float_layout, tail_store). No dict
and no tail map is built per frame: after the frame's sleep every Python object touched is a
cache miss (docs/kernel.md, "Serving a frame at 100 Hz"). The bytes are exactly what msgpack
gives for the same dict in the same order (tests/test_observe_kernel.py), so every reader
decodes the same map as before.
"""
from __future__ import annotations

import struct

import msgpack

# the tail's keys in order; the fields after `frame` and `wall_time_s` are the "slow" ones
TAIL_KEYS = ("frame", "epoch", "guidance_mode", "wall_time_s", "speed", "every", "run_state",
             "last_command")
_WALL = struct.Struct(">d")       # msgpack's float64 after its 0xcb marker


def _map_header(n: int) -> bytes:
    if n < 16:
        return bytes((0x80 | n,))
    if n < 1 << 16:
        return b"\xde" + struct.pack(">H", n)
    return b"\xdf" + struct.pack(">I", n)


class StateFrameCodec:
    def __init__(self, head: dict, fields):
        """head: the static leading items; fields: (name, number of floats) in order."""
        pk = msgpack.Packer(use_bin_type=True)
        self._pk = pk
        self._head = (_map_header(len(head) + len(fields) + len(TAIL_KEYS))
                      + b"".join(pk.pack(k) + pk.pack(v) for k, v in head.items()))
        # each float's fixed prefix: its key (and a list's header) before the first of a
        # field, then msgpack's float64 marker; one struct packs prefixes and floats at once
        prefixes = []
        for name, width in fields:
            lead = pk.pack(name) + (pk.pack([0.0] * width)[:-9 * width] if width != 1 else b"")
            prefixes += [lead + b"\xcb"] + [b"\xcb"] * (width - 1)
        self._struct = struct.Struct(">" + "".join(f"{len(p)}sd" for p in prefixes))
        self._args = [b""] * (2 * len(prefixes))
        self._args[0::2] = prefixes
        self.n_values = len(prefixes)
        self._prefixes = prefixes
        self._k_frame = pk.pack("frame")
        self._slow = None               # the slow fields _mid and _rest were packed from
        self._mid = self._rest = b""

    def float_layout(self) -> tuple:
        """(template, offsets): the map header, the head and the observed fields as bytes with
        every float's 8 bytes zero, then the tail's first key (`frame`), and where each
        float's bytes start; a compiled served frame (sim_server/kernel/served_frame.py)
        writes the floats into a copy of the template and the tail after it, from the bytes
        `tail_store` gives."""
        parts, offsets, at = [self._head], [], len(self._head)
        for p in self._prefixes:
            at += len(p)
            offsets.append(at)
            parts += [p, bytes(8)]
            at += 8
        return b"".join(parts) + self._k_frame, offsets

    def pack(self, values, frame: int, wall_time_s: float, slow: tuple) -> bytes:
        """The frame: values (n_values floats, in the fields' order) and the tail (frame,
        wall_time_s and `slow`, the other TAIL_KEYS' values in their order)."""
        args = self._args
        args[1::2] = values
        return self._head + self._struct.pack(*args) + self._tail(frame, wall_time_s, slow)

    def tail_store(self, slow: tuple):
        """(mid, rest): the tail's bytes between the frame number and the wall time's 8
        bytes (ending with its float64 marker), and after them, for `slow`; None when `slow`
        is what the last call packed (the tail's stored bytes stand)."""
        if slow == self._slow:
            return None
        self._pack_slow(slow)
        return self._mid, self._rest

    def _tail(self, frame: int, wall_time_s: float, slow: tuple) -> bytes:
        if slow != self._slow:
            self._pack_slow(slow)
        return b"".join((self._k_frame, self._pk.pack(frame), self._mid,
                         _WALL.pack(wall_time_s), self._rest))

    def _pack_slow(self, slow: tuple) -> None:
        """The tail's bytes around the frame number and the wall time: epoch and guidance mode
        (then wall_time_s's key and marker), and speed, every, run state, last command."""
        pk = self._pk
        epoch, guidance_mode, *rest = slow
        self._mid = (pk.pack("epoch") + pk.pack(epoch) + pk.pack("guidance_mode")
                     + pk.pack(guidance_mode) + pk.pack("wall_time_s") + b"\xcb")
        self._rest = b"".join(pk.pack(k) + pk.pack(v) for k, v in zip(TAIL_KEYS[4:], rest))
        # a copy of a dict (last_command), so a change made in place is still seen as one
        self._slow = tuple(dict(v) if isinstance(v, dict) else v for v in slow)
