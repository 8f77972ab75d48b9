"""The virtual tribometer: a lone foot block on the surface, pulled by a slowly ramped force.

It steps the very same bristled foot (:class:`inchworm_mj.contact.BristledFoot`) the robot uses,
so it shows what the sole law and the coefficients in a surface file really do in the simulator:
the breakaway force, the pre-sliding displacement before it, the kinetic friction after it, the
force-displacement loop of a load reversal, and the (absent) creep under a steady load.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from inchworm_mj import hooks
from inchworm_mj.build import build_block_spec
from inchworm_mj.contact import BristledFoot
from inchworm_mj.friction import BACKWARD, FORWARD, SoleLaw
from inchworm_mj.params import Params

DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "sideways": (0.0, 1.0)}
PULL_HEIGHT_M = 0.001  # the pull acts 1 mm above the sole, so the cube does not tip
SLIDE_DISTANCE_M = 6e-3  # a ramp ends after 6 mm of gross sliding
KINETIC_AFTER_M = 3e-3  # kinetic friction is read past 3 mm of sliding: the aged contacts of the start are renewed
# by then (20 memory lengths) and the block slides far above the Stribeck speed
RAMP_TIME_S = 20.0  # a ramp reaches the static limit in this time (slow: the foot's contacts stay aged, static)
LOOP_FRACTION = 0.9  # a loop's force amplitude, as a fraction of the smaller static limit on its axis: past the
# 0.76 at which the least loaded bristle group slides (load spread 0.3), so the loop shows micro-slip hysteresis


@dataclass(frozen=True)
class RampResult:
    """One drag test: breakaway force, pre-sliding and the coefficients they imply (N, m, s)."""

    direction: str
    normal_n: float
    breakaway_force_n: float
    presliding_m: float
    static_mu: float
    kinetic_mu: float
    t_s: np.ndarray
    force_n: np.ndarray
    displacement_m: np.ndarray


@dataclass(frozen=True)
class LoopResult:
    """A force-controlled load reversal 0 -> +A -> -A -> +A along one axis (N, m)."""

    direction: str
    force_n: np.ndarray  # pull along the direction's axis (+ along the direction)
    displacement_m: np.ndarray
    law_force_n: np.ndarray  # the sole law's closed form (SoleLaw.path_forces) at the measured displacements


class FootBlock:
    """A foot block on the floor, settled, with one pulling force (N) along a unit direction.

    Its foot is updated by the same per-step hook as the robot's (:mod:`inchworm_mj.hooks`), at
    the same point of the step. Use it as a context manager (the hook is removed on exit).
    """

    def __init__(self, params: Params, foot: str = "rear", settle_s: float = 0.5) -> None:
        self.model = hooks.compile_with_hooks_off(build_block_spec(params).compile)
        self.data = mujoco.MjData(self.model)
        self.friction = params.surface.foot(foot)
        self.law = SoleLaw.from_params(params)
        self.foot = BristledFoot(self.model, self.data, "rear", self.friction, self.law)
        self._body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
        self.weight_n = float(self.model.body_subtreemass[self._body]) * -self.model.opt.gravity[2]
        self._force_at: Callable[[float], float] = lambda t: 0.0
        self._direction, self._t0, self.force_n = (1.0, 0.0), 0.0, 0.0
        # views into fixed mjData buffers, made once (each attribute access builds a new view)
        self._sole = self.data.site_xpos[self.foot.site]
        self._com, self._xfrc = self.data.xipos[self._body], self.data.xfrc_applied[self._body]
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
        return self._sole[:2].copy()

    def _step(self) -> None:
        """Per-step hook: the sole's force (written by the foot), then this step's pull added (``force_n``):
        the force F u in the plane at ``PULL_HEIGHT_M`` above the sole centre, and its moment r x F u about the
        block's centre of mass."""
        d = self.data
        self.foot.update(d)
        self.force_n = force = self._force_at(d.time - self._t0)
        fx, fy = self._direction[0] * force, self._direction[1] * force
        sole, com, xfrc = self._sole, self._com, self._xfrc
        rx, ry, rz = sole[0] - com[0], sole[1] - com[1], sole[2] + PULL_HEIGHT_M - com[2]
        xfrc[0] += fx
        xfrc[1] += fy
        xfrc[3] -= rz * fy
        xfrc[4] += rz * fx
        xfrc[5] += rx * fy - ry * fx

    def run(self, duration_s: float, force_at: Callable[[float], float], direction: tuple[float, float],
            every: int = 0) -> list[tuple[float, float, float, bool]]:
        """Step for ``duration_s`` with force ``force_at(t)``.

        Returns samples (t, F, travel along ``direction``, foot in gross sliding) every ``every`` steps,
        from the first.
        """
        m, d = self.model, self.data
        self._force_at, self._direction, self._t0 = force_at, direction, d.time
        n = int(round(duration_s / m.opt.timestep))
        rows = []
        done = 0
        while done < n:  # in chunks between samples: steps 1, 1 + every, 1 + 2 every, ... are sampled
            k = n - done if not every else 1 if done == 0 else min(every, n - done)
            mujoco.mj_step(m, d, k)
            done += k
            if every and (done - 1) % every == 0:
                rows.append((d.time - self._t0, self.force_n, float(np.dot(self.position() - self.origin, direction)),
                             self.foot.sliding))
        return rows


def ramp(params: Params, direction: str, foot: str = "rear", rate_n_s: float | None = None,
         record_hz: float = 500.0) -> RampResult:
    """Pull with a force rising at ``rate_n_s`` (default: the static limit in RAMP_TIME_S) until it slides 6 mm.

    Breakaway is the first step in gross sliding (every element of the sole at its limit); the
    pre-sliding displacement is the travel up to it.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: got {direction!r}; allowed: {', '.join(DIRECTIONS)}")
    u = DIRECTIONS[direction]
    rows: list[tuple[float, float, float, bool]] = []
    with FootBlock(params, foot) as block:
        limit = block.static_limit_n(direction)
        rate = rate_n_s or limit / RAMP_TIME_S
        every = max(1, int(round(1.0 / (record_hz * block.model.opt.timestep))))
        start = None
        while not rows or (rows[-1][1] < 3.0 * limit and (start is None or rows[-1][2] - rows[start][2] < SLIDE_DISTANCE_M)):
            t_done = rows[-1][0] if rows else 0.0
            rows += [(t + t_done, f, x, s) for t, f, x, s in block.run(0.1, lambda t: rate * (t + t_done), u, every)]
            if start is None:
                start = next((i for i, r in enumerate(rows) if r[3]), None)
    if start is None:
        raise RuntimeError(f"the block did not slide {direction} under {rows[-1][1]:.4f} N")
    t, force, travel = (np.array(c) for c in list(zip(*rows))[:3])
    breakaway, presliding = float(force[start]), float(travel[start])
    # kinetic: m a = F - mu_k N over the renewed sliding part, from a quadratic fit of travel(t)
    sl = slice(start + int(np.argmax(travel[start:] - presliding > KINETIC_AFTER_M)), len(t))
    accel = 2.0 * np.polyfit(t[sl], travel[sl], 2)[0]
    mass = block.weight_n / -block.model.opt.gravity[2]
    kinetic = float(np.mean(force[sl]) - mass * accel) / block.weight_n
    return RampResult(direction, block.weight_n, breakaway, presliding, breakaway / block.weight_n, kinetic,
                      t, force, travel)


def loop(params: Params, direction: str = "forward", foot: str = "rear", fraction: float = LOOP_FRACTION,
         leg_s: float = 4.0, record_hz: float = 100.0) -> LoopResult:
    """Force-controlled reversal along ``direction``'s axis: 0 -> +A -> -A -> +A, each leg in ``leg_s``.

    A = ``fraction`` of the smaller static limit of the axis (forward/backward, or sideways both
    ways), so the sole stays in pre-sliding. Also returns the law's closed form at the measured
    displacements (:meth:`inchworm_mj.friction.SoleLaw.path_forces`).
    """
    u = DIRECTIONS[direction]
    with FootBlock(params, foot) as block:
        s = block.friction.static
        if direction == "sideways":
            plus = minus = s[2] * block.weight_n
        else:  # + along the direction: the sole resists it with that direction's limit
            plus, minus = (s[FORWARD], s[BACKWARD]) if direction == "forward" else (s[BACKWARD], s[FORWARD])
            plus, minus = plus * block.weight_n, minus * block.weight_n
        a = fraction * min(plus, minus)

        def force_at(t: float) -> float:  # a triangle wave: 0 -> +a (leg 0.5), -> -a (leg 1), -> +a (leg 1)
            phase = t / leg_s
            if phase < 0.5:
                return 2.0 * a * phase
            if phase < 1.5:
                return a - 2.0 * a * (phase - 0.5)
            return -a + 2.0 * a * min(phase - 1.5, 1.0)

        every = max(1, int(round(1.0 / (record_hz * block.model.opt.timestep))))
        rows = block.run(2.5 * leg_s, force_at, u, every)
        law = block.law
    force, travel = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    return LoopResult(direction, force, travel, law.path_forces(travel, plus, minus))


def creep_speed(params: Params, direction: str, load_fraction: float = 0.5, duration_s: float = 60.0,
                foot: str = "rear") -> float:
    """Mean speed (m/s) of the block held by ``load_fraction`` of its static limit for ``duration_s``,
    after the load is applied (1 s) and the elastic deflection has settled (1 s)."""
    u = DIRECTIONS[direction]
    with FootBlock(params, foot) as block:
        force = load_fraction * block.static_limit_n(direction)
        block.run(2.0, lambda t: force * min(1.0, t), u)
        start = block.position()
        block.run(duration_s, lambda t: force, u)
        return float(np.dot(block.position() - start, u)) / duration_s
