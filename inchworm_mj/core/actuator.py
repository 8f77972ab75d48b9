"""MuJoCo glue of the SMA spring: the heater's plugin config, and a view of its state.

The heater is the actuator ``heater`` on the tendon ``sma_spring``, backed by the engine plugin "inchworm.sma"
(``inchworm_mj/plugin/src/sma_plugin.c``): its ``ctrl`` is the heater current (A); every physics step the plugin
gives the spring's tension at the tendon's length from its state (the spring law tension = k(xi) (L - L_A - xi
delta_L), or eq. 7), with the spring's damping while taut, as the actuator's force (``forcerange`` keeps it a
tension: connectors cannot push), and advances the state [T (K), xi, kinetic fronts, T_sleeve (K)] over the step at
that current and the wire stress of that tension (:meth:`~inchworm_mj.core.sma.model.SmaModel.step`, the same C).
"""

from __future__ import annotations

import mujoco
import numpy as np

from inchworm_mj.core.params import Params
from inchworm_mj.core.plugin import config_value
from inchworm_mj.core.sma.kinetics import INITIAL_MARTENSITE
from inchworm_mj.core.sma.model import SmaModel

CURRENT, STATE_SIZE = 5, 6  # the SMA plugin's state after the law's five: the last step's current (plugins.h)


def sma_config(sma: SmaModel, params: Params, drive_in_model: bool) -> dict[str, str]:
    """The "inchworm.sma" plugin's config attributes: the spring's constants, its damping, the martensite fraction
    it starts at, and the drive: ``ctrl`` (``drive_in_model`` False), or the run's square wave from ``run.settle_s``
    on (the plugin switches the heater itself)."""
    run = params.run
    drive = (run.current_a, run.period_s, run.duty * run.period_s, run.settle_s) if drive_in_model else (0, 0, 0, 0)
    return {**sma.plugin_config(), "damping_n_s_m": config_value(params.spring.damping_n_s_m),
            "initial_martensite": config_value(INITIAL_MARTENSITE),
            **{key: config_value(value) for key, value in
               zip(("drive_current_a", "drive_period_s", "drive_on_s", "drive_start_s"), drive)}}


def sma_state_address(model: mujoco.MjModel) -> int:
    """Where the heater's SMA plugin state starts in ``model``'s plugin state (a display model's userdata holds a copy
    of it, :func:`inchworm_mj.core.build.build_display_model`)."""
    heater = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "heater")
    return int(model.plugin_stateadr[model.actuator_plugin[heater]])


class SpringActuator:
    """The heater ``heater`` of ``model``/``data`` on the tendon ``sma_spring``: a view of its plugin's state."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, sma: SmaModel) -> None:
        self.sma = sma
        self.index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "heater")
        self._tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "sma_spring")
        adr, size = sma_state_address(model), int(model.plugin_statenum[model.actuator_plugin[self.index]])
        if size != STATE_SIZE:
            raise RuntimeError(f"the SMA plugin holds {size} numbers; this package reads {STATE_SIZE} (a plugin "
                               f"library of another version)")
        # views into fixed buffers, made once (each attribute access builds a new view)
        self._state: np.ndarray = data.plugin_state[adr:adr + size]
        self._ctrl, self._force, self._ten_length = data.ctrl, data.actuator_force, data.ten_length

    @property
    def current_a(self) -> float:
        """The heater current (A) of the last step."""
        return float(self._state[CURRENT])

    @current_a.setter
    def current_a(self, value: float) -> None:
        self._ctrl[self.index] = value

    @property
    def temp_k(self) -> float:
        return float(self._state[0])

    @property
    def martensite_frac(self) -> float:
        return float(self._state[1])

    @property
    def force_n(self) -> float:
        """Spring tension (N) of the last step, with its damping."""
        return -float(self._force[self.index])

    @property
    def length_m(self) -> float:
        """Connector-to-connector length (m)."""
        return float(self._ten_length[self._tendon])

    def state(self) -> list[float]:
        """The SMA state: T (K), xi, the kinetic fronts (and the embedded sleeve's T, K)."""
        return self._state[:self.sma.state_size].tolist()

    def tension_n(self) -> float:
        """The spring's tension (N, >= 0, without damping) at its present length and state."""
        return self.sma.force(self.length_m, self.martensite_frac, self.temp_k)

