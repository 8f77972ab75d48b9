"""External vs embedded assembly: the sleeve from material properties, and the slower cycle."""

from __future__ import annotations

import pytest
from scipy.integrate import solve_ivp

from conftest import (AMBIENT_K, TEN_G_N, WIRE_HEAT_CAPACITY_J_K, Constant, SleeveReference, sma_model,
                      wire_resistance_ohm)
from inchworm_mj.core.config import load_params
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.sim import Simulation
from inchworm_mj.core.sma.bench import run_bench
from inchworm_mj.core.sma.cycle import sma_cycle_s
from inchworm_mj.core.sma.model import SmaModel


def test_wire_and_sleeve_temperatures_match_the_two_node_ode() -> None:
    """Phase frozen, 4 A for 60 s then 300 s off: wire and sleeve against solve_ivp of
    C_w dT/dt = I^2 R - G (T - T_s), C_s dT_s/dt = G (T - T_s) - loss_s(T_s), every constant stated here
    (silicone density, heat capacity, conductivity, sleeve size, convection, emissivity)."""
    m = sma_model(thermal={"assembly": "embedded", "phase_change": False})
    sl = SleeveReference(load_params().spring.installed_length_m)  # the sleeve spans the connectors [cal]
    power = 4.0**2 * wire_resistance_ohm(0.99)

    def rhs(t, y):
        conducted = sl.wire_conductance_w_k * (y[0] - y[1])
        return [((power if t < 60.0 else 0.0) - conducted) / WIRE_HEAT_CAPACITY_J_K,
                (conducted - sl.loss_w(y[1])) / sl.heat_capacity_j_k]

    ref = solve_ivp(rhs, (0.0, 360.0), [AMBIENT_K, AMBIENT_K], rtol=1e-9, atol=1e-9, max_step=0.1,
                    dense_output=True)
    dt, state = 0.005, m.initial_state(0.99)
    for k in range(1, 72001):
        state = m.step(state, 4.0 if k <= 12000 else 0.0, 0.029, 0.0, dt)
        if k % 6000 == 0:
            wire, sleeve = ref.sol(k * dt)
            assert state[0] == pytest.approx(wire, abs=0.01 * (wire - AMBIENT_K))
            assert state[4] == pytest.approx(sleeve, abs=0.01 * (sleeve - AMBIENT_K))
    # the silicone stores more heat than the wire and loses it through less conductance than the bare wire
    assert m.sleeve.heat_capacity_j_k > m.heat_capacity_j_k
    assert m.sleeve.air_conductance_w_k < m.conductance_w_k
    external = sma_model(thermal={"assembly": "external"})
    assert external.sleeve is None and external.state_size == 4 and m.state_size == 5


@pytest.mark.parametrize("current_a, factor", [(3.2, 1.0), (4.0, 1.5)])
def test_embedded_cycles_slower_than_external(current_a, factor) -> None:
    """At 4 A for 60 s (the paper's drive) markedly; at 3.2 A, where the embedded spring transforms only part-way
    (its sleeve keeps it within 2 K of A_s; at 3 A it would hardly leave martensite), less so."""
    cycles, peaks = {}, {}
    for assembly in ("external", "embedded"):
        run = run_bench(sma_model(thermal={"assembly": assembly}), TEN_G_N, current_a, 60.0, 1500.0)
        cycles[assembly] = sma_cycle_s(run.t_s, run.current, run.xi)
        peaks[assembly] = run.temp_k.max()
    assert cycles["embedded"] > factor * cycles["external"]
    assert peaks["embedded"] < peaks["external"]  # the sleeve soaks up the heat


def test_embedded_robot_carries_the_sleeve_temperature() -> None:
    p = load_params(overrides={"thermal": {"assembly": "embedded"}, "run": {"settle_s": 0.2}})
    with Simulation(p, Constant(4.0)) as sim:
        assert len(sim.spring.state()) == 5  # T, xi, the fronts and the sleeve's T
        sim.advance_to(10.0)
        wire, sleeve = sim.spring.state()[0], sim.spring.state()[4]
        assert wire > sleeve > p.thermal.ambient_k + 1.0


def test_sleeve_must_be_wider_than_the_coil() -> None:
    with pytest.raises(ConfigError, match="silicone_diameter_m"):
        p = load_params(overrides={"thermal": {"assembly": "embedded", "silicone_diameter_m": 0.005}})
        SmaModel.from_params(p.spring, p.thermal)


def test_unknown_assembly_is_refused() -> None:
    with pytest.raises(ConfigError, match="thermal.assembly"):
        load_params(overrides={"thermal": {"assembly": "glued"}})
