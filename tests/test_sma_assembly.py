"""External vs embedded assembly: the sleeve from material properties, and the slower cycle."""

from __future__ import annotations

import math

import pytest

from inchworm_mj.drive import Constant
from inchworm_mj.params import ConfigError, load_params
from inchworm_mj.sim import Simulation
from inchworm_mj.sma.bench import STANDARD_GRAVITY_M_S2, run_bench
from inchworm_mj.sma.cycle import sma_cycle_s
from inchworm_mj.sma.model import SmaModel


def model(assembly: str) -> SmaModel:
    p = load_params(overrides={"thermal": {"assembly": assembly}})
    return SmaModel.from_params(p.spring, p.thermal)


def test_sleeve_follows_the_material_properties() -> None:
    m = model("embedded")
    p = load_params()
    t, s, g = p.thermal, p.spring, m.geom
    volume = math.pi * t.silicone_diameter_m**2 / 4 * s.installed_length_m - g.wire_area_m2 * g.wire_length_m
    r_i = s.wire_diameter_m / 2
    r_o = math.sqrt(r_i**2 + volume / (math.pi * g.wire_length_m))
    sl = m.sleeve
    assert sl.heat_capacity_j_k == pytest.approx(t.silicone_density_kg_m3 * t.silicone_specific_heat_j_kgk * volume)
    assert sl.wire_conductance_w_k == pytest.approx(
        2 * math.pi * t.silicone_conductivity_w_mk * g.wire_length_m / math.log(r_o / r_i))
    # the silicone stores more heat than the wire and loses it through less conductance than the bare wire
    assert sl.heat_capacity_j_k > m.heat_capacity_j_k
    assert sl.air_conductance_w_k < m.conductance_w_k
    assert model("external").sleeve is None and model("external").state_size == 4 and m.state_size == 5


@pytest.mark.parametrize("current_a, factor", [(3.0, 1.0), (4.0, 1.5)])
def test_embedded_cycles_slower_than_external(current_a, factor) -> None:
    """At 4 A for 60 s (the paper's drive) markedly; at 3 A it transforms only part-way, less so."""
    cycles, peaks = {}, {}
    for assembly in ("external", "embedded"):
        run = run_bench(model(assembly), 0.010 * STANDARD_GRAVITY_M_S2, current_a, 60.0, 1500.0)
        cycles[assembly] = sma_cycle_s(run.t_s, run.current, run.xi)
        peaks[assembly] = run.temp_k.max()
    assert cycles["embedded"] > factor * cycles["external"]
    assert peaks["embedded"] < peaks["external"]  # the sleeve soaks up the heat


def test_embedded_robot_carries_the_sleeve_temperature() -> None:
    p = load_params(overrides={"thermal": {"assembly": "embedded"}, "run": {"settle_s": 0.2}})
    with Simulation(p, Constant(4.0)) as sim:
        adr = sim._act_adr
        assert sim.model.actuator_actnum[sim._actuator] == 5
        sim.advance_to(10.0)
        wire, sleeve = sim.data.act[adr], sim.data.act[adr + 4]
        assert wire > sleeve > p.thermal.ambient_k + 1.0


def test_sleeve_must_be_wider_than_the_coil() -> None:
    with pytest.raises(ConfigError, match="silicone_diameter_m"):
        p = load_params(overrides={"thermal": {"assembly": "embedded", "silicone_diameter_m": 0.005}})
        SmaModel.from_params(p.spring, p.thermal)


def test_unknown_assembly_is_refused() -> None:
    with pytest.raises(ConfigError, match="thermal.assembly"):
        load_params(overrides={"thermal": {"assembly": "glued"}})
