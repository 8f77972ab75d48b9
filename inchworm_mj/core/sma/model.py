"""The SMA spring as one lumped element: temperature and martensite fraction -> force.

:class:`SmaModel` advances the state over one time step from the heater current and the
spring's length and length rate, coupling the thermal balance (eq. 1, with Joule heating
through a phase-dependent resistance, latent heat, and the heat path of the assembly) to the
phase kinetics (Tanaka or Liang-Rogers) with stress-shifted transformation temperatures
(eqs. 11-15), and gives the spring force (the one-way spring law or the paper's eq. 7).

The state is ``(T, xi, heating front, cooling front)`` (the fronts are the kinetics' memory,
:meth:`SmaModel.transform`) for the external assembly (spring in air: convection and radiation
from the wire), plus ``T_s`` for the embedded one, where the wire heats a silicone sleeve of
temperature ``T_s`` by radial conduction and the sleeve loses heat from its surface.
The law itself is C, the "inchworm.sma" plugin's (``inchworm_mj/plugin/src/sma_law.c``): the step, the kinetics and
the tension line here call it through ctypes on the model's :attr:`SmaModel.constants` (one implementation; the
Python it was ported from is the test-only reference ``tests/reference/sma.py``).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.params import PAPER_PRESETS, ZERO_C_IN_K, SpringParams, ThermalParams
from inchworm_mj.core.plugin import config_value, function
from inchworm_mj.core.sma import force as force_law
from inchworm_mj.core.sma import kinetics, thermal
from inchworm_mj.core.sma.spring import SpringGeometry, geometry

PERCENT = 100.0
C_STATE = 5  # the C law's state: (T, xi, heating front, cooling front, T_sleeve), T_sleeve ambient when external
KINETICS_CODES = {"tanaka": 0, "liang_rogers": 1}  # sma_law.h: SMA_TANAKA, SMA_LIANG_ROGERS
FORCE_LAW_CODES = {"spring": 0, "paper": 1}  # SMA_SPRING_LAW, SMA_PAPER_LAW
ASSEMBLY_CODES = {"external": 0, "embedded": 1}  # the constant "embedded"
PAPER_CONSTANTS = ("paper_a1", "paper_a2", "paper_a3", "paper_b1", "paper_b2", "paper_b3")  # force.PAPER_TERMS

_State = ctypes.c_double * C_STATE
_Pair = ctypes.c_double * 2
_Triple = ctypes.c_double * 3


class _Law:
    """The C law's functions (the plugin library's, argument types set once), bound on first use (:func:`_bind`)."""

    names: tuple[str, ...] = ()
    tension_line = step = step_at_stress = transform = None


def _bind() -> type[_Law]:
    if _Law.step is None:
        dp, d = ctypes.POINTER(ctypes.c_double), ctypes.c_double
        name = function("inchworm_sma_constant_name", [ctypes.c_int], ctypes.c_char_p)
        _Law.names = tuple(name(i).decode() for i in range(function("inchworm_sma_constant_count", [], ctypes.c_int)()))
        _Law.tension_line = function("inchworm_sma_tension_line", [dp, d, d, d, dp])
        _Law.step_at_stress = function("inchworm_sma_step_at_stress", [dp, dp, d, d, d, dp])
        _Law.transform = function("inchworm_sma_transform", [dp, d, d, d, d, d, dp])
        _Law.step = function("inchworm_sma_step", [dp, dp, d, d, d, dp])
    return _Law


def constant_names() -> tuple[str, ...]:
    """The C law's constants (``SmaConstants`` in ``sma_law.h``), in its order: that of :attr:`SmaModel.constants`."""
    return _bind().names


@dataclass(frozen=True)
class Sleeve:
    """Silicone sleeve of the embedded assembly: a cylinder cast around the spring between its connectors.

    The wire exchanges heat with the silicone by radial conduction 2 pi k L_w / ln(r_o / r_i),
    where r_o is the radius of the silicone cylinder that each metre of wire owns (same volume);
    the silicone is one lumped heat capacity (its Biot number h R / k is about 0.2) that loses
    heat from its outer surface by free convection and radiation.
    """

    heat_capacity_j_k: float
    wire_conductance_w_k: float
    air_conductance_w_k: float
    surface_m2: float
    emissivity: float

    @classmethod
    def from_params(cls, spring: SpringParams, g: SpringGeometry, env: ThermalParams) -> "Sleeve":
        diameter, length = env.silicone_diameter_m, spring.installed_length_m
        if diameter <= spring.coil_diameter_m:
            raise ConfigError(f"thermal.silicone_diameter_m: got {diameter!r}; allowed: more than "
                              f"spring.coil_diameter_m ({spring.coil_diameter_m})")
        volume = math.pi * diameter**2 / 4.0 * length - g.wire_area_m2 * g.wire_length_m
        r_wire = spring.wire_diameter_m / 2.0
        r_outer = math.sqrt(r_wire**2 + volume / (math.pi * g.wire_length_m))
        surface = math.pi * diameter * length + 2.0 * math.pi * diameter**2 / 4.0
        return cls(
            heat_capacity_j_k=env.silicone_density_kg_m3 * env.silicone_specific_heat_j_kgk * volume,
            wire_conductance_w_k=thermal.cylinder_conductance(env.silicone_conductivity_w_mk, g.wire_length_m,
                                                              r_wire, r_outer),
            air_conductance_w_k=env.silicone_convection_w_m2k * surface,
            surface_m2=surface,
            emissivity=env.silicone_emissivity,
        )


class HeatFlows(NamedTuple):
    """Heat flows of one state (W)."""

    joule_w: float  # I^2 R into the wire
    to_air_w: float  # from the wire (external) or from the sleeve surface (embedded) to the air
    to_sleeve_w: float  # wire -> silicone (0 for the external assembly)


@dataclass(frozen=True)
class SmaModel:
    """Constants of one spring in its surroundings, and its step and force functions."""

    spring: SpringParams
    env: ThermalParams
    geom: SpringGeometry
    heat_capacity_j_k: float
    latent_j: float
    conductance_w_k: float
    spring_law: force_law.SpringLaw  # the spring law's constants (used with force_law "spring")
    sleeve: Sleeve | None  # None: external assembly
    paper_coefficients: tuple[float, ...] | None  # eq. 7 coefficients; None: the spring law
    _stress_per_force: float  # equivalent tensile stress per newton of tension (Pa/N)
    # the C law's constants in its order (:func:`constant_names`), float64, C-contiguous: from the fields above
    constants: np.ndarray = field(init=False, repr=False, compare=False)
    _c_constants: object = field(init=False, repr=False, compare=False)  # the same memory as a ctypes pointer

    def __post_init__(self) -> None:
        by_name = self.constants_by_name()
        names = constant_names()
        missing, unknown = set(names) - set(by_name), set(by_name) - set(names)
        if missing or unknown:
            raise RuntimeError(f"the SMA plugin's constants and SmaModel's differ: the library has "
                               f"{sorted(missing)} unset, SmaModel sets {sorted(unknown)} it does not know")
        constants = np.ascontiguousarray([by_name[name] for name in names], dtype=np.float64)
        constants.flags.writeable = False
        object.__setattr__(self, "constants", constants)
        object.__setattr__(self, "_c_constants", constants.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))

    def __getstate__(self) -> dict:  # pickles (process pools) and copies: the fields; the C view is rebuilt
        return {k: v for k, v in self.__dict__.items() if k not in ("constants", "_c_constants")}

    def __setstate__(self, state: dict) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, v)
        self.__post_init__()

    def constants_by_name(self) -> dict[str, float]:
        """The C law's constants (``SmaConstants`` in ``sma_law.h``) by name: codes as numbers, sleeve constants 0
        for the external assembly, eq. 7's coefficients 0 for the spring law."""
        spring, env, g, law, sl = self.spring, self.env, self.geom, self.spring_law, self.sleeve
        paper = self.paper_coefficients or (0.0,) * len(PAPER_CONSTANTS)
        return {
            "heat_capacity_j_k": self.heat_capacity_j_k, "latent_j": self.latent_j,
            "conductance_w_k": self.conductance_w_k, "surface_m2": g.surface_m2, "emissivity": env.emissivity,
            "ambient_k": env.ambient_k, "resistance_martensite_ohm": g.resistance_martensite_ohm,
            "resistance_austenite_ohm": g.resistance_austenite_ohm, "phase_change": 1.0 if env.phase_change else 0.0,
            "kinetics": KINETICS_CODES[spring.kinetics], "austenite_start_k": spring.austenite_start_k,
            "austenite_finish_k": spring.austenite_finish_k, "martensite_start_k": spring.martensite_start_k,
            "martensite_finish_k": spring.martensite_finish_k,
            "stress_coeff_austenite_pa_k": spring.stress_coeff_austenite_pa_k,
            "stress_coeff_martensite_pa_k": spring.stress_coeff_martensite_pa_k,
            "stress_per_force_pa_n": self._stress_per_force,
            "embedded": ASSEMBLY_CODES["external" if sl is None else "embedded"],
            "sleeve_heat_capacity_j_k": 0.0 if sl is None else sl.heat_capacity_j_k,
            "sleeve_wire_conductance_w_k": 0.0 if sl is None else sl.wire_conductance_w_k,
            "sleeve_air_conductance_w_k": 0.0 if sl is None else sl.air_conductance_w_k,
            "sleeve_surface_m2": 0.0 if sl is None else sl.surface_m2,
            "sleeve_emissivity": 0.0 if sl is None else sl.emissivity,
            "force_law": FORCE_LAW_CODES["spring" if self.paper_coefficients is None else "paper"],
            "rate_martensite_n_m": law.rate_martensite_n_m, "rate_austenite_n_m": law.rate_austenite_n_m,
            "austenite_length_m": law.austenite_length_m, "martensite_set_m": law.martensite_set_m,
            **{name: float(v) for name, v in zip(PAPER_CONSTANTS, paper, strict=True)},
            "wire_area_m2": g.wire_area_m2, "reference_length_m": self.reference_length_m,
        }

    def plugin_config(self) -> dict[str, str]:
        """:attr:`constants` as the "inchworm.sma" plugin's config attributes (``<config key=... value=...>``):
        the codes as its words, numbers exactly (:func:`inchworm_mj.core.plugin.config_value`)."""
        words = {"kinetics": KINETICS_CODES, "force_law": FORCE_LAW_CODES, "embedded": ASSEMBLY_CODES}
        out = {}
        for name, value in zip(constant_names(), self.constants.tolist(), strict=True):
            if name in words:
                out[name] = next(word for word, code in words[name].items() if code == value)
            else:
                out[name] = config_value(value)
        return out

    @classmethod
    def from_params(cls, spring: SpringParams, env: ThermalParams) -> "SmaModel":
        g = geometry(spring)
        paper = None
        if spring.force_law == "paper":
            paper = spring.paper_coefficients or PAPER_PRESETS[spring.paper_preset]
        return cls(
            spring=spring,
            env=env,
            geom=g,
            heat_capacity_j_k=g.mass_kg * spring.specific_heat_j_kgk,
            latent_j=g.mass_kg * spring.latent_heat_j_kg if env.latent_heat else 0.0,
            conductance_w_k=env.convection_w_m2k * g.surface_m2,
            spring_law=force_law.SpringLaw(spring.shear_modulus_martensite_pa * g.rate_per_shear_modulus_m,
                                           spring.shear_modulus_austenite_pa * g.rate_per_shear_modulus_m,
                                           spring.austenite_length_m, spring.martensite_set_m),
            sleeve=Sleeve.from_params(spring, g, env) if env.assembly == "embedded" else None,
            paper_coefficients=paper,
            _stress_per_force=force_law.equivalent_stress(1.0, g.shear_stress_per_force_pa_n),
        )

    # -- state --------------------------------------------------------------------------------
    @property
    def state_size(self) -> int:
        """Length of the state (T, xi, heating front, cooling front[, T_sleeve]): 4 external, 5 embedded."""
        return 4 if self.sleeve is None else 5

    def initial_state(self, xi: float) -> tuple[float, ...]:
        """Everything at ambient temperature and unloaded, martensite fraction ``xi``."""
        t0 = self.env.ambient_k
        fronts = (kinetics.heating_progress(self.spring, t0, 0.0), kinetics.cooling_progress(self.spring, t0, 0.0))
        return (t0, xi, *fronts) if self.sleeve is None else (t0, xi, *fronts, t0)

    # -- force ----------------------------------------------------------------------------------
    @property
    def reference_length_m(self) -> float:
        """Length at zero strain of eq. 7 (m): the cold length under the bench load, L_A + delta_L."""
        return self.spring.austenite_length_m + self.spring.martensite_set_m

    def strain_pct(self, length_m: float) -> float:
        """Contraction strain (percent) of eq. 7 and of bench data: 100 (L_ref - L) / L_ref."""
        ref = self.reference_length_m
        return PERCENT * (ref - length_m) / ref

    def length_m(self, strain_pct: float) -> float:
        """Spring length (m) at a contraction strain (percent)."""
        return self.reference_length_m * (1.0 - strain_pct / PERCENT)

    def tension_line(self, length_m: float, temp_k: float, xi: float) -> tuple[float, float]:
        """(tension N, d tension / d length N/m) at this state, before clamping to tension only (the C law's).

        The spring law (:class:`~inchworm_mj.core.sma.force.SpringLaw`) is affine in length (exact for any length while
        taut); eq. 7 gives its tangent: tension = A_wire sigma(strain, T_C), strain = 100 (L_ref - L) / L_ref.
        """
        out = _Pair()
        _Law.tension_line(self._c_constants, length_m, temp_k, xi, out)
        return out[0], out[1]

    def force(self, length_m: float, xi: float, temp_k: float) -> float:
        """Spring tension (N) at this length, phase and temperature; 0 when slack."""
        return max(0.0, self.tension_line(length_m, temp_k, xi)[0])

    def length_at_tension(self, tension_n: float, temp_k: float, xi: float, guess_m: float) -> float:
        """Length (m) at which the spring carries ``tension_n`` > 0 (the eq. 7 root nearest ``guess_m``).

        NaN where eq. 7 has no real root: the load has no equilibrium on the polynomial surface.
        """
        if self.paper_coefficients is None:
            rate, free = self.spring_law.line(xi)
            return free + tension_n / rate
        strain = force_law.paper_strain(tension_n / self.geom.wire_area_m2, temp_k - ZERO_C_IN_K,
                                        self.paper_coefficients, self.strain_pct(guess_m))
        return self.length_m(strain)

    def stress(self, force_n: float) -> float:
        """Equivalent tensile stress (Pa) in the wire for a spring tension (N)."""
        return force_n * self._stress_per_force

    # -- heat -----------------------------------------------------------------------------------
    def resistance(self, xi: float) -> float:
        """Electrical resistance (ohm) at martensite fraction xi."""
        return thermal.resistance(xi, self.geom.resistance_martensite_ohm, self.geom.resistance_austenite_ohm)

    def heat_flows(self, state, current_a: float) -> HeatFlows:
        """Joule heating and the heat leaving the wire and the assembly at this state (W)."""
        temp_k, xi = state[0], state[1]
        joule = current_a * current_a * self.resistance(xi)
        sl, ambient = self.sleeve, self.env.ambient_k
        if sl is None:
            return HeatFlows(joule, thermal.loss_to_air(temp_k, ambient, self.conductance_w_k, self.geom.surface_m2,
                                                        self.env.emissivity), 0.0)
        temp_s = state[4]
        return HeatFlows(joule, thermal.loss_to_air(temp_s, ambient, sl.air_conductance_w_k, sl.surface_m2,
                                                    sl.emissivity), sl.wire_conductance_w_k * (temp_k - temp_s))

    def stored_heat_j(self, state) -> float:
        """Heat stored relative to all-martensite at ambient (J): m c (T - T0) + H_m (1 - xi) [+ C_s (T_s - T0)]."""
        t0 = self.env.ambient_k
        stored = self.heat_capacity_j_k * (state[0] - t0) + self.latent_j * (1.0 - state[1])
        if self.sleeve is not None:
            stored += self.sleeve.heat_capacity_j_k * (state[4] - t0)
        return stored

    def transform(self, xi: float, heat_front: float, cool_front: float, temp_k: float,
                  stress_pa: float) -> tuple[float, float, float]:
        """(xi, heat_front, cool_front) after the state moves to (temp_k, stress_pa) (the C law's kinetics).

        The fronts are the furthest band progress u reached on each branch since the other branch
        last transformed: heating transforms only beyond the heating front, and a transformation on
        one branch resets the other branch's front to the current state's progress. So a
        temperature that wanders back and forth inside a band (sensor noise, latent-heat chatter)
        transforms nothing until it passes its previous extreme (return-point memory), and a new
        branch restarts from the fraction reached (xi = xi_rev h(u) / h(u_rev)). The law is ``spring.kinetics``.
        """
        out = _Triple()
        _Law.transform(self._c_constants, xi, heat_front, cool_front, temp_k, stress_pa, out)
        return out[0], out[1], out[2]

    def step(self, state, current_a: float, length_m: float, length_rate_m_s: float,
             dt_s: float) -> tuple[float, ...]:
        """State after ``dt_s`` at constant current and length rate (K, -, -, -[, K]; see :attr:`state_size`)."""
        if length_rate_m_s:
            tension, slope = self.tension_line(length_m, state[0], state[1])
            stress_next = self._stress_per_force * max(0.0, tension + slope * length_rate_m_s * dt_s)
            return self.step_at_stress(state, current_a, stress_next, dt_s)
        c_state = _State(*state) if len(state) == C_STATE else _State(*state, self.env.ambient_k)
        _Law.step(self._c_constants, c_state, current_a, length_m, dt_s, c_state)  # sma_step: the plugin's
        return tuple(c_state[:self.state_size])

    def step_at_stress(self, state, current_a: float, stress_pa: float, dt_s: float) -> tuple[float, ...]:
        """:meth:`step` with the wire stress (Pa) at the end of the step given (e.g. by a hanging weight).

        m c dT = P dt + H_m dxi, P = Joule heat minus the heat to the air (external) or to the
        sleeve (embedded), with xi(T + dT) from the kinetics: this monotone equation in dT is
        solved (Illinois regula falsi between the sensible-only step and the step with the latent
        heat of that step's transformation), so temperature and phase stay consistent and energy
        balances to round-off every step. The sleeve takes the wire's conduction and gives heat
        to the air (explicit Euler; its time constants are seconds). The C law's step
        (``sma_step_at_stress``).
        """
        c_state = _State(*state) if len(state) == C_STATE else _State(*state, self.env.ambient_k)
        _Law.step_at_stress(self._c_constants, c_state, current_a, stress_pa, dt_s, c_state)
        return tuple(c_state[:self.state_size])
