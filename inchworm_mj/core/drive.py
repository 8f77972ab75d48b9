"""Heater current as a function of time and of what the drive can sense (A, s, K).

At every drive interval (`contact.sma_step_s`) the simulation asks its drive for the current, passing the true SMA
temperature and martensite fraction. Open-loop drives ignore them; closed-loop drives pass them
through their sensor model (:mod:`inchworm_mj.core.sensor`) and act only on the sensed values.
:func:`make_drive` builds the drive of a run from ``params.drive``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from inchworm_mj.core.thermostat import Phase, ThermostatSettings, ThermostatState, pi_update, thermostat_update
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.params import Params
from inchworm_mj.core.sensor import SensorSpec
from inchworm_mj.core.sma.spring import geometry
from inchworm_mj.core.sma.thermal import loss_to_air

MIN_COOL_S = 5.0  # off-times shorter than this are the thermostat's PI hold, not the gap between cycles


class Drive(Protocol):
    """Anything that gives the heater current at a drive time, given the true SMA state."""

    def current(self, t_s: float, temp_k: float = math.nan, martensite_frac: float = math.nan) -> float: ...


@dataclass(frozen=True)
class SquareWave:
    """The STM32's square wave: ``current_a`` for the first ``duty`` of each ``period_s``, then off."""

    current_a: float
    duty: float
    period_s: float

    @property
    def on_time_s(self) -> float:
        return self.duty * self.period_s

    def current(self, t_s: float, temp_k: float = math.nan, martensite_frac: float = math.nan) -> float:
        if t_s < 0.0:
            return 0.0
        phase = t_s - math.floor(t_s / self.period_s) * self.period_s
        return self.current_a if phase < self.on_time_s else 0.0

    def next_edge(self, t_s: float) -> float:
        """The first switching time (s) after ``t_s``: the simulation splits a drive interval there."""
        if t_s < 0.0:
            return 0.0
        start = math.floor(t_s / self.period_s) * self.period_s
        on_end = start + self.on_time_s
        return on_end if t_s < on_end and self.duty < 1.0 else start + self.period_s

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


class Thermostat:
    """The thermostat drive (:mod:`inchworm_mj.core.thermostat`) on a sensor; one object per run."""

    def __init__(self, settings: ThermostatSettings, sensor: SensorSpec) -> None:
        self.settings = settings
        self.sensor = sensor.build()
        self.state = ThermostatState()
        self.cycle_starts_s = [0.0]
        self._current = settings.max_current_a
        self._last_sample_s: float | None = None

    def current(self, t_s: float, temp_k: float = math.nan, martensite_frac: float = math.nan) -> float:
        self.sensor.update(t_s, temp_k, martensite_frac)
        if self.sensor.fresh:
            reading = self.sensor.reading()
            dt = 0.0 if self._last_sample_s is None else t_s - self._last_sample_s
            self._last_sample_s = t_s
            self._current, state = thermostat_update(self.settings, self.state, t_s, dt, reading.temp_k,
                                                     reading.martensite_frac)
            if state.cycles != self.state.cycles:
                self.cycle_starts_s.append(t_s)
            self.state = state
        return self._current

    @property
    def phase(self) -> Phase:
        return self.state.phase


class SetpointTracker:
    """PI on the sensed temperature toward a setpoint (K; None: heater off) set between simulation
    calls: the inner loop of cascaded displacement control and of the dm_env temperature action."""

    def __init__(self, max_current_a: float, kp_a_k: float, ki_a_ks: float, sensor: SensorSpec,
                 setpoint_k: float | None) -> None:
        self.max_current_a, self.kp, self.ki = max_current_a, kp_a_k, ki_a_ks
        self.sensor = sensor.build()
        self.setpoint_k = setpoint_k
        self._integral = 0.0
        self._current = 0.0
        self._last_sample_s: float | None = None

    @property
    def sensed_k(self) -> float:
        return self.sensor.reading().temp_k

    def current(self, t_s: float, temp_k: float = math.nan, martensite_frac: float = math.nan) -> float:
        self.sensor.update(t_s, temp_k, martensite_frac)
        if self.sensor.fresh:
            dt = 0.0 if self._last_sample_s is None else t_s - self._last_sample_s
            self._last_sample_s = t_s
            if self.setpoint_k is None:
                self._current, self._integral = 0.0, 0.0
            else:
                self._current, self._integral = pi_update(self.kp, self.ki, self._integral,
                                                          self.setpoint_k - self.sensed_k, dt, self.max_current_a)
        return self._current


def sensor_spec(params: Params) -> SensorSpec:
    """The sensor of ``params.drive`` (resistances from the spring geometry, reference at ambient)."""
    d, s = params.drive, params.spring
    g = geometry(s)
    return SensorSpec(d.sensor, d.sensor_sample_s, d.sensor_tau_s, d.sensor_noise_kelvin, d.sensor_resolution_kelvin,
                      g.resistance_martensite_ohm, g.resistance_austenite_ohm, d.resistance_tcr_per_kelvin,
                      params.thermal.ambient_k, 0.5 * (s.martensite_start_k + s.martensite_finish_k),
                      d.resistance_noise_ohm, d.resistance_resolution_ohm, d.noise_seed)


def holding_current_a(params: Params, temp_k: float) -> float:
    """Current (A) that keeps the austenitic wire at ``temp_k`` in still air (Joule heat = loss)."""
    g, th = geometry(params.spring), params.thermal
    loss = loss_to_air(temp_k, th.ambient_k, th.convection_w_m2k * g.surface_m2, g.surface_m2, th.emissivity)
    return math.sqrt(max(loss, 0.0) / g.resistance_austenite_ohm)


def setpoints_k(params: Params) -> tuple[float, float]:
    """(hot, cold) setpoints (K): stress-shifted A_f and M_f plus the configured offsets."""
    d, s = params.drive, params.spring
    hot = s.austenite_finish_k + d.stress_pa / s.stress_coeff_austenite_pa_k + d.hot_above_af_kelvin
    cold = s.martensite_finish_k + d.stress_pa / s.stress_coeff_martensite_pa_k + d.cold_above_mf_kelvin
    return hot, cold


def thermostat_settings(params: Params) -> ThermostatSettings:
    """The thermostat of ``params.drive``, limited to ``run.current_a``; ConfigError when the setpoints
    are not ordered or the hot one reaches ``spring.max_temp_c``."""
    d = params.drive
    hot, cold = setpoints_k(params)
    if not cold < hot:
        raise ConfigError(f"drive.cold_above_mf_kelvin: the cold setpoint {cold - 273.15:.1f} C is not below the "
                          f"hot one {hot - 273.15:.1f} C; allowed: a smaller value")
    if hot >= params.spring.max_temp_k:
        raise ConfigError(f"drive.hot_above_af_kelvin: the hot setpoint {hot - 273.15:.1f} C reaches "
                          f"spring.max_temp_c; allowed: a setpoint below {params.spring.max_temp_k - 273.15:g} C")
    return ThermostatSettings(hot, cold, d.hold_s, params.run.current_a, d.kp_a_per_kelvin, d.ki_a_per_kelvin_s,
                              d.reextended_frac, holding_current_a(params, hot))


def make_drive(params: Params) -> Drive:
    """A fresh drive for one run: the square wave of ``params.run`` or the thermostat of ``params.drive``."""
    run = params.run
    if params.drive.mode == "square":
        return SquareWave(run.current_a, run.duty, run.period_s)
    return Thermostat(thermostat_settings(params), sensor_spec(params))


def settled_cycle_s(t_s: np.ndarray, current_a: np.ndarray) -> float | None:
    """The cycle period (s) a drive has settled to: the spacing of the last two heating starts in a
    record, a heating start being the current coming on after at least ``MIN_COOL_S`` off (or
    for the first time). None with fewer than two."""
    t, on = np.asarray(t_s, float), np.asarray(current_a, float) > 0.0
    starts: list[float] = []
    off_since = -math.inf  # the record starts after a rest
    for k in range(len(t)):
        if on[k]:
            if off_since is not None and t[k] - off_since >= MIN_COOL_S:
                starts.append(float(t[k]))
            off_since = None
        elif off_since is None:
            off_since = float(t[k])
    return starts[-1] - starts[-2] if len(starts) >= 2 else None
