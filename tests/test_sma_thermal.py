"""Thermal balance (eq. 1) against the analytic first-order solution, and the spring geometry."""

from __future__ import annotations

import math

import pytest

from inchworm_mj.drive import Constant
from inchworm_mj.params import load_params
from inchworm_mj.sim import Simulation
from inchworm_mj.sma.model import SmaModel
from inchworm_mj.sma.spring import geometry
from inchworm_mj.sma.thermal import first_order_response

NO_PHASE = {"thermal": {"phase_change": False, "emissivity": 0.0}}


def test_spring_geometry_matches_hand_values() -> None:
    g = geometry(load_params().spring)
    assert g.mean_diameter_m == pytest.approx(0.005)
    assert g.wire_length_m == pytest.approx(30 * math.pi * 0.005)  # n pi D = 0.471 m
    assert g.mass_kg == pytest.approx(6450 * math.pi * 0.001**2 / 4 * g.wire_length_m)  # ~2.4 g
    assert 0.45 < g.resistance_martensite_ohm < 0.5 and 0.55 < g.resistance_austenite_ohm < 0.65
    assert g.wahl_factor == pytest.approx((4 * 5 - 1) / (4 * 5 - 4) + 0.615 / 5)
    # k_A = G d^4 / (8 D^3 n) = 28e9 * 1e-12 / (8 * 1.25e-7 * 30) = 0.933 N/mm
    assert g.rate_per_shear_modulus_m * 2.8e10 == pytest.approx(933.3, rel=1e-3)


def test_temperature_rise_matches_first_order_solution() -> None:
    p = load_params(overrides=NO_PHASE)
    sma = SmaModel.from_params(p.spring, p.thermal)
    current, xi, t0 = 2.0, 0.99, p.thermal.ambient_k
    r = sma.resistance(xi)
    steady = t0 + current**2 * r / sma.conductance_w_k
    tau = sma.heat_capacity_j_k / sma.conductance_w_k
    dt, state = 0.002, sma.initial_state(xi)
    for k in range(1, int(3 * tau / dt) + 1):
        state = sma.step(state, current, 0.036, 0.0, dt)
        if k % 5000 == 0:
            expected = first_order_response(k * dt, t0, steady, tau)
            assert abs(state[0] - expected) <= 0.01 * (expected - t0)
    assert state[1] == 0.99


def test_simulated_robot_heats_like_the_analytic_solution() -> None:
    """The same check through the MuJoCo actuator state (60 s of heating, phase frozen)."""
    p = load_params(overrides={**NO_PHASE, "run": {"settle_s": 0.2}})
    sma = SmaModel.from_params(p.spring, p.thermal)
    t0 = p.thermal.ambient_k
    steady = t0 + 3.0**2 * sma.resistance(0.99) / sma.conductance_w_k
    tau = sma.heat_capacity_j_k / sma.conductance_w_k
    with Simulation(p, Constant(3.0)) as sim:
        for t in (10.0, 30.0, 60.0):
            sim.advance_to(t)
            expected = first_order_response(sim.time_s, t0, steady, tau)
            assert abs(sim.sma_temp_k - expected) <= 0.01 * (expected - t0)


def test_latent_heat_slows_heating_through_the_band() -> None:
    p = load_params()
    with_latent = SmaModel.from_params(p.spring, p.thermal)
    without = SmaModel.from_params(p.spring, load_params(overrides={"thermal": {"latent_heat": False}}).thermal)

    def time_to(model: SmaModel, target_k: float) -> float:
        state, t = model.initial_state(0.99), 0.0
        while state[0] < target_k:
            state = model.step(state, 4.0, 0.036, 0.0, 0.01)
            t += 0.01
        return t

    af = p.spring.austenite_finish_k + 1
    assert time_to(with_latent, af) > time_to(without, af) + 1.0


def test_energy_balances_every_step() -> None:
    """m c dT = (I^2 R - losses) dt + H_m dxi, to round-off, through a transformation."""
    p = load_params()
    sma = SmaModel.from_params(p.spring, p.thermal)
    state, dt = sma.initial_state(0.99), 0.002
    for k in range(60000):
        current = 4.0 if k < 30000 else 0.0
        joule, to_air, _ = sma.heat_flows(state, current)
        new = sma.step(state, current, 0.036, 0.0, dt)
        lhs = sma.heat_capacity_j_k * (new[0] - state[0])
        assert lhs == pytest.approx((joule - to_air) * dt + sma.latent_j * (new[1] - state[1]), rel=1e-9, abs=1e-12)
        state = new
