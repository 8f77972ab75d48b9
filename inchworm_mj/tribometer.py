"""The virtual tribometer: a lone foot block on the surface, dragged and pulled as a lab would.

It steps the very same bristled foot (:class:`inchworm_mj.core.contact.BristledFoot`) the robot uses,
so it shows what the sole law and the coefficients in a surface file really do in the simulator:

* drags at constant speeds (a stage pulling the block through a stiff spring), forward and
  backward: the sliding coefficient against speed, the rate law a drag test of the real feet checks;
* a slowly ramped force: the pre-sliding travel before every bristle group slips (breakaway);
* a steady load: the creep it gives under the rate law;
* a force-controlled load reversal: the pre-sliding hysteresis loop against the law's closed form.

:func:`measure` runs them all and returns the numbers; the ``tribometer`` command writes and plots them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from inchworm_mj.core.build import build_block_spec
from inchworm_mj.core.contact import BristledFoot, check_block_step
from inchworm_mj.core.friction import BACKWARD, FORWARD, SoleLaw
from inchworm_mj.core.params import Params

DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "sideways": (0.0, 1.0)}
DRAG_SPEEDS_M_S = (1e-5, 1e-4, 1e-3)  # the drag test's speeds: 0.01, 0.1 and 1 mm/s (the crawl's tips slip at 0.1-2)
DRAG_DISTANCE_M = 1.2e-3  # a drag moves the stage this far: the block is in steady sliding over its second half
STAGE_STIFFNESS_N_M = 100.0  # the stage's spring (a soft load cell): its stretch is the force
PULL_HEIGHT_M = 0.001  # the pull acts 1 mm above the sole, so the cube does not tip
SLIDE_DISTANCE_M = 1e-3  # a ramp ends after 1 mm of gross sliding
RAMP_TIME_S = 20.0  # a ramp reaches the sliding force at the held slip speed in this time
LOOP_FRACTION = 0.9  # a loop's force amplitude, as a fraction of the breakaway force on its axis: past the 0.76 at
# which the least loaded bristle group slides (load spread 0.3), so the loop shows micro-slip hysteresis


@dataclass(frozen=True)
class DragResult:
    """A constant-speed drag: the steady sliding coefficient it measured."""

    direction: str
    speed_m_s: float
    normal_n: float
    mu_sliding: float


@dataclass(frozen=True)
class RampResult:
    """A slowly ramped pull: breakaway force and the pre-sliding travel before it (N, m, s)."""

    direction: str
    normal_n: float
    breakaway_force_n: float
    presliding_m: float
    t_s: np.ndarray
    force_n: np.ndarray
    displacement_m: np.ndarray

    @property
    def breakaway_mu(self) -> float:
        return self.breakaway_force_n / self.normal_n


@dataclass(frozen=True)
class LoopResult:
    """A force-controlled load reversal 0 -> +A -> -A -> +A along one axis (N, m)."""

    direction: str
    force_n: np.ndarray  # pull along the direction's axis (+ along the direction)
    displacement_m: np.ndarray
    law_force_n: np.ndarray  # the sole law's closed form (SoleLaw.path_forces) at the measured displacements


@dataclass(frozen=True)
class TribometerResult:
    """Everything :func:`measure` ran on one foot."""

    law: SoleLaw
    kinetic: tuple[float, float, float]  # the foot's configured coefficients at the reference speed
    drags: list[DragResult]
    ramps: list[RampResult]
    creep_m_s: list[float]  # per ramp direction, under CREEP_LOAD_FRACTION of its breakaway force
    loop: LoopResult

    def law_mu(self, direction: str, speed_m_s: float) -> float:
        """The rate law's steady sliding coefficient for ``direction`` at ``speed_m_s``."""
        return self.law.sliding_coefficient(self.kinetic[direction_index(direction)], speed_m_s)


CREEP_LOAD_FRACTION = 0.5  # of the measured breakaway force
CREEP_DURATION_S = 60.0


class FootBlock:
    """A foot block on the floor, settled, with one pulling force (N) along a unit direction.

    Its sole is the robot's rear foot's sole plugin. Each step is MuJoCo's two halves: after the first (kinematics
    and the sole's force) the pull of this step is set from the block's position, then the second integrates. Use it
    as a context manager (a run reads as a block).
    """

    def __init__(self, params: Params, foot: str = "rear", settle_s: float = 0.5) -> None:
        self.model = build_block_spec(params, foot).compile()
        self.data = mujoco.MjData(self.model)
        self.friction = params.surface.foot(foot)
        self.law = SoleLaw.from_params(params)
        self.foot = BristledFoot(self.model, self.data, "rear", self.law)
        self._body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
        self.weight_n = float(self.model.body_subtreemass[self._body]) * -self.model.opt.gravity[2]
        self._force_at: Callable[[float, float], float] = lambda t, x: 0.0
        self._direction, self._t0, self.force_n = (1.0, 0.0), 0.0, 0.0
        # views into fixed mjData buffers, made once (each attribute access builds a new view)
        self._sole = self.data.site_xpos[self.foot.site]
        self._com, self._xfrc = self.data.xipos[self._body], self.data.xfrc_applied[self._body]
        mujoco.mj_forward(self.model, self.data)
        check_block_step(self.law, float(self.model.body_mass[self._body]), float(self.model.opt.timestep))
        self.origin = self.position()
        self.run(settle_s, lambda t, x: 0.0, (1.0, 0.0))
        self.origin = self.position()

    def __enter__(self) -> "FootBlock":
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def position(self) -> np.ndarray:
        """Sole-centre position in the plane (m)."""
        return self._sole[:2].copy()

    def _step(self) -> None:
        """One step: its first half (kinematics, the sole's force), this step's pull (``force_n``): the force F u
        in the plane at ``PULL_HEIGHT_M`` above the sole centre, and its moment r x F u about the block's centre of
        mass, then the second half."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        sole = self._sole
        travel = (sole[0] - self.origin[0]) * self._direction[0] + (sole[1] - self.origin[1]) * self._direction[1]
        self.force_n = force = self._force_at(d.time - self._t0, travel)
        fx, fy = self._direction[0] * force, self._direction[1] * force
        com, xfrc = self._com, self._xfrc
        rx, ry, rz = sole[0] - com[0], sole[1] - com[1], sole[2] + PULL_HEIGHT_M - com[2]
        xfrc[0], xfrc[1], xfrc[2] = fx, fy, 0.0
        xfrc[3], xfrc[4], xfrc[5] = -rz * fy, rz * fx, rx * fy - ry * fx
        mujoco.mj_step2(m, d)

    def run(self, duration_s: float, force_at: Callable[[float, float], float], direction: tuple[float, float],
            every: int = 0) -> list[tuple[float, float, float, bool]]:
        """Step for ``duration_s`` with the pull ``force_at(t, travel)`` (N; t from now, travel along ``direction``
        from the settled position).

        Returns samples (t, F, travel, foot in gross sliding) every ``every`` steps, from the first.
        """
        m, d = self.model, self.data
        self._force_at, self._direction, self._t0 = force_at, direction, d.time
        n = int(round(duration_s / m.opt.timestep))
        rows = []
        done = 0
        while done < n:  # in chunks between samples: steps 1, 1 + every, 1 + 2 every, ... are sampled
            k = n - done if not every else 1 if done == 0 else min(every, n - done)
            for _ in range(k):
                self._step()
            done += k
            if every and (done - 1) % every == 0:
                rows.append((d.time - self._t0, self.force_n, float(np.dot(self.position() - self.origin, direction)),
                             self.foot.sliding))
        return rows


def drag(params: Params, direction: str, speed_m_s: float, foot: str = "rear") -> DragResult:
    """Drag the block at ``speed_m_s``: a stage moving at that speed pulls it through a spring of
    ``STAGE_STIFFNESS_N_M``; the sliding coefficient is the mean pull over the drag's second half over N."""
    u = _unit(direction)
    with FootBlock(params, foot) as block:
        rows = block.run(DRAG_DISTANCE_M / speed_m_s,
                         lambda t, x: STAGE_STIFFNESS_N_M * (speed_m_s * t - x), u, _every(block, 200.0))
        force = np.array([r[1] for r in rows])
        return DragResult(direction, speed_m_s, block.weight_n, float(np.mean(force[len(force) // 2:])) / block.weight_n)


def ramp(params: Params, direction: str, foot: str = "rear", rate_n_s: float | None = None,
         record_hz: float = 500.0) -> RampResult:
    """Pull with a force rising at ``rate_n_s`` (default: the sliding force at the held slip speed in RAMP_TIME_S)
    until it slides 1 mm.

    Breakaway is the first step in gross sliding (every bristle group's tips slip faster than the held slip
    speed, ``contact.held_slip_m_s``): under the rate law, the sliding force at about that speed. The
    pre-sliding displacement is the travel up to it.
    """
    u = _unit(direction)
    rows: list[tuple[float, float, float, bool]] = []
    with FootBlock(params, foot) as block:
        mu = block.law.sliding_coefficient(block.friction.kinetic[direction_index(direction)], block.law.held_slip_m_s)
        rate = rate_n_s or mu * block.weight_n / RAMP_TIME_S
        every = _every(block, record_hz)
        start = None
        while not rows or (start is None and rows[-1][1] < 3.0 * mu * block.weight_n) or (
                start is not None and rows[-1][2] - rows[start][2] < SLIDE_DISTANCE_M):
            t_done = rows[-1][0] if rows else 0.0
            rows += [(t + t_done, f, x, s) for t, f, x, s in block.run(0.1, lambda t, x: rate * (t + t_done), u, every)]
            if start is None:
                start = next((i for i, r in enumerate(rows) if r[3]), None)
        weight = block.weight_n
    t, force, travel = (np.array(c) for c in list(zip(*rows))[:3])
    return RampResult(direction, weight, float(force[start]), float(travel[start]), t, force, travel)


def loop(params: Params, direction: str = "forward", foot: str = "rear", fraction: float = LOOP_FRACTION,
         leg_s: float = 4.0, record_hz: float = 100.0) -> LoopResult:
    """Force-controlled reversal along ``direction``'s axis: 0 -> +A -> -A -> +A, each leg in ``leg_s``.

    A = ``fraction`` of the smaller sliding force of the axis at the held slip speed (forward/backward, or
    sideways both ways), so the sole stays in pre-sliding. Also returns the law's closed form at the measured
    displacements, with the elements' limits at that speed (:meth:`inchworm_mj.core.friction.SoleLaw.path_forces`).
    """
    u = _unit(direction)
    with FootBlock(params, foot) as block:
        held = block.law.held_slip_m_s

        def limit(i: int) -> float:
            return block.law.sliding_coefficient(block.friction.kinetic[i], held) * block.weight_n

        if direction == "sideways":
            plus = minus = limit(2)
        else:  # + along the direction: the sole resists it with that direction's limit
            ahead, behind = (FORWARD, BACKWARD) if direction == "forward" else (BACKWARD, FORWARD)
            plus, minus = limit(ahead), limit(behind)
        a = fraction * min(plus, minus)

        def force_at(t: float, _x: float) -> float:  # a triangle wave: 0 -> +a (leg 0.5), -> -a (leg 1), -> +a (leg 1)
            phase = t / leg_s
            if phase < 0.5:
                return 2.0 * a * phase
            if phase < 1.5:
                return a - 2.0 * a * (phase - 0.5)
            return -a + 2.0 * a * min(phase - 1.5, 1.0)

        rows = block.run(2.5 * leg_s, force_at, u, _every(block, record_hz))
        law = block.law
    force, travel = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    return LoopResult(direction, force, travel, law.path_forces(travel, plus, minus))


def creep_speed(params: Params, direction: str, force_n: float, duration_s: float = CREEP_DURATION_S,
                foot: str = "rear") -> float:
    """Mean speed (m/s) of the block held by a pull of ``force_n`` for ``duration_s``, after the load is applied
    (1 s) and the elastic deflection has settled (1 s)."""
    u = _unit(direction)
    with FootBlock(params, foot) as block:
        block.run(2.0, lambda t, x: force_n * min(1.0, t), u)
        start = block.position()
        block.run(duration_s, lambda t, x: force_n, u)
        return float(np.dot(block.position() - start, u)) / duration_s


def measure(params: Params, foot: str = "rear", progress: Callable[[int, int], None] | None = None,
            speeds_m_s: tuple[float, ...] = DRAG_SPEEDS_M_S) -> TribometerResult:
    """The whole drag test of one foot: drags at ``speeds_m_s`` forward and backward, a ramp, creep under
    CREEP_LOAD_FRACTION of the breakaway force and a forward load reversal in each direction."""
    jobs = [("drag", d, v) for d in ("forward", "backward") for v in speeds_m_s] + [("ramp", d, 0.0) for d in DIRECTIONS]
    total, done = len(jobs) + 1, 0
    drags, ramps, creep = [], [], []
    for kind, direction, speed in jobs:
        if kind == "drag":
            drags.append(drag(params, direction, speed, foot))
        else:
            r = ramp(params, direction, foot)
            ramps.append(r)
            creep.append(creep_speed(params, direction, CREEP_LOAD_FRACTION * r.breakaway_force_n, foot=foot))
        done += 1
        if progress is not None:
            progress(done, total)
    reversal = loop(params, "forward", foot)
    if progress is not None:
        progress(total, total)
    return TribometerResult(SoleLaw.from_params(params), params.surface.foot(foot).kinetic, drags, ramps, creep,
                            reversal)


def direction_index(direction: str) -> int:
    """The [forward, backward, sideways] index of a key of :data:`DIRECTIONS`."""
    return list(DIRECTIONS).index(direction)


def _unit(direction: str) -> tuple[float, float]:
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: got {direction!r}; allowed: {', '.join(DIRECTIONS)}")
    return DIRECTIONS[direction]


def _every(block: FootBlock, record_hz: float) -> int:
    return max(1, int(round(1.0 / (record_hz * block.model.opt.timestep))))
