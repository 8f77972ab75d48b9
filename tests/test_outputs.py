"""Outputs complete or absent: a command's files appear together, an interrupted run leaves nothing, JSON is
strict, and every error ends in one line."""

from __future__ import annotations

import dataclasses
import errno
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from inchworm_mj import outputs
from inchworm_mj.cli import main
from inchworm_mj.core.config import load_params
from inchworm_mj.core.params import FootFriction
from inchworm_mj.core.sim import simulate

SHORT = ["--period", "20", "--cycles", "1", "--quiet"]


def test_a_staged_set_replaces_the_last_run_s_and_keeps_other_files(tmp_path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "variants.csv").write_text("from an earlier run")
    with outputs.staged(out, ("gait.json", "variants.csv")):
        outputs.write_json(out / "gait.json", {"speed_mm_s": 0.09})
        assert not (out / "gait.json").exists()  # not until the command has finished
    assert json.loads((out / "gait.json").read_text()) == {"speed_mm_s": 0.09}
    assert not (out / "variants.csv").exists() and (out / "notes.txt").read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_an_interrupted_set_leaves_the_folder_as_it_was(tmp_path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    with pytest.raises(KeyboardInterrupt), outputs.staged(out, ("summary.json", "trajectory.csv")):
        outputs.write_csv(out / "trajectory.csv", ("t_s",), [[0.0]])
        raise KeyboardInterrupt
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"] and (out / "summary.json").read_text() == "{}"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_json_holds_no_nan_or_infinity(tmp_path) -> None:
    outputs.write_json(tmp_path / "s.json", {"rate": math.inf, "cycle_s": math.nan, "runs": [1.0, -math.inf]})

    def refuse(name: str) -> None:
        raise AssertionError(f"not JSON: {name}")

    assert json.loads((tmp_path / "s.json").read_text(), parse_constant=refuse) == {
        "rate": None, "cycle_s": None, "runs": [1.0, None]}


def test_a_sole_the_plugin_cannot_run_is_refused_before_the_run() -> None:
    """A sole whose coefficient is infinite (past the config file's checks) is refused by the sole plugin's own
    config check, naming the attribute, before anything steps (it once divided by zero inside the step)."""
    p = load_params(overrides={"run": {"cycles": 1, "period_s": 20.0}})
    bad = FootFriction(static=(math.inf,) * 3, kinetic=(math.inf,) * 3)
    with pytest.raises(ValueError, match="inchworm.sole: config attribute 'static' is 'inf inf inf'; allowed: numbers"):
        simulate(dataclasses.replace(p, surface=dataclasses.replace(p.surface, rear=bad)))


def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(tmp_path, capsys, monkeypatch) -> None:
    from inchworm_mj.core import sim

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(sim, "simulate", broken)
    assert main(["simulate", *SHORT, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == ["inchworm-mj: simulate: internal error: RuntimeError: a bug (run with --debug for the "
                                "traceback, and please report it)"]
    assert main(["--debug", "simulate", *SHORT, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().endswith("please report it)") and not (tmp_path / "o").exists()


def test_sigterm_stops_a_run_like_ctrl_c_and_leaves_nothing(tmp_path) -> None:
    """The console entry point under SIGTERM: exit status 143, one line on a line of its own, no output folder
    and no temporary files."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "inchworm_mj.cli", "simulate", "--period", "3600", "--cycles", "2",
                             "--out", str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".run.partial-*")) and time.monotonic() < deadline:
        time.sleep(0.05)  # started: its output is being staged
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert err.replace("\r", "\n").splitlines()[-1] == "inchworm-mj: terminated"
    assert list(tmp_path.iterdir()) == []


def _names(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_mount_point_as_out_gets_every_file(tmp_path) -> None:
    """--out a tmpfs mounted in a mount namespace of the test's own: the files are there, and nothing else, and the
    file list is printed."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", 'mount -t tmpfs none "$0"', str(mnt)], capture_output=True)
    if probe.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {probe.stderr.decode().strip()}")
    script = ('mount -t tmpfs none "$0" && "$1" -m inchworm_mj.cli simulate --cycles 1 --period 20 --quiet --out "$0" '
              '&& echo ":" && ls -A "$0"')
    proc = subprocess.run(["unshare", "-rm", "sh", "-c", script, str(mnt), sys.executable], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    printed, listing = proc.stdout.split(":\n")
    assert listing.split() == ["summary.json", "trajectory.csv", "trajectory.png"]
    assert printed.splitlines()[-1] == "-> " + ", ".join(str(mnt / f) for f in ("trajectory.csv", "summary.json",
                                                                                "trajectory.png"))


def test_a_rename_that_would_cross_file_systems_is_a_copy_fsync_and_rename(tmp_path, monkeypatch) -> None:
    """Where a rename from the stage would cross devices (EXDEV), each file is copied beside its place, synced to
    disk and renamed there: the files arrive whole, the stage goes."""
    replace, synced = os.replace, []

    def no_crossing(src, dst) -> None:
        if ".partial-" in str(src) and ".partial-" not in str(dst):
            raise OSError(errno.EXDEV, os.strerror(errno.EXDEV), str(src), None, str(dst))
        replace(src, dst)

    fsync = os.fsync
    monkeypatch.setattr(os, "replace", no_crossing)
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), fsync(fd)))
    for out in (tmp_path / "new", tmp_path / "existing"):
        if out.name == "existing":
            out.mkdir()
        synced.clear()
        with outputs.staged(out, ("a.json", "b.csv")):
            outputs.write_json(out / "a.json", {"x": 1})
            outputs.write_csv(out / "b.csv", ("t_s",), [[0.5]])
        assert _names(out) == ["a.json", "b.csv"] and len(synced) == 2
        assert json.loads((out / "a.json").read_text()) == {"x": 1} and (out / "b.csv").read_text() == "t_s\n0.5\n"
    assert _names(tmp_path) == ["existing", "new"]


def test_the_file_list_is_printed_once_the_files_are_there(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    with outputs.staged(out, ("a.json",)):
        outputs.write_json(out / "a.json", {})
        outputs.when_written(out, "-> out/a.json")
        assert capsys.readouterr().out == "" and not out.exists()
    assert capsys.readouterr().out == "-> out/a.json\n" and (out / "a.json").exists()
    with pytest.raises(KeyboardInterrupt), outputs.staged(out, ("a.json",)):
        outputs.when_written(out, "-> out/a.json")
        raise KeyboardInterrupt
    assert capsys.readouterr().out == ""


@pytest.fixture
def read_only(tmp_path):
    """A folder this process cannot write in, holding a folder it can (root: the parent made immutable)."""
    parent = tmp_path / "ro"
    (parent / "sub").mkdir(parents=True)
    if os.geteuid() == 0:
        made = subprocess.run(["chattr", "+i", str(parent)], capture_output=True)
        if made.returncode:
            pytest.skip(f"cannot make a folder read-only for root here: {made.stderr.decode().strip()}")
        yield parent
        subprocess.run(["chattr", "-i", str(parent)], check=True)
    else:
        parent.chmod(0o555)
        yield parent
        parent.chmod(0o755)


def test_an_out_that_is_writable_in_a_read_only_folder_is_used(read_only, capsys) -> None:
    """``ro`` cannot be written, ``ro/sub`` can: the run's files go into ``ro/sub`` (the stage inside it)."""
    with pytest.raises(OSError):
        (read_only / "probe").mkdir()
    assert main(["simulate", *SHORT, "--out", str(read_only / "sub")]) == 0
    assert _names(read_only / "sub") == ["summary.json", "trajectory.csv", "trajectory.png"]
    assert main(["simulate", *SHORT, "--out", str(read_only / "new")]) == 2  # it would have to be made in ro
    assert capsys.readouterr().err.strip().endswith("allowed: a folder this user can write")


def test_a_stage_left_by_a_killed_run_is_named_and_removed_when_a_day_old_or_with_clean(tmp_path, capsys) -> None:
    """SIGKILL leaves the stage; the next run into the same --out names it and keeps it while it is young, removes
    it once a day old, or at once with --clean. A stage that a running command holds is never touched."""
    out = tmp_path / "run"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "inchworm_mj.cli", "simulate", "--period", "3600", "--cycles", "2",
                             "--out", str(out)], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not list(out.glob(".partial-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    [left] = list(out.glob(".partial-*"))
    assert main(["simulate", *SHORT, "--out", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(left) in err[0] and "kept" in err[0] and "--clean" in err[0], err
    assert left.is_dir()
    day_ago = time.time() - outputs.STALE_S - 60
    os.utime(left, (day_ago, day_ago))
    assert main(["simulate", *SHORT, "--out", str(out)]) == 0
    assert "removed" in capsys.readouterr().err and not left.exists()
    beside = tmp_path / ".run.partial-x"  # a run killed before --out was made stages beside it
    beside.mkdir()
    assert main(["simulate", *SHORT, "--clean", "--out", str(out)]) == 0
    assert str(beside) in capsys.readouterr().err and _names(tmp_path) == ["run"]
    assert _names(out) == ["summary.json", "trajectory.csv", "trajectory.png"]
    with outputs.staged(out, ("a.json",)) as stage:
        assert outputs.sweep_stale(out, clean=True) == [] and stage.is_dir()  # held: a run in progress
    assert capsys.readouterr().err == ""
