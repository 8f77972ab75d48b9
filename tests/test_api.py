"""The Python API (inchworm_mj.api, at the package's top level): its names, the command line's results through it,
overrides by dotted name, errors naming the argument, progress, and a light ``import inchworm_mj``."""

from __future__ import annotations

import inspect
import json
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

import inchworm_mj
from inchworm_mj import api
from inchworm_mj.cli import main
from inchworm_mj.core.config import load_params as config_load_params
from inchworm_mj.core.errors import OverTemperatureWarning
from inchworm_mj.core.params import ZERO_C_IN_K

SHORT = {"period_s": 40.0, "cycles": 1}  # 10 s of heating: the spring does not pass its limit
SHORT_FLAGS = ["--period", "40", "--cycles", "1", "--quiet"]
UNITS = re.compile(r"\((?:[^()]*\b)?(?:s|A|N|m|mm|mm/cycle|mm/s|mm/stroke|C|px|px/mm|m/s|SI)\b[^()]*\)|"
                   r"\b(?:in|of) (?:s|A|N|m|mm|C|SI)\b|``\w+_(?:s|a|mm|m|c|n)``")


# -- the names -----------------------------------------------------------------------------------------------------
def test_each_api_name_is_typed_and_documented_with_units() -> None:
    """Every function of __all__ has an annotated signature (its parameters and its return) and every function
    and result type a docstring naming units."""
    functions = [n for n in inchworm_mj.__all__ if inspect.isfunction(getattr(inchworm_mj, n))]
    results = ["Run", "SurfaceComparison", "Uncertainty", "Tracked"]
    assert len(functions) == 11 and set(results) <= set(inchworm_mj.__all__)
    quantities = [n for n in functions if n not in ("load_plugins", "plugin_path")]  # those two: a file's path
    for name in functions:
        sig = inspect.signature(getattr(inchworm_mj, name))
        assert sig.return_annotation is not inspect.Signature.empty, name
        missing = [p for p, v in sig.parameters.items() if v.annotation is inspect.Parameter.empty]
        assert not missing, f"{name}: {missing}"
    for name in quantities + results:
        doc = inspect.getdoc(getattr(inchworm_mj, name)) or ""
        assert UNITS.search(doc), f"{name}: no unit in its docstring"
    for name in inchworm_mj.__all__:
        assert inspect.getdoc(getattr(inchworm_mj, name)), name


def test_the_package_and_the_api_module_list_the_same_names() -> None:
    assert inchworm_mj.__all__ == api.__all__ and all(hasattr(api, n) for n in api.__all__)


def test_the_unit_check_fails_a_docstring_without_units() -> None:
    assert UNITS.search("the period (s)") and UNITS.search("``period_s``") and not UNITS.search("runs the robot")


def test_import_inchworm_mj_is_light_and_the_api_loads_on_use() -> None:
    code = ("import sys, inchworm_mj; heavy = [m for m in ('mujoco', 'matplotlib', 'dask', 'inchworm_mj.api') "
            "if m in sys.modules]; inchworm_mj.load_params; print(heavy, 'inchworm_mj.api' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[] True"


def test_submodules_of_the_same_name_do_not_hide_the_functions() -> None:
    """``inchworm_mj.render``, ``.tribometer`` and ``.uncertainty`` are the API's functions, also once their
    submodules are imported (which binds a submodule to its package's attribute)."""
    import importlib

    for name in ("render", "tribometer", "uncertainty"):
        module = importlib.import_module(f"inchworm_mj.{name}")
        assert getattr(inchworm_mj, name) is getattr(api, name) and module is sys.modules[f"inchworm_mj.{name}"]
        assert inspect.ismodule(module)
    from inchworm_mj import render

    assert render is api.render


# -- one path: the command line's files ----------------------------------------------------------------------------
def _summary(path) -> dict:
    s = json.loads(path.read_text())
    return {k: v for k, v in s.items() if k not in ("wall_s", "realtime_factor")}


def test_simulate_saves_the_files_of_the_command_and_its_arrays_are_its_columns(tmp_path) -> None:
    assert main(["simulate", "--surface", "wood", *SHORT_FLAGS, "--out", str(tmp_path / "cli")]) == 0
    run = inchworm_mj.simulate("wood", progress=False, **SHORT)
    run.save(tmp_path / "api")
    for name in ("trajectory.csv", "trajectory.png"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert _summary(tmp_path / "api" / "summary.json") == _summary(tmp_path / "cli" / "summary.json")
    header = (tmp_path / "cli" / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert list(run.trajectory) == header
    raw = run.result.trajectory
    assert np.array_equal(run.trajectory["sma_temp_c"], raw.array("sma_temp_k") - ZERO_C_IN_K)
    assert np.array_equal(run.trajectory["com_x_mm"], raw.array("com_x_m") * 1e3)
    com = run.trajectory["com_x_mm"]
    assert run.summary["displacement_mm"] == pytest.approx(com[-1] - com[0], rel=1e-12)
    assert run.summary["over_temp_limit"] is False
    frame = pytest.importorskip("pandas") and run.to_pandas()
    assert list(frame.columns) == header and len(frame) == len(com)
    assert len(run.plot().axes) == 5


def test_compare_surfaces_saves_the_files_of_the_command(tmp_path) -> None:
    assert main(["compare-surfaces", "--surfaces", "paper,sandpaper", *SHORT_FLAGS,
                 "--out", str(tmp_path / "cli")]) == 0
    comparison = inchworm_mj.compare_surfaces(["paper", "sandpaper"], progress=False, **SHORT)
    comparison.save(tmp_path / "api")
    for name in ("surfaces.csv", "displacement.png"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert list(comparison.table["surface"]) == ["paper", "sandpaper"]
    assert comparison["sandpaper"].params.surface.name == "sandpaper"
    assert comparison.table["max_sma_temp_c"][1] == comparison["sandpaper"].summary["max_sma_temp_c"]


# -- parameters ----------------------------------------------------------------------------------------------------
def test_overrides_by_dotted_name_go_through_the_config_files_checks(tmp_path) -> None:
    p = inchworm_mj.load_params(**{"run.record_hz": 5.0, "spring.max_temp_c": 120.0})
    assert p.run.record_hz == 5.0 and p.spring.max_temp_k == pytest.approx(120.0 + ZERO_C_IN_K)
    config = tmp_path / "c.toml"
    config.write_text("[run]\nrecord_hz = 5.0\n[spring]\nmax_temp_c = 120.0\n")
    assert p == config_load_params(config) == inchworm_mj.load_params(config)
    for overrides, message in (({"run.record_hz": -1.0}, "^run.record_hz: got -1.0; allowed: "),
                               ({"run.cycles": 1.5}, "^run.cycles: got 1.5; allowed: "),
                               ({"run.nope": 1}, "^run.nope: unknown key; allowed: "),
                               ({"nope.x": 1}, "^nope.x: unknown parameter; allowed: SECTION.KEY"),
                               ({"cycles": 1}, "^cycles: unknown parameter")):
        with pytest.raises(inchworm_mj.ConfigError, match=message):
            inchworm_mj.load_params(**overrides)


def test_errors_name_the_argument_not_the_option(tmp_path) -> None:
    cases = ((lambda: inchworm_mj.simulate(current_a=-1.0), r"^current_a: got -1"),
             (lambda: inchworm_mj.simulate(current_a=1e9), r"^current_a: got 1e\+09 A; allowed: 0 to "),
             (lambda: inchworm_mj.simulate(surface="ice"), r"^surface: unknown surface 'ice'; allowed: wood, "),
             (lambda: inchworm_mj.simulate(params=inchworm_mj.load_params(), duty=2.0), r"^duty: got 2"),
             (lambda: inchworm_mj.simulate(params=inchworm_mj.load_params(), **{"run.duty": 0.5}),
              r"^run.duty: not read with params"),
             (lambda: inchworm_mj.load_params(tmp_path / "none.toml"), r"^config: "),
             (lambda: inchworm_mj.surfaces(tmp_path / "none.toml"), r"^surface_file: "),
             (lambda: inchworm_mj.compare_surfaces("wood"), r"^surfaces: got 'wood'"),
             (lambda: inchworm_mj.compare_surfaces(workers=0), r"^workers: got 0"),
             (lambda: inchworm_mj.tribometer(foot="middle"), r"^foot: got 'middle'"),
             (lambda: inchworm_mj.tune_friction(), r"^trace: give one of"),
             (lambda: inchworm_mj.tune_friction(target_mm_per_cycle=1.0, forward_bounds=(2.0, 1.0)),
              r"^forward_bounds: got \(2.0, 1.0\)"),
             (lambda: inchworm_mj.uncertainty(method="guess"), r"^method: got 'guess'"),
             (lambda: inchworm_mj.render(tmp_path / "gait.avi"), r"^path: "),
             (lambda: inchworm_mj.render(tmp_path / "gait.mp4", width=161), r"^width: got 161"),
             (lambda: inchworm_mj.track(tmp_path / "none.mp4"), r"^video: '.*none.mp4' not found"),
             (lambda: inchworm_mj.track(tmp_path / "none.mp4", ruler=(1.0, 1.0, 5.0)), r"^ruler: got '1.0,1.0,5.0'"))
    for call, message in cases:
        with pytest.raises(inchworm_mj.ConfigError, match=message):
            call()
    with api.command_line(), pytest.raises(inchworm_mj.ConfigError, match="^--config: "):
        inchworm_mj.load_params(tmp_path / "none.toml")


def test_params_and_run_arguments_give_the_parameters_of_the_command_line() -> None:
    base = inchworm_mj.load_params()
    p = api._params(base, None, {"surface": "wood", "cycles": 2}, {})
    assert p == config_load_params(overrides={"run": {"surface": "wood", "cycles": 2}})
    assert api._params(None, None, {"surface": "wood", "cycles": 2}, {}) == p
    assert inchworm_mj.surfaces()["wood"] == p.surface and set(inchworm_mj.surfaces()) == {"wood", "paper", "sandpaper"}


# -- warnings and progress -----------------------------------------------------------------------------------------
def test_a_run_past_the_springs_limit_warns_except_under_the_command_line() -> None:
    hot = {"period_s": 40.0, "cycles": 1, "spring.max_temp_c": 40.0}  # the short drive peaks near 60 C
    with pytest.warns(OverTemperatureWarning, match="^sandpaper: the spring peaked at .* C, above its limit "
                                                    "spring.max_temp_c = 40 C$"):
        run = inchworm_mj.simulate(progress=False, **hot)
    assert run.summary["over_temp_limit"] is True
    with warnings.catch_warnings(), api.command_line():
        warnings.simplefilter("error")
        inchworm_mj.simulate(progress=False, **hot)


def test_progress_is_a_bar_a_callback_or_nothing(capsys) -> None:
    seen: list[tuple[float, float]] = []
    inchworm_mj.simulate(progress=lambda done, total: seen.append((done, total)), **SHORT)
    assert seen[-1] == (40.0, 40.0) and all(t == 40.0 for _, t in seen)
    capsys.readouterr()
    inchworm_mj.simulate(progress=False, **SHORT)
    assert capsys.readouterr().err == ""
    inchworm_mj.simulate(**SHORT)
    assert "simulate sandpaper" in capsys.readouterr().err  # tqdm.auto outside Jupyter: text on stderr
