"""The paper's PID tuning procedure, automated (pure functions, no MuJoCo).

1. :func:`find_critical_gain`: close the loop with a P controller (I = D = 0) and raise Kp
   (doubling) until the oscillation no longer decays; then bisect (geometrically) between the
   last decaying and the first non-decaying gain. The critical gain Ku is where the swings
   neither grow nor decay; the critical period Pu is the mean spacing of the peaks there.
   "Decays" is measured by :func:`swing_ratio`, the mean ratio of successive half-swings.
2. :func:`pid_from_critical`: Kp = 60 % of Ku (the paper), and the Ziegler-Nichols classic
   times Ti = Pu / 2, Td = Pu / 8 (which go with exactly that Kp = 0.6 Ku).

The loop it is run on is any ``response(kp) -> (t, y)``. The crawl itself only ratchets
forward, so a P loop around it cannot oscillate about a target (docs/control.md); the robot
is tuned on the first-order-plus-dead-time model (:class:`Fopdt`) fitted to its open-loop
step response by :func:`fit_fopdt`, as the paper tuned on its Simulink model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from inchworm_mj.control.metrics import first_reach
from inchworm_mj.control.pid import PidGains

LoopResponse = Callable[[float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Fopdt:
    """First order plus dead time, K exp(-theta s) / (tau s + 1): gain (output per input unit), s, s."""

    gain: float
    time_constant_s: float
    dead_time_s: float


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time y reaches ``level`` (linear interpolation between samples); ValueError if it never does."""
    reached = first_reach(t, y, level)
    if reached is None:
        raise ValueError(f"the response never reaches {level:.4g}")
    return reached


def fit_fopdt(t_s: np.ndarray, y: np.ndarray, u_step: float) -> Fopdt:
    """Two-point fit (C. L. Smith 1972) to an open-loop step of size ``u_step`` applied at t = 0 from rest.

    K = y_final / u_step; with t28, t63 the times the response reaches 28.3 % and 63.2 % of its
    final value, tau = 1.5 (t63 - t28) and theta = t63 - tau.
    """
    t, y = np.asarray(t_s, float), np.asarray(y, float) - float(y[0])
    final = float(y[-1])
    if not final > 0 or not u_step > 0:
        raise ValueError("the step response must end above its start for a positive step")
    t28, t63 = _crossing(t, y, 0.283 * final), _crossing(t, y, 0.632 * final)
    tau = 1.5 * (t63 - t28)
    return Fopdt(gain=final / u_step, time_constant_s=tau, dead_time_s=max(t63 - tau - float(t[0]), 0.0))


def p_loop_response(plant: Fopdt, kp: float, samples_per_dead_time: int = 200, periods: float = 12.0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Unit reference step into a P loop around ``plant`` (no saturation): times (s) and output.

    Sampled loop u[k] = kp (1 - y[k]) held over each step, plant discretised exactly (zero-order
    hold): y[k+1] = a y[k] + b u[k - d]. Holding u adds half a step of lag, so the step is
    dt = theta / (d + 1/2) and the loop's total delay is theta, as in continuous time. The run
    covers ``periods`` x 4 theta, more than that many critical periods (2 theta < Pu < 4 theta).
    """
    theta, tau = plant.dead_time_s, plant.time_constant_s
    if not theta > 0:
        raise ValueError("a first-order plant without dead time has no critical gain")
    delay = samples_per_dead_time
    dt = theta / (delay + 0.5)
    n = int(math.ceil(periods * 4 * theta / dt))
    a = math.exp(-dt / tau) if tau > 0 else 0.0
    b = plant.gain * (1.0 - a)
    y = [0.0] * (n + 1)
    u = [0.0] * (n + 1)
    for k in range(n):
        u[k] = kp * (1.0 - y[k])
        y[k + 1] = a * y[k] + (b * u[k - delay] if k >= delay else 0.0)
    return np.arange(n + 1) * dt, np.array(y)


def _extrema(y: np.ndarray) -> np.ndarray:
    """Indices of the strict local maxima and minima (plateaus count once)."""
    dy = np.diff(y)
    nonzero = np.flatnonzero(dy)
    signs = np.sign(dy[nonzero])
    turns = np.flatnonzero(signs[1:] != signs[:-1])
    return nonzero[turns] + 1


def swing_ratio(y: np.ndarray) -> float:
    """Geometric mean ratio of successive half-swings (peak to trough) after the first one.

    Above 1 the oscillation grows, below 1 it decays; 0 when there are fewer than three swings.
    """
    ext = _extrema(np.asarray(y, float))
    swings = np.abs(np.diff(y[ext]))
    swings = swings[1:]  # the first half-swing is the transient of the step itself
    swings = swings[swings > 0]
    if len(swings) < 2:
        return 0.0
    return float(np.exp(np.mean(np.diff(np.log(swings)))))


def oscillation_period(t: np.ndarray, y: np.ndarray) -> float:
    """Mean spacing (s) of the local maxima, the first one excluded."""
    ext = _extrema(np.asarray(y, float))
    peaks = [k for k in ext if 0 < k < len(y) - 1 and y[k] >= y[k - 1] and y[k] >= y[k + 1]]
    if len(peaks) < 3:
        raise ValueError("fewer than three peaks: no oscillation to time")
    return float(np.mean(np.diff(np.asarray(t)[peaks[1:]])))


@dataclass(frozen=True)
class CriticalPoint:
    """Ultimate (critical) gain and period of a loop, and how many loop runs found them."""

    gain: float
    period_s: float
    evaluations: int


def find_critical_gain(response: LoopResponse, kp_start: float, rel_tol: float = 1e-3,
                       max_evaluations: int = 200) -> CriticalPoint:
    """Raise Kp from ``kp_start`` (x2 per try) until the P loop stops decaying, then bisect to ``rel_tol``."""
    evaluations = 0

    def sustained(kp: float) -> bool:
        nonlocal evaluations
        evaluations += 1
        return swing_ratio(response(kp)[1]) >= 1.0

    lo, hi = 0.0, kp_start
    while not sustained(hi):
        if evaluations >= max_evaluations:
            raise ValueError(f"no sustained oscillation up to Kp = {hi:.4g}")
        lo, hi = hi, 2.0 * hi
    if lo == 0.0:  # kp_start already oscillates: halve down to a decaying gain
        lo = hi / 2.0
        while sustained(lo):
            if evaluations >= max_evaluations:
                raise ValueError(f"the loop oscillates down to Kp = {lo:.4g}")
            hi, lo = lo, lo / 2.0
    while hi / lo - 1.0 > rel_tol:
        if evaluations >= max_evaluations:
            break
        mid = math.sqrt(lo * hi)
        if sustained(mid):
            hi = mid
        else:
            lo = mid
    t, y = response(hi)
    return CriticalPoint(gain=math.sqrt(lo * hi), period_s=oscillation_period(t, y), evaluations=evaluations + 1)


def pid_from_critical(critical: CriticalPoint, gain_fraction: float, integral_time_ratio: float,
                      derivative_time_ratio: float) -> PidGains:
    """Kp = fraction x Ku, Ti = ratio x Pu, Td = ratio x Pu, as parallel gains Ki = Kp / Ti, Kd = Kp Td."""
    kp = gain_fraction * critical.gain
    ti = integral_time_ratio * critical.period_s
    td = derivative_time_ratio * critical.period_s
    return PidGains(kp_a_m=kp, ki_a_ms=kp / ti, kd_a_s_m=kp * td)
