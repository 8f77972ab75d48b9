"""The bristled sole: its pure law against the rate law's closed forms and the published properties of
Maxwell-slip/Iwan models, the bristle mechanics against beam theory, the substrate engagement, and a foot
block in MuJoCo against the law's steady sliding, creep and pre-sliding.

Reference numbers are stated here (geometry, modulus, masses, the rate coefficient), not read from the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from conftest import FOOT_M, SILICONE_DENSITY_KG_M3, STANDARD_GRAVITY_M_S2
from inchworm_mj.core.config import load_params
from inchworm_mj.core.friction import (SoleLaw, bristle_stiffness, contact_age, directional_coefficient,
                                  engaged_coefficients, rate_coefficient, slip_speed, sole_step)
from inchworm_mj.tribometer import DIRECTIONS, creep_speed, drag, loop, ramp

STATIC, KINETIC = (0.6, 1.5, 1.0), (0.5, 1.2, 0.8)
REF_SPEED = 1e-3  # m/s: the coefficients' reference speed (sole.reference_speed_m_s)
PER_DECADE = 0.055  # [lit est] the tips' friction rises 5.5 % per decade of speed: middle of the 0.01-0.10 band
SLOW_RATE = 0.002 / math.log(10.0)  # per e-fold: a nearly rate-independent law (0.2 % per decade)
MEMORY, HEAL = 1.4e-4, 0.14  # the dwell peak's memory length (m) and healing time (s)
N = 0.04  # normal load, N
K = np.full(4, 10.0)  # a sole of 4 equal elements, 40 N/m in all, load shares 0.1 .. 0.4
W = np.array([0.1, 0.2, 0.3, 0.4])
FOOT_WEIGHT_N = SILICONE_DENSITY_KG_M3 * FOOT_M**3 * STANDARD_GRAVITY_M_S2  # a 10 mm silicone cube: 10.5 mN

# Shore 10A silicone and the documented bristle geometry (models/params.toml [sole], docs/friction.md)
E_SILICONE = 1.8e5  # Pa, small-strain modulus 0.15-0.22 MPa (mid value)
BRISTLES, LENGTH, BASE_R, TIP_R = 36, 1.5e-3, 0.5e-3, 0.1e-3


def law(per_decade: float = PER_DECADE, dwell: float = 0.0) -> SoleLaw:
    return SoleLaw(k=K, w=W, rows_x_m=np.zeros(1), row_bristles=1, bristle_length_m=LENGTH, damping_time_s=0.0,
                   rate=per_decade / math.log(10.0), ref_speed_m_s=REF_SPEED, dwell=dwell, heal_s=HEAL, memory_m=MEMORY,
                   held_slip_m_s=1e-6)


def log_law(mu_ref: float, speed: float, per_decade: float = PER_DECADE) -> float:
    """The rate law's logarithmic branch, written out: mu_ref (1 + b log10(v / v_ref))."""
    return mu_ref * (1.0 + per_decade * math.log10(speed / REF_SPEED))


def drive(sole: SoleLaw, path: list[tuple[float, float]], static=STATIC, kinetic=KINETIC, normal=N, dt=1.0,
          age_s=1e6) -> np.ndarray:
    """Move the contact point along ``path`` (m, 2-D points from the origin), one point per ``dt`` (s),
    from contacts ``age_s`` old; the force after each point."""
    z = np.zeros((len(sole.k), 2))
    age = np.full(len(sole.k), age_s)
    last = np.zeros(2)
    forces = []
    for point in path:
        d = np.asarray(point) - last
        fx, fy, _ = sole_step(z, age, sole.k, sole.w, static, kinetic, d[0], d[1], normal, dt, sole.rule())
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


def test_rate_law_rises_by_its_coefficient_per_decade() -> None:
    """Above the creep speed the law is mu_ref (1 + b log10(v / v_ref)) (Schallamach's thermally activated
    friction): mu_ref at the reference speed, b mu_ref more per decade."""
    rate = PER_DECADE / math.log(10.0)
    for speed in (1e-6, 1e-5, 1e-3, 1e-1, 10.0):
        assert rate_coefficient(0.5, rate, speed, REF_SPEED) == pytest.approx(log_law(0.5, speed), rel=1e-9)
    assert rate_coefficient(0.5, rate, 10 * REF_SPEED, REF_SPEED) - 0.5 == pytest.approx(0.5 * PER_DECADE, rel=1e-9)


def test_rate_law_has_no_static_limit() -> None:
    """Far below the creep speed v_ref exp(-1 / a) (a per e-fold) the sliding force falls linearly to zero:
    any load creeps, there is no force the tips hold without slipping."""
    rate = PER_DECADE / math.log(10.0)
    creep_speed_m_s = REF_SPEED * math.exp(-1.0 / rate)
    tiny = [1e-6 * creep_speed_m_s, 1e-4 * creep_speed_m_s]
    mus = [rate_coefficient(0.5, rate, v, REF_SPEED) for v in tiny]
    assert mus[1] / mus[0] == pytest.approx(100.0, rel=1e-6)
    assert rate_coefficient(0.5, rate, 0.0, REF_SPEED) == 0.0


@pytest.mark.parametrize("deflection, dt", [(1e-4, 2e-3), (3e-4, 2e-3), (2e-5, 0.05), (5e-3, 2e-3), (2.4e-4, 1e3)])
def test_slip_speed_balances_the_element(deflection: float, dt: float) -> None:
    """The backward-Euler slip speed s solves k (x - s dt) = F_a asinh(s / (2 v_ref) e^(mu_ref / A)), here by a
    bracketing root finder on the equation as written."""
    k, mu_ref, load = 10.0, 0.5, 0.4 * N
    a = PER_DECADE / math.log(10.0)
    scale = load * a * mu_ref

    def balance(s: float) -> float:
        return k * (deflection - s * dt) - scale * math.asinh(s / (2 * REF_SPEED) * math.exp(1.0 / a))

    expected = brentq(balance, 0.0, deflection / dt, xtol=1e-30, rtol=1e-13)
    assert slip_speed(deflection, k, scale, 1.0 / a, dt, REF_SPEED) == pytest.approx(expected, rel=1e-9, abs=1e-300)


@pytest.mark.parametrize("speed", [1e-5, 1e-3, 1e-1])
def test_steady_sliding_follows_the_rate_law(speed: float) -> None:
    """Dragged at a steady speed, the whole sole slides at N mu_ref (1 + b log10(v / v_ref)) (every element at the
    drag speed, sum of shares 1)."""
    step = 1e-5
    f = drive(law(), line(0.0, 5e-3, 501), dt=step / speed)[-1, 0]
    assert -f / N == pytest.approx(log_law(KINETIC[0], speed), rel=1e-6)


def test_held_element_relaxes_logarithmically() -> None:
    """An element loaded near its reference limit f_ref = w N mu_ref and then held still creeps on its spring:
    k dx/dt = -k s(f), whose log-branch solution is f(t) = f_ref - F_a ln(exp(-(f0 - f_ref) / F_a) + k v_ref t / F_a)
    (F_a = a f_ref, a per e-fold): the logarithmic stress relaxation of thermally activated friction."""
    a = PER_DECADE / math.log(10.0)
    sole = SoleLaw(k=np.array([10.0]), w=np.array([1.0]), rows_x_m=np.zeros(1), row_bristles=1, bristle_length_m=LENGTH,
                   damping_time_s=0.0, rate=a, ref_speed_m_s=REF_SPEED,
                   dwell=0.0, heal_s=HEAL, memory_m=MEMORY, held_slip_m_s=1e-6)
    f_ref = N * KINETIC[0]
    f_a = a * f_ref
    f0 = 0.97 * f_ref
    z, age = np.array([[f0 / 10.0, 0.0]]), np.array([1e6])
    t, dt, out = 0.0, 1e-3, []
    for _ in range(20000):  # 20 s
        fx, _, _ = sole_step(z, age, sole.k, sole.w, STATIC, KINETIC, 0.0, 0.0, N, dt, sole.rule())
        t += dt
        out.append((t, -fx))
    for t, f in out[99::2000]:
        expected = f_ref - f_a * math.log(math.exp(-(f0 - f_ref) / f_a) + 10.0 * REF_SPEED * t / f_a)
        assert f == pytest.approx(expected, rel=2e-4)
    assert out[-1][1] < 0.9 * f0  # it relaxed: no force is held forever


def test_contact_age_integrates_the_aging_law() -> None:
    """d theta / dt = 1 - v theta / D_c (Ruina 1983), integrated numerically, against the exact step."""
    from scipy.integrate import solve_ivp
    for theta0, v, dt in ((5.0, 2e-3, 1e-3), (0.01, 1e-4, 0.5), (1e3, 0.05, 0.01), (0.2, 0.0, 0.3)):
        ode = solve_ivp(lambda _t, th: 1.0 - v * th / MEMORY, (0.0, dt), [theta0], rtol=1e-11, atol=1e-14)
        assert contact_age(theta0, v * dt, dt, MEMORY) == pytest.approx(ode.y[0, -1], rel=1e-8)


def test_no_memory_by_default() -> None:
    """Without a dwell peak the tips' history does not matter: contacts set down an hour ago and fresh ones
    resist a drag alike (nothing but the element's own deflection holds a foot)."""
    path = line(0.0, 2e-3, 201)
    aged, fresh = drive(law(), path, dt=0.01, age_s=3600.0), drive(law(), path, dt=0.01, age_s=0.0)
    assert np.array_equal(aged, fresh)


def test_optional_dwell_peak_breaks_away_at_static_and_decays_to_kinetic() -> None:
    """With dwell_peak = 1, contacts aged far beyond the healing time break away near mu_s N when dragged at the
    reference speed, and once the tips have slid many memory lengths they are D_c / v old: the steady force keeps
    theta / (theta + t_h) of the dwell excess (aging law, Ruina 1983), half of it at v = D_c / t_h = 1 mm/s."""
    f = -drive(law(dwell=1.0), line(0.0, 5e-3, 501), dt=1e-5 / REF_SPEED, age_s=1e6)[:, 0] / N
    assert f.max() == pytest.approx(STATIC[0], rel=0.02)
    theta = MEMORY / REF_SPEED
    assert f[-1] == pytest.approx(KINETIC[0] + (STATIC[0] - KINETIC[0]) * theta / (theta + HEAL), rel=1e-3)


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
    """The sole's stiffness reaches the model from the silicone modulus and the bristle geometry, and its rate
    law from the stated rate coefficient and reference speed."""
    p = load_params()
    per_bristle = 1.0 / quad(lambda x: (LENGTH - x) ** 2 / (
        E_SILICONE * math.pi * (BASE_R + (TIP_R - BASE_R) * x / LENGTH) ** 4 / 4.0), 0.0, LENGTH)[0]
    sole = SoleLaw.from_params(p)
    assert sole.stiffness_n_m == pytest.approx(BRISTLES * per_bristle, rel=1e-6)
    assert 40.0 < sole.stiffness_n_m < 75.0  # the estimate for 25-50 bristles
    assert sole.w.sum() == pytest.approx(1.0)
    assert sole.sliding_coefficient(0.5, 10 * REF_SPEED) == pytest.approx(0.5 * (1 + PER_DECADE), rel=1e-9)
    assert sole.dwell == 0.0


def test_the_dwell_memory_is_the_tips_contact_diameter() -> None:
    """sole.slip_memory_m (used by the optional dwell peak) is the Hertz contact diameter 2 (3 F R / 4 E*)^(1/3)
    of a tip of radius 0.1 mm under its share of the robot's 8.3 g (81.6 mN on 2 x 36 bristles), E* = 4 E / 3 for
    incompressible silicone (Johnson 1985); its healing time is that over 1 mm/s."""
    per_tip = 81.6e-3 / (2 * BRISTLES)
    diameter = 2.0 * (3.0 * per_tip * TIP_R / (4.0 * (4.0 / 3.0) * E_SILICONE)) ** (1.0 / 3.0)
    sole = SoleLaw.from_params(load_params())
    assert sole.memory_m == pytest.approx(diameter, rel=0.05)
    assert sole.heal_s == pytest.approx(diameter / 1e-3, rel=0.05)


def test_virgin_curve_is_the_sum_of_clipped_elements() -> None:
    """A nearly rate-independent law dragged at the reference speed: monotonic loading from rest gives
    F(x) = sum min(k_i x, w_i mu N) (Iwan), then gross sliding at mu N."""
    xs = np.linspace(0.0, 3e-3, 301)[1:]
    sole = law(per_decade=0.002)
    f = drive(sole, [(x, 0.0) for x in xs], dt=1e-5 / REF_SPEED)[:, 0]
    expected = [sum(min(10.0 * x, wi * 0.5 * N) for wi in W) for x in xs]
    assert np.allclose(-f, expected, rtol=2e-3, atol=1e-7)
    assert -f[-1] == pytest.approx(0.5 * N, rel=1e-6)
    # pre-sliding ends where the strongest element slides: 0.4 * 0.5 * 0.04 N / 10 N/m = 0.8 mm
    assert sole.presliding_m(0.5 * N) == pytest.approx(0.8e-3)
    assert sole.virgin_force(0.5e-3, 0.5 * N) == pytest.approx(sum(min(10.0 * 0.5e-3, wi * 0.5 * N) for wi in W))


def test_masing_rule_and_closed_loops() -> None:
    """Symmetric limits, a nearly rate-independent law: after a reversal at (x_r, F_r) the branch is
    F_r - 2 F_v((x_r - x) / 2) (Masing); a cycle between two turning points closes (return-point memory)."""
    iso = (0.8, 0.8, 0.8)
    xr = 0.7e-3
    path = line(0.0, xr) + line(xr, -xr, 400) + line(-xr, xr, 400)
    f = -drive(law(per_decade=0.002), path, iso, iso, dt=3.5e-6 / REF_SPEED)[:, 0]
    fr = f[198]
    down = np.array([p[0] for p in path[199:598]])

    def virgin(x: float) -> float:
        return sum(min(10.0 * x, wi * 0.8 * N) for wi in W)

    assert np.allclose(f[199:598], [fr - 2.0 * virgin((xr - x) / 2.0) for x in down], atol=2e-3 * fr)
    assert f[-1] == pytest.approx(fr, rel=2e-3)  # back at x_r: the loop closes
    assert f[597] == pytest.approx(-fr, rel=2e-3)  # at -x_r: the loop is point-symmetric


def test_steady_sliding_opposes_the_motion_in_every_direction() -> None:
    """At the reference speed the sole slides at mu(u) N exactly against the motion, the coefficient of the
    direction u (elliptic between along-track and sideways)."""
    for angle in np.radians([0, 30, 90, 135, 180, 250]):
        u = np.array([math.cos(angle), math.sin(angle)])
        path = [tuple(u * s) for s in np.linspace(0.0, 5e-3, 200)[1:]]
        f = drive(law(), path, dt=(5e-3 / 199) / REF_SPEED)[-1]
        mu = directional_coefficient(KINETIC, u[0], u[1])
        assert np.linalg.norm(f) == pytest.approx(mu * N, rel=1e-6)
        assert np.dot(f, u) == pytest.approx(-mu * N, rel=1e-6)


def test_mirrored_coefficients_mirror_the_force() -> None:
    """Swapping forward and backward and dragging the mirrored path gives the mirrored force (bristles reversed)."""
    path = line(0.0, 1.5e-3, 150) + line(1.5e-3, -0.4e-3, 190) + [(-0.4e-3 + 1e-5 * i, 2e-5 * i) for i in range(50)]
    mirrored = [(-x, y) for x, y in path]
    swap = lambda t: (t[1], t[0], t[2])  # noqa: E731
    f = drive(law(), path, dt=0.02)
    g = drive(law(), mirrored, swap(STATIC), swap(KINETIC), dt=0.02)
    assert np.allclose(g, f * np.array([-1.0, 1.0]), rtol=1e-12, atol=1e-15)


def test_lifted_sole_carries_nothing() -> None:
    f = drive(law(), line(0.0, 1e-3), normal=0.0)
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


# the built-in surfaces' sourced middles (models/bands.toml): Rz and the flat-silicone kinetic coefficient
ROUGHNESS_M = {"wood": 13.75e-6, "paper": 15e-6, "sandpaper": 80e-6}
FLAT_KINETIC = {"wood": 0.65, "paper": 0.65, "sandpaper": 1.0}
MAX_ANISOTROPY, TIP_FRACTION = 0.185, 0.5


def test_built_in_surfaces_follow_their_roughness() -> None:
    """Tips of 0.1 mm radius catch on 130-grit sandpaper (Rz 80 um) far more than on paper (15 um) or wood
    (13.75 um); forward is half the flat-silicone kinetic middle (sandpaper 1.0, paper and wood 0.65)."""
    for name, rz in ROUGHNESS_M.items():
        s = load_params(overrides={"run": {"surface": name}}).surface.rear.kinetic
        assert s[0] == pytest.approx(TIP_FRACTION * FLAT_KINETIC[name])
        rho2 = (rz / TIP_R) ** 2
        assert s[1] / s[0] == pytest.approx(1 + MAX_ANISOTROPY * rho2 / (1 + rho2))


# -- the foot block in MuJoCo ---------------------------------------------------------------
@pytest.fixture(scope="module")
def sandpaper():
    return load_params(overrides={"run": {"surface": "sandpaper"}})


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_dragged_block_slides_at_the_rate_law(sandpaper, direction: str) -> None:
    """The lone foot dragged at 0.01, 0.1 and 1 mm/s (the drag test of a real foot) slides at
    mu_ref (1 + b log10(v / v_ref)) x its weight: the rate law reaches MuJoCo intact."""
    mu_ref = sandpaper.surface.rear.kinetic[list(DIRECTIONS).index(direction)]
    for speed in (1e-5, 1e-4, 1e-3):
        assert drag(sandpaper, direction, speed).mu_sliding == pytest.approx(log_law(mu_ref, speed), rel=2e-3)


def test_block_breaks_away_after_its_presliding(sandpaper) -> None:
    """A slowly pulled block slides grossly (every group's tips faster than 1 um/s) a little above the law's
    sliding force at 1 um/s (the groups that went first slip faster), after the pre-sliding of its most loaded
    group (share (1 + 0.3 * 0.8) / 5, stiffness k / 5, k the 36 bristles' stiffness)."""
    mu_held = log_law(sandpaper.surface.rear.kinetic[0], 1e-6)
    r = ramp(sandpaper, "forward")
    assert r.normal_n == pytest.approx(FOOT_WEIGHT_N, rel=1e-3)
    assert mu_held < r.breakaway_mu < 1.1 * mu_held
    k = BRISTLES * bristle_stiffness(E_SILICONE, LENGTH, BASE_R, TIP_R)
    assert r.presliding_m == pytest.approx(0.248 * mu_held * FOOT_WEIGHT_N / (k / 5), rel=0.12)


def test_block_creeps_at_the_rate_law_under_a_steady_load(sandpaper) -> None:
    """Held by a steady pull F, every group slips at the one speed whose sliding force is F:
    v = v_ref 10^((F / (mu_ref N) - 1) / b). At 90 % of the reference force that is 15 um/s; at 50 % nothing
    measurable (1e-12 m/s)."""
    mu_ref = sandpaper.surface.rear.kinetic[0]
    for fraction in (0.9, 0.95):
        expected = REF_SPEED * 10 ** ((fraction - 1.0) / PER_DECADE)
        assert creep_speed(sandpaper, "forward", fraction * mu_ref * FOOT_WEIGHT_N, 20.0) == pytest.approx(
            expected, rel=0.05)
    assert abs(creep_speed(sandpaper, "forward", 0.5 * mu_ref * FOOT_WEIGHT_N, 20.0)) < 1e-9


def test_block_loop_follows_the_law(sandpaper) -> None:
    """A load reversal at 90 % of breakaway (its least loaded bristle groups slide: a hysteresis loop) traces the
    law's rate-independent closed form within 5 % (the groups at their limit creep a little) and closes."""
    for direction in ("forward", "sideways"):
        lp = loop(sandpaper, direction)
        scale = np.max(np.abs(lp.force_n))
        assert np.max(np.abs(lp.force_n - lp.law_force_n)) < 0.05 * scale
        turn = int(np.argmax(lp.force_n[: len(lp.force_n) // 3]))
        assert lp.displacement_m[-1] == pytest.approx(lp.displacement_m[turn], abs=3e-6)  # back where it turned
