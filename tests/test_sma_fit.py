"""fit-sma recovers the known parameters of the shipped synthetic bench data (docs/validation.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import inchworm_mj.data
from inchworm_mj.cli import main
from inchworm_mj.fit.sma import fit_paper, fit_spring, read_bench_csv
from inchworm_mj.params import ConfigError, load_params
from inchworm_mj.sma.force import PAPER_PRESETS
from inchworm_mj.sma.model import SmaModel

DATA = Path(inchworm_mj.data.__file__).parent
TRUTH = DATA / "bench_synthetic_truth.toml"


def test_spring_fit_recovers_the_truth() -> None:
    data = read_bench_csv(DATA / "bench_synthetic_spring.csv")
    result = fit_spring(data, load_params(), data.branch_mask("all"))
    got = dict(zip(result.names, zip(result.values, result.ci95)))
    truth = load_params(TRUTH).spring
    for name, value_k in (("austenite_start", truth.austenite_start_k), ("austenite_finish", truth.austenite_finish_k),
                          ("martensite_start", truth.martensite_start_k),
                          ("martensite_finish", truth.martensite_finish_k)):
        assert got[name][0] + 273.15 == pytest.approx(value_k, abs=0.2)
    assert got["martensite_set"][0] == pytest.approx(truth.martensite_set_m * 1e3, rel=0.01)
    assert got["shear_modulus_martensite"][0] == pytest.approx(truth.shear_modulus_martensite_pa * 1e-9, rel=0.05)
    # the austenite rate shows only in W / k_A, 0.1-0.2 mm here: loosely determined, but bracketed
    g_a, ci = got["shear_modulus_austenite"]
    assert abs(g_a - truth.shear_modulus_austenite_pa * 1e-9) <= 2 * ci
    assert result.rms_residual < 0.5  # percent strain; noise 0.05 % strain + 0.1 K through the band


def test_paper_fit_recovers_table_2() -> None:
    data = read_bench_csv(DATA / "bench_synthetic_paper.csv")
    p = load_params()
    result = fit_paper(data, SmaModel.from_params(p.spring, p.thermal), data.branch_mask("all"))
    truth = np.array(PAPER_PRESETS["6mm_contraction"])
    assert np.all(np.abs(result.values - truth) <= 2 * result.ci95)
    assert result.values[3:] == pytest.approx(truth[3:], rel=0.01)  # the B terms are sharply determined


def test_shipped_data_are_what_the_documented_command_makes(tmp_path) -> None:
    args = ["bench-test", "--config", str(TRUTH), "--load-g", "10,20", "--current", "2.5,3,4",
            "--noise-temp-c", "0.1", "--noise-strain-pct", "0.05", "--seed", "7", "--sample-hz", "1",
            "--out", str(tmp_path), "--quiet"]
    assert main(args) == 0
    assert (tmp_path / "bench.csv").read_bytes() == (DATA / "bench_synthetic_spring.csv").read_bytes()


def test_fit_command_writes_results_and_refuses_bad_data(tmp_path, capsys) -> None:
    assert main(["fit-sma", str(DATA / "bench_synthetic_paper.csv"), "--out", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "fit.json").exists() and (tmp_path / "fit.png").exists()
    assert "RMS residual" in capsys.readouterr().out
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,temp_c,strain_pct\n0,25,0\n")
    assert main(["fit-sma", str(bad), "--out", str(tmp_path)]) == 2
    assert "lacks column(s) load_n" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="not found"):
        read_bench_csv(tmp_path / "missing.csv")
