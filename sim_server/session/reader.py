"""Read a session file: every complete record, a torn last record detected and ignored."""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import msgpack

from sim_server.session.format import READABLE_VERSIONS, SessionError


@dataclass
class Session:
    path: str
    header: dict
    records: list = field(default_factory=list)      # every record after the header
    trailer: dict | None = None
    torn_bytes: int = 0                               # bytes of an incomplete last record

    def of_type(self, kind: str) -> list:
        return [r for r in self.records if r.get("type") == kind]


def read_session(path: str) -> Session:
    try:
        size = os.path.getsize(path)
        fh = open(path, "rb")
    except OSError as e:
        raise SessionError(f"{path}: cannot read: {e.strerror}") from None
    recs, good_end = [], 0
    with fh:
        u = msgpack.Unpacker(fh, raw=False, max_buffer_size=64 << 20, strict_map_key=False)
        try:
            for r in u:
                recs.append(r)
                good_end = u.tell()
        except (ValueError, msgpack.UnpackException):
            pass                                    # garbage after a good prefix: keep the prefix
    if not recs:
        raise SessionError(f"{path}: not a udoftt session file (no complete record)")
    head = recs[0]
    if not isinstance(head, dict) or head.get("type") != "header":
        raise SessionError(f"{path}: not a udoftt session file (first record is not a header)")
    ver = head.get("format_version")
    if ver not in READABLE_VERSIONS:
        raise SessionError(f"{path}: session format version {ver!r}; this build reads "
                           f"version{'s' if len(READABLE_VERSIONS) > 1 else ''} "
                           f"{', '.join(map(str, READABLE_VERSIONS))}")
    body = [r for r in recs[1:] if isinstance(r, dict)]
    trailer = body[-1] if body and body[-1].get("type") == "trailer" else None
    return Session(path, head, body, trailer, size - good_end)
