"""Heater current as a function of time (A, s)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol


class Drive(Protocol):
    """Anything that gives the heater current at a drive time."""

    def current(self, t_s: float) -> float: ...


@dataclass(frozen=True)
class SquareWave:
    """The STM32's square wave: ``current_a`` for the first ``duty`` of each ``period_s``, then off."""

    current_a: float
    duty: float
    period_s: float

    @property
    def on_time_s(self) -> float:
        return self.duty * self.period_s

    def current(self, t_s: float) -> float:
        if t_s < 0.0:
            return 0.0
        phase = t_s - math.floor(t_s / self.period_s) * self.period_s
        return self.current_a if phase < self.on_time_s else 0.0

    def switch_times(self, t_end_s: float) -> list[tuple[float, float]]:
        """(time, new current) at each on/off edge in [0, t_end_s)."""
        edges = []
        k = 0
        while k * self.period_s < t_end_s:
            start = k * self.period_s
            edges.append((start, self.current_a))
            if self.duty < 1.0 and start + self.on_time_s < t_end_s:
                edges.append((start + self.on_time_s, 0.0))
            k += 1
        return edges


@dataclass(frozen=True)
class Constant:
    """A constant current (A)."""

    current_a: float

    def current(self, t_s: float) -> float:
        return self.current_a if t_s >= 0.0 else 0.0
