"""PID law for crawl displacement with the heater current as actuator (pure functions, SI).

The controller is sampled (period ``dt_s``): error e = r - y in m, output a current in A,
clamped to [0, u_max]. Three pieces, each a function of numbers:

- :func:`pid_update`: parallel PID, derivative on the measurement (no kick when the reference
  steps) low-passed at N / Td, anti-windup by conditional integration (the integral holds
  while the output is saturated in the direction the error pushes it);
- :func:`time_proportioned`: the on/off actuator (MOSFET relay switching the full current):
  on for the fraction u / u_max of each window, so the mean current is u;
- :func:`stroke_guard`: the gait rule a displacement PID lacks. The crawl only ratchets
  forward, and a heated spring gives one stroke; to go further it must cool and re-extend.
  Once the heating stroke is spent (martensite fraction low) while short of the target, or
  the SMA is over its temperature limit, the heater stays off until the spring has re-extended.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple


@dataclass(frozen=True)
class PidGains:
    """Parallel-form gains: A per m of error, A per (m s) of its integral, A s per m of its rate."""

    kp_a_m: float
    ki_a_ms: float
    kd_a_s_m: float


class PidState(NamedTuple):
    """Integral of the error (m s), last measurement (m; None before the first sample),
    filtered measurement rate (m/s)."""

    integral_m_s: float = 0.0
    last_y_m: float | None = None
    rate_m_s: float = 0.0


def pid_update(gains: PidGains, state: PidState, reference_m: float, measured_m: float, dt_s: float,
               u_max_a: float, derivative_filter: float) -> tuple[float, PidState]:
    """One controller sample: the current (A) in [0, u_max_a] and the next state.

    u = Kp e + Ki int(e) - Kd dy/dt; dy/dt passes a first-order low-pass of time constant
    Td / N (Td = Kd / Kp, N = ``derivative_filter``), discretised by backward Euler.
    """
    error = reference_m - measured_m
    rate = state.rate_m_s
    if state.last_y_m is not None and gains.kd_a_s_m > 0:
        tf = gains.kd_a_s_m / gains.kp_a_m / derivative_filter if gains.kp_a_m > 0 else 0.0
        rate = (tf * state.rate_m_s + (measured_m - state.last_y_m)) / (tf + dt_s)
    integral = state.integral_m_s + error * dt_s
    u = gains.kp_a_m * error + gains.ki_a_ms * integral - gains.kd_a_s_m * rate
    if (u > u_max_a and error > 0) or (u < 0.0 and error < 0):
        integral = state.integral_m_s  # conditional integration: do not wind up
        u = gains.kp_a_m * error + gains.ki_a_ms * integral - gains.kd_a_s_m * rate
    return min(max(u, 0.0), u_max_a), PidState(integral, measured_m, rate)


def time_proportioned(u_a: float, u_max_a: float, t_s: float, window_s: float) -> float:
    """On/off current (A): ``u_max_a`` during the first u / u_max of each window, else 0."""
    if u_max_a <= 0.0:
        return 0.0
    phase = (t_s % window_s) / window_s
    return u_max_a if phase < u_a / u_max_a else 0.0


def stroke_guard(cooling: bool, error_m: float, martensite_frac: float, temp_k: float, max_temp_k: float,
                 spent_frac: float, reextended_frac: float) -> bool:
    """Whether the heater must stay off for the next sample (``cooling`` is the last answer).

    Starts cooling when the heating stroke is spent (xi <= ``spent_frac``) short of the target
    (error > 0), or at ``max_temp_k``; keeps cooling until xi >= ``reextended_frac``.
    """
    if cooling:
        return martensite_frac < reextended_frac
    return (martensite_frac <= spent_frac and error_m > 0.0) or temp_k >= max_temp_k
