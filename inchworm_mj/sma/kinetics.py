"""Tanaka phase kinetics (paper eqs. 8-15) in incremental form.

Martensite fraction ``xi`` follows the exponential laws of the paper along the stress-shifted
temperature ``T - sigma / C``. Written as d(ln xi) = -a_A dT_eff on heating through
[A_s, A_f] and d(ln(1 - xi)) = a_M dT_eff on cooling through [M_f, M_s], the kinetics restart
from whatever fraction was reached when the temperature reverses, which is the same as storing
the fraction at each reversal; xi never jumps, stays in [0, 1], and does not change outside the
bands. A full heating pass takes xi from 1 to 0.01 and a full cooling pass from 0 to 0.99 (eq. 15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

LN_001 = math.log(0.01)


@dataclass(frozen=True)
class TransformationTemps:
    """Stress-free transformation temperatures (K) and stress influence coefficients (Pa/K)."""

    austenite_start_k: float
    austenite_finish_k: float
    martensite_start_k: float
    martensite_finish_k: float
    stress_coeff_austenite_pa_k: float
    stress_coeff_martensite_pa_k: float

    @property
    def a_austenite(self) -> float:
        """a_A = ln(0.01) / (A_s - A_f)  (1/K, positive)."""
        return LN_001 / (self.austenite_start_k - self.austenite_finish_k)

    @property
    def a_martensite(self) -> float:
        """a_M = ln(0.01) / (M_s - M_f)  (1/K, negative)."""
        return LN_001 / (self.martensite_start_k - self.martensite_finish_k)


def _overlap(lo: float, hi: float, band_lo: float, band_hi: float) -> float:
    return max(0.0, min(hi, band_hi) - max(lo, band_lo))


def advance(xi: float, temp_from_k: float, temp_to_k: float, stress_from_pa: float, stress_to_pa: float,
            tt: TransformationTemps) -> float:
    """Martensite fraction after the temperature and stress move linearly between two states."""
    heat_from = temp_from_k - stress_from_pa / tt.stress_coeff_austenite_pa_k
    heat_to = temp_to_k - stress_to_pa / tt.stress_coeff_austenite_pa_k
    if heat_to > heat_from:
        span = _overlap(heat_from, heat_to, tt.austenite_start_k, tt.austenite_finish_k)
        if span > 0.0:
            xi = xi * math.exp(-tt.a_austenite * span)
    cool_from = temp_from_k - stress_from_pa / tt.stress_coeff_martensite_pa_k
    cool_to = temp_to_k - stress_to_pa / tt.stress_coeff_martensite_pa_k
    if cool_to < cool_from:
        span = _overlap(cool_to, cool_from, tt.martensite_finish_k, tt.martensite_start_k)
        if span > 0.0:
            xi = 1.0 - (1.0 - xi) * math.exp(tt.a_martensite * span)
    return xi


def slope(xi: float, temp_k: float, stress_pa: float, heating: bool, tt: TransformationTemps) -> float:
    """d xi / d T_eff (1/K) on the active branch at this state; 0 outside the band."""
    if heating:
        t_eff = temp_k - stress_pa / tt.stress_coeff_austenite_pa_k
        if tt.austenite_start_k <= t_eff < tt.austenite_finish_k:
            return -tt.a_austenite * xi
        return 0.0
    t_eff = temp_k - stress_pa / tt.stress_coeff_martensite_pa_k
    if tt.martensite_finish_k < t_eff <= tt.martensite_start_k:
        return tt.a_martensite * (1.0 - xi)
    return 0.0
