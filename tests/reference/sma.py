"""Reference of the SMA spring's per-step law (``inchworm_mj/plugin/src/sma_law.c``): the Python it was ported from.

Functions of a :class:`inchworm_mj.core.sma.model.SmaModel` (its constants as Python floats and words), on tuples:
the thermal balance with latent heat (:func:`step_at_stress`, :func:`step`), the kinetics with return-point memory
(:func:`transform`) and the force laws' tension line (:func:`tension_line`). Test-only: the package calls the C.
"""

from __future__ import annotations

import math

from inchworm_mj.core.params import ZERO_C_IN_K
from inchworm_mj.core.sma.model import SmaModel

PERCENT = 100.0
LN_001 = math.log(0.01)
STEFAN_BOLTZMANN_W_M2K4 = 5.670374419e-8
LATENT_ITERATIONS = 60  # regula falsi iterations of the latent-heat solve (converges in a few)
LATENT_TOLERANCE_K = 1e-6  # temperature consistency of phase and heat (K); energy balances exactly regardless


def branch_shape(law: str, u: float) -> float:
    """h(u): share of the parent phase left after a part u in [0, 1] of the band."""
    if law == "tanaka":
        return math.exp(LN_001 * u)
    return 0.5 * (1.0 + math.cos(math.pi * u))


def heating_progress(spring, temp_k: float, stress_pa: float) -> float:
    t_eff = temp_k - stress_pa / spring.stress_coeff_austenite_pa_k
    u = (t_eff - spring.austenite_start_k) / (spring.austenite_finish_k - spring.austenite_start_k)
    return min(1.0, max(0.0, u))


def cooling_progress(spring, temp_k: float, stress_pa: float) -> float:
    t_eff = temp_k - stress_pa / spring.stress_coeff_martensite_pa_k
    u = (spring.martensite_start_k - t_eff) / (spring.martensite_start_k - spring.martensite_finish_k)
    return min(1.0, max(0.0, u))


def transform(xi: float, heat_front: float, cool_front: float, temp_k: float, stress_pa: float,
              spring) -> tuple[float, float, float]:
    """(xi, heat_front, cool_front) after the state moves to (temp_k, stress_pa): heating transforms only beyond the
    heating front, cooling only beyond the cooling front, and a transformation on one branch resets the other
    branch's front to the current state's progress (return-point memory)."""
    u = heating_progress(spring, temp_k, stress_pa)
    if u > heat_front:
        xi = xi * branch_shape(spring.kinetics, u) / branch_shape(spring.kinetics, heat_front)
        return xi, u, cooling_progress(spring, temp_k, stress_pa)
    u = cooling_progress(spring, temp_k, stress_pa)
    if u > cool_front:
        xi = 1.0 - (1.0 - xi) * branch_shape(spring.kinetics, u) / branch_shape(spring.kinetics, cool_front)
        heat_front, cool_front = heating_progress(spring, temp_k, stress_pa), u
    return xi, heat_front, cool_front


def tension_line(model: SmaModel, length_m: float, temp_k: float, xi: float) -> tuple[float, float]:
    """(tension N, d tension / d length N/m) before clamping: the spring law k(xi) (L - L_A - xi delta_L), or the
    paper's eq. 7 times the wire's area with its tangent."""
    if model.paper_coefficients is None:
        law = model.spring_law
        rate = xi * law.rate_martensite_n_m + (1.0 - xi) * law.rate_austenite_n_m
        free = law.austenite_length_m + xi * law.martensite_set_m
        return rate * (length_m - free), rate
    a1, a2, a3, b1, b2, b3 = model.paper_coefficients
    area, ref = model.geom.wire_area_m2, model.reference_length_m
    e, t = PERCENT * (ref - length_m) / ref, temp_k - ZERO_C_IN_K
    stress = e * (a1 + e * (a2 + e * a3)) + t * (b1 + e * (b2 + e * b3))
    slope = a1 + e * (2.0 * a2 + 3.0 * a3 * e) + t * (b2 + 2.0 * b3 * e)
    return area * stress, -area * slope * PERCENT / ref


def loss_to_air(temp_k, ambient_k, conductance_w_k, area_m2, emissivity) -> float:
    radiation = emissivity * STEFAN_BOLTZMANN_W_M2K4 * area_m2 * (temp_k**4 - ambient_k**4)
    return conductance_w_k * (temp_k - ambient_k) + radiation


def step(model: SmaModel, state, current_a: float, length_m: float, length_rate_m_s: float,
         dt_s: float) -> tuple[float, ...]:
    """State after ``dt_s`` at constant current and length rate: the stress at the step's end from the tension
    line."""
    tension, slope = tension_line(model, length_m, state[0], state[1])
    stress_next = model.stress(max(0.0, tension + slope * length_rate_m_s * dt_s))
    return step_at_stress(model, state, current_a, stress_next, dt_s)


def step_at_stress(model: SmaModel, state, current_a: float, stress_pa: float, dt_s: float) -> tuple[float, ...]:
    """m c dT = P dt + H_m dxi, P = Joule heat minus the heat to the air (external) or to the sleeve (embedded),
    with xi(T + dT) from the kinetics: the monotone equation in dT solved by :func:`latent_solve`; the sleeve by
    explicit Euler. Returns ``model.state_size`` entries."""
    temp_k, xi, heat_front, cool_front = state[0], state[1], state[2], state[3]
    geom, env, sl = model.geom, model.env, model.sleeve
    joule = current_a * current_a * (xi * geom.resistance_martensite_ohm + (1.0 - xi) * geom.resistance_austenite_ohm)
    if sl is None:
        power = joule - loss_to_air(temp_k, env.ambient_k, model.conductance_w_k, geom.surface_m2, env.emissivity)
        tail = ()
    else:
        to_sleeve = sl.wire_conductance_w_k * (temp_k - state[4])
        to_air = loss_to_air(state[4], env.ambient_k, sl.air_conductance_w_k, sl.surface_m2, sl.emissivity)
        power = joule - to_sleeve
        tail = (state[4] + (to_sleeve - to_air) * dt_s / sl.heat_capacity_j_k,)
    capacity, latent, spring = model.heat_capacity_j_k, model.latent_j, model.spring
    d_sensible = power * dt_s / capacity
    if not env.phase_change:
        return (temp_k + d_sensible, xi, heat_front, cool_front, *tail)
    kin = transform(xi, heat_front, cool_front, temp_k + d_sensible, stress_pa, spring)
    if kin[0] != xi and latent:
        kin = latent_solve(model, temp_k, xi, heat_front, cool_front, stress_pa, d_sensible, kin)
    d_temp = d_sensible + latent * (kin[0] - xi) / capacity
    return (temp_k + d_temp, *kin, *tail)


def latent_solve(model: SmaModel, temp_k: float, xi: float, heat_front: float, cool_front: float, stress_pa: float,
                 d_sensible: float, kin: tuple[float, float, float]) -> tuple[float, float, float]:
    """Kinetic state at the root of f(d) = d - d_sensible - H_m (xi(T + d) - xi) / m c (increasing in d): first the
    root with xi linearised through the sensible-only step, then Illinois regula falsi on the bracket between the
    sensible-only step and the step with that step's full latent heat."""
    ratio, spring = model.latent_j / model.heat_capacity_j_k, model.spring

    def f(d: float) -> tuple[float, tuple[float, float, float]]:
        k = transform(xi, heat_front, cool_front, temp_k + d, stress_pa, spring)
        return d - d_sensible - ratio * (k[0] - xi), k

    a, fa = d_sensible, -ratio * (kin[0] - xi)  # f at the sensible-only step
    b = d_sensible + ratio * (kin[0] - xi)
    guess = d_sensible / (1.0 - ratio * (kin[0] - xi) / d_sensible)
    fg, kin_g = f(guess)
    if abs(fg) < LATENT_TOLERANCE_K:
        return kin_g
    fb, kin_b = f(b)
    if fb == 0.0 or fa * fb > 0.0:  # the latent step is already consistent
        return kin_b
    if fg * fa > 0.0:  # narrow the bracket to the guess
        a, fa = guess, fg
    else:
        b, fb = guess, fg
    side = 0
    for _ in range(LATENT_ITERATIONS):
        c = (a * fb - b * fa) / (fb - fa)
        fc, kin_c = f(c)
        if abs(fc) < LATENT_TOLERANCE_K or abs(b - a) < LATENT_TOLERANCE_K:
            return kin_c
        if fc * fb > 0.0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return kin_c
