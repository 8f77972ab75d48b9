"""Configuration: defaults with sources, overrides, and one-line errors naming the field."""

from __future__ import annotations

import pytest

from inchworm_mj.params import ConfigError, load_params, load_surface, surface_names


def test_defaults_are_the_papers_experiment() -> None:
    p = load_params()
    assert (p.run.surface, p.run.current_a, p.run.duty, p.run.period_s) == ("sandpaper", 4.0, 0.25, 240.0)
    assert (p.body.length_m, p.body.width_m, p.body.thickness_m) == (0.060, 0.010, 0.005)
    assert p.spring.austenite_start_k == pytest.approx(68.0 + 273.15)  # _c keys become kelvin


def test_every_default_names_its_source() -> None:
    from inchworm_mj.assets import models_dir

    for line in (models_dir() / "params.toml").read_text().splitlines():
        code = line.split("#")[0].strip()
        if "=" in code and not code.startswith("["):
            assert "#" in line, f"no source comment: {line}"
    for name in surface_names():
        assert load_surface(name).source


def test_user_config_overrides(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[thermal]\nambient_c = 20.0\n[run]\ncycles = 5\n")
    p = load_params(cfg, {"run": {"cycles": 2}})
    assert p.thermal.ambient_k == pytest.approx(293.15)
    assert p.run.cycles == 2  # explicit overrides beat the file


@pytest.mark.parametrize("text, field", [
    ("[run]\nduty = 1.5\n", "run.duty"),
    ("[run]\ncurrent_a = -1\n", "run.current_a"),
    ("[spring]\nwire_diameter = 1\n", "spring.wire_diameter"),
    ("[nonsense]\nx = 1\n", "[nonsense]"),
    ("[run\n", "not valid TOML"),
    ("[spring]\naustenite_start_c = 90.0\n", "spring.austenite_finish_c"),
])
def test_bad_config_names_the_field(tmp_path, text, field) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_params(cfg)
    assert field in str(err.value) and "\n" not in str(err.value)


def test_unknown_surface() -> None:
    with pytest.raises(ConfigError, match="allowed: wood, paper, sandpaper"):
        load_params(overrides={"run": {"surface": "ice"}})


def test_surface_file_with_per_foot_override(tmp_path) -> None:
    f = tmp_path / "s.toml"
    f.write_text("[felt]\nstatic = [0.5, 0.9, 0.7]\nkinetic = [0.4, 0.8, 0.6]\n"
                 "[felt.front]\nstatic = [0.4, 1.0, 0.7]\nkinetic = [0.3, 0.9, 0.6]\n")
    s = load_surface("felt", f)
    assert s.rear.static == (0.5, 0.9, 0.7) and s.front.static == (0.4, 1.0, 0.7)
    f.write_text("[felt]\nstatic = [0.5, 0.9, 0.7]\nkinetic = [0.6, 0.8, 0.6]\n")
    with pytest.raises(ConfigError, match="kinetic <= static"):
        load_surface("felt", f)
