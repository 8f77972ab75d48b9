"""Every number a user can give, and the range it must lie in: one table for the parameters (TOML keys of
``models/params.toml`` and ``models/control.toml``, by ``section.key``) and one for the command-line options.

A range is physical (a friction coefficient above 0) or practical: what the model represents and what a run
here finishes in (a drive period from 1 s, which the 50 ms drive interval resolves, to a day; at most 1,000
cycles). A run that would take more than :data:`LONG_RUN_S` of wall time is refused unless ``--allow-long``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inchworm_mj.core.errors import ConfigError

DAY_S = 86400.0
LONG_RUN_S = 3600.0  # a run estimated to take longer here needs --allow-long
SIM_COST_S_PER_S = 1.0 / 100.0  # wall seconds per simulated second, generous: a 240 s cycle takes about 1.5 s here


@dataclass(frozen=True)
class Bound:
    """``low`` <= value <= ``high`` (``low`` itself excluded when ``above``); ``whole``: an integer."""

    low: float
    high: float
    above: bool = False
    whole: bool = False
    unit: str = ""

    def text(self) -> str:
        """What is allowed, in words."""
        kind = "a whole number" if self.whole else "a number"
        if self.above:
            span = f"above {self.low:g}" + ("" if math.isinf(self.high) else f" and at most {self.high:g}")
        else:
            span = f"from {self.low:g}" + ("" if math.isinf(self.high) else f" to {self.high:g}")
        return f"{kind} {span}{' ' + self.unit if self.unit else ''}"

    def holds(self, value: object) -> bool:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.whole and not isinstance(value, int):
            return False
        try:
            if not math.isfinite(value):
                return False
        except OverflowError:  # an int too big for a double
            return False
        return (value > self.low if self.above else value >= self.low) and value <= self.high


def shown(value: object, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters (a refusal stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def check(value: object, name: str, bound: Bound) -> float:
    """``value`` if it lies in ``bound``, else ConfigError naming ``name`` and what is allowed."""
    if not bound.holds(value):
        raise ConfigError(f"{name}: got {shown(value)}; allowed: {bound.text()}")
    return value  # type: ignore[return-value]


def _pos(high: float, unit: str = "") -> Bound:
    return Bound(0.0, high, above=True, unit=unit)


def _nonneg(high: float, unit: str = "") -> Bound:
    return Bound(0.0, high, unit=unit)


def _whole(low: int, high: int) -> Bound:
    return Bound(low, high, whole=True)


FRACTION = Bound(0.0, 1.0, above=True)

# parameters, by section.key as the files write them (temperatures by their _c key, in degrees C)
PARAMS: dict[str, Bound] = {
    "body.length_m": Bound(0.01, 1.0, unit="m"), "body.width_m": Bound(1e-3, 0.1, unit="m"),
    "body.thickness_m": Bound(1e-3, 0.05, unit="m"), "body.density_kg_m3": Bound(500.0, 3000.0, unit="kg/m^3"),
    "body.young_pa": Bound(1e4, 1e8, unit="Pa (soft elastomers)"), "body.hinges": _whole(2, 64),
    "body.viscous_time_s": _nonneg(1.0, "s"), "body.block_count": _whole(0, 20),
    "body.block_length_m": Bound(1e-4, 0.05, unit="m"), "body.block_width_m": Bound(1e-4, 0.1, unit="m"),
    "body.block_height_m": Bound(1e-4, 0.05, unit="m"),
    "feet.size_m": Bound(2e-3, 0.05, unit="m"), "feet.density_kg_m3": Bound(500.0, 3000.0, unit="kg/m^3"),
    "sole.bristles": _whole(1, 10000), "sole.rows": _whole(1, 64), "sole.bristle_length_m": Bound(1e-4, 0.01, unit="m"),
    "sole.bristle_base_radius_m": Bound(1e-5, 5e-3, unit="m"), "sole.bristle_tip_radius_m": Bound(1e-6, 5e-3, unit="m"),
    "sole.elements": _whole(1, 64), "sole.load_spread": Bound(0.0, 0.99),
    "sole.max_anisotropy": _nonneg(10.0), "sole.tip_fraction": FRACTION,
    "sole.rate_per_decade": Bound(0.005, 1.0, unit="(below 0.005 the tips' creep speed underflows a double)"),
    "sole.reference_speed_m_s": Bound(1e-6, 1.0, unit="m/s"), "sole.dwell_peak": Bound(0.0, 1.0),
    "sole.dwell_heal_s": Bound(1e-3, 100.0, unit="s"), "sole.slip_memory_m": Bound(1e-7, 1e-2, unit="m"),
    "spring.wire_diameter_m": Bound(5e-5, 5e-3, unit="m"), "spring.coil_diameter_m": Bound(1e-4, 0.05, unit="m"),
    "spring.active_coils": Bound(1.0, 1000.0), "spring.austenite_length_m": Bound(1e-3, 0.5, unit="m"),
    "spring.martensite_set_m": _nonneg(0.5, "m"), "spring.installed_length_m": Bound(1e-3, 1.0, unit="m"),
    "spring.attach_height_m": _pos(0.05, "m"),
    "spring.shear_modulus_austenite_pa": Bound(1e9, 1e11, unit="Pa"),
    "spring.shear_modulus_martensite_pa": Bound(1e9, 1e11, unit="Pa"),
    "spring.density_kg_m3": Bound(1000.0, 20000.0, unit="kg/m^3"),
    "spring.specific_heat_j_kgk": Bound(100.0, 5000.0, unit="J/(kg K)"),
    "spring.latent_heat_j_kg": _nonneg(1e5, "J/kg"),
    "spring.resistivity_martensite_ohm_m": Bound(1e-8, 1e-5, unit="ohm m"),
    "spring.resistivity_austenite_ohm_m": Bound(1e-8, 1e-5, unit="ohm m"),
    # transformation temperatures (NiTi grades span about -50 C to 110 C)
    "spring.austenite_start_c": Bound(-100.0, 200.0, unit="C"),
    "spring.austenite_finish_c": Bound(-100.0, 200.0, unit="C"),
    "spring.martensite_start_c": Bound(-100.0, 200.0, unit="C"),
    "spring.martensite_finish_c": Bound(-100.0, 200.0, unit="C"),
    "spring.stress_coeff_austenite_pa_k": Bound(1e5, 1e8, unit="Pa/K"),
    "spring.stress_coeff_martensite_pa_k": Bound(1e5, 1e8, unit="Pa/K"),
    # a limit above 300 C would let the drive approach the 400-550 C at which NiTi's shape is set anew
    "spring.max_temp_c": Bound(0.0, 300.0, unit="C"),
    "spring.damping_n_s_m": _nonneg(100.0, "N s/m"),
    "thermal.ambient_c": Bound(-40.0, 80.0, unit="C"),
    "thermal.convection_w_m2k": _nonneg(1000.0, "W/(m^2 K)"), "thermal.emissivity": Bound(0.0, 1.0),
    "thermal.silicone_conductivity_w_mk": Bound(0.01, 10.0, unit="W/(m K)"),
    "thermal.silicone_density_kg_m3": Bound(500.0, 3000.0, unit="kg/m^3"),
    "thermal.silicone_specific_heat_j_kgk": Bound(100.0, 5000.0, unit="J/(kg K)"),
    "thermal.silicone_diameter_m": Bound(1e-3, 0.1, unit="m"),
    "thermal.silicone_convection_w_m2k": _nonneg(1000.0, "W/(m^2 K)"), "thermal.silicone_emissivity": Bound(0.0, 1.0),
    "contact.timestep_s": Bound(1e-5, 0.01, unit="s"), "contact.contact_timeconst_s": Bound(1e-4, 0.1, unit="s"),
    "contact.held_slip_m_s": Bound(1e-9, 1e-3, unit="m/s"),
    "contact.sma_step_s": Bound(1e-4, 0.05, unit="s (the default 0.05 is converged)"),
    "contact.rest_speed_m_s": _nonneg(1e-3, "m/s (0: take every step)"),
    "contact.rest_force_n": _nonneg(1e-3, "N (0: take every step)"),
    "run.current_a": _nonneg(math.inf, "A"),  # above: the melting-point check (inchworm_mj.core.sma.limits)
    "run.duty": FRACTION,
    "run.period_s": Bound(1.0, DAY_S, unit="s (1 s to a day)"), "run.cycles": _whole(1, 1000),
    "run.settle_s": _nonneg(600.0, "s"), "run.record_hz": Bound(1.0, 500.0, unit="Hz"),
    "drive.stress_pa": _nonneg(1e9, "Pa"), "drive.hot_above_af_kelvin": Bound(-50.0, 100.0, unit="K"),
    "drive.cold_above_mf_kelvin": Bound(-50.0, 100.0, unit="K"), "drive.hold_s": _nonneg(3600.0, "s"),
    "drive.kp_a_per_kelvin": _nonneg(100.0, "A/K"), "drive.ki_a_per_kelvin_s": _nonneg(100.0, "A/(K s)"),
    "drive.reextended_frac": FRACTION, "drive.sensor_sample_s": Bound(1e-3, 10.0, unit="s"),
    "drive.sensor_tau_s": _nonneg(100.0, "s"), "drive.sensor_noise_kelvin": _nonneg(100.0, "K"),
    "drive.sensor_resolution_kelvin": _nonneg(100.0, "K"), "drive.resistance_tcr_per_kelvin": _pos(0.1, "1/K"),
    "drive.resistance_noise_ohm": _nonneg(1.0, "ohm"), "drive.resistance_resolution_ohm": _nonneg(1.0, "ohm"),
    "drive.noise_seed": _whole(0, 2**32 - 1),
    # models/control.toml (shipped, not a user's config; the same checks)
    "pid.control_period_s": _pos(60.0, "s"), "pid.pwm_window_s": _pos(60.0, "s"), "pid.derivative_filter": _pos(1e3),
    "pid.stroke_spent_frac": FRACTION, "pid.reextended_frac": FRACTION,
    "cascade.kp_kelvin_per_m": _nonneg(1e7, "K/m"), "cascade.ki_kelvin_per_m_s": _nonneg(1e7, "K/(m s)"),
    "cascade.spent_margin_kelvin": _nonneg(100.0, "K"),
    "tuning.gain_fraction": FRACTION, "tuning.integral_time_ratio": _pos(100.0),
    "tuning.derivative_time_ratio": _nonneg(100.0), "tuning.identify_horizon_s": _pos(DAY_S, "s"),
    "response.step_m": _pos(0.1, "m"), "response.hold_s": _pos(DAY_S, "s"), "response.settling_band": FRACTION,
    "env.control_timestep_s": _pos(60.0, "s"), "env.episode_s": _pos(DAY_S, "s"), "env.max_current_a": _pos(100.0, "A"),
    "env.temp_penalty_per_k": _nonneg(100.0),
    "gait.cycles": _whole(1, 1000), "gait.simplex_step": FRACTION, "gait.evaluations": _whole(1, 10000),
    "gait.variant_evaluations": _whole(1, 10000), "gait.thermostat_max_s": _pos(DAY_S, "s"),
    "gait.thermostat_evaluations": _whole(1, 10000), "gait.thermostat_variant_evaluations": _whole(1, 10000),
}

# surface-file values (every surface, each foot)
FRICTION = Bound(0.0, 5.0, above=True, unit="(a friction coefficient)")
ROUGHNESS = Bound(0.0, 2e-3, unit="m (Rz; the coarsest abrasive papers are about 1 mm)")
COLOUR = Bound(0.0, 1.0)

# command-line options, by flag
OPTIONS: dict[str, Bound] = {
    "--horizon": _pos(DAY_S, "s"), "--step": _pos(100.0, "mm"), "--sine": _pos(100.0, "mm"),
    "--target-displacement": _pos(100.0, "mm per cycle"), "--max-temp": Bound(0.0, 300.0, above=True, unit="C"),
    "--evaluations": _whole(1, 10000), "--grid": _whole(1, 50), "--workers": _whole(1, 256),
    "--heat-s": _pos(DAY_S, "s"), "--cool-s": _nonneg(DAY_S, "s"), "--sample-hz": Bound(0.01, 1000.0, unit="Hz"),
    "--noise-temp-c": _nonneg(100.0, "C"), "--noise-strain-pct": _nonneg(100.0, "%"),
    "--load-g": _pos(1000.0, "g"), "--max-s": _pos(DAY_S, "s"),
    "--current": _nonneg(math.inf, "A"),  # and the melting-point check (inchworm_mj.core.sma.limits)
    "--speedup": Bound(0.01, 1e5, unit="(simulated seconds per wall-clock second)"),
    "--fps": Bound(1.0, 240.0, unit="frames per second"), "--width": _whole(16, 7680), "--height": _whole(16, 4320),
    "--frames": _whole(1, 100), "--duration": _pos(DAY_S, "s"), "--seed": _whole(0, 2**32 - 1),
    "--port": _whole(0, 65535), "--tcp": _whole(0, 65535), "--baud": _whole(300, 4_000_000),
    "--marker-mm": _pos(1000.0, "mm"), "--marker-height-mm": _pos(1000.0, "mm"),
    "--scale-px-per-mm": _pos(1e5, "px/mm"), "--switch-on": _nonneg(DAY_S, "s"),
    "--samples": _whole(2, 1_000_000),  # uncertainty's parameter sets (the design's own minimum is checked with it)
    "--order-samples": _whole(2, 1_000_000),  # uncertainty's space-filling sample of the order (a power of 2 is taken)
    "grid points": _whole(1, 100),  # COUNT of --forward / --backward
}


def wall_estimate_s(simulated_s: float, simulations: int = 1, workers: int = 1) -> float:
    """A generous estimate of the wall time (s) here of ``simulations`` runs of ``simulated_s`` each."""
    return simulated_s * SIM_COST_S_PER_S * math.ceil(simulations / max(1, workers))


def check_long(estimate_s: float, allow_long: bool, what: str) -> None:
    """Refuse a run estimated to take more than :data:`LONG_RUN_S` unless ``allow_long``."""
    if estimate_s > LONG_RUN_S and not allow_long:
        hours = estimate_s / 3600
        raise ConfigError(f"{what}: would take about {hours:{'.1f' if hours < 100 else ',.0f'}} h here (more than "
                          f"{LONG_RUN_S / 3600:g} h); allowed: a shorter run, or --allow-long to run it anyway")
