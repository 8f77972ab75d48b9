"""setuptools' build of inchworm_mj (the metadata is pyproject.toml's): the Python packages, plus ``build_plugins``,
the MuJoCo engine plugins in C (``inchworm_mj/plugin/src/*.c``) compiled into one shared library,
``inchworm_mj/plugin/libinchworm_plugins.so`` (the compiler and flags: build_backend/inchworm_build.py). An
editable install builds it into the source tree."""

import sys
from pathlib import Path

from setuptools import Command, setup
from setuptools.command.build import build
from setuptools.dist import Distribution

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "build_backend"))
import inchworm_build  # noqa: E402

PLUGIN = Path("inchworm_mj", "plugin")


class build_plugins(Command):  # noqa: N801 - setuptools' command naming
    description = "compile inchworm_mj/plugin/src/*.c into the MuJoCo plugin library"
    user_options: list = []

    def initialize_options(self) -> None:
        self.build_lib = None
        self.editable_mode = False  # set by setuptools' editable_wheel: build into the source tree

    def finalize_options(self) -> None:
        self.set_undefined_options("build", ("build_lib", "build_lib"))

    def _target(self) -> Path:
        return (HERE if self.editable_mode else Path(self.build_lib)) / PLUGIN / inchworm_build.LIBRARY

    def get_source_files(self) -> list[str]:
        return [str(p.relative_to(HERE)) for p in sorted((HERE / PLUGIN / "src").glob("*.[ch]"))]

    def run(self) -> None:
        inchworm_build.build_library(sorted((HERE / PLUGIN / "src").glob("*.c")), self._target())

    def get_outputs(self) -> list[str]:
        return [str(self._target())]

    def get_output_mapping(self) -> dict[str, str]:
        return {}


class build_with_plugins(build):  # noqa: N801
    sub_commands = build.sub_commands + [("build_plugins", None)]


class BinaryDistribution(Distribution):
    """A wheel with a compiled library in it: tagged for this platform, not pure Python."""

    def has_ext_modules(self) -> bool:
        return True


setup(distclass=BinaryDistribution, cmdclass={"build": build_with_plugins, "build_plugins": build_plugins})
