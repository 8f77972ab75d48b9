"""The square wave's switching times are honoured to the nearest physics step (the heater current is a step's ctrl),
wherever they fall in a drive interval."""

from __future__ import annotations

import numpy as np
import pytest

from inchworm_mj.core.config import load_params
from inchworm_mj.core.drive import SquareWave
from inchworm_mj.core.sim import simulate


def test_next_edge_walks_the_square_wave() -> None:
    wave = SquareWave(current_a=4.0, duty=0.25, period_s=2.0)
    assert [wave.next_edge(t) for t in (-1.0, 0.0, 0.3, 0.5, 1.9, 2.0, 2.6)] == [0.0, 0.5, 0.5, 2.0, 2.0, 2.5, 4.0]
    assert SquareWave(current_a=4.0, duty=1.0, period_s=2.0).next_edge(0.5) == 2.0


@pytest.mark.parametrize("period_s, duty", [(1.0, 0.25), (2.0, 0.013), (1.0, 0.999), (240.0, 0.25)])
def test_the_heater_is_on_for_the_duty_asked_for(period_s, duty) -> None:
    """On-times of 26 ms to 999 ms against the 50 ms drive interval: the heater's on-time is the duty's to the
    nearest 2 ms step at each switch (within one step a period: 0.999 s is 499.5 steps)."""
    p = load_params(overrides={"run": {"cycles": 2, "period_s": period_s, "duty": duty, "settle_s": 0.0,
                                       "record_hz": 1.0}})
    r = simulate(p)
    assert r.summary()["heater_on_frac"] == pytest.approx(duty, abs=p.contact.timestep_s / period_s + 1e-12)


def test_an_on_time_inside_an_sma_interval_heats_as_with_intervals_on_its_edges() -> None:
    """13 ms pulses of 10 A every second, phase change off (the wire's temperature then follows the heat balance
    alone): the 50 ms drive interval, split at the edges, against a 1 ms one, whose intervals end on them. Without
    the split each pulse would last a whole 50 ms interval: 3.8 x the heat."""
    def peak_rise_k(sma_step_s: float) -> float:
        p = load_params(overrides={"run": {"cycles": 10, "period_s": 1.0, "duty": 0.013, "settle_s": 0.0,
                                           "current_a": 10.0},
                                   "thermal": {"phase_change": False}, "contact": {"sma_step_s": sma_step_s}})
        r = simulate(p)
        return float(np.max(r.trajectory.array("sma_temp_k"))) - p.thermal.ambient_k

    split, aligned = peak_rise_k(0.05), peak_rise_k(0.001)
    assert aligned > 0.5  # the pulses heat the wire measurably (K)
    assert split == pytest.approx(aligned, rel=0.02)
