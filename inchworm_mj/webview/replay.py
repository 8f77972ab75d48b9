"""The replay: a finished ``simulate`` run played from its ``DIR/trajectory.csv``, nothing simulated.

The model is built from the run options, the surface from ``DIR/summary.json`` unless
``--surface`` names one (a run made with ``--config`` or ``--assembly`` needs them again). Each
frame is one recorded row: the SMA state and the heater current as recorded, the robot posed by
:class:`inchworm_mj.webview.pose.ArchFit` from the feet and the spring's span.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np

from inchworm_mj.core import bounds
from inchworm_mj.core.actuator import sma_state_address
from inchworm_mj.core.build import build_display_model, build_model
from inchworm_mj.core.config import surface_names
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.inputs import read_columns, read_text
from inchworm_mj.options import params_from_args
from inchworm_mj.outputs import TRAJECTORY_COLUMNS
from inchworm_mj.core.params import DRIVE_MODES
from inchworm_mj.webview.heater import DriveSettings, current_limit_a
from inchworm_mj.webview.pose import ArchFit
from inchworm_mj.webview.series import COLUMNS

_ALLOWED = "allowed: a folder written by `inchworm-mj simulate`"


def read_trajectory(path: Path) -> np.ndarray:
    """``trajectory.csv`` back in SI units: rows in the column order of :data:`COLUMNS` (ConfigError if unreadable)."""
    names = tuple(c[0] for c in TRAJECTORY_COLUMNS)
    columns = read_columns(path, "--replay", names, min_rows=2)
    rows = np.empty((len(columns[names[0]]), len(COLUMNS)))
    for name, src, scale, offset in TRAJECTORY_COLUMNS:
        rows[:, COLUMNS.index(src)] = (columns[name] - offset) / scale
    if len(rows) < 2 or not np.all(np.diff(rows[:, 0]) > 0):
        raise ConfigError(f"--replay: {path} has fewer than 2 rows or times that do not increase; {_ALLOWED}")
    return rows


SUMMARY_NUMBERS = {"current_a": "run.current_a", "duty": "run.duty", "period_s": "run.period_s"}  # and their bounds


def run_summary(directory: Path, surfaces: list[str] | None) -> dict:
    """The drive and surface of ``DIR/summary.json`` (empty if the run has none), each checked: the surface one of
    ``surfaces`` (None: not read), the drive one of :data:`DRIVE_MODES`, the numbers inside the bounds of the
    ``run`` keys they were written from; ConfigError naming the file and the key otherwise."""
    path = directory / "summary.json"
    if not path.exists():
        return {}
    text = read_text(path, "--replay", _ALLOWED.removeprefix("allowed: "))
    try:
        summary = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise ConfigError(f"--replay: cannot read {path} ({exc}); {_ALLOWED}") from None
    if not isinstance(summary, dict):
        kind = {list: "an array", str: "a string", bool: "true or false", type(None): "null"}.get(type(summary),
                                                                                               "a number")
        raise ConfigError(f"--replay: {path} holds {kind}, not an object of the run's values; {_ALLOWED}")
    where = f"--replay: {path}"
    for key, allowed in (("surface", surfaces), ("drive", DRIVE_MODES)):
        if key in summary and allowed is not None and summary[key] not in allowed:
            raise ConfigError(f"{where}: {key}: got {bounds.shown(summary[key])}; allowed: {', '.join(allowed)}")
    for key, param in SUMMARY_NUMBERS.items():
        if key in summary:
            bounds.check(summary[key], f"{where}: {key}", bounds.PARAMS[param])
    return summary


class ReplayRun:
    """A recorded run shown frame by frame, one frame per recorded row (the recording's 10 Hz)."""

    replay = True

    def __init__(self, args: argparse.Namespace, directory: Path) -> None:
        summary = run_summary(directory, surface_names(args.surface_file) if args.surface is None else None)
        self.rows = read_trajectory(directory / "trajectory.csv")
        surface = args.surface if args.surface is not None else summary.get("surface")
        self.params = params_from_args(args, surface=surface)
        self.settings = DriveSettings(summary.get("drive", self.params.drive.mode),
                                      *(float(summary.get(k, d)) for k, d in
                                        (("current_a", self.params.run.current_a), ("duty", self.params.run.duty),
                                         ("period_s", self.params.run.period_s))))
        self.title = f"replay of {directory} ({self.params.surface.name})"
        self.max_current_a = current_limit_a(self.params)
        simulated = build_model(self.params)
        self.model = build_display_model(self.params, simulated)  # what Studio shows: the robot without its plugins
        self._sma = sma_state_address(simulated)  # the SMA plugin's state, in the display's userdata
        self.frame_s = float(self.rows[1, 0] - self.rows[0, 0])
        self.end_s = float(self.rows[-1, 0])
        self.restart()

    def _col(self, name: str) -> float:
        return float(self.rows[self._i, COLUMNS.index(name)])

    @property
    def time_s(self) -> float:
        return self._col("t_s")

    @property
    def heating(self) -> bool:
        return self._col("current_a") > 0.0

    def advance_to(self, t_s: float) -> None:
        """Show the last row at or before drive time ``t_s`` (s)."""
        self._i = max(0, int(np.searchsorted(self.rows[:, 0], t_s + 1e-6, side="right")) - 1)

    def sample(self) -> tuple[float, ...]:
        return tuple(self.rows[self._i])

    def show(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Pose the robot and set the recorded SMA state and current in Studio's ``data``."""
        data.qpos[:] = self._fit.qpos(*(self._col(c) for c in ("rear_x_m", "rear_z_m", "front_x_m", "front_z_m",
                                                                 "sma_length_m")))
        data.qvel[:] = 0.0
        data.userdata[self._sma:self._sma + 2] = self._col("sma_temp_k"), self._col("martensite_frac")
        data.ctrl[:] = self._col("current_a")
        data.time = self.time_s

    def start_drive(self, settings: DriveSettings) -> None:
        raise ConfigError("replay: the drive is the recorded one; allowed: `view --web` without --replay to drive")

    def stop_drive(self) -> None:
        """Nothing to switch off: the recorded current plays as recorded."""

    def restart(self) -> None:
        """Back to the first row."""
        self._i = 0
        self._fit = ArchFit(self.model)

    def close(self) -> None:
        pass
