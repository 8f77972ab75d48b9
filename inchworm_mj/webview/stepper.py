"""The Studio simulation plugin that steps the run in place of Studio's ``StepControl``.

Each of Studio's ``StepEvent`` s advances the run (:class:`.live.LiveRun` through
``Simulation.advance_to``, or :class:`.replay.ReplayRun`) by whole frames (one drive interval, or one
recorded row), as many as the wall-clock time since the last one asks for at ``--speedup``
drive seconds per second, scaled by Studio's speed (100 % = ``--speedup``), then copies the
frame into Studio's model and data, which Studio streams to the browser and records in its
history (``SimHistory``). Every frame's sample goes to the panel (:class:`.events.SamplesEvent`).

Studio's own controls: Pause/Run and the speed (``StepControlSnapshot``), Step (one frame),
Reset (the run starts over, heater off; Reload and a model dropped onto the page do nothing), scrubbing (``SimHistory`` loads a recorded frame into
Studio's data; the simulation is not rewound: what Studio loads is a copy, and the drive lives outside MuJoCo's
state, so Run goes on from the newest frame). The panel's drive requests (:class:`.events.DriveRequestEvent`)
go through the command line's checks; a refusal or a simulation fault switches the heater off.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from typing import Protocol

import mujoco
import numpy as np
from mujoco.studio import messages, plugin, sim, sim_history

from inchworm_mj.core.errors import ConfigError, SimulationError
from inchworm_mj.core.params import Params
from inchworm_mj.webview.events import DriveRequestEvent, RunResetEvent, RunStatusSnapshot, SamplesEvent
from inchworm_mj.webview.heater import DriveSettings

FRAME_WALL_S = 1.0 / 60.0  # wall-clock time between StepEvents (Studio streams at 60 Hz)
STEP_BUDGET_S = 0.1  # wall-clock time one StepEvent may step; a run that cannot keep up shows a lower rate
VIEW_EXTENT_M = 0.08  # Studio's free camera frames this much around the robot's start
RATE_SMOOTHING = 0.05  # weight of the newest StepEvent in the shown rate
STATUS_EVERY_S = 0.5  # the shown rate is re-sent at most this often


class Run(Protocol):
    """What the stepper steps (:class:`.live.LiveRun`, :class:`.replay.ReplayRun`); times in s."""

    model: mujoco.MjModel
    params: Params
    title: str
    replay: bool
    frame_s: float
    end_s: float
    settings: DriveSettings
    max_current_a: float

    @property
    def time_s(self) -> float: ...

    @property
    def heating(self) -> bool: ...

    def advance_to(self, t_s: float) -> None: ...

    def sample(self) -> tuple[float, ...]: ...

    def show(self, model: mujoco.MjModel, data: mujoco.MjData) -> None: ...

    def start_drive(self, settings: DriveSettings) -> None: ...

    def stop_drive(self) -> None: ...

    def restart(self) -> None: ...


class Stepper(plugin.SimPlugin):
    """Steps ``run`` at ``speedup`` drive seconds per wall-clock second (at Studio's speed 100 %)."""

    def __init__(self, run: Run, speedup: float) -> None:
        self.run, self.speedup = run, speedup
        self.control = sim.StepControl()  # the pause and speed Studio's UI sets (its own stepping is not used)
        self.model = copy.deepcopy(run.model)  # Studio's copy: what the browser's edits and scrubbing touch
        self.data = mujoco.MjData(self.model)
        run.show(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        root = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")  # the robot's root body
        self.model.stat.center = self.data.subtree_com[root]  # Studio's free camera looks at the robot
        self.model.stat.extent = VIEW_EXTENT_M
        self.error = ""
        self.rate = 0.0  # drive seconds shown per wall-clock second, smoothed
        self._owed_s = 0.0  # drive time asked for but not yet a whole frame (s)
        self._last_wall: float | None = None
        self._history_index = 0  # 0 at the newest frame of Studio's history, < 0 while scrubbing
        self._at_head = False  # moving Studio's history to its newest frame: its pause request is ours
        self._pending: list[tuple[float, ...]] = []
        self._stale = True  # Studio's data does not hold the run's frame (start, Reset)
        self._reported_pct = -1.0
        self._step_control: messages.StepControlSnapshot | None = None  # as last sent or received
        self._status: RunStatusSnapshot | None = None
        self._status_wall = 0.0

    # -- publishing ----------------------------------------------------------------------
    def publish(self) -> None:
        """Hand Studio the model and data it shows (call once the viewer runs)."""
        self._show()
        self.handle.set_model(self.model, data=self.data)
        self._send_status(force=True)

    def _show(self) -> None:
        """The run's frame into Studio's data, its sample to the panel."""
        self.run.show(self.model, self.data)
        self._pending.append(self.run.sample())
        self._stale = False

    def status(self) -> RunStatusSnapshot:
        r = self.run
        p = r.params
        return RunStatusSnapshot(r.title, r.replay, r.heating, r.settings, self.error, p.spring.max_temp_k,
                                 r.max_current_a, round(self.rate, 1))

    def _send_status(self, force: bool = False) -> None:
        status, now = self.status(), time.monotonic()
        if status == self._status:
            return
        if not force and self._status is not None and now - self._status_wall < STATUS_EVERY_S \
                and dataclasses.replace(status, rate=self._status.rate) == self._status:
            return
        self._status, self._status_wall = status, now
        self.handle.send_to_viewer(status)

    def _report_step_control(self) -> None:
        """Studio's pause and speed, and the speed achieved (in % of ``--speedup``, 1 % deadband), when changed."""
        pct = 100.0 * self.rate / self.speedup
        if self._reported_pct < 0.0 or abs(pct - self._reported_pct) >= 1.0:
            self._reported_pct = pct
        snapshot = messages.StepControlSnapshot.from_step_control(self.control, speed_measured=self._reported_pct)
        if snapshot != self._step_control:
            self._step_control = snapshot
            self.handle.send_to_viewer(snapshot)

    def _pause(self, paused: bool) -> None:
        self.control.set_pause_state(sim.PauseState.NORMAL_PAUSED if paused else sim.PauseState.UNPAUSED)
        self._report_step_control()

    @property
    def paused(self) -> bool:
        return self.control.get_pause_state() != sim.PauseState.UNPAUSED

    # -- Studio's controls ---------------------------------------------------------------
    @messages.handler
    def on_step_control(self, event: messages.StepControlSnapshot) -> bool:
        self.control.set_pause_state(event.pause_state)
        self.control.set_speed(event.speed)
        self.control.set_noise_parameters(event.noise_scale, event.noise_rate)  # kept, not applied: no noise
        self._step_control = dataclasses.replace(event, speed_measured=self._reported_pct)  # no echo
        return True

    @messages.handler
    def on_pause(self, event: messages.RequestPauseEvent) -> bool:
        if not self._at_head:
            self._pause(event.pause_state != sim.PauseState.UNPAUSED)
        return True

    @messages.handler
    def on_scrub(self, snapshot: sim_history.SimHistorySnapshot) -> None:
        self._history_index = snapshot.index  # SimHistory (after this) loads the frame into Studio's data

    @messages.handler
    def on_single_step(self, _: messages.SingleStepEvent) -> bool:
        self._to_head()
        self._advance(1)
        return True

    @messages.handler
    def on_reset(self, _: messages.ResetEvent) -> None:
        """Start the run over (Studio's Reset); SimHistory and the handle then reset their side."""
        self.run.restart()
        self.error, self._owed_s, self._pending, self._stale = "", 0.0, [], True
        self.handle.send_to_viewer(RunResetEvent())

    @messages.handler
    def on_load_model(self, _: messages.LoadModelEvent) -> bool:
        """A model dropped onto the page (or Reload) is not loaded: this viewer shows the run."""
        return True

    @messages.handler
    def on_drive(self, event: DriveRequestEvent) -> bool:
        try:
            self.error = ""
            if event.settings is None:
                self.run.stop_drive()
            else:
                self.run.start_drive(event.settings)
        except ConfigError as exc:
            self.run.stop_drive()
            self.error = str(exc)
        self._send_status(force=True)
        return True

    # -- stepping ------------------------------------------------------------------------
    def _to_head(self) -> None:
        """Studio's history back at its newest frame (recording after a scrubbed one would drop the frames after
        it); the next frame is the run's own again."""
        if self._history_index:
            self._at_head = True
            self.handle.dispatch(sim_history.SimHistorySnapshot(index=0))
            self._at_head = False

    def _advance(self, frames: int) -> bool:
        """Up to ``frames`` frames within the step budget; False if it stopped short (budget, end, fault)."""
        start, run = time.perf_counter(), self.run
        done = 0
        try:
            while done < frames:
                if run.time_s + 0.5 * run.frame_s > run.end_s:
                    self._pause(True)  # the replay's end
                    break
                run.advance_to(run.time_s + run.frame_s)
                self._pending.append(run.sample())
                done += 1
                if time.perf_counter() - start > STEP_BUDGET_S:
                    break
        except SimulationError as exc:
            run.stop_drive()
            self.error = f"simulation error: {exc}; Reset starts the run over"
            self._pause(True)
        if done:
            run.show(self.model, self.data)
        return done == frames

    @messages.handler
    def on_step(self, event: messages.StepEvent) -> bool:
        now = time.perf_counter()
        wall = min(now - self._last_wall, STEP_BUDGET_S) if self._last_wall is not None else 0.0
        self._last_wall = now
        if not self.paused:
            self._to_head()
            t0 = self.run.time_s
            self._owed_s += wall * self.speedup * self.control.get_speed() / 100.0
            frames = int(self._owed_s / self.run.frame_s)
            self._owed_s = self._owed_s - frames * self.run.frame_s if self._advance(frames) else 0.0
            if wall > 0.0:
                self.rate += RATE_SMOOTHING * ((self.run.time_s - t0) / wall - self.rate)
        if self._stale:
            self._show()
        if self._pending:
            self.handle.send_to_viewer(SamplesEvent(np.array(self._pending)))
            self._pending = []
        self._report_step_control()
        self._send_status()
        time.sleep(max(0.001, FRAME_WALL_S - (time.perf_counter() - now)))
        return True
