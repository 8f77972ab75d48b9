"""Tanaka kinetics: property tests over arbitrary temperature histories, and the full passes."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inchworm_mj.params import load_params
from inchworm_mj.sma.kinetics import TransformationTemps, advance

P = load_params().spring
TT = TransformationTemps(P.austenite_start_k, P.austenite_finish_k, P.martensite_start_k,
                         P.martensite_finish_k, P.stress_coeff_austenite_pa_k, P.stress_coeff_martensite_pa_k)
temps = st.floats(min_value=273.15, max_value=450.0)
fractions = st.floats(min_value=0.0, max_value=1.0)
stresses = st.floats(min_value=0.0, max_value=2e8)


@given(xi=fractions, history=st.lists(temps, min_size=2, max_size=40), stress=stresses)
def test_fraction_stays_in_unit_interval(xi, history, stress) -> None:
    for a, b in zip(history, history[1:]):
        xi = advance(xi, a, b, stress, stress, TT)
        assert 0.0 <= xi <= 1.0


@given(xi=fractions, t=temps, stress=stresses, step=st.floats(min_value=-1e-3, max_value=1e-3))
def test_fraction_is_continuous(xi, t, stress, step) -> None:
    # |dxi/dT| <= max(a_A, |a_M|), so a tiny temperature step gives a tiny change
    bound = max(TT.a_austenite, -TT.a_martensite) * abs(step)
    assert abs(advance(xi, t, t + step, stress, stress, TT) - xi) <= bound + 1e-15


REGIONS = [(250.0, TT.martensite_finish_k), (TT.martensite_start_k, TT.austenite_start_k),
           (TT.austenite_finish_k, 500.0)]


@given(xi=fractions, region=st.sampled_from(REGIONS), u=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20))
def test_unchanged_outside_the_bands(xi, region, u) -> None:
    lo, hi = region
    history = [lo + (hi - lo) * f for f in u]
    for a, b in zip(history, history[1:]):
        assert advance(xi, a, b, 0.0, 0.0, TT) == xi


@given(xi=fractions, ramp=st.lists(st.floats(min_value=0.0, max_value=5.0), min_size=1, max_size=40),
       start=temps, heating=st.booleans())
def test_monotone_on_monotone_temperature(xi, ramp, start, heating) -> None:
    sign = 1.0 if heating else -1.0
    t = start
    for dt in ramp:
        new = advance(xi, t, t + sign * dt, 0.0, 0.0, TT)
        assert (new <= xi) if heating else (new >= xi)
        xi, t = new, t + sign * dt


@settings(max_examples=200)
@given(split=st.lists(st.floats(min_value=0.01, max_value=1.0), min_size=1, max_size=30))
def test_partial_heating_reaches_the_same_fraction(split) -> None:
    """Stopping and restarting a heating pass anywhere gives the same xi as one pass (no jumps)."""
    a, b = TT.austenite_start_k - 5, TT.austenite_finish_k + 5
    total = sum(split)
    xi, t = 0.99, a
    for s in split:
        t_next = t + (b - a) * s / total
        xi = advance(xi, t, t_next, 0.0, 0.0, TT)
        xi = advance(xi, t_next, t_next - 3.0, 0.0, 0.0, TT)  # cool a little (above Ms: no change)
        xi = advance(xi, t_next - 3.0, t_next, 0.0, 0.0, TT)
        t = t_next
    assert xi == pytest.approx(advance(0.99, a, b, 0.0, 0.0, TT), rel=1e-9)


def test_full_passes_follow_eq_15() -> None:
    heated = advance(1.0, 300.0, 400.0, 0.0, 0.0, TT)
    assert heated == pytest.approx(0.01)
    assert advance(0.0, 400.0, 300.0, 0.0, 0.0, TT) == pytest.approx(0.99)


def test_stress_raises_transformation_temperatures() -> None:
    """eq. 11: M_s and A_s shift up by sigma / C."""
    stress = 50e6  # shifts A_s by 6.25 K
    mid = (TT.austenite_start_k + TT.austenite_finish_k) / 2
    plain = advance(1.0, 300.0, mid, 0.0, 0.0, TT)
    loaded = advance(1.0, 300.0, mid, stress, stress, TT)
    assert loaded > plain
