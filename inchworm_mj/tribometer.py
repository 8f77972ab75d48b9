"""The virtual tribometer: a lone foot block on the surface, pulled by a slowly ramped force.

It steps the very same stick/slip foot (:class:`inchworm_mj.contact.StickSlipFoot`) the robot
uses, so it shows what the coefficients in a surface file really do in the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from inchworm_mj import hooks
from inchworm_mj.build import build_block_spec
from inchworm_mj.contact import StickSlipFoot
from inchworm_mj.params import Params

DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "sideways": (0.0, 1.0)}
PULL_HEIGHT_M = 0.001  # the pull acts 1 mm above the sole, so the cube does not tip
SLIDE_DISTANCE_M = 2e-3  # the test ends after 2 mm of sliding
SLIDE_SPEED_M_S = 1e-3  # sliding starts when the block passes 1 mm/s (sticking creep is ~nm/s)


@dataclass(frozen=True)
class RampResult:
    """One drag test: breakaway force and the coefficients it implies (N, m, s)."""

    direction: str
    normal_n: float
    breakaway_force_n: float
    static_mu: float
    kinetic_mu: float
    t_s: np.ndarray
    force_n: np.ndarray
    displacement_m: np.ndarray


class FootBlock:
    """A foot block on the floor, settled, with one pulling force (N) along a unit direction.

    Its foot is updated by the same per-step hook as the robot's (:mod:`inchworm_mj.hooks`), at
    the same point of the step. Use it as a context manager (the hook is removed on exit).
    """

    def __init__(self, params: Params, foot: str = "rear", settle_s: float = 0.5) -> None:
        self.model = hooks.compile_with_hooks_off(build_block_spec(params).compile)
        self.data = mujoco.MjData(self.model)
        self.friction = params.surface.foot(foot)
        self.foot = StickSlipFoot(self.model, self.data, "rear", self.friction, params.contact.stick_speed_m_s,
                                  params.contact.stribeck_speed_m_s)
        self._body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
        self.weight_n = float(self.model.body_subtreemass[self._body]) * -self.model.opt.gravity[2]
        self._force_at: Callable[[float], float] = lambda t: 0.0
        self._direction, self._t0, self.force_n = (1.0, 0.0), 0.0, 0.0
        mujoco.mj_forward(self.model, self.data)
        hooks.install(self.data, self._step)
        self.run(settle_s, lambda t: 0.0, (1.0, 0.0))
        self.origin = self.position()

    def __enter__(self) -> "FootBlock":
        return self

    def __exit__(self, *exc: object) -> None:
        hooks.remove(self.data)

    def static_limit_n(self, direction: str) -> float:
        """mu_s N (N) for sliding in ``direction`` (a key of :data:`DIRECTIONS`)."""
        return self.friction.static[list(DIRECTIONS).index(direction)] * self.weight_n

    def position(self) -> np.ndarray:
        """Sole-centre position in the plane (m)."""
        return self.data.site_xpos[self.foot.site, :2].copy()

    def _step(self) -> None:
        """Per-step hook: the foot's stick/slip update, then this step's pull (``force_n``)."""
        d = self.data
        self.foot.update(d, 0)
        self.force_n = force = self._force_at(d.time - self._t0)
        u = self._direction
        f = np.array([u[0] * force, u[1] * force, 0.0])
        point = d.site_xpos[self.foot.site] + np.array([0.0, 0.0, PULL_HEIGHT_M])
        d.xfrc_applied[self._body, :3] = f
        d.xfrc_applied[self._body, 3:] = np.cross(point - d.xipos[self._body], f)

    def run(self, duration_s: float, force_at: Callable[[float], float], direction: tuple[float, float],
            every: int = 0) -> list[tuple[float, float, float]]:
        """Step for ``duration_s`` with force ``force_at(t)``; returns samples (t, F, travel) every ``every`` steps."""
        m, d = self.model, self.data
        self._force_at, self._direction, self._t0 = force_at, direction, d.time
        n = int(round(duration_s / m.opt.timestep))
        rows = []
        for k in range(n):
            mujoco.mj_step(m, d)
            if every and k % every == 0:
                rows.append((d.time - self._t0, self.force_n, float(np.dot(self.position() - self.origin, direction))))
        return rows


def ramp(params: Params, direction: str, foot: str = "rear", rate_n_s: float | None = None,
         record_hz: float = 500.0) -> RampResult:
    """Pull with a force rising at ``rate_n_s`` (default: the static limit in 5 s) until it slides 2 mm."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: got {direction!r}; allowed: {', '.join(DIRECTIONS)}")
    u = DIRECTIONS[direction]
    rows: list[tuple[float, float, float]] = []
    with FootBlock(params, foot) as block:
        limit = block.static_limit_n(direction)
        rate = rate_n_s or limit / 5.0
        every = max(1, int(round(1.0 / (record_hz * block.model.opt.timestep))))
        while not rows or (rows[-1][2] < SLIDE_DISTANCE_M and rows[-1][1] < 3.0 * limit):
            t_done = rows[-1][0] if rows else 0.0
            rows += [(t + t_done, f, x) for t, f, x in block.run(0.1, lambda t: rate * (t + t_done), u, every)]
    t, force, travel = (np.array(c) for c in zip(*rows))
    speed = np.gradient(travel, t)
    moving = np.nonzero(speed > SLIDE_SPEED_M_S)[0]
    if travel[-1] < SLIDE_DISTANCE_M or len(moving) == 0:
        raise RuntimeError(f"the block did not slide {direction} under {force[-1]:.4f} N")
    k = int(moving[0])
    breakaway = float(force[k])
    # kinetic: m a = F - mu_k N over the sliding part, from a quadratic fit of travel(t)
    sl = slice(k + 1, len(t))
    accel = 2.0 * np.polyfit(t[sl], travel[sl], 2)[0]
    mass = block.weight_n / -block.model.opt.gravity[2]
    kinetic = float(np.mean(force[sl]) - mass * accel) / block.weight_n
    return RampResult(direction, block.weight_n, breakaway, breakaway / block.weight_n, kinetic, t, force, travel)


def creep_speed(params: Params, direction: str, load_fraction: float = 0.5, duration_s: float = 60.0,
                foot: str = "rear") -> float:
    """Mean speed (m/s) of the block held by ``load_fraction`` of its static limit for ``duration_s``."""
    u = DIRECTIONS[direction]
    with FootBlock(params, foot) as block:
        force = load_fraction * block.static_limit_n(direction)
        block.run(1.0, lambda t: force * min(1.0, t), u)  # load it, let the elastic offset settle
        start = block.position()
        block.run(duration_s, lambda t: force, u)
        return float(np.dot(block.position() - start, u)) / duration_s
