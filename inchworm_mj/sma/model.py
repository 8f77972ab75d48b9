"""The SMA spring as one lumped element: temperature and martensite fraction -> force.

:class:`SmaModel` advances the state ``(T, xi)`` over one time step from the heater current
and the spring's length and length rate, coupling the thermal balance (eq. 1, with Joule
heating through a phase-dependent resistance, convection, radiation and latent heat) to the
Tanaka kinetics with stress-shifted transformation temperatures (eqs. 11-15), and gives the
one-way spring force. Pure Python on floats: it is called every simulation step.
"""

from __future__ import annotations

from dataclasses import dataclass

from inchworm_mj.params import SpringParams, ThermalParams
from inchworm_mj.sma import force as force_law
from inchworm_mj.sma import kinetics, thermal
from inchworm_mj.sma.spring import SpringGeometry, geometry


@dataclass(frozen=True)
class SmaModel:
    """Constants of one spring in its surroundings, and its step and force functions."""

    spring: SpringParams
    env: ThermalParams
    geom: SpringGeometry
    temps: kinetics.TransformationTemps
    heat_capacity_j_k: float
    latent_j: float
    conductance_w_k: float
    rate_martensite_n_m: float
    rate_austenite_n_m: float

    @classmethod
    def from_params(cls, spring: SpringParams, env: ThermalParams) -> "SmaModel":
        g = geometry(spring)
        return cls(
            spring=spring,
            env=env,
            geom=g,
            temps=kinetics.TransformationTemps(
                spring.austenite_start_k, spring.austenite_finish_k,
                spring.martensite_start_k, spring.martensite_finish_k,
                spring.stress_coeff_austenite_pa_k, spring.stress_coeff_martensite_pa_k,
            ),
            heat_capacity_j_k=g.mass_kg * spring.specific_heat_j_kgk,
            latent_j=g.mass_kg * spring.latent_heat_j_kg if env.latent_heat else 0.0,
            conductance_w_k=env.convection_w_m2k * g.surface_m2,
            rate_martensite_n_m=spring.shear_modulus_martensite_pa * g.rate_per_shear_modulus_m,
            rate_austenite_n_m=spring.shear_modulus_austenite_pa * g.rate_per_shear_modulus_m,
        )

    def resistance(self, xi: float) -> float:
        """Electrical resistance (ohm) at martensite fraction xi."""
        return thermal.resistance(xi, self.geom.resistance_martensite_ohm, self.geom.resistance_austenite_ohm)

    def force(self, length_m: float, xi: float) -> float:
        """Spring tension (N) at this length and phase."""
        s = self.spring
        return force_law.spring_force(length_m, xi, self.rate_martensite_n_m, self.rate_austenite_n_m,
                                      s.austenite_length_m, s.martensite_set_m)

    def stress(self, force_n: float) -> float:
        """Equivalent tensile stress (Pa) in the wire for a spring tension (N)."""
        return force_law.equivalent_stress(force_n, self.geom.shear_stress_per_force_pa_n)

    def heat_flow(self, temp_k: float, xi: float, current_a: float) -> float:
        """Joule heating minus convection and radiation (W), the latent term excluded."""
        return thermal.heat_flow(temp_k, current_a, self.resistance(xi), self.env.ambient_k,
                                 self.conductance_w_k, self.geom.surface_m2, self.env.emissivity)

    def step(self, temp_k: float, xi: float, current_a: float, length_m: float, length_rate_m_s: float,
             dt_s: float) -> tuple[float, float]:
        """State (T in K, xi) after ``dt_s`` at constant current and length rate.

        m c dT = P dt + H_m dxi with dxi from the kinetics along T - sigma/C: the latent term is
        solved together with the temperature (linearised on the active branch), then xi is
        advanced exactly and dT recomputed so that energy balances to round-off every step.
        """
        power = self.heat_flow(temp_k, xi, current_a)
        if not self.env.phase_change:
            return temp_k + power * dt_s / self.heat_capacity_j_k, xi
        stress = self.stress(self.force(length_m, xi))
        stress_next = self.stress(self.force(length_m + length_rate_m_s * dt_s, xi))
        heating = power > 0.0
        coeff = self.temps.stress_coeff_austenite_pa_k if heating else self.temps.stress_coeff_martensite_pa_k
        g = kinetics.slope(xi, temp_k, stress, heating, self.temps) if self.latent_j else 0.0
        d_temp = (power * dt_s - self.latent_j * g * (stress_next - stress) / coeff) / (
            self.heat_capacity_j_k - self.latent_j * g)
        xi_next = kinetics.advance(xi, temp_k, temp_k + d_temp, stress, stress_next, self.temps)
        d_temp = (power * dt_s + self.latent_j * (xi_next - xi)) / self.heat_capacity_j_k
        return temp_k + d_temp, xi_next
