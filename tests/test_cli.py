"""The command line end to end: outputs, their columns, and one-line errors with exit 2."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from inchworm_mj.cli import main

SHORT = ["--period", "40", "--duty", "0.5", "--cycles", "1", "--quiet"]


def test_simulate_writes_trajectory_and_summary(tmp_path) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "--surface", "paper", "--current", "4", *SHORT, "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "trajectory.csv")))
    for col in ("t_s", "current_a", "sma_temp_c", "martensite_frac", "sma_force_n", "sma_length_mm",
                "rear_x_mm", "front_x_mm", "com_x_mm"):
        assert col in rows[0]
    assert len(rows) == 40 * 10 + 1  # 10 Hz
    s = json.load(open(out / "summary.json"))
    for key in ("surface", "current_a", "duty", "period_s", "cycles", "displacement_mm",
                "displacement_mm_per_cycle", "speed_mm_s", "max_sma_temp_c", "wall_s", "realtime_factor"):
        assert key in s
    assert s["surface"] == "paper" and s["period_s"] == 40.0
    assert s["displacement_mm"] == pytest.approx(float(rows[-1]["com_x_mm"]) - float(rows[0]["com_x_mm"]), abs=1e-4)


@pytest.mark.parametrize("args, field", [
    (["--current", "-1"], "--current"),
    (["--duty", "0"], "--duty"),
    (["--duty", "1.5"], "--duty"),
    (["--surface", "ice"], "--surface"),
    (["--cycles", "0"], "--cycles"),
    (["--period", "abc"], "--period"),
])
def test_bad_input_exits_2_with_one_line_and_no_files(tmp_path, capsys, args, field) -> None:
    out = tmp_path / "never"
    assert main(["simulate", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_unknown_config_key(tmp_path, capsys) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[spring]\ncolour = 'red'\n")
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "spring.colour" in capsys.readouterr().err


def test_compare_surfaces_runs_in_parallel_and_plots(tmp_path) -> None:
    out = tmp_path / "cmp"
    assert main(["compare-surfaces", "--surfaces", "wood,sandpaper", *SHORT, "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "surfaces.csv")))
    assert [r["surface"] for r in rows] == ["wood", "sandpaper"]
    assert set(rows[0]) == {"surface", "displacement_mm_per_cycle", "speed_mm_s", "max_sma_temp_c"}
    assert (out / "displacement.png").stat().st_size > 10_000


def test_console_script_entry_point() -> None:
    r = subprocess.run([sys.executable, "-m", "inchworm_mj.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "simulate" in r.stdout and "compare-surfaces" in r.stdout
