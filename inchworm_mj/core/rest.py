"""Rest: drive intervals that take no physics step (docs/architecture.md, "Rest").

For much of a gait cycle nothing moves but creep: the spring's phase is complete, so its force is constant,
and both feet hold. The robot is *at rest* (:meth:`Rest.at_rest`) when no bristle group of either sole slips
faster than the held slip speed and every generalised velocity would stay below ``contact.rest_speed_m_s``
over an interval at the last step's acceleration. An interval at rest (:meth:`Rest.pass_interval`) advances only
the plugins' state, in C (``inchworm_rest``): the soles creep with their feet still (their tips slip under their
load and age), the spring takes every step's SMA update at its length and heater current; MuJoCo's state stays as
the last step left it. The interval is kept only if the spring's tension and either sole's force stay within
``contact.rest_force_n`` of where the robot came to rest; otherwise the plugins' state is put back and the interval
is stepped.
"""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np

from inchworm_mj.core.actuator import SpringActuator
from inchworm_mj.core.contact import BristledFoot
from inchworm_mj.core.plugin import function


class Rest:
    """The rest state of one robot: its model and data, its two feet and its spring."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, feet: list[BristledFoot],
                 spring: SpringActuator, interval_s: float, speed_m_s: float, force_n: float) -> None:
        self._data, self._feet, self._spring = data, feet, spring
        self._qvel, self._qacc, self._plugin_state = data.qvel, data.qacc, data.plugin_state
        self._interval_s, self._speed, self._force = interval_s, speed_m_s, force_n
        self._rest = function("inchworm_rest", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int])
        self._pointers = (ctypes.c_void_p(model._address), ctypes.c_void_p(data._address))
        self.resting = False  # this interval takes no physics steps
        self.rested_s = 0.0  # simulated time spent at rest, without physics steps (s)
        self._spring_at = 0.0  # the spring's tension (N) when the robot came to rest
        self._soles_at = np.zeros((2, 2))  # the soles' forces (N, x and y per foot) when the robot came to rest

    def at_rest(self) -> bool:
        """No bristle group slips faster than the held slip speed and every generalised velocity stays below
        ``contact.rest_speed_m_s`` (m/s, rad/s) over an interval at the last step's acceleration:
        |v| + |a| dt (a state released from rest, or one swinging through zero velocity, has accelerations of
        m/s^2 and is not at rest)."""
        if self._speed <= 0.0 or any(foot.slipping for foot in self._feet):
            return False
        return bool(np.all(np.abs(self._qvel) + np.abs(self._qacc) * self._interval_s < self._speed))

    def begin(self) -> None:
        """Coming to rest at the spring's tension and the soles' forces now."""
        self._spring_at = self._spring.tension_n()
        for i, foot in enumerate(self._feet):
            self._soles_at[i] = foot.force_n

    def pass_interval(self, schedule: list[list[float]]) -> bool:
        """The interval ``schedule`` ([heater current A, steps] parts) at rest, if the spring's tension and the
        soles' forces stay within ``contact.rest_force_n`` of where the robot came to rest over it; returns whether
        it did (if not, nothing has changed)."""
        d = self._data
        saved, time, ctrl = self._plugin_state.copy(), d.time, d.ctrl.copy()
        for current_a, steps in schedule:
            self._spring.current_a = current_a
            self._rest(*self._pointers, int(steps))
        drift = max(float(np.hypot(*(foot.force_n - self._soles_at[i]))) for i, foot in enumerate(self._feet))
        if drift <= self._force and abs(self._spring.tension_n() - self._spring_at) <= self._force:
            self.rested_s += self._interval_s
            return True
        self._plugin_state[:], d.time, d.ctrl[:] = saved, time, ctrl
        return False
