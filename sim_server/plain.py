"""msgpack-safe copies: what a session record or a snapshot carries must be dicts, lists and
scalars only, so it reads back exactly as written (floats are IEEE doubles either way)."""
from __future__ import annotations


def plain(obj):
    """A copy of `obj` with tuples as lists and dict keys as strings."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    return obj
