"""The shipped models/scene.xml and `inchworm-mj export-model`: standalone MJCF that plain MuJoCo loads with the
project's plugin library, holding the same model the simulator builds (tests/test_plugins.py runs it)."""

from __future__ import annotations

from importlib import resources

import mujoco
import numpy as np
import pytest

from inchworm_mj.core.build import build_model
from inchworm_mj.cli import main
from inchworm_mj.core.config import load_params
from inchworm_mj.core.plugin import load_plugins
from inchworm_mj.export import scene_xml

REGENERATE = "regenerate it with `inchworm-mj export-model --out models` and commit it"


def test_shipped_scene_is_the_default_robot_as_built_now() -> None:
    shipped = resources.files("inchworm_mj.models").joinpath("scene.xml").read_text(encoding="utf-8")
    assert shipped == scene_xml(load_params()), f"models/scene.xml is out of date: {REGENERATE}"


def test_shipped_scene_loads_on_its_own_in_plain_mujoco() -> None:
    """With the plugin library loaded: the heater's SMA instance and a sole on each foot, the cameras."""
    load_plugins()
    with resources.as_file(resources.files("inchworm_mj.models").joinpath("scene.xml")) as path:
        m = mujoco.MjModel.from_xml_path(str(path))
    heater = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "heater")
    feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{name}_foot") for name in ("rear", "front")]
    assert m.nplugin == 3 and m.actuator_plugin[heater] >= 0 and all(m.body_plugin[b] >= 0 for b in feet)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "side") >= 0


@pytest.mark.parametrize("surface, assembly", [("wood", "external"), ("paper", "embedded")])
def test_exported_scene_is_the_simulated_model(tmp_path, surface, assembly) -> None:
    out = tmp_path / "model"
    assert main(["export-model", "--surface", surface, "--assembly", assembly, "--out", str(out)]) == 0
    exported = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    built = build_model(load_params(overrides={"run": {"surface": surface}, "thermal": {"assembly": assembly}}))
    assert exported.npluginstate == built.npluginstate and exported.nplugin == built.nplugin == 3
    # the plugins' config, every parameter, written exactly: the same but for the heater's drive (in the file, the
    # run's square wave; built, ctrl)
    attributes = [bytes(m.plugin_attr).split(b"\0") for m in (exported, built)]
    differ = [(a, b) for a, b in zip(*attributes) if a != b]
    assert len(attributes[0]) == len(attributes[1]) and len(differ) == 4 and all(b == b"0.0" for _, b in differ)
    assert (b"embedded" if assembly == "embedded" else b"external") in attributes[0]
    assert (exported.nbody, exported.njnt) == (built.nbody, built.njnt)
    # to_xml writes numbers to about 6 significant digits
    np.testing.assert_allclose(mujoco.mj_getTotalmass(exported), mujoco.mj_getTotalmass(built), rtol=1e-5)
    np.testing.assert_allclose(exported.jnt_stiffness, built.jnt_stiffness, rtol=1e-5)
    np.testing.assert_allclose(exported.geom_rgba, built.geom_rgba, rtol=1e-5)  # the surface's colour


def test_exported_robot_rests_on_the_floor_with_its_weight_carried_by_the_feet(tmp_path) -> None:
    """Statics in plain MuJoCo (the plugins only; the heater is still off at 1 s): the floor's normal forces add up
    to m g."""
    assert main(["export-model", "--out", str(tmp_path)]) == 0
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, int(1.0 / m.opt.timestep))
    force = np.zeros(6)
    normal = 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, force)
        normal += force[0]
    robot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")  # the root: the ruler is static scenery
    weight = m.body_subtreemass[robot] * -m.opt.gravity[2]
    assert normal == pytest.approx(weight, rel=0.01)
    assert np.max(np.abs(d.qvel)) < 1e-3  # at rest
