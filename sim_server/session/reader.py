"""Read a session file: every complete record, a torn last record detected and ignored."""
from __future__ import annotations

import mmap
import os
from dataclasses import dataclass, field

import msgpack

from sim_server.session.format import READABLE_VERSIONS, SessionError, check_record


@dataclass
class Session:
    path: str
    header: dict
    records: list = field(default_factory=list)      # every record after the header
    trailer: dict | None = None
    torn_bytes: int = 0                               # bytes of an incomplete last record

    def of_type(self, kind: str) -> list:
        return [r for r in self.records if r.get("type") == kind]


# every record a writer packs starts with its "type" key: a state record's first bytes after
# the map header are these, so a reader that needs no states skips them undecoded
_STATE_PREFIX = msgpack.packb("type") + msgpack.packb("state")


def _is_state(buf, p: int) -> bool:
    b = buf[p]
    q = p + 1 if 0x80 <= b <= 0x8F else p + 3 if b == 0xDE else p + 5 if b == 0xDF else -1
    return q > 0 and buf[q:q + len(_STATE_PREFIX)] == _STATE_PREFIX


def read_session(path: str, states: bool = True) -> Session:
    """Every complete record. `states=False`: without the state records (skipped undecoded,
    the costly bulk of a long session): enough to re-fly or rewind it."""
    try:
        size = os.path.getsize(path)
        fh = open(path, "rb")
    except OSError as e:
        raise SessionError(f"{path}: cannot read: {e.strerror}") from None
    recs, good_end = [], 0
    with fh:
        u = msgpack.Unpacker(fh, raw=False, max_buffer_size=64 << 20, strict_map_key=False)
        buf = None if states or size == 0 else mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            while True:
                if buf is not None and good_end < size and recs and _is_state(buf, good_end):
                    u.skip()
                else:
                    recs.append(u.unpack())
                good_end = u.tell()
        except msgpack.OutOfData:
            pass
        except (ValueError, msgpack.UnpackException):
            pass                                    # garbage after a good prefix: keep the prefix
        finally:
            if buf is not None:
                buf.close()
    if not recs:
        raise SessionError(f"{path}: not a udoftt session file (no complete record)")
    head = recs[0]
    if not isinstance(head, dict) or head.get("type") != "header":
        raise SessionError(f"{path}: not a udoftt session file (first record is not a header)")
    ver = head.get("format_version")
    if isinstance(ver, bool) or not isinstance(ver, int) or ver not in READABLE_VERSIONS:
        raise SessionError(f"{path}: session format version {ver!r}; this build reads "
                           f"version{'s' if len(READABLE_VERSIONS) > 1 else ''} "
                           f"{', '.join(map(str, READABLE_VERSIONS))}")
    for i, r in enumerate(recs):       # typed: a crafted file is refused here, in one line
        check_record(r, i, path)
    body = recs[1:]
    trailer = body[-1] if body and body[-1].get("type") == "trailer" else None
    return Session(path, head, body, trailer, size - good_end)
