"""The laws the package ships in C (``inchworm_mj/plugin/src``: the SMA spring's and the bristled sole's, called
through ctypes by :class:`inchworm_mj.core.sma.model.SmaModel` and :mod:`inchworm_mj.core.friction`) against the
Python they were ported from (``tests/reference``), on a few hundred random inputs each (seeded): every kinetic
law, force law and assembly, latent heat and phase change on and off, loads from 0 up, moves large and small,
lifted rows, the dwell peak on and off. They agree to rounding: the arithmetic is the same, the C only groups a
sum or two differently and takes libm's hypot where Python has its own.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from conftest import sma_model
from inchworm_mj.core import friction
from inchworm_mj.core.sma.model import SmaModel, constant_names
from reference import friction as ref_friction
from reference import sma as ref_sma

RTOL = 1e-12
CASES = 24  # per SMA configuration (32 of them): 768 steps
SOLE_CASES = 300
CONFIGS = list(itertools.product(("tanaka", "liang_rogers"), ("spring", "paper"), ("external", "embedded"),
                                 (True, False), (True, False)))


def configured(kinetics: str, force_law: str, assembly: str, latent: bool, phase_change: bool) -> SmaModel:
    return sma_model(spring={"kinetics": kinetics, "force_law": force_law},
                     thermal={"assembly": assembly, "latent_heat": latent, "phase_change": phase_change})


def random_state(rng: np.random.Generator, m: SmaModel) -> tuple[float, ...]:
    """A state anywhere in and around the bands: fronts as the kinetics could have left them."""
    temp = rng.uniform(290.0, 400.0)
    state = (temp, rng.uniform(0.0, 1.0), rng.choice([0.0, 1.0, rng.uniform(0.0, 1.0)]),
             rng.choice([0.0, 1.0, rng.uniform(0.0, 1.0)]))
    return state + ((temp - rng.uniform(0.0, 40.0),) if m.state_size == 5 else ())


def close(a, b, scale: float = 1.0) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL * np.maximum(np.abs(b), scale)))


def test_the_constants_are_the_c_laws_by_name() -> None:
    """SmaModel sets every constant the C law has and no other; the array is float64, C-ordered, in the library's
    order; the plugin config gives them back exactly, codes as words."""
    m = configured("liang_rogers", "paper", "embedded", True, True)
    names = constant_names()
    assert set(m.constants_by_name()) == set(names) and len(names) == len(set(names))
    assert m.constants.dtype == np.float64 and m.constants.flags.c_contiguous and m.constants.shape == (len(names),)
    by_name = dict(zip(names, m.constants.tolist()))
    assert by_name["reference_length_m"] == m.spring.austenite_length_m + m.spring.martensite_set_m
    assert by_name["stress_per_force_pa_n"] == m.stress(1.0)
    assert by_name["conductance_w_k"] == m.env.convection_w_m2k * m.geom.surface_m2
    config = m.plugin_config()
    assert list(config) == list(names)
    assert (config["kinetics"], config["force_law"], config["embedded"]) == ("liang_rogers", "paper", "embedded")
    assert all(float(config[n]) == by_name[n] for n in names if n not in ("kinetics", "force_law", "embedded"))
    external = configured("tanaka", "spring", "external", False, False).constants_by_name()
    assert external["embedded"] == 0 and external["kinetics"] == 0 and external["force_law"] == 0
    assert all(external[n] == 0.0 for n in names if n.startswith(("sleeve_", "paper_")))
    assert external["latent_j"] == 0.0 and external["phase_change"] == 0.0


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: "-".join(map(str, c)))
def test_the_sma_step_is_the_reference(config) -> None:
    """The step at a given stress and at a length (with and without a length rate), the kinetics and the tension
    line equal the reference's to rounding; the state keeps its size (4 external, 5 embedded)."""
    m = configured(*config)
    rng = np.random.default_rng(CONFIGS.index(config))
    latent_steps = 0
    for _ in range(CASES):
        state = random_state(rng, m)
        current = rng.choice([0.0, rng.uniform(0.0, 6.0)])
        stress = rng.choice([0.0, 10 ** rng.uniform(5.0, 8.5)])
        dt = 10 ** rng.uniform(-4.0, 0.0)
        got, want = m.step_at_stress(state, current, stress, dt), ref_sma.step_at_stress(m, state, current, stress, dt)
        assert len(got) == m.state_size and close(got, want), (state, current, stress, dt, got, want)
        latent_steps += got[1] != state[1]
        length = m.spring.installed_length_m * rng.uniform(0.7, 1.3)
        rate = rng.choice([0.0, rng.uniform(-0.05, 0.05)])
        got, want = m.step(state, current, length, rate, dt), ref_sma.step(m, state, current, length, rate, dt)
        assert len(got) == m.state_size and close(got, want), (state, current, length, rate, dt, got, want)
        temp, xi = state[0], state[1]
        assert close(m.tension_line(length, temp, xi), ref_sma.tension_line(m, length, temp, xi), scale=1e-9)
        assert close(m.transform(*state[1:4], temp, stress), ref_sma.transform(*state[1:4], temp, stress, m.spring))
    if config[4]:  # phase change on: some steps transformed
        assert latent_steps > 0


def random_rule(rng: np.random.Generator) -> tuple[float, ...]:
    return (rng.uniform(0.002, 0.1) / math.log(10.0), 10 ** rng.uniform(-4.0, -2.0),
            rng.choice([0.0, rng.uniform(0.0, 1.0)]), rng.uniform(0.01, 1.0), 10 ** rng.uniform(-5.0, -3.0),
            rng.choice([1e-6, 1e-5]), rng.choice([0.0, rng.uniform(1e-3, 0.05)]))


def test_the_sole_rows_step_is_the_reference() -> None:
    """Random soles in random states (rows 1-6 with some lifted, 1-8 elements) moved by random amounts (1 nm to
    1 mm) under loads from 0 up: deflections, ages and forces equal to rounding, the sliding count exactly."""
    rng = np.random.default_rng(33)
    slid = lifted = 0
    for _ in range(SOLE_CASES):
        rows, n = int(rng.integers(1, 7)), int(rng.integers(1, 9))
        k = rng.uniform(1.0, 20.0, n)
        w = rng.uniform(0.5, 1.5, n)
        w /= w.sum()
        kinetic = tuple(rng.uniform(0.2, 1.5, 3))
        static = tuple(mu * rng.uniform(1.0, 1.5) for mu in kinetic)
        z = rng.normal(0.0, 1e-4, (rows, n, 2)) * (rng.uniform(size=(rows, n, 1)) < 0.8)
        age = np.where(rng.uniform(size=(rows, n)) < 0.2, 0.0, 10 ** rng.uniform(-3.0, 4.0, (rows, n)))
        moves = rng.choice([-1.0, 1.0], (rows, 2)) * 10 ** rng.uniform(-9.0, -3.0, (rows, 2))
        moves[rng.uniform(size=(rows, 2)) < 0.2] = 0.0
        shares = np.where(rng.uniform(size=rows) < 0.25, 0.0, rng.uniform(0.1, 1.0, rows))
        shares /= max(shares.sum(), 1.0)
        normal = rng.choice([0.0, 10 ** rng.uniform(-4.0, -1.0)])
        dt, rule = 10 ** rng.uniform(-4.0, -1.0), random_rule(rng)
        z_c, age_c, f_c = z.copy(), age.copy(), np.zeros((rows, 2))
        z_r, age_r, f_r = z.copy(), age.copy(), np.zeros((rows, 2))
        s_c = friction.rows_step(z_c, age_c, k, w, static, kinetic, moves, shares, normal, dt, rule, f_c)
        s_r = ref_friction.rows_step(z_r, age_r, k, w, static, kinetic, moves, shares, normal, dt, rule, f_r)
        scale = max(np.abs(z).max(), np.abs(moves).max(), 1e-12)
        assert s_c == s_r
        assert close(z_c, z_r, scale=scale) and close(age_c, age_r, scale=dt)
        assert close(f_c, f_r, scale=k.max() * scale * (1.0 + rule[6] / dt))
        slid += s_c
        lifted += int((shares == 0.0).sum())
    assert slid > 0 and lifted > 0


def test_the_sole_pieces_are_the_reference() -> None:
    """Row shares, slip speed, contact age and the coefficient by direction on random inputs."""
    rng = np.random.default_rng(34)
    for _ in range(SOLE_CASES):
        rows = int(rng.integers(1, 7))
        heights = rng.uniform(-0.5e-3, 3e-3, rows)
        got, want = np.zeros(rows), np.zeros(rows)
        assert friction.row_shares(heights, 1.5e-3, got) == ref_friction.row_shares(heights, 1.5e-3, want)
        assert close(got, want)
        x, k, dt, v = 10 ** rng.uniform(-9.0, -3.0), rng.uniform(1.0, 20.0), 10 ** rng.uniform(-4, -1), 1e-3
        scale, ratio = rng.choice([0.0, 10 ** rng.uniform(-6.0, -2.0)]), rng.uniform(5.0, 500.0)
        assert close(friction.slip_speed(x, k, scale, ratio, dt, v), ref_friction.slip_speed(x, k, scale, ratio, dt, v),
                     scale=1e-300)
        age, slip, memory = 10 ** rng.uniform(-3, 4), rng.choice([0.0, 10 ** rng.uniform(-12, -3)]), 1.4e-4
        assert close(friction.contact_age(age, slip, dt, memory), ref_friction.contact_age(age, slip, dt, memory))
        coeffs, (ux, uy) = tuple(rng.uniform(0.2, 1.5, 3)), rng.normal(size=2) * rng.choice([0.0, 1.0], 2)
        assert close(friction.directional_coefficient(coeffs, ux, uy),
                     ref_friction.directional_coefficient(coeffs, ux, uy))
