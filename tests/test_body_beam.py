"""The project's bar-chain (``inchworm_mj.build.layout``) as a clamped cantilever vs beam theory.

The chain's hinges (positions and stiffnesses from ``layout``, damping = stiffness x
``body.viscous_time_s``) are mounted between a clamp at the rear foot's inner face and a free tip
at the front foot's inner face; a vertical tip load giving ~1.5 % of the span is applied with
gravity and contacts off, under the robot's integrator and timestep, and the settled tip deflection
is compared with beam theory.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inchworm_mj.build import block_centres, block_rigidity, layout, strip_rigidity
from inchworm_mj.params import ConfigError, Params, load_params

SETTLE_S = 3.0  # s, > 20 time constants of the first mode


def chain_tip_deflection(p: Params, load_n: float) -> float:
    """Settled tip deflection (m) of the layout's chain, clamped at x = feet.size_m, under a tip load (N)."""
    lay = layout(p)
    b = p.body
    clamp_x = p.feet.size_m
    tip_x = clamp_x + lay.span_m
    spec = mujoco.MjSpec()
    spec.option.timestep = p.contact.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0, 0, 0]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    parent, parent_x = spec.worldbody, clamp_x
    for x, k, x_end in zip(lay.hinge_x, lay.hinge_stiffness_nm_rad, [*lay.hinge_x[1:], tip_x]):
        cell = parent.add_body(pos=[x - parent_x, 0, 0])
        cell.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], stiffness=[k, 0, 0],
                       damping=k * b.viscous_time_s)
        cell.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[(x_end - x) / 2, b.width_m / 2, b.thickness_m / 2],
                      pos=[(x_end - x) / 2, 0, 0], density=b.density_kg_m3)
        parent, parent_x = cell, x
    # jointless point body at the tip, so that xfrc_applied acts exactly at the tip
    parent.add_body(name="tip", pos=[tip_x - parent_x, 0, 0], mass=1e-9, inertia=[1e-15] * 3,
                    ipos=[0, 0, 0], explicitinertial=True)
    model = spec.compile()
    data = mujoco.MjData(model)
    tip = model.body("tip").id
    data.xfrc_applied[tip, 2] = load_n
    mujoco.mj_step(model, data, nstep=round(SETTLE_S / model.opt.timestep))
    assert np.isfinite(data.qpos).all()
    assert np.abs(data.qvel).max() < 1e-6
    return float(data.xpos[tip, 2])


def piecewise_tip_compliance(p: Params) -> float:
    """Cantilever tip compliance (m/N): integral over the span of (L - x)^2 / EI(x) dx, blocks as stiffer pieces."""
    lo = p.feet.size_m
    tip = lo + layout(p).span_m
    half = p.body.block_length_m / 2
    blocks = [(c - half, c + half) for c in block_centres(p)]
    cuts = sorted({lo, tip, *(min(max(x, lo), tip) for blk in blocks for x in blk)})
    ei, ei_block = strip_rigidity(p), block_rigidity(p)
    total = 0.0
    for x0, x1 in zip(cuts, cuts[1:]):
        mid = (x0 + x1) / 2
        rigidity = ei_block if any(b0 <= mid <= b1 for b0, b1 in blocks) else ei
        total += ((tip - x0) ** 3 - (tip - x1) ** 3) / 3 / rigidity
    return total


def small_load(p: Params) -> float:
    """Tip load (N) bending the plain strip's cantilever by 1.5 % of the span (linear regime)."""
    span = layout(p).span_m
    return 3 * strip_rigidity(p) * 0.015 / span**2


@pytest.mark.parametrize("hinges", [4, 8])
def test_uniform_strip_matches_euler_bernoulli(hinges: int) -> None:
    p = load_params(overrides={"body": {"block_count": 0, "hinges": hinges}})
    span, load = layout(p).span_m, small_load(p)
    ratio = chain_tip_deflection(p, load) / (load * span**3 / (3 * strip_rigidity(p)))
    assert abs(ratio - 1) < 0.05
    # and the Hencky bar-chain factor itself (1e-3: geometric nonlinearity at 1.5 % deflection)
    assert ratio == pytest.approx(1 - 1 / (4 * hinges**2), abs=1e-3)


@pytest.mark.parametrize("hinges", [4, 8])
def test_blocked_strip_matches_piecewise_rigidity(hinges: int) -> None:
    p = load_params(overrides={"body": {"hinges": hinges}})
    assert p.body.block_count > 0
    load = small_load(p)
    ratio = chain_tip_deflection(p, load) / (load * piecewise_tip_compliance(p))
    assert abs(ratio - 1) < 0.05


def test_overlapping_blocks_are_refused() -> None:
    # 13 blocks of 3 mm evenly spaced in the 40 mm span would overlap (pitch 2.86 mm)
    with pytest.raises(ConfigError, match="body.block_count"):
        layout(load_params(overrides={"body": {"block_count": 13}}))
    assert len(layout(load_params(overrides={"body": {"block_count": 12}})).hinge_x) == 4
