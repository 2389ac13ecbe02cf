"""Sim-time ticks shared by the panels: which display / prediction period a time falls in."""
from __future__ import annotations

import math


def tick_index(t_s: float, every_s: float) -> int:
    """Which interval of `every_s` seconds sim time t_s falls in (robust to float noise)."""
    return int(math.floor(t_s / every_s + 1e-9))
