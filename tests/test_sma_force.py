"""Force laws: the spring law, the paper's eq. 7 with the Table 2 presets, and the units study."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import (COILS, MEAN_COIL_D_M, SHEAR_MODULUS_A_PA, SHEAR_MODULUS_M_PA, TEN_G_N, WIRE_AREA_M2, WIRE_D_M,
                      sma_model)
from inchworm_mj.core.config import load_params
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.experiments.bench import table2_study
from inchworm_mj.core.params import PAPER_PRESETS
from inchworm_mj.core.sma.force import paper_strain, paper_stress

HOT_LENGTH_M, SET_M = 0.030, 0.020  # [paper] close-wound hot length, martensitic set (50 mm cold - 30 mm hot)
TABLE_2_6MM = (127.1, -4.0, -0.1, 6254.5, -249.0, 4.2)  # [paper] Table 2, 6 mm contraction: A1 A2 A3 B1 B2 B3


def test_eq_7_term_by_term() -> None:
    c = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)  # A1 A2 A3 B1 B2 B3
    e, t = 2.0, 10.0
    assert paper_stress(e, t, c) == 1 * e + 4 * t + 2 * e**2 + 5 * t * e + 3 * e**3 + 6 * t * e**2
    assert paper_strain(paper_stress(e, t, c), t, c, 1.9) == pytest.approx(e)


@given(length_mm=st.floats(30.0, 55.0), temp_c=st.floats(20.0, 150.0), xi=st.floats(0.0, 1.0),
       law=st.sampled_from(["spring", "paper"]))
def test_tension_line_is_the_local_force_law(length_mm, temp_c, xi, law) -> None:
    m = MODELS[law]
    length, temp = length_mm * 1e-3, temp_c + 273.15
    tension, slope = m.tension_line(length, temp, xi)
    h = 1e-7
    numeric = (m.tension_line(length + h, temp, xi)[0] - m.tension_line(length - h, temp, xi)[0]) / (2 * h)
    assert slope == pytest.approx(numeric, rel=1e-5, abs=1e-6)


@given(length_mm=st.floats(30.0, 55.0), temp_c=st.floats(20.0, 150.0), xi=st.floats(0.0, 1.0))
def test_forces_follow_the_stated_laws(length_mm, temp_c, xi) -> None:
    """Spring law: F = k(xi) (L - L_A - xi delta_L), k = xi k_M + (1 - xi) k_A, k = G d^4 / (8 D^3 n), 0 when
    slack; eq. 7: F = A_wire sigma(100 (L_ref - L) / L_ref, T in C) with Table 2's 6 mm row."""
    length = length_mm * 1e-3
    k_m, k_a = (g * WIRE_D_M**4 / (8 * MEAN_COIL_D_M**3 * COILS) for g in (SHEAR_MODULUS_M_PA, SHEAR_MODULUS_A_PA))
    spring = (xi * k_m + (1 - xi) * k_a) * (length - HOT_LENGTH_M - xi * SET_M)
    assert MODELS["spring"].force(length, xi, temp_c + 273.15) == pytest.approx(max(0.0, spring), rel=1e-9,
                                                                                 abs=1e-12)
    a1, a2, a3, b1, b2, b3 = TABLE_2_6MM
    e = 100 * (HOT_LENGTH_M + SET_M - length) / (HOT_LENGTH_M + SET_M)
    t = temp_c
    sigma = a1 * e + b1 * t + a2 * e**2 + b2 * t * e + a3 * e**3 + b3 * t * e**2
    assert MODELS["paper"].force(length, xi, temp_c + 273.15) == pytest.approx(max(0.0, WIRE_AREA_M2 * sigma),
                                                                                rel=1e-9, abs=1e-12)


MODELS = {"spring": sma_model(), "paper": sma_model(spring={"force_law": "paper"})}


@pytest.mark.parametrize("law", ["spring", "paper"])
def test_length_at_tension_inverts_the_force_law(law) -> None:
    m = MODELS[law]
    temp = 273.15 + 30.0
    length = m.length_at_tension(TEN_G_N, temp, 0.99, m.reference_length_m)
    assert m.force(length, 0.99, temp) == pytest.approx(TEN_G_N, rel=1e-9)


def test_paper_law_uses_the_preset_or_given_coefficients() -> None:
    m = sma_model(spring={"force_law": "paper", "paper_preset": "7mm_elongation"})
    assert m.paper_coefficients == PAPER_PRESETS["7mm_elongation"]
    given = sma_model(spring={"force_law": "paper", "paper_coefficients": [1, 2, 3, 4, 5, 6]})
    assert given.paper_coefficients == (1, 2, 3, 4, 5, 6)
    assert sma_model().paper_coefficients is None
    assert PAPER_PRESETS["6mm_contraction"] == TABLE_2_6MM


@pytest.mark.parametrize("override, field", [
    ({"force_law": "polynomial"}, "spring.force_law"), ({"kinetics": "brinson"}, "spring.kinetics"),
    ({"paper_preset": "8mm"}, "spring.paper_preset"), ({"paper_coefficients": [1, 2]}, "spring.paper_coefficients")])
def test_bad_force_law_settings_are_refused(override, field) -> None:
    with pytest.raises(ConfigError, match=field):
        load_params(overrides={"spring": override})


def test_units_of_table_2() -> None:
    """No interpretation reproduces the bench; the project's one gets the cold start right only."""
    m = MODELS["spring"]
    rows = table2_study(m)
    assert len(rows) == 3 * 2 * 2 * 2 * 6
    assert not any(r["reproduces"] for r in rows)
    ours = next(r for r in rows if (r["preset"], r["strain_unit"], r["temp_unit"], r["sigma"], r["strain_reading"])
                == ("6mm_contraction", "percent", "C", "tensile Pa", "contraction from cold"))
    assert abs(ours["cold_strain_pct"]) < 0.5  # sigma / B1 = (10 g / wire area) / 6254.5 = 20.0 C: zero strain at 20 C
    assert 45.0 < ours["branch_end_c"] < 55.0  # the fold: no equilibrium under 10 g above ~50 C
    assert 10.0 < ours["stroke_mm"] < 20.0  # most, not all, of the 20 mm stroke
    assert ours["shift_20g_k"] > 10.0  # 20 g moves the curve by ~20 K (physically ~0.02 K)


def test_robot_runs_with_the_paper_law() -> None:
    """Short gait with eq. 7: the hot spring contracts to coil-bind (not past it) and stays there."""
    p = load_params(overrides={"spring": {"force_law": "paper"},
                               "run": {"cycles": 1, "period_s": 60.0, "duty": 0.5}})
    from inchworm_mj.core.sim import simulate

    traj = simulate(p).trajectory
    length = traj.array("sma_length_m")
    assert length.min() > p.spring.austenite_length_m - 0.5e-3
    assert length[0] - length.min() > 5e-3
