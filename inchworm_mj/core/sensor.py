"""What a temperature loop can measure on the spring (SI units; pure, no MuJoCo).

Two sensors, chosen by ``drive.sensor`` in ``models/params.toml``:

- :class:`Thermocouple`: a K-type bead on the wire read by a MAX31855 converter. The bead
  follows the wire with a first-order lag (time constant ``sensor_tau_s``), each conversion
  adds Gaussian noise (``sensor_noise_kelvin`` RMS) and is rounded to the converter's step in
  degrees C (``sensor_resolution_kelvin``); a new value comes every ``sensor_sample_s`` and is held.
- :class:`SelfSensing`: the wire's own resistance R(xi, T) = [xi R_M + (1 - xi) R_A]
  (1 + alpha (T - T_ref)), read as a voltage at the known current (noise and quantisation in
  ohms). It gives two estimates: the temperature on the austenite branch (exact once the stroke
  is done, xi = 0; below it during a stroke, since R_M < R_A) and the martensite fraction at the
  reverse-transformation temperature (M_s + M_f) / 2 (how re-extension is sensed).

Sensors are stateful (lag, sample-and-hold, a seeded noise generator: runs are deterministic);
:meth:`Thermocouple.update` is called each time the drive is asked for the current (every drive interval) with the
true state, :meth:`Thermocouple.reading` returns what
the controller sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from inchworm_mj.core.params import ZERO_C_IN_K


class Reading(NamedTuple):
    """A sensor reading: temperature (K) and, from self-sensing only, the martensite fraction."""

    temp_k: float
    martensite_frac: float | None = None


def lag_step(sensed: float, true: float, dt_s: float, tau_s: float) -> float:
    """First-order lag tau dy/dt = x - y over ``dt_s`` at constant input x (exact)."""
    if tau_s <= 0.0:
        return true
    return true + (sensed - true) * math.exp(-dt_s / tau_s)


def quantise(value: float, step: float) -> float:
    """``value`` rounded to the nearest multiple of ``step`` (no rounding when step is 0)."""
    return value if step <= 0.0 else round(value / step) * step


def wire_resistance(xi: float, temp_k: float, r_martensite_ohm: float, r_austenite_ohm: float,
                    tcr_per_k: float, ref_k: float) -> float:
    """R(xi, T) (ohm): phase mixture in series, each phase's resistance linear in temperature."""
    return (xi * r_martensite_ohm + (1.0 - xi) * r_austenite_ohm) * (1.0 + tcr_per_k * (temp_k - ref_k))


def austenite_temp_k(resistance_ohm: float, r_austenite_ohm: float, tcr_per_k: float, ref_k: float) -> float:
    """Temperature (K) at which all-austenite wire has ``resistance_ohm`` (inverse of R(0, T))."""
    return ref_k + (resistance_ohm / r_austenite_ohm - 1.0) / tcr_per_k


def martensite_frac_at(resistance_ohm: float, temp_k: float, r_martensite_ohm: float, r_austenite_ohm: float,
                       tcr_per_k: float, ref_k: float) -> float:
    """Martensite fraction with resistance ``resistance_ohm`` at ``temp_k`` (inverse of R(xi, T) in xi)."""
    scale = 1.0 + tcr_per_k * (temp_k - ref_k)
    return (r_austenite_ohm - resistance_ohm / scale) / (r_austenite_ohm - r_martensite_ohm)


class _Sampled:
    """Sample-and-hold at a fixed period with seeded Gaussian noise and quantisation."""

    def __init__(self, sample_s: float, noise: float, resolution: float, seed: int) -> None:
        self.sample_s, self.noise, self.resolution = sample_s, noise, resolution
        self._rng = np.random.default_rng(seed)
        self._next_s = 0.0
        self.fresh = False  # a new conversion came with the last update
        self._t_s: float | None = None

    def _due(self, t_s: float) -> tuple[float, bool]:
        """Time since the last update (s) and whether a conversion is due now."""
        dt = 0.0 if self._t_s is None else t_s - self._t_s
        self._t_s = t_s
        due = t_s >= self._next_s - 1e-9
        if due:
            self._next_s = t_s + self.sample_s
        self.fresh = due
        return dt, due

    def _convert(self, value: float) -> float:
        noisy = value + (self.noise * float(self._rng.standard_normal()) if self.noise > 0 else 0.0)
        return quantise(noisy, self.resolution)


class Thermocouple(_Sampled):
    """Bead on the wire: lagged true temperature, converted every ``sample_s`` (K)."""

    def __init__(self, tau_s: float, noise_k: float, resolution_k: float, sample_s: float, seed: int = 0) -> None:
        super().__init__(sample_s, noise_k, resolution_k, seed)
        self.tau_s = tau_s
        self._bead_k: float | None = None
        self._reading = Reading(math.nan)

    def update(self, t_s: float, temp_k: float, martensite_frac: float) -> None:
        dt, due = self._due(t_s)
        self._bead_k = temp_k if self._bead_k is None else lag_step(self._bead_k, temp_k, dt, self.tau_s)
        if due:  # the converter rounds in degrees C
            self._reading = Reading(self._convert(self._bead_k - ZERO_C_IN_K) + ZERO_C_IN_K)

    def reading(self) -> Reading:
        return self._reading


class SelfSensing(_Sampled):
    """The wire's resistance R(xi, T), sampled (ohm), as a temperature and a phase estimate."""

    def __init__(self, r_martensite_ohm: float, r_austenite_ohm: float, tcr_per_k: float, ref_k: float,
                 reverse_k: float, noise_ohm: float, resolution_ohm: float, sample_s: float, seed: int = 0) -> None:
        super().__init__(sample_s, noise_ohm, resolution_ohm, seed)
        self.r_m, self.r_a, self.tcr, self.ref_k, self.reverse_k = (
            r_martensite_ohm, r_austenite_ohm, tcr_per_k, ref_k, reverse_k)
        self._reading = Reading(math.nan, math.nan)

    def update(self, t_s: float, temp_k: float, martensite_frac: float) -> None:
        _, due = self._due(t_s)
        if due:
            r = self._convert(wire_resistance(martensite_frac, temp_k, self.r_m, self.r_a, self.tcr, self.ref_k))
            self._reading = Reading(austenite_temp_k(r, self.r_a, self.tcr, self.ref_k),
                                    martensite_frac_at(r, self.reverse_k, self.r_m, self.r_a, self.tcr, self.ref_k))

    def reading(self) -> Reading:
        return self._reading


@dataclass(frozen=True)
class SensorSpec:
    """Everything a sensor is built from (SI), so a drive can make a fresh one per run."""

    kind: str
    sample_s: float
    tau_s: float
    noise_k: float
    resolution_k: float
    r_martensite_ohm: float
    r_austenite_ohm: float
    tcr_per_k: float
    ref_k: float
    reverse_k: float
    noise_ohm: float
    resolution_ohm: float
    seed: int = 0

    def build(self) -> Thermocouple | SelfSensing:
        if self.kind == "thermocouple":
            return Thermocouple(self.tau_s, self.noise_k, self.resolution_k, self.sample_s, self.seed)
        return SelfSensing(self.r_martensite_ohm, self.r_austenite_ohm, self.tcr_per_k, self.ref_k, self.reverse_k,
                           self.noise_ohm, self.resolution_ohm, self.sample_s, self.seed)
