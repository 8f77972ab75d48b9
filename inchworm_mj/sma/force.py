"""One-way spring force law: F = k(xi) (delta - xi delta_L), tension only (N, m, Pa)."""

from __future__ import annotations

import math


def shear_modulus(xi: float, g_martensite_pa: float, g_austenite_pa: float) -> float:
    """Shear modulus of the phase mixture (Voigt rule of mixtures), Pa."""
    return xi * g_martensite_pa + (1.0 - xi) * g_austenite_pa


def spring_force(length_m: float, xi: float, rate_martensite_n_m: float, rate_austenite_n_m: float,
                 austenite_length_m: float, martensite_set_m: float) -> float:
    """Tension (N) of the spring at a given length; 0 when slack (connectors cannot push).

    delta = length - austenite length is the elongation over the hot, close-wound length;
    xi delta_L is the part of it that is martensitic set, recovered on heating.
    """
    rate = xi * rate_martensite_n_m + (1.0 - xi) * rate_austenite_n_m
    stretch = length_m - austenite_length_m - xi * martensite_set_m
    return rate * stretch if stretch > 0.0 else 0.0


def equivalent_stress(force_n: float, shear_stress_per_force_pa_n: float) -> float:
    """Von Mises equivalent tensile stress (Pa) of the Wahl-corrected wire shear stress."""
    return math.sqrt(3.0) * shear_stress_per_force_pa_n * force_n
