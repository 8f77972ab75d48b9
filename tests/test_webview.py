"""`view --web` without a browser: the samples table, the panel's readouts, the drive switch and its limits,
the stepper on Studio's message channels (the project's Simulation, pause, step, scrubbing, reset), the replay
and its poses, the command's errors, and the server's binding and shutdown in a subprocess."""

from __future__ import annotations

import argparse
import signal
import socket
import urllib.request
from importlib import resources

import mujoco
import numpy as np
import pytest
from mujoco.studio import launch_thread, messages, sim, sim_history, viewer_handle

from conftest import AMBIENT_K, start_web_server
from inchworm_mj.cli import build_parser, main
from inchworm_mj.core.actuator import sma_state_address
from inchworm_mj.core.build import build_model
from inchworm_mj.core.config import load_params
from inchworm_mj.core.drive import SquareWave
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.api import Run
from inchworm_mj.runs import write_run
from inchworm_mj.core.sim import Simulation, simulate
from inchworm_mj.webview.events import DriveRequestEvent, RunResetEvent, RunStatusSnapshot, SamplesEvent
from inchworm_mj.webview.heater import DriveSettings, SwitchedDrive, drive_params
from inchworm_mj.webview.live import LiveRun
from inchworm_mj.webview.panel import readouts
from inchworm_mj.webview.pose import ArchFit
from inchworm_mj.webview.replay import ReplayRun, read_trajectory
from inchworm_mj.webview.series import COLUMNS, Series
from inchworm_mj.webview.server import HISTORY_S
from inchworm_mj.webview.stepper import Stepper

PAPER = DriveSettings("square", 4.0, 0.25, 240.0)  # the paper's drive: 4 A, 60 s on, 180 s off
LOOPBACK_HEX = "0100007F"  # 127.0.0.1 as /proc/net/tcp writes it (little-endian hex)


def sma_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The heater's SMA plugin state in Studio's ``data`` of the display ``model`` (no plugins): T (K), xi, ...,
    copied into its userdata at the place the simulated model keeps it."""
    assert model.nplugin == 0  # Studio's page runs MuJoCo in the browser, which cannot load the plugins
    adr = sma_state_address(build_model(load_params()))
    return data.userdata[adr:adr + 6]  # T, xi, the fronts, the sleeve's T, the current


def row(**values: float) -> np.ndarray:
    r = np.zeros(len(COLUMNS))
    for name, v in values.items():
        r[COLUMNS.index(name)] = v
    return r


def view_args(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(["view", "--web", *argv])


# -- the samples table and the readouts -------------------------------------------------------------------------
def test_series_finds_the_sample_of_a_frame_and_drops_the_oldest_half_when_full() -> None:
    s = Series(capacity=8)
    s.extend(np.array([row(t_s=0.05 * k, sma_temp_k=300.0 + k) for k in range(6)]))
    assert s.at(0.10)[COLUMNS.index("sma_temp_k")] == 302.0  # exact frame time
    assert s.at(0.12)[COLUMNS.index("sma_temp_k")] == 302.0  # between frames: the one before
    assert s.at(-0.05) is None
    s.extend(np.array([row(t_s=0.05 * k) for k in range(6, 10)]))  # 10 > 8: keep the newest, at most half
    t = s.column("t_s")
    assert len(s) <= 8 and t[-1] == pytest.approx(0.45) and np.all(np.diff(t) > 0)
    thinned = s.decimated(2)
    assert len(thinned) <= 3 and thinned[-1, 0] == pytest.approx(0.45)  # the newest sample is always drawn


def test_readouts_give_the_values_in_display_units_and_flag_the_limit() -> None:
    first = row(rear_x_m=0.0050, com_x_m=0.0300)
    hot = row(t_s=61.25, current_a=4.0, sma_temp_k=433.15, martensite_frac=0.25, sma_force_n=0.0815,
              rear_x_m=0.0073, front_x_m=0.0501, com_x_m=0.0312)
    values = dict(readouts(hot, first, max_temp_k=423.15))
    assert values == {"time": "61.2 s", "heater": "ON 4.00 A", "SMA temperature": "160.0 C  OVER LIMIT 150 C",
                      "martensite fraction": "0.250", "spring force": "81.5 mN", "rear foot x": "2.30 mm",
                      "front foot x": "45.10 mm", "crawl so far": "1.20 mm"}
    cool = dict(readouts(row(sma_temp_k=AMBIENT_K), first, max_temp_k=423.15))
    assert cool["heater"] == "off" and cool["SMA temperature"] == "25.0 C" and cool["spring force"] == "0.0 mN"


# -- the drive switch and its limits ------------------------------------------------------------------------------
def test_a_started_square_wave_begins_with_its_heating_phase() -> None:
    heater = SwitchedDrive()
    assert heater.current(10.0) == 0.0 and not heater.running  # off until started
    params = drive_params(view_args(), PAPER)
    heater.start(params, 100.0)  # 100 s into the run: the paper's wave is off there (100 mod 240 > 60)
    assert SquareWave(4.0, 0.25, 240.0).current(100.0) == 0.0
    assert heater.current(100.5) == 4.0 and heater.current(159.5) == 4.0 and heater.current(160.5) == 0.0
    heater.stop()
    assert heater.current(100.5) == 0.0


@pytest.mark.parametrize("settings", [DriveSettings("square", 30.0, 0.25, 240.0),
                                      DriveSettings("square", 4.0, 1.5, 240.0),
                                      DriveSettings("square", 4.0, 0.25, -1.0)])
def test_the_panel_refuses_what_the_command_line_refuses_with_its_line(settings, capsys, tmp_path) -> None:
    argv = ["--current", f"{settings.current_a:g}", "--duty", f"{settings.duty:g}", "--period", f"{settings.period_s:g}"]
    assert main(["simulate", *argv, "--quiet", "--out", str(tmp_path)]) == 2
    cli_line = capsys.readouterr().err.strip().removeprefix("inchworm-mj: error: ")
    with pytest.raises(ConfigError) as refused:
        drive_params(view_args(), settings)
    assert str(refused.value) == cli_line


def test_the_thermostat_refuses_a_hot_setpoint_at_the_temperature_limit(tmp_path, capsys) -> None:
    cfg = tmp_path / "hot.toml"
    cfg.write_text("[drive]\nhot_above_af_kelvin = 90.0\n")  # 78 + 0.4 + 90 C: above the 150 C limit
    assert main(["simulate", "--drive", "thermostat", "--config", str(cfg), "--quiet", "--out", str(tmp_path)]) == 2
    cli_line = capsys.readouterr().err.strip().removeprefix("inchworm-mj: error: ")
    with pytest.raises(ConfigError) as refused:
        drive_params(view_args("--config", str(cfg)), DriveSettings("thermostat", 4.0, 0.25, 240.0))
    assert str(refused.value) == cli_line and "spring.max_temp_c" in cli_line


# -- the stepper on Studio's channels, no viewer ------------------------------------------------------------------
class Headless:
    """A Stepper and Studio's SimHistory behind a ViewerHandle whose viewer end the test plays."""

    def __init__(self, run, speedup: float = 1e6) -> None:
        self.run = run
        self.stepper = Stepper(run, speedup)
        self.history = sim_history.SimHistory(min_seconds=HISTORY_S)
        self.viewer, sim_end = launch_thread.make_thread_endpoints()
        self.handle = viewer_handle.ViewerHandle(sim_end, sim_plugins=[self.stepper, self.history])
        self.stepper.publish()
        self.events: list = []
        self.snapshots: dict = {}

    def sync(self, n: int = 1) -> None:
        for _ in range(n):
            self.handle.sync()
            self.events += self.viewer.get_sim_events()
            self.snapshots |= {type(s): s for s in self.viewer.get_sim_snapshots()}

    def until(self, t_s: float, max_syncs: int = 500) -> None:
        for _ in range(max_syncs):
            if self.run.time_s >= t_s:
                return
            self.sync()
        raise AssertionError(f"the run did not reach {t_s} s in {max_syncs} syncs (at {self.run.time_s} s)")

    def send(self, message: messages.Message) -> None:
        self.viewer.send_to_sim(message)
        self.sync()

    def samples(self) -> np.ndarray:
        return np.vstack([e.rows for e in self.events if isinstance(e, SamplesEvent)])

    def close(self) -> None:
        self.handle.close()
        self.run.close()


@pytest.fixture
def headless(request):
    """A live run stepped as fast as the budget allows, or at ``speedup`` (indirect parameter)."""
    h = Headless(LiveRun(view_args(), load_params()), getattr(request, "param", 1e6))
    yield h
    h.close()


def test_the_stepper_runs_the_projects_simulation_with_the_panels_drive(headless) -> None:
    """Reference: a Simulation of its own with the paper's square wave from t = 0, advanced to the same drive time:
    the same samples to the last bit (the drive intervals and rest of Simulation.advance_to, not a bare mj_step)."""
    headless.send(DriveRequestEvent(PAPER))  # before any frame: the drive starts at t = 0
    headless.until(20.0)
    t = headless.run.time_s
    with Simulation(load_params(), SquareWave(4.0, 0.25, 240.0)) as ref:
        ref.advance_to(t)
        assert headless.run.sample() == ref.sample()
    rows = headless.samples()
    assert rows[-1, 0] == t and np.all(np.diff(rows[:, 0]) == pytest.approx(0.05))  # one sample per 50 ms frame
    temp = rows[:, COLUMNS.index("sma_temp_k")]
    assert temp[0] == pytest.approx(AMBIENT_K) and temp[-1] > AMBIENT_K + 20.0
    # Studio's data (what it streams and records) carries the SMA state: the heater plugin's state [T, xi, ...]
    assert sma_state(headless.stepper.model, headless.stepper.data)[0] == temp[-1] and headless.stepper.data.time == t
    status = headless.snapshots[RunStatusSnapshot]
    assert status.heating and status.settings == PAPER and status.error == ""


def test_a_refused_drive_switches_the_heater_off_and_says_why(headless) -> None:
    headless.send(DriveRequestEvent(PAPER))
    headless.until(1.0)
    assert headless.run.heating and headless.run.sim.current_a == 4.0
    headless.send(DriveRequestEvent(DriveSettings("square", 30.0, 0.25, 240.0)))
    status = headless.snapshots[RunStatusSnapshot]
    assert not status.heating and status.error.startswith("--current: got 30 A; allowed: 0 to")
    headless.until(headless.run.time_s + 0.2)
    assert headless.run.sim.current_a == 0.0  # off from the next drive interval on


def test_pause_holds_the_run_and_a_step_is_one_sma_update(headless) -> None:
    headless.until(0.5)
    headless.send(messages.StepControlSnapshot(pause_state=sim.PauseState.NORMAL_PAUSED))
    t = headless.run.time_s
    headless.sync(5)
    assert headless.run.time_s == t
    headless.send(messages.SingleStepEvent())
    assert headless.run.time_s == pytest.approx(t + load_params().contact.sma_step_s)
    assert headless.stepper.paused  # a step does not resume


@pytest.mark.parametrize("headless", [30.0], indirect=True)  # ~0.5 s of drive time a frame: many recorded frames
def test_scrubbing_shows_a_recorded_frame_with_its_sma_state_and_run_goes_on_from_the_newest(headless) -> None:
    headless.send(DriveRequestEvent(PAPER))
    headless.until(15.0)
    headless.send(messages.StepControlSnapshot(pause_state=sim.PauseState.NORMAL_PAUSED))
    live_t = headless.run.time_s
    size = headless.snapshots[sim_history.SimHistorySnapshot].size
    assert size > 5
    headless.send(sim_history.SimHistorySnapshot(index=-(size - 2)))  # far back in Studio's history
    shown_t, data = headless.stepper.data.time, headless.stepper.data
    assert shown_t < live_t - 5.0 and headless.run.time_s == live_t  # the simulation is not rewound
    series = Series()
    series.extend(headless.samples())
    sample = series.at(shown_t)
    assert sample[0] == pytest.approx(shown_t, abs=1e-9)  # the panel has that frame's sample
    sma = sma_state(headless.stepper.model, data)
    assert sma[0] == sample[COLUMNS.index("sma_temp_k")]  # and Studio's frame its SMA state
    assert sma[1] == sample[COLUMNS.index("martensite_frac")]
    assert sma[0] < headless.run.sim.sma_temp_k - 1.0  # an earlier, cooler state than the live one
    headless.send(messages.StepControlSnapshot(pause_state=sim.PauseState.UNPAUSED))
    headless.sync(3)
    assert headless.stepper.data.time > live_t and headless.snapshots[sim_history.SimHistorySnapshot].index == 0
    assert headless.snapshots[sim_history.SimHistorySnapshot].size >= size  # no recorded frame dropped


def test_reset_starts_the_run_over_with_the_heater_off(headless) -> None:
    headless.send(DriveRequestEvent(PAPER))
    headless.until(5.0)
    headless.send(messages.StepControlSnapshot(pause_state=sim.PauseState.NORMAL_PAUSED))
    headless.events.clear()
    headless.send(messages.ResetEvent())
    assert headless.run.time_s == 0.0 and not headless.run.heating
    assert headless.run.sim.sma_temp_k == pytest.approx(AMBIENT_K)
    assert isinstance(headless.events[0], RunResetEvent)  # the panel drops its samples, then gets the new start
    assert headless.samples()[0, 0] == 0.0 and headless.stepper.data.time == 0.0


def test_a_model_dropped_onto_the_page_is_not_loaded(headless) -> None:
    """Studio loads a dropped file (LoadModelEvent with its path) unless a plugin consumes the event; the shipped
    scene is a model it would load."""
    scene = resources.files("inchworm_mj.models") / "scene.xml"
    assert mujoco.MjModel.from_xml_path(str(scene)).nbody > 0
    headless.send(messages.LoadModelEvent(path=str(scene)))
    assert headless.handle.model is headless.stepper.model and headless.handle.data is headless.stepper.data


# -- the replay ---------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """One 60 s period of a half-duty square wave on sandpaper, written as `simulate` writes it; and the qpos of the same run
    at its 10 Hz samples (the poses the replay should approach)."""
    params = load_params(overrides={"run": {"surface": "sandpaper", "current_a": 4.0, "duty": 0.5, "period_s": 60.0,
                                            "cycles": 1}})
    out = tmp_path_factory.mktemp("run")
    result = simulate(params)
    write_run(out, Run(result))
    qpos = []
    with Simulation(params) as sim_:
        for t in result.trajectory.array("t_s"):
            sim_.advance_to(t)
            qpos.append(sim_.data.qpos.copy())
    return out, result, np.array(qpos)


def test_the_replay_reads_trajectory_csv_back_in_si_units(short_run) -> None:
    out, result, _ = short_run
    rows = read_trajectory(out / "trajectory.csv")
    assert rows.shape == (len(result.trajectory.rows), len(COLUMNS))
    np.testing.assert_allclose(rows, np.array(result.trajectory.rows), rtol=1e-5, atol=1e-9)  # the CSV's 6 digits


def test_the_replayed_pose_has_the_recorded_feet_and_span_and_the_simulated_arch(short_run) -> None:
    out, result, qpos = short_run
    run = ReplayRun(view_args("--replay", str(out)), out)
    assert run.params.surface.name == "sandpaper"  # from summary.json
    model, data = run.model, mujoco.MjData(run.model)
    truth = mujoco.MjData(model)
    worst_site, worst_body = 0.0, 0.0
    for k in range(0, len(run.rows), 5):
        run.advance_to(run.rows[k, 0])
        run.show(model, data)
        mujoco.mj_kinematics(model, data)
        r = run.rows[k]
        for site, x, z in (("rear_sole", "rear_x_m", "rear_z_m"), ("front_sole", "front_x_m", "front_z_m")):
            pos = data.site(site).xpos
            worst_site = max(worst_site, abs(pos[0] - r[COLUMNS.index(x)]), abs(pos[2] - r[COLUMNS.index(z)]))
        truth.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, truth)
        worst_body = max(worst_body, float(np.max(np.abs(data.xpos[1:] - truth.xpos[1:]))))
        assert sma_state(model, data)[0] == r[COLUMNS.index("sma_temp_k")]
        assert data.ctrl[0] == r[COLUMNS.index("current_a")]
    assert worst_site < 2e-6  # the recorded sole centres (m)
    assert worst_body < 0.5e-3  # every body within half a millimetre of the simulated one (m)
    assert result.summary()["min_martensite_frac"] < 0.1  # the run did arch the body


@pytest.mark.parametrize("hinges", [2, 8])
def test_the_arch_fit_poses_any_chain(hinges: int) -> None:
    """A chain of other than 4 hinges, arched by the heated spring: the fitted pose has the simulated sole centres
    and spring span, and its bodies lie within a millimetre of the simulated ones."""
    with Simulation(load_params(overrides={"body": {"hinges": hinges}, "run": {"cycles": 1}})) as sim_:
        sim_.advance_to(40.0)
        m, d = sim_.model, sim_.data
        rear, front = (d.site(f"{f}_sole").xpos.copy() for f in ("rear", "front"))
        span = float(np.linalg.norm(d.site("front_anchor").xpos - d.site("rear_anchor").xpos))
        bodies = d.xpos[1:].copy()
        fit = ArchFit(m)
        q = fit.qpos(rear[0], rear[2], front[0], front[2], span)
    posed = mujoco.MjData(m)
    posed.qpos[:] = q
    mujoco.mj_kinematics(m, posed)
    for site, x in (("rear_sole", rear), ("front_sole", front)):
        assert posed.site(site).xpos[[0, 2]] == pytest.approx(x[[0, 2]], abs=2e-6)
    posed_span = np.linalg.norm(posed.site("front_anchor").xpos - posed.site("rear_anchor").xpos)
    assert posed_span == pytest.approx(span, abs=2e-6)
    assert np.max(np.abs(posed.xpos[1:] - bodies)) < 1e-3


def test_a_replay_plays_every_recorded_row_and_pauses_at_the_end(short_run) -> None:
    out, result, _ = short_run
    h = Headless(ReplayRun(view_args("--replay", str(out)), out))
    try:
        h.until(result.trajectory.rows[-1][0])
        h.sync(2)
        assert h.stepper.paused and h.snapshots[RunStatusSnapshot].replay
        np.testing.assert_array_equal(h.samples(), read_trajectory(out / "trajectory.csv"))  # each row once, in order
    finally:
        h.close()


# -- the command's errors ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, flag", [
    (["view", "--port", "8080"], "--port"),
    (["view", "--replay", "out"], "--replay"),
    (["view", "--web", "--port", "70000"], "--port"),
    (["view", "--web", "--speedup", "0"], "--speedup"),
    (["view", "--web", "--host", "192.0.2.1"], "--host"),  # TEST-NET-1 (RFC 5737): no machine's own address
    (["view", "--web", "--replay", "nowhere"], "--replay"),
])
def test_bad_input_exits_2_with_one_line_naming_the_option(argv, flag, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and "allowed" in err and "Traceback" not in err


def test_a_replay_refuses_drive_options(short_run, capsys) -> None:
    assert main(["view", "--web", "--replay", str(short_run[0]), "--current", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--current: not with --replay" in err


def test_a_port_in_use_exits_2_with_one_line(capsys) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["view", "--web", "--quiet", "--port", str(port)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"inchworm-mj: error: --port: {port} is in use; allowed: a free port (1-65535), or 0 for the first "
                   f"free one from 8080")


# -- the server, in a subprocess ------------------------------------------------------------------------------------
def listening_addresses(port: int) -> set[str]:
    """Local addresses (hex, as /proc/net/tcp{,6} write them) with a socket listening on ``port``."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in open(table).read().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


@pytest.mark.parametrize(("sig", "status", "line"), [(signal.SIGTERM, 143, "terminated"),
                                                     (signal.SIGINT, 130, "interrupted")])
def test_the_server_listens_on_loopback_only_and_stops_on_sigterm_or_ctrl_c(tmp_path, sig, status, line) -> None:
    """Stopped cleanly (and said so), then the command line's own ending, as for every command."""
    proc, url = start_web_server(tmp_path, "--quiet")
    try:
        port = int(url.rsplit(":", 1)[1].strip("/"))
        assert listening_addresses(port) == {LOOPBACK_HEX}
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
        proc.send_signal(sig)
        assert proc.wait(timeout=30) == status
        assert (tmp_path / "stdout.txt").read_text().strip().endswith("inchworm-mj: view --web stopped")
        assert (tmp_path / "stderr.txt").read_text().strip().endswith(f"inchworm-mj: {line}")
    finally:
        if proc.poll() is None:
            proc.kill()
