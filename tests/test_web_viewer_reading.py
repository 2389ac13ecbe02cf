"""How the browser tests read the page's sim time: readings no page can show are set aside
(tests/web_viewer.split_misreads), the rest kept in order."""
from __future__ import annotations

from tests import web_viewer


def _clock(samples):
    clock = object.__new__(web_viewer.SimClock)      # its samples only, no server polled
    clock.samples = samples
    return clock


def test_a_reading_back_in_time_or_ahead_of_the_server_is_a_misread():
    clock = _clock([(float(w), 5.0 * w) for w in range(0, 500)])     # 5x: sim t = 5 wall s
    shown = [(w - 0.1, float(w), 5.0 * w - 6.0) for w in range(200, 220)]   # ~1.2 s behind
    shown[5] = (shown[5][0], shown[5][1], shown[5][2] - 1000.0)      # a thousands digit low
    shown[12] = (shown[12][0], shown[12][1], shown[12][2] + 1000.0)  # ... and one high
    kept, misread = web_viewer.split_misreads(shown, clock, 5.0)
    assert misread == [shown[5], shown[12]]
    assert kept == [x for i, x in enumerate(shown) if i not in (5, 12)]
    # a readout that stays on one value (the page not redrawn) is a lag, not a misread
    still = [(w - 0.1, float(w), 990.0) for w in range(200, 210)]
    assert web_viewer.split_misreads(still, clock, 5.0) == (still, [])
