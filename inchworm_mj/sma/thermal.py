"""Thermal balance of the spring (paper eq. 1) without the latent term: heat flows in watts."""

from __future__ import annotations

import math

STEFAN_BOLTZMANN_W_M2K4 = 5.670374419e-8


def resistance(xi: float, r_martensite_ohm: float, r_austenite_ohm: float) -> float:
    """Electrical resistance (ohm) of a phase mixture with martensite fraction ``xi`` (series rule)."""
    return xi * r_martensite_ohm + (1.0 - xi) * r_austenite_ohm


def heat_flow(
    temp_k: float,
    current_a: float,
    resistance_ohm: float,
    ambient_k: float,
    conductance_w_k: float,
    radiating_area_m2: float,
    emissivity: float,
) -> float:
    """Net heat into the wire (W): Joule heating I^2 R minus convection hA(T - T0) and radiation."""
    radiation = emissivity * STEFAN_BOLTZMANN_W_M2K4 * radiating_area_m2 * (temp_k**4 - ambient_k**4)
    return current_a * current_a * resistance_ohm - conductance_w_k * (temp_k - ambient_k) - radiation


def first_order_response(t_s: float, temp0_k: float, steady_k: float, tau_s: float) -> float:
    """Analytic T(t) of m c dT/dt = P - hA (T - T0): exponential approach to the steady state."""
    return steady_k + (temp0_k - steady_k) * math.exp(-t_s / tau_s)
