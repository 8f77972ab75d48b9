"""The SMA commands end to end, on short runs: files written, bad input refused in one line."""

from __future__ import annotations

import csv
import json

import pytest

from inchworm_mj.cli import main


def test_bench_test_writes_curves_loop_and_units_study(tmp_path, capsys) -> None:
    args = ["bench-test", "--current", "4", "--load-g", "10", "--heat-s", "40", "--cool-s", "150", "--out",
            str(tmp_path), "--quiet"]
    assert main(args) == 0
    for name in ("bench.csv", "curves.png", "hysteresis.png", "summary.json", "table2_units.csv", "table2.png"):
        assert (tmp_path / name).exists(), name
    with open(tmp_path / "bench.csv") as fh:
        assert next(csv.reader(fh)) == ["t_s", "temp_c", "strain_pct", "load_n"]
    run = json.loads((tmp_path / "summary.json").read_text())["runs"][0]
    assert run["heating_half_stroke_c"] > run["cooling_half_stroke_c"]
    assert "0 of 144" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["bench-test", "--current", "2,x"], "--current"), (["bench-test", "--load-g", "-10"], "--load-g"),
    (["bench-test", "--heat-s", "0"], "--heat-s"), (["simulate", "--assembly", "glued"], "--assembly"),
    (["compare-assembly", "--max-s", "10"], "--max-s")])
def test_bad_input_is_one_line_exit_2(args, message, tmp_path, capsys) -> None:
    assert main([*args, "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_compare_assembly_and_models_on_a_short_drive(tmp_path, capsys) -> None:
    drive = ["--current", "4", "--duty", "0.5", "--period", "40", "--out", str(tmp_path), "--quiet"]
    assert main(["compare-assembly", *drive, "--max-s", "60"]) == 0
    rows = list(csv.DictReader(open(tmp_path / "assembly.csv")))
    assert [r["assembly"] for r in rows] == ["external", "embedded"]
    assert float(rows[1]["peak_temp_c"]) < float(rows[0]["peak_temp_c"])
    # a whole cycle (the spring back to martensite before it ends), over which the symmetric two-point model cannot
    # crawl
    assert main(["compare-models", "--current", "4", "--duty", "0.25", "--period", "240", "--cycles", "1",
                 "--out", str(tmp_path), "--quiet"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["two_point_direction_independent_friction_net_mm"] == pytest.approx(0.0, abs=1e-6)
    assert (tmp_path / "models.png").exists()
    assert "two_point" in capsys.readouterr().out
