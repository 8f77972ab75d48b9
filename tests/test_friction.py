"""The bristled sole: its pure law against the published properties of Maxwell-slip/Iwan models,
the bristle mechanics against beam theory, the substrate engagement, and a foot block in MuJoCo
against mu N, the law's closed form and the no-creep requirement.

Reference numbers are stated here (geometry, modulus, masses), not read from the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from inchworm_mj.friction import (SoleLaw, aged_coefficient, bristle_stiffness, contact_age, directional_coefficient,
                                  engaged_coefficients, sole_step)
from inchworm_mj.params import load_params
from inchworm_mj.tribometer import DIRECTIONS, creep_speed, loop, ramp

STATIC, KINETIC = (0.6, 1.5, 1.0), (0.5, 1.2, 0.8)
MEMORY = 1.4e-4  # m, the tips' memory length D_c
HEAL_AT_ONCE, HEAL_NEVER = 1e-12, 1e12  # healing times (s) that keep every contact static / kinetic
# a sole of 4 equal elements, 40 N/m in all, load shares 0.1 .. 0.4
LAW = SoleLaw(k=np.full(4, 10.0), w=np.array([0.1, 0.2, 0.3, 0.4]), damping_time_s=0.0, memory_m=MEMORY,
              stribeck_speed_m_s=1e-3)
N = 0.04  # normal load, N

# Shore 10A silicone and the documented bristle geometry (models/params.toml [sole], docs/friction.md)
E_SILICONE = 1.8e5  # Pa, small-strain modulus 0.15-0.22 MPa (mid value)
BRISTLES, LENGTH, BASE_R, TIP_R = 36, 1.5e-3, 0.5e-3, 0.1e-3
FOOT_MASS = 1070.0 * 0.01**3  # kg: a 10 mm silicone cube
G = 9.81


def drive(law: SoleLaw, path: list[tuple[float, float]], static=STATIC, kinetic=KINETIC, normal=N, heal_s=HEAL_AT_ONCE,
          dt=1.0, age_s=1e6):
    """Move the contact point along ``path`` (m, 2-D points from the origin), one point per ``dt`` (s),
    from contacts ``age_s`` old; the force after each point."""
    z = np.zeros((len(law.k), 2))
    age = np.full(len(law.k), age_s)
    last = np.zeros(2)
    forces = []
    for point in path:
        d = np.asarray(point) - last
        fx, fy, _ = sole_step(z, age, law.k, law.w, static, kinetic, d[0], d[1], normal, dt, MEMORY, heal_s, 0.0)
        forces.append((fx, fy))
        last = np.asarray(point, dtype=float)
    return np.array(forces)


def line(x0: float, x1: float, n: int = 200) -> list[tuple[float, float]]:
    return [(x, 0.0) for x in np.linspace(x0, x1, n)[1:]]


def test_coefficient_by_direction() -> None:
    assert directional_coefficient(STATIC, 1.0, 0.0) == 0.6
    assert directional_coefficient(STATIC, -2.0, 0.0) == 1.5
    assert directional_coefficient(STATIC, 0.0, -1.0) == pytest.approx(1.0)
    # the ellipse between along-track and sideways values: 1/mu^2 = cos^2/0.6^2 + sin^2/1.0^2
    assert directional_coefficient(STATIC, 1.0, 1.0) == pytest.approx(1.0 / math.sqrt(0.5 / 0.36 + 0.5 / 1.0))


def test_contact_age_integrates_the_aging_law() -> None:
    """d theta / dt = 1 - v theta / D_c (Ruina 1983), integrated numerically, against the exact step."""
    from scipy.integrate import solve_ivp
    for theta0, v, dt in ((5.0, 2e-3, 1e-3), (0.01, 1e-4, 0.5), (1e3, 0.05, 0.01), (0.2, 0.0, 0.3)):
        ode = solve_ivp(lambda _t, th: 1.0 - v * th / MEMORY, (0.0, dt), [theta0], rtol=1e-11, atol=1e-14)
        assert contact_age(theta0, v * dt, dt, MEMORY) == pytest.approx(ode.y[0, -1], rel=1e-8)


def test_aged_coefficient_runs_from_kinetic_to_static() -> None:
    """Fresh contacts slide at mu_k, aged ones hold at mu_s, contacts as old as the healing time halfway."""
    assert aged_coefficient(STATIC, KINETIC, 1.0, 0.0, 0.0, 0.14) == 0.5
    assert aged_coefficient(STATIC, KINETIC, 1.0, 0.0, 1e9, 0.14) == pytest.approx(0.6)
    assert aged_coefficient(STATIC, KINETIC, -1.0, 0.0, 0.14, 0.14) == pytest.approx(0.5 * (1.5 + 1.2))


def test_steady_sliding_follows_a_stribeck_curve() -> None:
    """Dragged at a steady speed v for many memory lengths, the sole slides at mu_k + (mu_s - mu_k) / (1 + v / v_s),
    v_s = D_c / t_h: half the static excess is left at v = v_s, nearly all of it at v << v_s, none at v >> v_s."""
    heal = 0.14  # s: v_s = 1 mm/s
    for v, excess in ((1e-3, 0.5), (1e-5, 1.0 / 1.01), (0.1, 1.0 / 101.0)):
        dt = 1e-5 / v  # 10 um a step, 5 mm in all: 36 memory lengths
        f = drive(LAW, line(0.0, 5e-3, 501), heal_s=heal, dt=dt)[-1, 0]
        assert -f / N == pytest.approx(0.5 + 0.1 * excess, rel=1e-3)


def test_static_friction_grows_with_hold_time() -> None:
    """Slide, stop, hold for t, pull again: the breakaway peak rises with t towards mu_s N (aging;
    Dieterich 1972), from the age D_c / v the sliding left: theta = D_c / v + t."""
    heal, v, step = 0.14, 1e-3, 1e-5
    peaks = []
    for hold in (0.0, 0.14, 1.4, 14.0):
        path = line(0.0, 5e-3, 501) + [(5e-3, 0.0)] + line(5e-3, 6e-3, 101)
        dts = [step / v] * 500 + [hold] + [step / v] * 100
        z, age = np.zeros((4, 2)), np.full(4, 10.0)  # aged 10 s: forgotten after ln(10 / 0.14) = 4.3 D_c of slip
        last, forces = 0.0, []
        for (x, _), dt in zip(path, dts):
            forces.append(-sole_step(z, age, LAW.k, LAW.w, STATIC, KINETIC, x - last, 0.0, N, max(dt, 1e-9), MEMORY,
                                     heal, 0.0)[0])
            last = x
        peaks.append(max(forces[501:]))
        theta = MEMORY / v + hold
        assert peaks[-1] / N == pytest.approx(0.5 + 0.1 * theta / (theta + heal), rel=2e-3)
    assert peaks == sorted(peaks)


def test_sliding_is_steady_where_the_bristles_outweigh_the_weakening() -> None:
    """One element of stiffness k whose base is driven at constant speed (a spring-slider): with k D_c well above
    (mu_s - mu_k) N / 4 (the critical stiffness of the aging law at v = v_s, Ruina 1983) the force
    settles without stick-slip."""
    heal = 0.14
    k = 10.0  # N/m: k D_c = 1.4 mN against (0.6 - 0.5) N / 4 = 1 mN
    z, age = np.zeros((1, 2)), np.full(1, 1e6)
    forces = []
    for _ in range(20000):  # 1 mm/s for 20 s: 1 ms steps
        forces.append(-sole_step(z, age, np.array([k]), np.array([1.0]), STATIC, KINETIC, 1e-6, 0.0, N, 1e-3, MEMORY,
                                 heal, 0.0)[0])
    tail = np.array(forces[10000:])
    assert np.ptp(tail) < 1e-3 * tail.mean()
    assert tail.mean() / N == pytest.approx(0.55, rel=1e-3)


def test_tapered_bristle_stiffness_is_the_beam_integral() -> None:
    """Tip compliance of a cone: integral of (L - x)^2 / (E I(x)) dx, I = pi r(x)^4 / 4, r linear."""
    def integrand(x: float) -> float:
        r = BASE_R + (TIP_R - BASE_R) * x / LENGTH
        return (LENGTH - x) ** 2 / (E_SILICONE * math.pi * r**4 / 4.0)

    compliance, _ = quad(integrand, 0.0, LENGTH)
    assert bristle_stiffness(E_SILICONE, LENGTH, BASE_R, TIP_R) == pytest.approx(1.0 / compliance, rel=1e-9)
    # a cylinder (R = r) is the textbook cantilever 3 E I / L^3
    assert bristle_stiffness(E_SILICONE, LENGTH, BASE_R, BASE_R) == pytest.approx(
        3 * E_SILICONE * math.pi * BASE_R**4 / 4 / LENGTH**3)


def test_the_built_in_sole_is_its_bristles() -> None:
    """The sole's stiffness reaches the model from the silicone modulus and the bristle geometry."""
    p = load_params()
    per_bristle = 1.0 / quad(lambda x: (LENGTH - x) ** 2 / (
        E_SILICONE * math.pi * (BASE_R + (TIP_R - BASE_R) * x / LENGTH) ** 4 / 4.0), 0.0, LENGTH)[0]
    law = SoleLaw.from_params(p)
    assert law.stiffness_n_m == pytest.approx(BRISTLES * per_bristle, rel=1e-6)
    assert 40.0 < law.stiffness_n_m < 75.0  # the estimate for 25-50 bristles
    assert law.w.sum() == pytest.approx(1.0)


def test_the_tips_memory_is_their_contact_diameter() -> None:
    """sole.slip_memory_m is D_c ~ the contact size: the Hertz contact diameter 2 (3 F R / 4 E*)^(1/3) of a
    tip of radius 0.1 mm under its share of the robot's 8.3 g (81.6 mN on 2 x 36 bristles), E* = 4 E / 3
    for incompressible silicone (Johnson 1985)."""
    per_tip = 81.6e-3 / (2 * BRISTLES)
    diameter = 2.0 * (3.0 * per_tip * TIP_R / (4.0 * (4.0 / 3.0) * E_SILICONE)) ** (1.0 / 3.0)
    p = load_params()
    assert SoleLaw.from_params(p).memory_m == pytest.approx(diameter, rel=0.05)
    assert SoleLaw.from_params(p).heal_s == pytest.approx(diameter / 1e-3, rel=0.05)  # v_s 1 mm/s


def test_virgin_curve_is_the_sum_of_clipped_elements() -> None:
    """Monotonic loading from rest: F(x) = sum min(k_i x, w_i mu_s N), then gross sliding at mu_s N."""
    xs = np.linspace(0.0, 3e-3, 301)[1:]
    f = drive(LAW, [(x, 0.0) for x in xs])[:, 0]
    expected = [sum(min(10.0 * x, wi * 0.6 * N) for wi in (0.1, 0.2, 0.3, 0.4)) for x in xs]
    assert np.allclose(-f, expected, rtol=1e-9, atol=1e-12)
    assert -f[-1] == pytest.approx(0.6 * N)  # sliding force = the static (zero-speed) limit
    # pre-sliding ends where the strongest element slides: 0.4 * 0.6 * 0.04 N / 10 N/m = 0.96 mm
    assert LAW.presliding_m(0.6 * N) == pytest.approx(0.96e-3)
    assert LAW.virgin_force(0.5e-3, 0.6 * N) == pytest.approx(
        sum(min(10.0 * 0.5e-3, wi * 0.6 * N) for wi in (0.1, 0.2, 0.3, 0.4)))


def test_masing_rule_and_closed_loops() -> None:
    """Symmetric limits: after a reversal at (x_r, F_r) the branch is F_r - 2 F_v((x_r - x) / 2) (Masing);
    a cycle between two turning points closes (return-point memory)."""
    iso = (0.8, 0.8, 0.8)
    xr = 0.7e-3
    path = line(0.0, xr) + line(xr, -xr, 400) + line(-xr, xr, 400)
    f = -drive(LAW, path, iso, iso)[:, 0]
    fr = f[198]
    down = np.array([p[0] for p in path[199:598]])

    def virgin(x: float) -> float:
        return sum(min(10.0 * x, wi * 0.8 * N) for wi in (0.1, 0.2, 0.3, 0.4))

    assert np.allclose(f[199:598], [fr - 2.0 * virgin((xr - x) / 2.0) for x in down], atol=1e-12)
    assert f[-1] == pytest.approx(fr, abs=1e-12)  # back at x_r: the loop closes
    assert f[597] == pytest.approx(-fr, abs=1e-12)  # at -x_r: the loop is point-symmetric


def test_steady_sliding_opposes_the_motion_at_the_limit_in_every_direction() -> None:
    for angle in np.radians([0, 30, 90, 135, 180, 250]):
        u = np.array([math.cos(angle), math.sin(angle)])
        path = [tuple(u * s) for s in np.linspace(0.0, 5e-3, 200)[1:]]
        for heal, coeffs in ((HEAL_AT_ONCE, STATIC), (HEAL_NEVER, KINETIC)):  # contacts that heal at once / never
            f = drive(LAW, path, heal_s=heal)[-1]
            mu = directional_coefficient(coeffs, u[0], u[1])
            assert np.linalg.norm(f) == pytest.approx(mu * N, rel=1e-9)
            assert np.dot(f, u) == pytest.approx(-mu * N, rel=1e-9)  # exactly against the motion


def test_lifted_sole_carries_nothing() -> None:
    f = drive(LAW, line(0.0, 1e-3), normal=0.0)
    assert np.all(f == 0.0)


def test_engagement_follows_roughness_against_tip_size() -> None:
    """Smooth: isotropic at the tips' coefficient. Rough (roughness >> tip): backward = (1 + max) forward.
    rho = 1: half engaged."""
    assert engaged_coefficients(0.8, 0.0, 1e-4, 0.27, 0.5) == (0.4, 0.4, 0.4)
    fwd, back, side = engaged_coefficients(0.8, 1e-4, 1e-4, 0.27, 0.5)
    assert (fwd, back, side) == pytest.approx((0.4, 0.4 * 1.135, 0.4 * 1.0675))
    assert engaged_coefficients(0.8, 1.0, 1e-4, 0.27, 1.0)[1] == pytest.approx(0.8 * 1.27, rel=1e-6)
    backs = [engaged_coefficients(0.8, r, 1e-4, 0.27, 0.5)[1] for r in (1e-6, 1e-5, 5e-5, 1e-4, 3e-4)]
    assert backs == sorted(backs)


def test_built_in_surfaces_follow_their_roughness() -> None:
    """Tips of 0.1 mm radius on 130-grit sandpaper (Rz 80 um) catch far more than on paper (15 um) or
    wood (20 um); forward is half the flat-silicone mid-band (sandpaper 1.25, paper and wood 0.85)."""
    ratio = {}
    for name, flat in (("wood", 0.85), ("paper", 0.85), ("sandpaper", 1.25)):
        s = load_params(overrides={"run": {"surface": name}}).surface.rear.static
        assert s[0] == pytest.approx(0.5 * flat)
        ratio[name] = s[1] / s[0]
    rho2 = (80e-6 / 1e-4) ** 2
    assert ratio["sandpaper"] == pytest.approx(1 + 0.27 * rho2 / (1 + rho2))
    assert ratio["paper"] < ratio["wood"] < 1.02 < ratio["sandpaper"]


# -- the foot block in MuJoCo ---------------------------------------------------------------
@pytest.fixture(scope="module")
def sandpaper():
    return load_params(overrides={"run": {"surface": "sandpaper"}})


@pytest.mark.parametrize("direction", list(DIRECTIONS))
def test_block_breaks_away_at_mu_n_after_its_presliding(sandpaper, direction: str) -> None:
    """A slowly pulled block starts sliding at mu_s N (N = the cube's weight) after pre-sliding mu N k-weighted."""
    r = ramp(sandpaper, direction)
    mu = sandpaper.surface.rear.static[list(DIRECTIONS).index(direction)]
    assert r.normal_n == pytest.approx(FOOT_MASS * G, rel=1e-6)
    assert r.breakaway_force_n == pytest.approx(mu * FOOT_MASS * G, rel=0.03)
    # pre-sliding ends when the most loaded element (share (1 + 0.3 * 0.8) / 5 of 5) slides:
    # x = 0.248 * mu N / (k / 5), k the 36 bristles' stiffness
    k = BRISTLES * bristle_stiffness(E_SILICONE, LENGTH, BASE_R, TIP_R)
    assert r.presliding_m == pytest.approx(0.248 * mu * FOOT_MASS * G / (k / 5), rel=0.12)
    assert r.kinetic_mu == pytest.approx(sandpaper.surface.rear.kinetic[list(DIRECTIONS).index(direction)], rel=0.02)


def test_block_loop_follows_the_law(sandpaper) -> None:
    """A load reversal at 90 % of the smaller limit (its least loaded bristle groups slide: a hysteresis loop)
    traces the law's closed form within 2 % and closes."""
    for direction in ("forward", "sideways"):
        lp = loop(sandpaper, direction)
        scale = np.max(np.abs(lp.force_n))
        assert np.max(np.abs(lp.force_n - lp.law_force_n)) < 0.02 * scale
        turn = int(np.argmax(lp.force_n[: len(lp.force_n) // 3]))
        assert lp.displacement_m[-1] == pytest.approx(lp.displacement_m[turn], abs=2e-6)  # back where it turned
        # a loop, not a line: at zero force the foot sits on opposite sides going down and coming up
        bottom = int(np.argmin(lp.force_n))
        down = lp.displacement_m[turn + int(np.argmax(lp.force_n[turn:bottom] <= 0.0))]
        up = lp.displacement_m[bottom + int(np.argmax(lp.force_n[bottom:] >= 0.0))]
        assert down - up > 2e-6


@pytest.mark.parametrize("direction", list(DIRECTIONS))
def test_no_creep_under_half_the_breakaway_load(sandpaper, direction: str) -> None:
    """MuJoCo's soft contacts alone creep at 50-155 um/s; the sole must hold still (< 0.5 um/s)."""
    assert abs(creep_speed(sandpaper, direction, load_fraction=0.5, duration_s=20.0)) < 0.5e-6
