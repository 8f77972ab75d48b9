"""The robot in MuJoCo: determinism, stationarity when held hot, stage kinematics, blow-up errors."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import Constant
from inchworm_mj.core.config import load_params
from inchworm_mj.core.drive import SquareWave
from inchworm_mj.core.errors import ConfigError, SimulationError
from inchworm_mj.core.sim import Simulation, simulate


def test_square_wave() -> None:
    w = SquareWave(4.0, 0.25, 240.0)
    assert [w.current(t) for t in (-1.0, 0.0, 59.9, 60.0, 239.9, 240.0)] == [0.0, 4.0, 4.0, 0.0, 0.0, 4.0]
    assert w.switch_times(480.0) == [(0.0, 4.0), (60.0, 0.0), (240.0, 4.0), (300.0, 0.0)]


def test_same_inputs_same_outputs_bit_for_bit() -> None:
    p = load_params(overrides={"run": {"cycles": 1, "period_s": 20.0, "duty": 0.5}})
    a, b = simulate(p), simulate(p)
    assert a.trajectory.rows == b.trajectory.rows


def test_a_sample_names_the_state_it_records() -> None:
    """Each field of a sample is the state of that name: the feet by name, the spring, the centre of mass."""
    with Simulation(load_params(overrides={"run": {"settle_s": 0.2}}), Constant(4.0)) as sim:
        sim.advance_to(2.0)
        sample = sim.sample()
        rear, front = sim.foot("rear"), sim.foot("front")
        assert sim.feet == [rear, front] and rear is not front
        assert sample.t_s == sim.time_s and sample.current_a == 4.0 and sample.sma_temp_k == sim.sma_temp_k
        assert (sample.rear_x_m, sample.front_x_m) == (sim.foot_x_m("rear"), sim.foot_x_m("front"))
        assert sample.rear_x_m < sample.com_x_m == sim.com_x_m < sample.front_x_m
        assert sample.rear_z_m == sim.data.site_xpos[rear.site, 2]
        assert (sample.rear_stuck, sample.front_bristles_touching) == (float(not rear.sliding),
                                                                       float(front.bristles_touching))


@pytest.mark.slow
def test_robot_held_hot_stays_put() -> None:
    """Heated at a constant current until the temperature settles, the feet move < 0.02 mm in 90 s (every step
    taken: resting would hold them by construction)."""
    p = load_params(overrides={"run": {"settle_s": 0.5}, "contact": {"rest_speed_m_s": 0.0}})
    with Simulation(p, Constant(2.5)) as sim:
        sim.advance_to(300.0)  # > 6 thermal time constants
        temp = sim.sma_temp_k
        assert sim.martensite_frac < 0.02  # austenite: the spring holds the arch
        start = [sim.foot_x_m("rear"), sim.foot_x_m("front")]
        sim.advance_to(390.0)
        assert abs(sim.sma_temp_k - temp) < 0.5
        moved = np.abs(np.array([sim.foot_x_m("rear"), sim.foot_x_m("front")]) - start)
        assert moved.max() < 0.02e-3


@pytest.mark.xdist_group("paper_cycle")  # shares the session's one cycle with the other users of it
def test_stage_kinematics_follow_table_1(paper_cycle) -> None:
    """Heating: rear foot forward, front foot holds (on sandpaper it tips onto its outer edge and gives back the
    deflection of the bristle rows it stands on, a fraction of the rear foot's travel)."""
    r = paper_cycle
    p = r.params
    t, com = r.trajectory.array("t_s"), r.trajectory.array("com_x_m")
    rear, front = r.trajectory.array("rear_x_m"), r.trajectory.array("front_x_m")
    on = int(np.searchsorted(t, p.run.duty * p.run.period_s))
    assert rear[on] - rear[0] > 5e-3  # rear foot pulled forward
    assert abs(front[on] - front[0]) < 0.2 * (rear[on] - rear[0])  # front foot held
    assert front[-1] - front[on] > 5e-3  # front foot pushed forward while cooling
    heat_crawl, cool_crawl = com[on] - com[0], com[-1] - com[on]
    assert cool_crawl > 0 and heat_crawl > 0
    # spring: contracted at switch-off, back to martensite before the next period
    assert r.trajectory.array("sma_length_m")[on] < p.spring.austenite_length_m + 0.5e-3
    assert r.trajectory.array("martensite_frac")[-1] > 0.95


def test_blow_up_is_reported_with_the_parameter_to_change() -> None:
    p = load_params(overrides={"contact": {"timestep_s": 0.01, "contact_timeconst_s": 0.02},
                               "run": {"cycles": 1, "period_s": 60.0, "duty": 0.5}})
    with pytest.raises((SimulationError, ConfigError), match="timestep_s"):
        simulate(p)


def test_soles_advance_only_in_the_robots_own_steps() -> None:
    """An ``mj_forward`` from outside (a viewer, dm_control's Physics) runs the plugins' compute too; it must
    not move the soles' elements (the plugin commits its state only at the end of ``mj_step``). A step does."""
    import mujoco

    every_step = {"run": {"settle_s": 0.5}, "contact": {"rest_speed_m_s": 0.0}}  # steps taken even at rest
    with Simulation(load_params(overrides=every_step), Constant(4.0)) as sim:
        sim.advance_to(19.5)  # heated: the spring pulls and the soles' elements are deflected
        feet = sim.feet
        before = [f.z.copy() for f in feet]
        for _ in range(3):
            mujoco.mj_forward(sim.model, sim.data)
        assert all(np.array_equal(f.z, b) for f, b in zip(feet, before))
        sim.step(5)
        assert any(not np.array_equal(f.z, b) for f, b in zip(feet, before))


WOOD = {"run": {"cycles": 1, "surface": "wood"}}


@pytest.fixture(scope="module")
def wood_cycle() -> dict:
    """Summary of one default cycle of the paper's drive on wood (the surface whose holding foot is closest
    to slipping). Its users carry ``xdist_group("wood_cycle")``, so the cycle runs once."""
    return simulate(load_params(overrides=WOOD)).summary()


@pytest.mark.xdist_group("wood_cycle")
def test_sma_update_interval_is_converged(wood_cycle) -> None:
    """The heater current is set and the rest checked every ``contact.sma_step_s`` (50 ms; the SMA state advances
    every step in its plugin); every 2 ms step instead, the paper's cycle on wood crawls within 0.3 % and with the
    same holding-foot back-slip within 3 %."""
    coarse = wood_cycle
    fine = simulate(load_params(overrides={**WOOD, "contact": {"sma_step_s": 0.002}})).summary()
    assert coarse["displacement_mm_per_cycle"] == pytest.approx(fine["displacement_mm_per_cycle"], rel=0.003)
    assert coarse["holding_backslip_mm_per_stroke"] == pytest.approx(fine["holding_backslip_mm_per_stroke"], rel=0.03)
    assert coarse["max_sma_temp_c"] == pytest.approx(fine["max_sma_temp_c"], abs=0.05)


@pytest.mark.xdist_group("wood_cycle")
def test_resting_changes_nothing_but_the_cost(wood_cycle) -> None:
    """Intervals at rest skip their physics steps. In the paper's cycle the robot is at rest for most of
    the time (the hot hold and the cold rest: the spring's phase is complete, so its force is constant, and the
    soles' creep has slowed below 1 um/s; the creep goes on at rest, foot by foot, and wakes the robot once it
    has moved a sole's force by contact.rest_force_n); taking every step instead gives the same crawl within
    0.05 %, the same back-slip within 0.5 % and the same peak temperature within 0.01 K."""
    rested = wood_cycle
    stepped = simulate(load_params(overrides={**WOOD, "contact": {"rest_speed_m_s": 0.0}})).summary()
    assert stepped["rested_frac"] == 0.0
    assert rested["rested_frac"] > 0.5
    assert rested["displacement_mm_per_cycle"] == pytest.approx(stepped["displacement_mm_per_cycle"], rel=5e-4)
    assert rested["holding_backslip_mm_per_stroke"] == pytest.approx(stepped["holding_backslip_mm_per_stroke"],
                                                                      rel=5e-3)
    assert rested["max_sma_temp_c"] == pytest.approx(stepped["max_sma_temp_c"], abs=0.01)


def test_a_body_let_go_is_not_at_rest() -> None:
    """At rest means settled, not merely still: the robot let go above the floor has zero velocity but
    falls at g, and is not at rest; settled on the floor with the heater off, it is, and an interval there
    moves nothing, lets the soles' tips creep (their forces move by less than contact.rest_force_n), ages their
    contacts by the interval and advances the time."""
    import mujoco

    with Simulation(load_params(overrides={"run": {"settle_s": 0.5}})) as sim:
        assert sim.at_rest()
        before = sim.data.qpos.copy(), [f.age.copy() for f in sim.feet], sim.data.time
        sim.step(sim._sma_steps * 3)
        interval = sim._sma_steps * 3 * sim.model.opt.timestep
        assert np.array_equal(sim.data.qpos, before[0])
        assert all(np.allclose(f.age, a + interval, rtol=0, atol=1e-9) for f, a in zip(sim.feet, before[1]))
        assert sim.data.time == pytest.approx(before[2] + interval, abs=1e-12)
        assert sim.rested_s == pytest.approx(interval, abs=1e-12)
        assert sim.rest.resting  # kept at rest: the soles' forces crept by at most contact.rest_force_n
        mujoco.mj_resetData(sim.model, sim.data)  # the initial pose, still, above the floor
        mujoco.mj_forward(sim.model, sim.data)
        assert np.max(np.abs(sim.data.qvel)) == 0.0
        assert not sim.at_rest()


def test_drive_time_counts_whole_steps() -> None:
    """The drive reads time as whole steps since it started, exactly, however the steps were taken (at rest
    or stepped, in chunks of any size): MuJoCo's ``data.time`` is a floating-point sum that lands either side
    of a switching time depending on that (it once gave one 50 ms interval more of heating at 42 s)."""
    with Simulation(load_params(overrides={"run": {"settle_s": 0.5}})) as sim:
        for chunk in (1, 7, 25, 1000, 12345):
            sim.step(chunk)
        assert sim.rested_s > 0.0
        assert sim.time_s == (1 + 7 + 25 + 1000 + 12345) * sim.model.opt.timestep


def _at_a_quarter_of_the_step(overrides: dict) -> dict:
    """Summary of the run ``overrides`` asks for, at 0.5 ms steps (the reference: a quarter of the default)."""
    return simulate(load_params(overrides={**overrides, "contact": {"timestep_s": 0.0005}})).summary()


REFERENCE_AGREEMENT = 0.002  # measured 0.01-0.06 % on the three surfaces over one cycle (docs/architecture.md); target 1 %


@pytest.mark.xdist_group("wood_cycle")
def test_time_step_is_converged_on_wood(wood_cycle) -> None:
    """The default 2 ms step crawls within 0.2 % of 0.5 ms steps on wood, one cycle of the paper's drive."""
    fine = _at_a_quarter_of_the_step(WOOD)
    assert wood_cycle["displacement_mm_per_cycle"] == pytest.approx(fine["displacement_mm_per_cycle"],
                                                                    rel=REFERENCE_AGREEMENT)


@pytest.mark.xdist_group("paper_cycle")
def test_time_step_is_converged_on_sandpaper(paper_cycle) -> None:
    """The same on sandpaper (the session's paper cycle)."""
    fine = _at_a_quarter_of_the_step({"run": {"cycles": 1}})
    assert paper_cycle.summary()["displacement_mm_per_cycle"] == pytest.approx(fine["displacement_mm_per_cycle"],
                                                                               rel=REFERENCE_AGREEMENT)


@pytest.mark.slow
def test_time_step_is_converged_on_paper() -> None:
    """The same on A4 paper, the surface whose feet's friction is most nearly alike."""
    paper = {"run": {"cycles": 1, "surface": "paper"}}
    coarse = simulate(load_params(overrides=paper)).summary()
    fine = _at_a_quarter_of_the_step(paper)
    assert coarse["displacement_mm_per_cycle"] == pytest.approx(fine["displacement_mm_per_cycle"],
                                                                rel=REFERENCE_AGREEMENT)
