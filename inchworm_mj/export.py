"""``export-model``: one configuration and surface as a standalone MJCF ``scene.xml`` that crawls in any MuJoCo host.

The file holds the whole robot: the scene (floor in the surface's colour), the bar-chain body with its hinge
stiffness and damping, the feet and blocks, the spring tendon, and the project's engine plugins with their
parameters as config attributes: the heater ``heater`` ("inchworm.sma", switching itself on the run's square wave
from ``run.settle_s`` on) and each foot's bristled sole ("inchworm.sole"). MuJoCo needs only the plugin library
(``inchworm-mj plugin-path`` prints where it is installed) loaded before it reads the file: ``mujoco.mj_loadPluginLibrary``
in Python, or the library copied into ``simulate``'s ``plugin`` folder (models/README.md).
``inchworm-mj export-model --out models`` regenerates the shipped ``models/scene.xml``.
"""

from __future__ import annotations

import argparse

from inchworm_mj import api, outputs
from inchworm_mj.core.build import build_spec
from inchworm_mj.options import add_command, model_options, output_options, params_from_args, sma_options
from inchworm_mj.core.params import Params

EXPORT_FILES = ("scene.xml",)


def scene_xml(params: Params) -> str:
    """Standalone MJCF text of the model for these parameters (no includes, no asset files), its heater on the run's
    square wave."""
    header = (f"<!-- inchworm_mj robot on {params.surface.name}, written by `inchworm-mj export-model`: load the "
              f"project's plugin library first (`inchworm-mj plugin-path`; models/README.md); the heater runs "
              f"{params.run.current_a:g} A for {params.run.duty * params.run.period_s:g} s of every "
              f"{params.run.period_s:g} s from t = {params.run.settle_s:g} s -->\n")
    return header + build_spec(params, drive_in_model=True).to_xml()


def run_export(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    path = args.out / EXPORT_FILES[0]
    outputs.atomic_write_bytes(path, scene_xml(params).encode())
    print(f"{params.surface.name} model -> {path}  (MuJoCo reads it once the plugin library `inchworm-mj plugin-path` names is loaded: see models/README.md)")
    return 0


def run_plugin_path(args: argparse.Namespace) -> int:
    print(api.plugin_path())
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "export-model", "the robot and surface as a standalone MJCF for MuJoCo, its SMA heater and "
                    "bristled soles the project's engine plugins (load the library `plugin-path` prints first)",
                    [model_options(), sma_options(omit=("--kinetics",)), output_options("out/model", quiet=False)],
                    EXPORT_FILES)
    p.set_defaults(func=run_export)
    p = add_command(sub, "plugin-path", "print the path of the project's MuJoCo engine plugin library (for "
                    "mujoco.mj_loadPluginLibrary, or MuJoCo's own tools, before loading a model that names the plugins)")
    p.set_defaults(func=run_plugin_path)
