"""A one-line progress bar on stderr (silent when disabled)."""

from __future__ import annotations

import sys
import time


class Progress:
    """Call with (done, total) in any unit; redraws at most 10 times a second."""

    def __init__(self, label: str, enabled: bool = True, width: int = 30) -> None:
        self.label, self.enabled, self.width = label, enabled, width
        self._start = time.perf_counter()
        self._last = 0.0

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        final = done >= total
        if not final and now - self._last < 0.1:
            return
        self._last = now
        frac = min(1.0, done / total) if total > 0 else 1.0
        bar = "#" * int(frac * self.width)
        elapsed = now - self._start
        eta = elapsed * (1 - frac) / frac if frac > 0 else 0.0
        sys.stderr.write(f"\r{self.label} [{bar:<{self.width}}] {frac * 100:5.1f}%  {elapsed:5.1f}s elapsed, ~{eta:4.0f}s left")
        if final:
            sys.stderr.write("\n")
        sys.stderr.flush()
