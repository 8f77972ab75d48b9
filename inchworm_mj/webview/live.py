"""The live run: the project's :class:`~inchworm_mj.core.sim.Simulation` (its engine plugins every step, the drive
every 50 ms), heater off until the panel starts the drive.

Only :meth:`Simulation.advance_to` steps it. What Studio gets is a copy of MuJoCo's state
(:meth:`LiveRun.show`) in a model and data of Studio's own, so nothing the browser sends (state
edits, perturbations, a history frame loaded while scrubbing) reaches the simulation.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from inchworm_mj.core.params import Params
from inchworm_mj.core.sim import Simulation
from inchworm_mj.webview.heater import DriveSettings, SwitchedDrive, current_limit_a, drive_params

STATE = int(mujoco.mjtState.mjSTATE_INTEGRATION)  # what Studio streams and records: time, qpos, qvel, act, ctrl, ...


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

    def _new_sim(self) -> None:
        """A new simulation settled on the floor, driven by the panel's heater."""
        self.sim = Simulation(self.params, self.heater)

    @property
    def model(self) -> mujoco.MjModel:
        return self.sim.model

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
        """Copy MuJoCo's state into Studio's ``data``, its time the drive time (s)."""
        mujoco.mj_getState(self.sim.model, self.sim.data, self._state, STATE)
        mujoco.mj_setState(model, data, self._state, STATE)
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
