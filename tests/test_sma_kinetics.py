"""Phase kinetics (Tanaka and Liang-Rogers): property tests over arbitrary temperature histories.

Each history is walked with :func:`transform` (the shipped C kinetics, ``SmaModel.transform``), carrying the
fraction and the branch fronts the way the simulator's state does.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import BRANCH_SHAPES
from inchworm_mj.core.config import load_params
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.params import KINETIC_LAWS as LAWS
from inchworm_mj.core.params import SpringParams
from inchworm_mj.core.sma.kinetics import INITIAL_MARTENSITE, cooling_progress, heating_progress
from inchworm_mj.core.sma.model import SmaModel

P = load_params().spring
THERMAL = load_params().thermal


@functools.lru_cache(maxsize=None)
def model_of(tt: SpringParams) -> SmaModel:
    return SmaModel.from_params(tt, THERMAL)


def transform(xi: float, heat_front: float, cool_front: float, temp_k: float, stress_pa: float,
              tt: SpringParams) -> tuple[float, float, float]:
    """The package's kinetics (the C law) for the spring ``tt``."""
    return model_of(tt).transform(xi, heat_front, cool_front, temp_k, stress_pa)
TTS = {law: dataclasses.replace(P, kinetics=law) for law in LAWS}
TT = TTS["tanaka"]
temps = st.floats(min_value=273.15, max_value=450.0)
fractions = st.floats(min_value=0.0, max_value=1.0)
stresses = st.floats(min_value=0.0, max_value=2e8)
laws = st.sampled_from(LAWS)
C_A_PA_K, C_M_PA_K = 8.0e6, 7.1e6  # [lit] Flexinol stress influence coefficients


def walk(xi: float, history: list[float], stress: float, tt: SpringParams) -> list[float]:
    """xi after each temperature of the history, starting with fronts at the first temperature."""
    fronts = (heating_progress(tt, history[0], stress), cooling_progress(tt, history[0], stress))
    out = [xi]
    for t in history[1:]:
        xi, *fronts = transform(xi, *fronts, t, stress, tt)
        out.append(xi)
    return out


def max_slope_per_k(tt: SpringParams) -> float:
    """Bound on |d xi / dT| of a branch started at a band edge (1/K)."""
    band = min(tt.austenite_finish_k - tt.austenite_start_k, tt.martensite_start_k - tt.martensite_finish_k)
    return (-math.log(0.01) if tt.kinetics == "tanaka" else math.pi / 2) / band


@given(law=laws, xi=fractions, history=st.lists(temps, min_size=2, max_size=40), stress=stresses)
def test_fraction_stays_in_unit_interval(law, xi, history, stress) -> None:
    assert all(0.0 <= x <= 1.0 for x in walk(xi, history, stress, TTS[law]))


@given(law=laws, xi=fractions, start=st.sampled_from([250.0, 500.0]), t=temps,
       step=st.floats(min_value=-1e-3, max_value=1e-3))
def test_fraction_is_continuous(law, xi, start, t, step) -> None:
    """From a state reached from below or above every band, a tiny step changes xi a little."""
    tt = TTS[law]
    _, before, after = walk(xi, [start, t, t + step], 0.0, tt)
    assert abs(after - before) <= max_slope_per_k(tt) * abs(step) + 1e-15


REGIONS = [(250.0, TT.martensite_finish_k), (TT.martensite_start_k, TT.austenite_start_k),
           (TT.austenite_finish_k, 500.0)]


@given(law=laws, xi=fractions, region=st.sampled_from(REGIONS),
       u=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20))
def test_unchanged_outside_the_bands(law, xi, region, u) -> None:
    lo, hi = region
    assert set(walk(xi, [lo + (hi - lo) * f for f in u], 0.0, TTS[law])) == {xi}


@given(law=laws, xi=fractions, ramp=st.lists(st.floats(min_value=0.0, max_value=5.0), min_size=1, max_size=40),
       start=temps, heating=st.booleans())
def test_monotone_on_monotone_temperature(law, xi, ramp, start, heating) -> None:
    sign = 1.0 if heating else -1.0
    history = [start]
    for dt in ramp:
        history.append(history[-1] + sign * dt)
    xs = walk(xi, history, 0.0, TTS[law])
    assert all((b <= a) if heating else (b >= a) for a, b in zip(xs, xs[1:]))


@settings(max_examples=200)
@given(law=laws, split=st.lists(st.floats(min_value=0.01, max_value=1.0), min_size=1, max_size=30),
       back_k=st.floats(min_value=0.0, max_value=8.0))
def test_partial_heating_reaches_the_same_fraction(law, split, back_k) -> None:
    """Stopping, cooling a little (above M_s) and reheating anywhere gives the same xi as one pass."""
    tt = TTS[law]
    a, b = tt.austenite_start_k - 5, tt.austenite_finish_k + 5
    total = sum(split)
    history, t = [a], a
    for s in split:
        t += (b - a) * s / total
        history += [t, t - back_k, t]
    assert walk(0.99, history, 0.0, tt)[-1] == pytest.approx(walk(0.99, [a, b], 0.0, tt)[-1], rel=1e-9, abs=1e-12)


@given(law=laws, u_rev=st.floats(min_value=0.05, max_value=0.95))
def test_reversal_restarts_from_the_fraction_reached(law, u_rev) -> None:
    """Heat part-way, cool through the whole martensite band, heat again: the new heating branch
    starts from the fraction reached on cooling, xi = xi_rev h(u) (no jump at A_s)."""
    tt = TTS[law]
    t_rev = tt.austenite_start_k + u_rev * (tt.austenite_finish_k - tt.austenite_start_k)
    m_mid = (tt.martensite_start_k + tt.martensite_finish_k) / 2
    xs = walk(1.0, [300.0, t_rev, m_mid, tt.austenite_start_k, tt.austenite_start_k + 0.5], 0.0, tt)
    xi_heated, xi_cooled, xi_at_as, xi_after = xs[1:]
    assert xi_heated == pytest.approx(BRANCH_SHAPES[law](u_rev))
    assert xi_cooled > xi_heated
    assert xi_at_as == xi_cooled
    band = tt.austenite_finish_k - tt.austenite_start_k
    assert xi_after == pytest.approx(xi_cooled * BRANCH_SHAPES[law](0.5 / band))


@given(law=laws, noise=st.lists(st.floats(min_value=-0.5, max_value=0.5), min_size=10, max_size=200))
def test_noisy_temperature_does_not_ratchet(law, noise) -> None:
    """A temperature wandering inside a band transforms only as far as its highest excursion."""
    tt = TTS[law]
    mid = (tt.austenite_start_k + tt.austenite_finish_k) / 2
    history = [300.0] + [mid + n for n in noise]
    final = walk(0.99, history, 0.0, tt)[-1]
    assert final == pytest.approx(walk(0.99, [300.0, max(history)], 0.0, tt)[-1], rel=1e-12)


@pytest.mark.parametrize("law, heated, cooled", [("tanaka", 0.01, 0.99), ("liang_rogers", 0.0, 1.0)])
def test_full_passes(law, heated, cooled) -> None:
    """Tanaka: eq. 15 (0.01 / 0.99 after full passes); Liang-Rogers: 0 / 1."""
    tt = TTS[law]
    assert walk(1.0, [300.0, 400.0], 0.0, tt)[-1] == pytest.approx(heated, abs=1e-12)
    assert walk(0.0, [400.0, 300.0], 0.0, tt)[-1] == pytest.approx(cooled, abs=1e-12)


@pytest.mark.parametrize("law", LAWS)
def test_stress_raises_transformation_temperatures(law) -> None:
    """eq. 11: the bands shift up by sigma / C: 50 MPa moves heating by 6.25 K and cooling by 7.04 K."""
    tt = TTS[law]
    stress = 50e6
    mid = (tt.austenite_start_k + tt.austenite_finish_k) / 2
    free = walk(1.0, [300.0, mid], 0.0, tt)[-1]
    assert walk(1.0, [300.0, mid], stress, tt)[-1] > free
    assert walk(1.0, [300.0, mid + stress / C_A_PA_K], stress, tt)[-1] == pytest.approx(free, rel=1e-9)
    m_mid = (tt.martensite_start_k + tt.martensite_finish_k) / 2
    cooled = walk(0.0, [400.0, m_mid], 0.0, tt)[-1]
    assert walk(0.0, [400.0, m_mid + stress / C_M_PA_K], stress, tt)[-1] == pytest.approx(cooled, rel=1e-9)


def test_unknown_law_is_refused() -> None:
    with pytest.raises(ConfigError, match="spring.kinetics.*allowed"):
        dataclasses.replace(P, kinetics="brinson")


def test_a_cold_spring_starts_where_a_full_cooling_pass_leaves_it() -> None:
    """INITIAL_MARTENSITE is eq. 15's full martensite: Tanaka's cooling pass from full austenite reaches it."""
    assert walk(0.0, [400.0, 250.0], 0.0, TTS["tanaka"])[-1] == pytest.approx(INITIAL_MARTENSITE, abs=1e-12)
