"""MuJoCo glue: the stepping object, SMA callbacks, stick/slip updates, recording.

Per step:
1. each foot's stick/slip state is updated from the last constraint solve (stick-constraint
   force, touch-sensor normal load, sole velocity) by :func:`inchworm_mj.friction.next_state`;
   a stuck foot gets its stick constraint (a soft ``connect`` to its stick point, free in z)
   and a frictionless contact, a sliding foot the kinetic coefficient of its sliding direction
   (written to the foot geom, which has contact priority, so collision detection copies it
   into each of the foot's contacts before the constraint solve);
2. the drive sets the heater current;
3. ``mj_step``, in which MuJoCo calls the SMA callbacks: ``mjcb_act_dyn`` advances
   act = [T (K), xi] with :meth:`SmaModel.step`, ``mjcb_act_bias`` returns the spring tension
   as the tendon actuator's force.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from inchworm_mj.build import MIN_FRICTION, build_model
from inchworm_mj.drive import Drive, SquareWave
from inchworm_mj.friction import next_state
from inchworm_mj.params import Params
from inchworm_mj.sma.model import SmaModel

INITIAL_MARTENSITE = 0.99  # eq. 15: full martensite is held at 0.99
MAX_SPEED_M_S = 1.0  # a 60 mm crawler moving faster than this has blown up


class SimulationError(RuntimeError):
    """The simulation became non-physical; the message names what to change."""


_ACTIVE: dict[int, "Simulation"] = {}


def _act_dyn(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    sim = _ACTIVE[d._address]
    adr = sim._act_adr
    temp, xi = d.act[adr], d.act[adr + 1]
    dt = sim._dt
    new_temp, new_xi = sim.sma.step(temp, xi, d.ctrl[i], d.ten_length[sim._tendon], d.ten_velocity[sim._tendon], dt)
    d.act_dot[adr] = (new_temp - temp) / dt
    d.act_dot[adr + 1] = (new_xi - xi) / dt
    return 0.0


def _act_bias(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    sim = _ACTIVE[d._address]
    return -sim.sma.force(d.ten_length[sim._tendon], d.act[sim._act_adr + 1])


@dataclass
class Trajectory:
    """Samples of one run in SI units (time from drive start)."""

    names: tuple[str, ...] = (
        "t_s", "current_a", "sma_temp_k", "martensite_frac", "sma_force_n", "sma_length_m",
        "rear_x_m", "front_x_m", "com_x_m", "rear_z_m", "front_z_m", "rear_stuck", "front_stuck",
    )
    rows: list[tuple[float, ...]] = field(default_factory=list)

    def array(self, name: str) -> np.ndarray:
        return np.array([r[self.names.index(name)] for r in self.rows])


class Simulation:
    """One robot on one surface, stepped in drive time (t = 0 when the drive starts)."""

    def __init__(self, params: Params, drive: Drive | None = None, sma_callbacks: bool = True) -> None:
        self.params = params
        self.model = build_model(params)
        self.data = mujoco.MjData(self.model)
        self.sma = SmaModel.from_params(params.spring, params.thermal)
        run = params.run
        self.drive: Drive = drive or SquareWave(run.current_a, run.duty, run.period_s)
        m = self.model
        self._dt = m.opt.timestep
        self._tendon = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "sma_spring")
        self._actuator = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "sma")
        self._act_adr = int(m.actuator_actadr[self._actuator])
        self._root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
        self._feet = []
        for name, foot in (("rear", params.surface.rear), ("front", params.surface.front)):
            self._feet.append(_Foot(
                friction=foot,
                geom=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_foot"),
                site=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}_sole"),
                eq=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"{name}_stick"),
                normal_adr=int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{name}_normal")]),
                vel_adr=int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{name}_vel")]),
            ))
        self._stick_speed = params.contact.stick_speed_m_s
        self.data.act[self._act_adr] = params.thermal.ambient_k
        self.data.act[self._act_adr + 1] = INITIAL_MARTENSITE
        self._callbacks = sma_callbacks
        if sma_callbacks:
            mujoco.set_mjcb_act_dyn(_act_dyn)
            mujoco.set_mjcb_act_bias(_act_bias)
            _ACTIVE[self.data._address] = self
        mujoco.mj_forward(m, self.data)
        self._t0 = 0.0
        self.advance_to(params.run.settle_s)  # settle on the floor, heater off
        self._t0 = self.data.time

    # -- state ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Drive time (s)."""
        return self.data.time - self._t0

    @property
    def current_a(self) -> float:
        return float(self.data.ctrl[self._actuator])

    @property
    def sma_temp_k(self) -> float:
        return float(self.data.act[self._act_adr])

    @property
    def martensite_frac(self) -> float:
        return float(self.data.act[self._act_adr + 1])

    @property
    def sma_force_n(self) -> float:
        return -float(self.data.actuator_force[self._actuator])

    @property
    def sma_length_m(self) -> float:
        return float(self.data.ten_length[self._tendon])

    def foot_x_m(self, which: int) -> float:
        """Sole-centre x (m) of foot 0 (rear) or 1 (front)."""
        return float(self.data.site_xpos[self._feet[which].site, 0])

    @property
    def com_x_m(self) -> float:
        return float(self.data.subtree_com[self._root, 0])

    def stuck(self, which: int) -> bool:
        return self._feet[which].stuck

    def sample(self) -> tuple[float, ...]:
        """One trajectory row (order of :attr:`Trajectory.names`)."""
        d, rear, front = self.data, self._feet[0], self._feet[1]
        return (
            self.time_s, self.current_a, self.sma_temp_k, self.martensite_frac, self.sma_force_n,
            self.sma_length_m, d.site_xpos[rear.site, 0], d.site_xpos[front.site, 0], self.com_x_m,
            d.site_xpos[rear.site, 2], d.site_xpos[front.site, 2], float(rear.stuck), float(front.stuck),
        )

    # -- stepping ------------------------------------------------------------------------
    def _update_feet(self) -> None:
        m, d = self.model, self.data
        sensors = d.sensordata
        row = 0  # stick-constraint rows come first in efc, in equality order
        for foot in self._feet:
            if foot.stuck:
                hold_fx, hold_fy = d.efc_force[row], d.efc_force[row + 1]
                row += 3
            else:
                hold_fx = hold_fy = 0.0
            v = foot.vel_adr
            state = next_state(foot.friction, foot.stuck, hold_fx, hold_fy, sensors[foot.normal_adr],
                               sensors[v], sensors[v + 1], self._stick_speed)
            sole = d.site_xpos[foot.site]
            if state.stuck:
                if not foot.stuck:
                    m.eq_data[foot.eq, 3:5] = sole[:2]
                    d.eq_active[foot.eq] = 1
                m.eq_data[foot.eq, 5] = sole[2]  # the stick holds x and y only
                m.geom_friction[foot.geom, 0] = MIN_FRICTION
            else:
                if foot.stuck:
                    d.eq_active[foot.eq] = 0
                m.geom_friction[foot.geom, 0] = state.kinetic_mu
            foot.stuck = state.stuck

    def step(self) -> None:
        """One physics step."""
        self._update_feet()
        self.data.ctrl[self._actuator] = self.drive.current(self.time_s)
        mujoco.mj_step(self.model, self.data)

    def check(self) -> None:
        """Raise :class:`SimulationError` if the state is not finite or not physical."""
        d = self.data
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or not np.all(np.isfinite(d.qvel)):
            raise SimulationError(
                f"simulation blew up at t = {self.time_s:.3f} s (non-finite accelerations); "
                f"reduce contact.timestep_s (now {self._dt}) or raise contact.contact_timeconst_s")
        speed = float(np.max(np.abs(d.qvel[:3])))
        if speed > MAX_SPEED_M_S:
            raise SimulationError(
                f"simulation blew up at t = {self.time_s:.3f} s (robot speed {speed:.1f} m/s); "
                f"reduce contact.timestep_s (now {self._dt}) or raise body.viscous_time_s")
        if not math.isfinite(self.sma_temp_k) or not 0.0 <= self.martensite_frac <= 1.0:
            raise SimulationError(f"SMA state left its range at t = {self.time_s:.3f} s; check the [spring] values")

    def advance_to(self, t_s: float, every: int = 0, on_sample: Callable[[], None] | None = None) -> None:
        """Step until drive time ``t_s``; call ``on_sample`` every ``every`` steps."""
        n = max(0, int(round((t_s - self.time_s) / self._dt)))
        for k in range(1, n + 1):
            self.step()
            if every and k % every == 0:
                self.check()
                if on_sample is not None:
                    on_sample()
        self.check()

    def close(self) -> None:
        """Uninstall the SMA callbacks."""
        if self._callbacks and _ACTIVE.pop(self.data._address, None) is not None and not _ACTIVE:
            mujoco.set_mjcb_act_dyn(None)
            mujoco.set_mjcb_act_bias(None)
        self._callbacks = False

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class _Foot:
    friction: object
    geom: int
    site: int
    eq: int
    normal_adr: int
    vel_adr: int
    stuck: bool = False


@dataclass
class Result:
    """A finished run: its parameters, trajectory (SI) and timing."""

    params: Params
    trajectory: Trajectory
    wall_s: float
    sim_s: float

    def summary(self) -> dict:
        """The user-facing summary (units in the key names)."""
        run = self.params.run
        traj = self.trajectory
        com = traj.array("com_x_m")
        displacement = float(com[-1] - com[0]) if len(com) else 0.0
        duration = run.cycles * run.period_s
        return {
            "surface": self.params.surface.name,
            "current_a": run.current_a,
            "duty": run.duty,
            "period_s": run.period_s,
            "cycles": run.cycles,
            "displacement_mm": displacement * 1e3,
            "displacement_mm_per_cycle": displacement * 1e3 / run.cycles,
            "speed_mm_s": displacement * 1e3 / duration,
            "max_sma_temp_c": float(np.max(traj.array("sma_temp_k"))) - 273.15,
            "min_martensite_frac": float(np.min(traj.array("martensite_frac"))),
            "wall_s": self.wall_s,
            "realtime_factor": self.sim_s / self.wall_s if self.wall_s > 0 else float("inf"),
        }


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
    return Result(params, traj, time.perf_counter() - start, duration)
