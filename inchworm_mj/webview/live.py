"""The live run: the project's :class:`~inchworm_mj.core.sim.Simulation` (its engine plugins every step, the drive
every 50 ms), heater off until the panel starts the drive.

Only :meth:`Simulation.advance_to` steps it. What Studio gets is a copy of MuJoCo's state
(:meth:`LiveRun.show`) in a model and data of Studio's own, so nothing the browser sends (state
edits, perturbations, a history frame loaded while scrubbing) reaches the simulation. That model is the robot
without its engine plugins (:func:`inchworm_mj.core.build.build_display_model`: Studio's page runs MuJoCo in the
browser, which cannot load them); the plugins' state travels in its ``userdata``.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from inchworm_mj.core.build import build_display_model
from inchworm_mj.core.params import Params
from inchworm_mj.core.sim import Simulation
from inchworm_mj.webview.heater import DriveSettings, SwitchedDrive, current_limit_a, drive_params

# what a frame copies from the simulation (its plugins' state goes into the display model's userdata)
STATE = int(mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_QVEL | mujoco.mjtState.mjSTATE_CTRL)


class LiveRun:
    """One robot on one surface, stepped in frames of one drive interval (``contact.sma_step_s``, 50 ms)."""

    replay = False
    end_s = float("inf")

    def __init__(self, args: argparse.Namespace, params: Params) -> None:
        self.args, self.params = args, params
        self.title = f"live: {params.surface.name}"
        self.frame_s = params.contact.sma_step_s
        self.settings = DriveSettings.of(params)
        self.max_current_a = current_limit_a(params)
        self.heater = SwitchedDrive()
        self._new_sim()
        self._state = np.empty(mujoco.mj_stateSize(self.sim.model, STATE))
        self.model = build_display_model(params, self.sim.model)  # what Studio shows

    def _new_sim(self) -> None:
        """A new simulation settled on the floor, driven by the panel's heater."""
        self.sim = Simulation(self.params, self.heater)

    @property
    def time_s(self) -> float:
        return self.sim.time_s

    @property
    def heating(self) -> bool:
        return self.heater.running

    def advance_to(self, t_s: float) -> None:
        self.sim.advance_to(t_s)

    def sample(self) -> tuple[float, ...]:
        return self.sim.sample()

    def show(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Copy MuJoCo's state into Studio's ``data`` (of the display model), the plugins' state into its
        ``userdata``, its time the drive time (s)."""
        mujoco.mj_getState(self.sim.model, self.sim.data, self._state, STATE)
        mujoco.mj_setState(model, data, self._state, STATE)
        data.userdata[:] = self.sim.data.plugin_state
        data.time = self.sim.time_s

    def start_drive(self, settings: DriveSettings) -> None:
        """Start a fresh drive of ``settings`` now (ConfigError, heater off, if the command line would refuse them)."""
        self.heater.stop()
        params = drive_params(self.args, settings)
        self.settings = settings
        self.heater.start(params, self.sim.time_s)

    def stop_drive(self) -> None:
        self.heater.stop()

    def restart(self) -> None:
        """Start the run over: a new simulation settled on the floor, heater off."""
        self.close()
        self.heater.stop()
        self._new_sim()

    def close(self) -> None:
        self.sim.close()
