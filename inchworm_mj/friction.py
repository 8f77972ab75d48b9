"""Direction-dependent stick/slip friction of a bristled foot (pure functions, no MuJoCo).

Coefficients come as triples ordered [forward, backward, sideways]; forward is sliding in +x,
the crawl direction. For a sliding direction (ux, uy) the coefficient interpolates on an
ellipse between the along-track value (forward or backward by the sign of ux) and the
sideways value, so any direction gets a well-defined limit.

Each foot is either *stuck* (held at its stick point by a constraint that supplies whatever
tangential force is needed) or *sliding* (Coulomb friction with the coefficient of the sliding
direction, falling from static to kinetic with speed along a Stribeck curve). A stuck foot
breaks away when the force needed to hold it exceeds the static limit for the direction it
would slide in, which is opposite to the holding force (its velocity is ~0 and carries no
direction); a sliding foot sticks again once its speed falls below a small threshold (its
contact friction is hard, MuJoCo's noslip pass, so a foot pushed by less than mu N stops).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from inchworm_mj.params import FootFriction

FORWARD, BACKWARD, SIDEWAYS = 0, 1, 2


def directional_coefficient(coeffs: tuple[float, float, float], ux: float, uy: float) -> float:
    """Friction coefficient for sliding along (ux, uy) (any length; zero gives the forward value)."""
    along = coeffs[FORWARD] if ux >= 0.0 else coeffs[BACKWARD]
    if uy == 0.0:
        return along
    side = coeffs[SIDEWAYS]
    # 1 / mu^2 = cos^2 / mu_along^2 + sin^2 / mu_side^2
    return math.hypot(ux, uy) / math.hypot(ux / along, uy / side)


class FootState(NamedTuple):
    """Stick/slip decision for one foot for the next step."""

    stuck: bool
    kinetic_mu: float  # coefficient the contact uses while sliding (0 while stuck)


STUCK = FootState(True, 0.0)


def next_state(
    foot: FootFriction,
    stuck: bool,
    hold_fx: float,
    hold_fy: float,
    normal_n: float,
    vx: float,
    vy: float,
    stick_speed: float,
    stribeck_speed: float,
) -> FootState:
    """Stick/slip state after one step.

    ``hold_fx, hold_fy``: tangential force (N) the stick constraint applies to a stuck foot;
    ``normal_n``: the foot's normal load (N); ``vx, vy``: velocity of the foot at its contact (m/s);
    ``stick_speed``: below it a sliding foot sticks again; ``stribeck_speed``: see
    :func:`sliding_coefficient` (m/s).
    """
    if stuck:
        # it would slide opposite to the force holding it
        limit = directional_coefficient(foot.static, -hold_fx, -hold_fy) * normal_n
        if normal_n > 0.0 and hold_fx * hold_fx + hold_fy * hold_fy <= limit * limit:
            return STUCK
        return FootState(False, sliding_coefficient(foot, -hold_fx, -hold_fy, 0.0, stribeck_speed))
    speed2 = vx * vx + vy * vy
    if normal_n > 0.0 and speed2 < stick_speed * stick_speed:
        return STUCK
    return FootState(False, sliding_coefficient(foot, vx, vy, math.sqrt(speed2), stribeck_speed))


def sliding_coefficient(foot: FootFriction, ux: float, uy: float, speed: float, stribeck_speed: float) -> float:
    """Friction of a foot sliding along (ux, uy) at ``speed`` (m/s): a Stribeck curve.

    mu = mu_k + (mu_s - mu_k) exp(-(v / v_s)^2): static at zero speed, kinetic well above the
    Stribeck speed v_s, so breaking away does not drop the force at once.
    """
    kinetic = directional_coefficient(foot.kinetic, ux, uy)
    static = directional_coefficient(foot.static, ux, uy)
    return kinetic + (static - kinetic) * math.exp(-((speed / stribeck_speed) ** 2))
