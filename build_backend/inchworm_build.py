"""The build backend of inchworm_mj (pyproject.toml's ``build-backend``): setuptools' own
(:mod:`setuptools.build_meta`), plus the C compiler the MuJoCo plugin library needs.

``setup.py``'s ``build_plugins`` step compiles every ``inchworm_mj/plugin/src/*.c`` into one shared library,
``inchworm_mj/plugin/libinchworm_plugins.so``, against the headers and ``libmujoco`` of the ``mujoco`` wheel of the
build environment (pyproject.toml pins it to the runtime dependency's range: the headers must match the engine's
ABI). The compiler is ``$CC`` (default ``cc``) when it compiles a trivial shared library; otherwise Zig's
(``python -m ziglang cc``, the PyPI package ``ziglang``), which this backend then adds to the build requirements:
a machine without a C compiler still installs with ``pip install .``, and one with a compiler downloads no Zig.
"""

from __future__ import annotations

import glob
import importlib.util
import os
import platform
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F401,F403  (the hooks this module does not change)

LIBRARY = "libinchworm_plugins.so"
FLAGS = ["-O2", "-fPIC", "-shared", "-std=c11"]
ZIGLANG = "ziglang>=0.13"


def system_compiler() -> list[str]:
    """``$CC`` (it may hold arguments: ``ccache gcc``), else ``cc``."""
    return shlex.split(os.environ.get("CC") or "cc")


def zig_compiler() -> list[str]:
    """Zig's C compiler from the ``ziglang`` package, for this machine's glibc Linux."""
    return [sys.executable, "-m", "ziglang", "cc", "-target", f"{platform.machine()}-linux-gnu"]


def works(cc: list[str]) -> bool:
    """Whether ``cc`` compiles and links a trivial shared library."""
    with tempfile.TemporaryDirectory() as tmp:
        source, out = Path(tmp, "probe.c"), Path(tmp, "probe.so")
        source.write_text("int inchworm_probe(void) { return 0; }\n")
        try:
            done = subprocess.run([*cc, *FLAGS, str(source), "-o", str(out)], capture_output=True, timeout=300)
        except (OSError, subprocess.TimeoutExpired):
            return False
        return done.returncode == 0 and out.is_file()


def compiler() -> list[str]:
    """The C compiler to build with: ``$CC``/``cc`` when it works, else Zig's."""
    cc = system_compiler()
    if works(cc):
        return cc
    if importlib.util.find_spec("ziglang") is None:
        raise RuntimeError(f"no working C compiler ({shlex.join(cc)}) and no ziglang package to fall back on: "
                           f"install a C compiler or `pip install {ZIGLANG}`")
    zig = zig_compiler()
    if not works(zig):
        raise RuntimeError(f"neither {shlex.join(cc)} nor Zig ({shlex.join(zig)}) compiles a shared library")
    return zig


def mujoco_dir() -> Path:
    """The ``mujoco`` package of the build environment (its ``include/`` and ``libmujoco.so.*``), found without
    running it."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or spec.origin is None:
        raise RuntimeError("the mujoco package is not installed in the build environment (pyproject.toml's "
                           "build-system requires names it)")
    return Path(spec.origin).parent


def build_library(sources: list[Path], target: Path) -> list[str]:
    """Compile ``sources`` into the shared library ``target``; returns the command it ran."""
    if not sources:
        raise RuntimeError("no C sources for the plugin library (inchworm_mj/plugin/src/*.c)")
    mujoco = mujoco_dir()
    engines = sorted(glob.glob(str(mujoco / "libmujoco.so.*")))
    if not engines:
        raise RuntimeError(f"no libmujoco.so.* in {mujoco}")
    target.parent.mkdir(parents=True, exist_ok=True)
    # linked by its full path, the engine is recorded by its soname (libmujoco.so.X.Y.Z); at run time the
    # installed library finds it beside itself in site-packages (rpath), or reuses the one `import mujoco` loaded
    command = [*compiler(), *FLAGS, "-Wall", f"-I{mujoco / 'include'}", *map(str, sources), "-o", str(target),
               engines[-1], "-lm", "-Wl,-rpath,$ORIGIN/../../mujoco"]
    print(shlex.join(command), flush=True)
    subprocess.run(command, check=True)
    return command


def _compiler_requires() -> list[str]:
    return [] if works(system_compiler()) else [ZIGLANG]


def get_requires_for_build_wheel(config_settings=None):  # noqa: D103 - PEP 517
    return _setuptools.get_requires_for_build_wheel(config_settings) + _compiler_requires()


def get_requires_for_build_editable(config_settings=None):  # noqa: D103 - PEP 660
    return _setuptools.get_requires_for_build_editable(config_settings) + _compiler_requires()
