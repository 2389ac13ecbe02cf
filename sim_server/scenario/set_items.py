"""`--set KEY=VALUE` on a plain scenario document, for the documents the re-entry loader does
not own: a boost scenario and a session header's recorded scenario. The value is read as a
TOML value (`"2.3 rad/s"`, `true`, `0.3`) or, failing that, as the raw string. Which keys exist
is for the document's own validator to say (boost: sim_server.boost.scenario.from_dict)."""
from __future__ import annotations

import copy
import tomllib


def apply_set_items(doc: dict, items) -> dict:
    """A copy of `doc` with every `dotted.key=value` item set; ValueError on a malformed item."""
    doc = copy.deepcopy(doc)
    for item in items or ():
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE")
        k, v = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {v}")["v"]
        except tomllib.TOMLDecodeError:
            value = v
        node = doc
        parts = k.strip().split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"--set {k}: {p} is not a table")
        node[parts[-1]] = value
    return doc
