"""The stepping object: one robot on one surface, stepped in drive time, and ``simulate``, which records a run.

The physics is MuJoCo's with the project's engine plugins (:mod:`inchworm_mj.core.plugin`): every physics step
(``contact.timestep_s``), each foot's "inchworm.sole" advances the Maxwell-slip elements of its touching rows of
bristles by each row's displacement over the step and applies their tangential forces
(:mod:`inchworm_mj.core.contact`), and the heater's "inchworm.sma" gives the spring's tension and advances the SMA
state at the heater current (:mod:`inchworm_mj.core.actuator`). No Python per step.

Every drive interval (``contact.sma_step_s``, a whole number of physics steps), between ``mj_step`` calls:
1. the drive gives the heater current over the interval (it is given the true SMA temperature and phase; a
   closed-loop drive passes them through its sensor model), split at the drive's switching times;
2. an interval at rest takes no physics step (:mod:`inchworm_mj.core.rest`): only the plugins' state and the time
   advance; otherwise the interval is stepped, the current set as ``ctrl`` at each part.
Step through :meth:`Simulation.step` or :meth:`Simulation.advance_to` to follow the drive; the model and data are
plain MuJoCo, so ``mj_step``, ``mj_forward``, ``mj_getState`` and ``mj_setState`` work on them as on any model.
"""

from __future__ import annotations

import math
import time
from typing import Callable

import mujoco
import numpy as np

from inchworm_mj.core.actuator import SpringActuator
from inchworm_mj.core.build import build_model
from inchworm_mj.core.contact import BristledFoot, check_step, whole_steps
from inchworm_mj.core.drive import Drive, make_drive
from inchworm_mj.core.errors import SimulationError
from inchworm_mj.core.friction import SoleLaw
from inchworm_mj.core.params import Params
from inchworm_mj.core.recording import Result, Sample, Trajectory
from inchworm_mj.core.rest import Rest
from inchworm_mj.core.sma.model import SmaModel

FEET = ("rear", "front")  # the robot's feet by name
MAX_SPEED_M_S = 1.0  # a 60 mm crawler moving faster than this has blown up
CHECK_EVERY = 100  # steps between blow-up checks when not recording
EDGE_TOLERANCE_S = 1e-9  # a drive edge this close to a drive interval's end falls on it (whole steps sum inexactly)


class Simulation:
    """One robot on one surface, stepped in drive time (t = 0 when the drive starts)."""

    def __init__(self, params: Params, drive: Drive | None = None) -> None:
        self.params = params
        self.model = build_model(params)
        self.data = mujoco.MjData(self.model)
        self.drive: Drive = drive or make_drive(params)
        m, d = self.model, self.data
        self._dt = m.opt.timestep
        self._root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
        law = SoleLaw.from_params(params)
        self._feet = {name: BristledFoot(m, d, name, law) for name in FEET}
        self.feet = list(self._feet.values())  # in the order of FEET
        self._sma_steps = whole_steps(params.contact.sma_step_s, self._dt)
        self._sma_interval_s = self._sma_steps * self._dt  # the drive interval (s)
        self._steps = 0  # physics steps since construction: drive intervals start at multiples of _sma_steps
        self._schedule: list[list[float]] = []  # what is left of this interval to step: [current A, steps] parts
        self.spring = SpringActuator(m, d, SmaModel.from_params(params.spring, params.thermal))
        self._start_step = 0  # the physics step at which the drive starts (time counts in whole steps)
        self._driving = False  # heater off while settling
        self._unchecked = False  # physics steps taken since the last check()
        self.heater_on_s = 0.0  # drive time with the heater on (s): the steps it was on, at rest or stepped
        self.peak_temp_k = 0.0  # the highest wire temperature at any drive interval's start or end (K)
        mujoco.mj_forward(m, d)
        check_step(m, d, law, FEET)
        # views into fixed buffers, made once (each attribute access builds a new view)
        self._site_xpos, self._subtree_com, self._plugin_state = d.site_xpos, d.subtree_com, d.plugin_state
        self.rest = Rest(m, d, self.feet, self.spring, self._sma_interval_s, params.contact.rest_speed_m_s,
                         params.contact.rest_force_n)
        self.advance_to(params.run.settle_s)  # settle on the floor, heater off
        self._start_step = self._steps
        self.rest.rested_s = 0.0
        self._driving = True

    # -- state ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Drive time (s): whole steps since the drive started (MuJoCo's ``data.time`` sums them in floating
        point, so it can land either side of a switching time, depending on how the steps were taken)."""
        return (self._steps - self._start_step) * self._dt

    @property
    def rested_s(self) -> float:
        """Drive time spent at rest, without physics steps (s)."""
        return self.rest.rested_s

    @property
    def current_a(self) -> float:
        return self.spring.current_a

    @property
    def sma_temp_k(self) -> float:
        return self.spring.temp_k

    @property
    def martensite_frac(self) -> float:
        return self.spring.martensite_frac

    @property
    def sma_force_n(self) -> float:
        return self.spring.force_n

    @property
    def sma_length_m(self) -> float:
        return self.spring.length_m

    def foot(self, name: str) -> BristledFoot:
        """The foot ``"rear"`` or ``"front"``."""
        return self._feet[name]

    def foot_x_m(self, name: str) -> float:
        """Sole-centre x (m) of the foot ``"rear"`` or ``"front"``."""
        return float(self._site_xpos[self._feet[name].site, 0])

    @property
    def com_x_m(self) -> float:
        return float(self._subtree_com[self._root, 0])

    def sample(self) -> Sample:
        """The state now, as one trajectory row."""
        rear, front = self.foot("rear"), self.foot("front")
        x = self._site_xpos
        return Sample(
            self.time_s, self.current_a, self.sma_temp_k, self.martensite_frac, self.sma_force_n,
            self.sma_length_m, float(x[rear.site, 0]), float(x[front.site, 0]), self.com_x_m,
            float(x[rear.site, 2]), float(x[front.site, 2]), float(not rear.sliding), float(not front.sliding),
            float(rear.bristles_touching), float(front.bristles_touching), rear.bend_frac, front.bend_frac,
        )

    def at_rest(self) -> bool:
        """The robot is at rest (:meth:`inchworm_mj.core.rest.Rest.at_rest`)."""
        return self.rest.at_rest()

    # -- stepping ------------------------------------------------------------------------
    def _begin_interval(self) -> None:
        """The drive interval starting now: its heater current in parts, then at rest (no physics step, the plugins'
        state advanced over it) or to be stepped (:attr:`_schedule`)."""
        self.peak_temp_k = max(self.peak_temp_k, self.spring.temp_k)
        schedule, done, elapsed = [], 0, 0.0
        for current, duration in self._segments():  # whole steps, the parts' ends rounded to the nearest step
            elapsed += duration
            end = min(self._sma_steps, int(round(elapsed / self._dt)))
            if end > done:
                schedule.append([current, end - done])
                done = end
        schedule[-1][1] += self._sma_steps - done
        self.heater_on_s += sum(steps for current, steps in schedule if current > 0.0) * self._dt
        rest = self.rest
        resting = rest.resting or rest.at_rest()
        if resting and not rest.resting:
            rest.begin()
        rest.resting = resting and rest.pass_interval(schedule)
        self._schedule = [] if rest.resting else schedule
        if rest.resting:
            self.peak_temp_k = max(self.peak_temp_k, self.spring.temp_k)

    def _segments(self) -> list[tuple[float, float]]:
        """The heater current over the coming drive interval: (current A, duration s) parts, split at the drive's
        switching times (a drive with ``next_edge``); :meth:`_begin_interval` puts each switch on its nearest physics
        step (the heater current is a step's ``ctrl``)."""
        t, end = self.time_s, self.time_s + self._sma_interval_s
        if not self._driving:
            return [(0.0, self._sma_interval_s)]
        next_edge = getattr(self.drive, "next_edge", None)
        if next_edge is None:  # a drive that switches only at drive intervals (it is told the state at each)
            state = self.spring.state()
            return [(self.drive.current(t, state[0], state[1]), self._sma_interval_s)]
        segments = []
        while True:
            edge = next_edge(t)
            stop = edge if edge < end - EDGE_TOLERANCE_S else end  # an edge on the interval's end is its end
            current = self.drive.current(0.5 * (t + stop))  # mid-part: clear of the edges' rounding
            duration = self._sma_interval_s if not segments and stop >= end else stop - t
            segments.append((current, duration))
            if stop >= end:
                return segments
            t = stop

    def step(self, nstep: int = 1) -> None:
        """``nstep`` physics steps' time (a drive interval at rest takes none: only the plugins' state advances)."""
        m, d, every = self.model, self.data, self._sma_steps
        while nstep > 0:
            phase = self._steps % every
            if phase == 0:
                self._begin_interval()
            k = min(every - phase, nstep)
            self._steps += k
            nstep -= k
            self._unchecked = self._unchecked or bool(self._schedule)
            while k > 0 and self._schedule:
                part = self._schedule[0]
                n = min(int(part[1]), k)
                self.spring.current_a = part[0]
                mujoco.mj_step(m, d, n)
                part[1] -= n
                k -= n
                if part[1] == 0:
                    self._schedule.pop(0)

    def check(self) -> None:
        """Raise :class:`SimulationError` if the state is not finite or not physical."""
        if not math.isfinite(self.sma_temp_k) or not 0.0 <= self.martensite_frac <= 1.0:
            raise SimulationError(f"SMA state left its range at t = {self.time_s:.3f} s; check the [spring] values")
        if not np.isfinite(self._plugin_state).all():
            raise SimulationError(f"a sole's state is not finite at t = {self.time_s:.3f} s (a division by zero or an "
                                  f"overflow in its law); check the surface's coefficients and the [sole] values")
        if not self._unchecked:  # no physics step since the last check
            return
        self._unchecked = False
        d = self.data
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or not np.all(np.isfinite(d.qvel)):
            raise SimulationError(
                f"simulation blew up at t = {self.time_s:.3f} s (non-finite accelerations); "
                f"reduce contact.timestep_s (now {self._dt} s; the default 0.002 is converged) and keep the "
                f"contact.*_timeconst_s at least twice the timestep")
        speed = float(np.max(np.abs(d.qvel[:3])))
        if speed > MAX_SPEED_M_S:
            raise SimulationError(
                f"simulation blew up at t = {self.time_s:.3f} s (robot speed {speed:.1f} m/s); "
                f"reduce contact.timestep_s (now {self._dt} s; the default 0.002 is converged) or check the spring "
                f"and body stiffness ([spring] shear moduli, body.young_pa)")

    def advance_to(self, t_s: float, every: int = 0, on_sample: Callable[[], None] | None = None) -> None:
        """Step until drive time ``t_s``; call ``on_sample`` every ``every`` steps."""
        n = max(0, int(round((t_s - self.time_s) / self._dt)))
        chunk = every or CHECK_EVERY
        while n > 0:
            k = min(chunk, n)
            self.step(k)
            n -= k
            self.check()
            if every and k == every and on_sample is not None:
                on_sample()

    def close(self) -> None:
        """Nothing to release (the plugins' state is the data's): kept so a run reads as a ``with`` block."""

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def simulate(params: Params, drive: Drive | None = None,
             progress: Callable[[float, float], None] | None = None) -> Result:
    """Run ``params.run.cycles`` drive periods from a settled rest state and record them."""
    start = time.perf_counter()
    run = params.run
    duration = run.cycles * run.period_s
    traj = Trajectory()
    with Simulation(params, drive) as sim:
        every = max(1, int(round(1.0 / (run.record_hz * sim._dt))))

        def on_sample() -> None:
            traj.rows.append(sim.sample())
            if progress is not None and len(traj.rows) % 50 == 0:
                progress(sim.time_s, duration)

        traj.rows.append(sim.sample())
        sim.advance_to(duration, every, on_sample)
        if progress is not None:
            progress(duration, duration)
    return Result(params, traj, time.perf_counter() - start, duration, sim.rested_s, sim.heater_on_s)
