"""The MuJoCo plugin library the install builds (setup.py, build_backend/inchworm_build.py): it is there, beside the
installed package; loading it registers the project's plugins with MuJoCo once however often it is asked; the
command line prints its path; and a missing library is an incomplete installation, in one line."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import inchworm_mj
from inchworm_mj.cli import main
from inchworm_mj.core import plugin


def test_the_library_is_built_into_the_installed_package() -> None:
    path = plugin.library_path()
    assert path.is_file() and path.name == "libinchworm_plugins.so"
    assert path.parent == Path(inchworm_mj.__file__).parent / "plugin"
    assert inchworm_mj.plugin_path() == path


# a fresh process: MuJoCo's plugin table before and after, through its C API (the engine the mujoco package loaded)
LOAD_TWICE = """
import ctypes, pathlib, mujoco, inchworm_mj
from inchworm_mj.core import plugin
engine = ctypes.CDLL(str(sorted(pathlib.Path(mujoco.__file__).parent.glob("libmujoco.so.*"))[-1]))
engine.mjp_getPluginAtSlot.restype = ctypes.POINTER(ctypes.c_char_p)  # an mjpPlugin's first field is its name
before = engine.mjp_pluginCount()
first = inchworm_mj.load_plugins()
after = engine.mjp_pluginCount()
again = inchworm_mj.load_plugins()
assert again == first == plugin.library_path() and engine.mjp_pluginCount() == after, "loaded twice"
assert plugin.library() is plugin.library()
names = [engine.mjp_getPluginAtSlot(slot)[0].decode() for slot in range(before, after)]
assert names and all(name.startswith("inchworm.") for name in names), names
print(" ".join(names))
"""


def test_load_plugins_registers_the_plugins_once() -> None:
    done = subprocess.run([sys.executable, "-c", LOAD_TWICE], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()


def _console_script() -> str:
    """The ``inchworm-mj`` script installed next to this interpreter (else the one on PATH)."""
    here = Path(sys.executable).with_name("inchworm-mj")
    script = str(here) if here.exists() else shutil.which("inchworm-mj")
    assert script, "no inchworm-mj console script installed"
    return script


def test_plugin_path_prints_the_library(tmp_path) -> None:
    done = subprocess.run([_console_script(), "plugin-path"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    printed = Path(done.stdout.strip())
    assert done.stdout.count("\n") == 1 and printed.is_file() and printed == plugin.library_path()


def test_a_library_not_built_is_an_incomplete_installation(monkeypatch, capsys) -> None:
    monkeypatch.setattr(plugin, "LIBRARY", "libnot_there.so")
    assert main(["plugin-path"]) == 1
    err = capsys.readouterr().err.strip()
    assert err == "inchworm-mj: the plugin library is not built: reinstall with pip install ."
