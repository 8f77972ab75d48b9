"""Direction-dependent stick/slip friction: the pure rule, and a foot block in MuJoCo."""

from __future__ import annotations

import math

import pytest

from inchworm_mj.friction import directional_coefficient, next_state, sliding_coefficient
from inchworm_mj.params import FootFriction, load_params
from inchworm_mj.tribometer import DIRECTIONS, creep_speed, ramp

FOOT = FootFriction(static=(0.6, 1.5, 1.0), kinetic=(0.5, 1.2, 0.8))
STICK, STRIBECK = 2e-5, 1e-3  # m/s


def test_coefficient_by_direction() -> None:
    assert directional_coefficient(FOOT.static, 1.0, 0.0) == 0.6
    assert directional_coefficient(FOOT.static, -2.0, 0.0) == 1.5
    assert directional_coefficient(FOOT.static, 0.0, -1.0) == pytest.approx(1.0)
    # the ellipse between along-track and sideways values: 1/mu^2 = cos^2/0.6^2 + sin^2/1.0^2
    mu = directional_coefficient(FOOT.static, 1.0, 1.0)
    assert mu == pytest.approx(1.0 / math.sqrt(0.5 / 0.36 + 0.5 / 1.0))


def test_stuck_foot_breaks_away_in_the_direction_it_is_pushed() -> None:
    n = 0.04
    # held by a backward force (pushed forward): the forward static limit 0.6 N applies
    assert next_state(FOOT, True, -0.023, 0.0, n, 0.0, 0.0, STICK, STRIBECK).stuck
    broke = next_state(FOOT, True, -0.025, 0.0, n, 0.0, 0.0, STICK, STRIBECK)
    assert not broke.stuck and broke.kinetic_mu == 0.6  # Stribeck: static at zero speed
    # held by a forward force (pushed backward): 1.5 N applies
    assert next_state(FOOT, True, 0.059, 0.0, n, 0.0, 0.0, STICK, STRIBECK).stuck
    assert not next_state(FOOT, True, 0.061, 0.0, n, 0.0, 0.0, STICK, STRIBECK).stuck


def test_stribeck_curve_falls_from_static_to_kinetic() -> None:
    mus = [sliding_coefficient(FOOT, 1.0, 0.0, v, STRIBECK) for v in (0.0, 0.5e-3, 1e-3, 3e-3)]
    assert mus[0] == 0.6 and mus[-1] == pytest.approx(0.5, abs=1e-4)
    assert mus == sorted(mus, reverse=True)
    assert mus[2] == pytest.approx(0.5 + 0.1 / math.e)


def test_lifted_foot_does_not_stick_and_slow_foot_sticks() -> None:
    assert not next_state(FOOT, True, 0.0, 0.0, 0.0, 0.0, 0.0, STICK, STRIBECK).stuck
    assert next_state(FOOT, False, 0.0, 0.0, 0.04, 1e-5, 0.0, STICK, STRIBECK).stuck
    sliding = next_state(FOOT, False, 0.0, 0.0, 0.04, -0.01, 0.0, STICK, STRIBECK)
    assert not sliding.stuck and sliding.kinetic_mu == pytest.approx(1.2)


@pytest.mark.parametrize("direction", list(DIRECTIONS))
@pytest.mark.parametrize("surface", ["sandpaper", "wood"])
def test_block_breaks_away_at_mu_n(surface: str, direction: str) -> None:
    """A foot block under a slowly ramped pull starts sliding at mu_s N (Coulomb), within 5 %."""
    p = load_params(overrides={"run": {"surface": surface}})
    r = ramp(p, direction)
    mu = p.surface.rear.static[list(DIRECTIONS).index(direction)]
    assert r.breakaway_force_n == pytest.approx(mu * r.normal_n, rel=0.05)
    assert r.normal_n == pytest.approx(1070 * 0.01**3 * 9.81, rel=0.01)  # the 1.05 g silicone cube


def test_forward_and_backward_differ_as_configured() -> None:
    p = load_params()
    fwd, back = ramp(p, "forward"), ramp(p, "backward")
    ratio = p.surface.rear.static[1] / p.surface.rear.static[0]
    assert back.breakaway_force_n / fwd.breakaway_force_n == pytest.approx(ratio, rel=0.05)


@pytest.mark.parametrize("direction", list(DIRECTIONS))
def test_no_creep_under_half_the_breakaway_load(direction: str) -> None:
    """MuJoCo's soft contacts alone creep at 50-155 um/s; the stick constraint must not creep."""
    speed = creep_speed(load_params(), direction, load_fraction=0.5, duration_s=60.0)
    assert abs(speed) < 0.5e-6
