"""The sole in rows of bristles across the crawl direction: which rows of a tilted foot touch and how they share
its load, against the geometry worked out here; a flat sole, every row touching, against the untilted sole law;
what a lifted row keeps; and the robot's feet, whose rows lift while they tip onto their outer edges.

Reference numbers (stated here, not read from the code): the 10 mm sole [paper] carries 36 bristles [est] in 6 rows
of 6 [est], 1.5 mm long [est]; its rows stand at the middles of six equal strips. A row touches while its base is
less than a bristle length over the surface; its bristles press by L - h (equal linear springs), so the touching
rows share the load as (L - h_r) / sum (L - h).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from conftest import FOOT_M
from inchworm_mj.core.build import build_block_spec, build_model
from inchworm_mj.core.config import load_params
from inchworm_mj.core.contact import BristledFoot
from inchworm_mj.core.friction import SoleLaw, row_shares, rows_step, sole_step

ROWS, PER_ROW, LENGTH = 6, 6, 1.5e-3
E_SILICONE, BASE_R, TIP_R = 1.8e5, 0.5e-3, 0.1e-3  # Pa, m: Shore 10A cones (docs/friction.md)
SOLE_N_M = ROWS * PER_ROW * 3 * math.pi * E_SILICONE * BASE_R**3 * TIP_R / (4 * LENGTH**3)  # 56.5 N/m, beam formula
FROM_EDGE_M = np.array([(ROWS - r - 0.5) * FOOT_M / ROWS for r in range(ROWS)])  # rear to front, from the front edge
STATIC, KINETIC = (0.6, 0.7, 0.65), (0.5, 0.55, 0.52)
N = 0.04  # normal load, N


def tilted_geometry(sin_pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """(heights (m), load shares) of the rows of a sole standing on its front edge, pitched by asin(sin_pitch)."""
    heights = FROM_EDGE_M * sin_pitch
    pressed = np.clip(LENGTH - heights, 0.0, None)
    return heights, pressed / pressed.sum()


@pytest.fixture(scope="module")
def params():
    return load_params(overrides={"run": {"surface": "sandpaper"}})


@pytest.mark.parametrize("degrees", [0.0, 10.0, math.degrees(math.asin(0.3)), 30.0])
def test_a_tilted_foot_touches_with_the_rows_within_a_bristle_length(params, degrees: float) -> None:
    """A foot block posed on its front edge at a known pitch: its rows' heights are their distances from the edge
    times sin(pitch); those under 1.5 mm touch (all 6 flat, 5 at 10 degrees, 3 at asin 0.3, where the shares are
    5/9, 3/9, 1/9, and 2 at 30 degrees); the sole's stiffness is theirs, 1/6 of 56.5 N/m a row. One step from the
    pose, at rest: the sole plugin's shares and rows are those of the pose the step starts from."""
    model = build_block_spec(params).compile()
    data = mujoco.MjData(model)
    foot = BristledFoot(model, data, "rear", SoleLaw.from_params(params))
    pitch = math.radians(degrees)
    data.qpos[:7] = [0.02, 0.0, (math.sin(pitch) + math.cos(pitch)) * FOOT_M / 2, math.cos(pitch / 2), 0.0,
                     math.sin(pitch / 2), 0.0]  # about +y: the front edge (x = +5 mm) down on the floor
    mujoco.mj_step(model, data)
    heights, shares = tilted_geometry(math.sin(pitch))
    assert foot.shares == pytest.approx(shares, abs=1e-12)
    touching = int(np.sum(heights < LENGTH))
    assert foot.rows_touching == touching == {0.0: 6, 10.0: 5, 30.0: 2}.get(degrees, 3)
    assert foot.bristles_touching == touching * PER_ROW
    assert foot.stiffness_n_m == pytest.approx(SOLE_N_M * touching / ROWS, rel=1e-9)
    if touching == 3:
        assert foot.shares[3:] == pytest.approx([1 / 9, 3 / 9, 5 / 9], abs=1e-12)


def test_row_shares_follow_the_bristles_compression() -> None:
    """Alike on a flat sole (also pressed in by 10 um), nothing for a row at or above a bristle length, nothing at
    all when every row is up."""
    shares = np.empty(4)
    assert row_shares(np.full(4, -1e-5), LENGTH, shares) == 4 and shares == pytest.approx(np.full(4, 0.25))
    assert row_shares(np.array([0.0, 0.5e-3, LENGTH, 2e-3]), LENGTH, shares) == 2
    assert shares == pytest.approx([0.6, 0.4, 0.0, 0.0])
    assert row_shares(np.full(4, 2e-3), LENGTH, shares) == 0 and not shares.any()


def drive_rows(law: SoleLaw, path, shares: np.ndarray, dt: float) -> tuple[np.ndarray, list[int]]:
    """The row-resolved sole dragged along ``path`` (2-D points, m), every row moving alike, at row ``shares``."""
    z, age = np.zeros((len(shares), len(law.k), 2)), np.full((len(shares), len(law.k)), 3600.0)
    forces, out, sliding, last = np.zeros((len(shares), 2)), [], [], np.zeros(2)
    for point in path:
        moves = np.tile(np.asarray(point) - last, (len(shares), 1))
        sliding.append(rows_step(z, age, law.row_k, law.w, STATIC, KINETIC, moves, shares, N, dt, law.rule(),
                                 forces))
        out.append(forces.sum(axis=0))
        last = np.asarray(point, dtype=float)
    return np.array(out), sliding


def zigzag() -> list[tuple[float, float]]:
    """Forward 1.5 mm, back 2 mm, then sideways and forward again: pre-sliding, gross sliding, reversals."""
    xs = np.concatenate([np.linspace(0, 1.5e-3, 150), np.linspace(1.5e-3, -0.5e-3, 200), np.full(100, -0.5e-3)])
    ys = np.concatenate([np.zeros(350), np.linspace(0, 0.8e-3, 100)])
    return list(zip(xs[1:], ys[1:]))


def test_a_flat_sole_is_the_untilted_sole_law(params) -> None:
    """Every row touching alike, the built-in sole (6 rows of 5 elements, each row k / 6 and 1/6 of the load) gives
    the force of the untilted law's 5 elements (k, w; friction.sole_step, checked against its closed forms in
    tests/test_friction.py) along a path with pre-sliding, gross sliding and reversals, to rounding."""
    law = SoleLaw.from_params(params)
    dt = 0.002
    rows, sliding = drive_rows(law, zigzag(), np.full(ROWS, 1 / ROWS), dt)
    z, age = np.zeros((len(law.k), 2)), np.full(len(law.k), 3600.0)
    last, flat, flat_sliding = np.zeros(2), [], []
    for point in zigzag():
        d = np.asarray(point) - last
        fx, fy, s = sole_step(z, age, law.k, law.w, STATIC, KINETIC, d[0], d[1], N, dt, law.rule())
        flat.append((fx, fy))
        flat_sliding.append(ROWS * s)
        last = np.asarray(point)
    flat = np.array(flat)
    assert np.max(np.abs(flat)) > 0.9 * KINETIC[0] * N  # it slid
    assert np.allclose(rows, flat, rtol=1e-12, atol=1e-15 * N)
    assert sliding == flat_sliding


def test_a_tipped_sole_holds_and_slides_by_its_touching_rows(params) -> None:
    """Three rows touching at shares 5/9, 3/9, 1/9 (the sole at asin 0.3), a nearly rate-independent law dragged
    forward: F(x) = sum over rows and elements of min(k_i / 6 x, w_i s_r mu N) (each row's elements clipped at
    their share of its load), half the flat sole's stiffness at first, gross sliding at the same mu N, reached
    after the pre-sliding of the most loaded row's strongest element: (5/9) / (1/6) = 3.3 times the flat sole's."""
    law = dataclasses.replace(SoleLaw.from_params(params), rate=0.002 / math.log(10.0), damping_time_s=0.0)
    _, shares = tilted_geometry(0.3)
    xs = np.linspace(0.0, 4e-3, 401)[1:]
    f, _ = drive_rows(law, [(x, 0.0) for x in xs], shares, 1e-5 / law.ref_speed_m_s)
    k_row, w = law.k / ROWS, law.w
    expected = [sum(min(ki * x, wi * s * KINETIC[0] * N) for s in shares for ki, wi in zip(k_row, w)) for x in xs]
    assert np.allclose(-f[:, 0], expected, rtol=5e-3, atol=1e-7)
    assert -f[0, 0] / xs[0] == pytest.approx(SOLE_N_M / 2, rel=1e-3)
    assert -f[-1, 0] == pytest.approx(KINETIC[0] * N, rel=1e-3)
    presliding = max(wi * s * KINETIC[0] * N / ki for s in shares for ki, wi in zip(k_row, w))
    assert presliding == pytest.approx(law.presliding_m(KINETIC[0] * N) * (5 / 9) * ROWS, rel=1e-9)


def test_a_lifted_row_carries_nothing_and_comes_back_fresh(params) -> None:
    """A row loaded and then lifted: while up it carries nothing; its bristles sprang back and its tips' contacts
    broke, so it comes back with no deflection and contacts of age 0, and its first step back is elastic from
    there (k_row d). A row lifting slowly lets go continuously: at 1 % of its load it carries at most about 1 % of
    what it held."""
    law = SoleLaw.from_params(params)
    z, age = np.zeros((2, len(law.k), 2)), np.full((2, len(law.k)), 3600.0)
    forces, dt = np.zeros((2, 2)), 0.002
    for _ in range(50):  # 0.5 mm forward at 5 mm/s, both rows down
        rows_step(z, age, law.row_k, law.w, STATIC, KINETIC, np.array([[1e-5, 0.0]] * 2), np.array([0.5, 0.5]), N,
                  dt, law.rule(), forces)
    held = -forces[1, 0]
    assert held > 0.5 * 0.5 * KINETIC[0] * N
    for share in np.linspace(0.5, 0.005, 100):  # the second row rises: its share falls to 1 % of what it was
        rows_step(z, age, law.row_k, law.w, STATIC, KINETIC, np.zeros((2, 2)), np.array([1 - share, share]), N, dt,
                  law.rule(), forces)
    assert -forces[1, 0] < 0.012 * held
    rows_step(z, age, law.row_k, law.w, STATIC, KINETIC, np.zeros((2, 2)), np.array([1.0, 0.0]), N, dt,
              law.rule(), forces)
    assert not forces[1].any() and not z[1].any() and not age[1].any()
    rows_step(z, age, law.row_k, law.w, STATIC, KINETIC, np.array([[0.0, 0.0], [1e-6, 0.0]]), np.array([0.5, 0.5]),
              N, dt, law.rule(), forces)
    damping = law.damping_time_s / dt
    assert -forces[1, 0] == pytest.approx(law.row_k.sum() * 1e-6 * (1 + damping), rel=1e-6)


@pytest.mark.xdist_group("paper_cycle")  # shares the session's one cycle with the other users of it
def test_bristles_touching_drop_while_the_feet_tilt(paper_cycle) -> None:
    """The paper's cycle on sandpaper: both feet stand on all 36 bristles at the start and after cooling; hot,
    they tip onto their outer edges, and the bristles touching are the rows whose distance from that edge times
    the tilt, sin(pitch) = 2 z_c / a from the sole centre's rise z_c, is under a bristle length."""
    traj, run = paper_cycle.trajectory, paper_cycle.params.run
    t = traj.array("t_s")
    hot = int(np.searchsorted(t, 0.9 * run.duty * run.period_s))
    for foot in ("rear", "front"):
        touching = traj.array(f"{foot}_bristles_touching")
        assert touching[0] == touching[-1] == ROWS * PER_ROW
        sin_pitch = 2 * traj.array(f"{foot}_z_m")[hot] / FOOT_M
        assert 0.2 < sin_pitch < 0.5  # tipped (~19 degrees)
        assert touching[hot] == PER_ROW * np.sum(FROM_EDGE_M * sin_pitch < LENGTH) < ROWS * PER_ROW


def test_bend_fraction_is_the_largest_group_deflection_over_the_length() -> None:
    """A foot whose one bristle group is deflected by (0.3, 0.4) mm and another by 0.1 mm: bend 0.5 mm / L."""
    params = load_params()
    model = build_model(params)
    data = mujoco.MjData(model)
    foot = BristledFoot(model, data, "rear", SoleLaw.from_params(params))
    foot.z[2, 1] = (3e-4, -4e-4)
    foot.z[4, 0] = (1e-4, 0.0)
    assert foot.bend_frac == pytest.approx(5e-4 / params.sole.bristle_length_m, rel=1e-12)
