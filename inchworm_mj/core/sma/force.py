"""Spring force laws (N, m, Pa): the one-way spring law tension = k(xi) (L - L_A - xi delta_L) (:class:`SpringLaw`)
and the paper's constitutive polynomial (eq. 7; its Table 2 presets are ``inchworm_mj.core.params.PAPER_PRESETS``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SpringLaw:
    """The one-way spring law of one spring: the phases' rates (N/m), its hot close-wound length L_A (m) and its
    martensitic set delta_L (m)."""

    rate_martensite_n_m: float
    rate_austenite_n_m: float
    austenite_length_m: float
    martensite_set_m: float

    def line(self, xi: float) -> tuple[float, float]:
        """(rate k N/m, unstretched length m) at phase xi: tension = k (length - unstretched).

        The rate mixes the phases' rates by xi (Voigt mixture of the shear moduli, k = G d^4 / 8 D^3 n);
        the unstretched length is L_A plus the martensitic set xi delta_L, recovered on heating.
        Connectors cannot push: the tension is clamped at 0 by the caller.
        """
        return (xi * self.rate_martensite_n_m + (1.0 - xi) * self.rate_austenite_n_m,
                self.austenite_length_m + xi * self.martensite_set_m)

    def tension_line(self, length_m: float, xi: float) -> tuple[float, float]:
        """(tension N, d tension / d length N/m) at this length and phase, before clamping (affine in length)."""
        rate, free = self.line(xi)
        return rate * (length_m - free), rate


def equivalent_stress(force_n: float, shear_stress_per_force_pa_n: float) -> float:
    """Von Mises equivalent tensile stress (Pa) of the Wahl-corrected wire shear stress."""
    return math.sqrt(3.0) * shear_stress_per_force_pa_n * force_n


# -- the paper's constitutive polynomial (eq. 7) ------------------------------------------------
# Table 2's coefficients are the data ``inchworm_mj.core.params.PAPER_PRESETS``.
PAPER_TERMS = ("A1", "A2", "A3", "B1", "B2", "B3")


def paper_stress(strain_pct, temp_c, coeffs):
    """Eq. 7: sigma = A1 e + B1 T + A2 e^2 + B2 T e + A3 e^3 + B3 T e^2 (works on floats and arrays)."""
    a1, a2, a3, b1, b2, b3 = coeffs
    e = strain_pct
    return e * (a1 + e * (a2 + e * a3)) + temp_c * (b1 + e * (b2 + e * b3))


def paper_stress_slope(strain_pct: float, temp_c: float, coeffs) -> float:
    """d sigma / d strain_pct of eq. 7 (stress per percent)."""
    a1, a2, a3, b1, b2, b3 = coeffs
    e = strain_pct
    return a1 + e * (2.0 * a2 + 3.0 * a3 * e) + temp_c * (b2 + 2.0 * b3 * e)


def paper_strain(stress: float, temp_c: float, coeffs, guess_pct: float) -> float:
    """The real root of eq. 7 in strain (percent) nearest ``guess_pct``; NaN if there is none."""
    a1, a2, a3, b1, b2, b3 = coeffs
    roots = np.roots([a3, a2 + b3 * temp_c, a1 + b2 * temp_c, b1 * temp_c - stress])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    return float(real[np.argmin(np.abs(real - guess_pct))]) if real.size else math.nan
