"""Gait optimiser: scoring, energy, design variants, and a short search that beats its start."""

from __future__ import annotations

import dataclasses
import json

import pytest

from inchworm_mj.cli import main
from inchworm_mj.control.settings import load_settings
from inchworm_mj.experiments import gait
from inchworm_mj.params import ZERO_C_IN_K, load_params
from inchworm_mj.sma.model import SmaModel


def test_any_gait_under_the_limit_beats_any_gait_over_it():
    slow_cool = gait.Gait(4.0, 0.2, 100.0, 0.001, 120.0, None)
    fast_hot = gait.Gait(5.0, 0.5, 100.0, 0.5, 151.0, 1.0)
    fast_cool = gait.Gait(5.0, 0.2, 80.0, 0.1, 140.0, 1.0)
    assert gait.score(fast_cool, 150.0) < gait.score(slow_cool, 150.0) < gait.score(fast_hot, 150.0)


def test_energy_lies_between_the_martensite_and_austenite_joule_heat():
    params = load_params(overrides={"run": {"cycles": 1}})
    g = gait.evaluate(params, 4.0, 0.25, 100.0)
    assert g.energy_j_per_mm is not None
    energy = g.energy_j_per_mm * g.speed_mm_s * g.period_s
    geom = SmaModel.from_params(params.spring, params.thermal).geom
    on_s = 0.25 * 100.0
    lo, hi = sorted((geom.resistance_martensite_ohm, geom.resistance_austenite_ohm))
    assert 16.0 * lo * on_s * 0.99 <= energy <= 16.0 * hi * on_s * 1.01


def test_variants_scale_heat_transfer_and_swap_the_grade_temperatures():
    params = load_params()
    variants = {v.name: v for v in load_settings().gait.variants}
    sink = gait.variant_params(params, variants["heat_sink_2x"])
    assert sink.thermal.convection_w_m2k == pytest.approx(2 * params.thermal.convection_w_m2k)
    assert sink.spring == params.spring
    grade = gait.variant_params(params, variants["grade_90c"])
    assert grade.spring.austenite_start_k == pytest.approx(88.0 + ZERO_C_IN_K)
    assert grade.spring.martensite_finish_k == pytest.approx(62.0 + ZERO_C_IN_K)
    assert grade.thermal == params.thermal


def test_optimize_gait_beats_its_starting_gait_on_a_short_horizon(tmp_path, monkeypatch, capsys):
    full = load_settings()
    small = dataclasses.replace(
        full.gait, current_bounds_a=(0.0, 5.0), duty_bounds=(0.1, 0.5), period_bounds_s=(40.0, 120.0),
        evaluations=5, variant_evaluations=2, variants=tuple(v for v in full.gait.variants if v.name in ("as_modelled", "heat_sink_2x")))
    monkeypatch.setattr(gait, "load_settings", lambda: dataclasses.replace(full, gait=small))
    out = tmp_path / "gait"
    # a slow gait that completes its strokes: a shorter period is faster while it still cools
    assert main(["optimize-gait", "--cycles", "1", "--current", "4", "--duty", "0.25", "--period", "120",
                 "--out", str(out), "--quiet"]) == 0
    record = json.loads((out / "gait.json").read_text())
    for section in (record, record["baseline"], record["start"]):
        assert set(gait.GAIT_KEYS) <= set(section)
    assert record["baseline"]["period_s"] == 240.0  # the paper's gait
    assert record["speed_mm_s"] > record["start"]["speed_mm_s"]
    assert record["max_sma_temp_c"] <= record["max_temp_c"]
    assert 5 <= record["evaluations"] <= 5 + 4
    assert [v["variant"] for v in record["variants"]] == ["as_modelled", "heat_sink_2x"]
    assert (out / "variants.csv").read_text().startswith("variant,")
    assert "best gait" in capsys.readouterr().out


def test_start_outside_the_search_box_is_a_usage_error(tmp_path, capsys):
    assert main(["optimize-gait", "--period", "1000", "--out", str(tmp_path), "--quiet"]) == 2
    assert "--period" in capsys.readouterr().err
