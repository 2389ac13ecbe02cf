"""The state frame's bytes from an observe vector, with no dict per frame.

A state frame is a msgpack map: a head that never changes during a session (type, v, sim_id,
scenario), the observed quantities in their declared order (sim_server.outputs.OBSERVED_FIELDS,
every value a float64: msgpack's 0xcb and 8 big-endian bytes, lists as fixed arrays of them),
then the few fields that are not numbers of the state (frame, epoch, guidance mode, wall time,
speed, every, run state, last command). The head and every key are packed once; per frame the
floats go into one precompiled struct with the keys and the tail is packed. The bytes are
exactly what msgpack gives for the same dict in the same order (tests/test_observe_kernel.py),
so every reader decodes the same map as before.
"""
from __future__ import annotations

import struct

import msgpack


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
        self._head = b"".join(pk.pack(k) + pk.pack(v) for k, v in head.items())
        # each float's fixed prefix: its key (and a list's header) before the first of a
        # field, then msgpack's float64 marker; one struct packs prefixes and floats at once
        prefixes = []
        for name, width in fields:
            lead = pk.pack(name) + (pk.pack([0.0] * width)[:-9 * width] if width != 1 else b"")
            prefixes += [lead + b"\xcb"] + [b"\xcb"] * (width - 1)
        self._struct = struct.Struct(">" + "".join(f"{len(p)}sd" for p in prefixes))
        self._args = [b""] * (2 * len(prefixes))
        self._args[0::2] = prefixes
        self._n_items = len(head) + len(fields)
        self.n_values = len(prefixes)
        self._prefixes = prefixes

    def float_layout(self) -> tuple:
        """(template, offsets): the head and the observed fields as bytes with every float's
        8 bytes zero, and where each float's bytes start; a compiled served frame
        (sim_server/kernel/served_frame.py) writes the floats into a copy of the template,
        `pack_section` adds the map header and the tail."""
        parts, offsets, at = [self._head], [], len(self._head)
        for p in self._prefixes:
            at += len(p)
            offsets.append(at)
            parts += [p, bytes(8)]
            at += 8
        return b"".join(parts), offsets

    def pack(self, values, tail: dict) -> bytes:
        """The frame: values (n_values floats, in the fields' order) and the tail's items."""
        args = self._args
        args[1::2] = values
        header, rest = self._framing(tail)
        return header + self._head + self._struct.pack(*args) + rest

    def pack_section(self, section: bytes, tail: dict) -> bytes:
        """The frame from `section`, the template of `float_layout` with the floats written
        in: the same bytes as `pack` of the same values."""
        header, rest = self._framing(tail)
        return header + section + rest

    def _framing(self, tail: dict) -> tuple:
        """The whole map's header and the tail's items without their own map header."""
        tail_bytes = self._pk.pack(tail)
        n = len(tail)
        skip = 1 if n < 16 else 3 if n < 1 << 16 else 5
        return _map_header(self._n_items + n), tail_bytes[skip:]
