"""The project's MuJoCo engine plugins, compiled from ``inchworm_mj/plugin/src/*.c`` at install time into one shared
library (``inchworm_mj/plugin/libinchworm_plugins.so``): its path, its registration with MuJoCo (once per process)
and its plain C functions through ctypes."""

from __future__ import annotations

import atexit
import ctypes
import shutil
import tempfile
import threading
from importlib import resources
from collections.abc import Iterable
from pathlib import Path

from inchworm_mj.core.assets import InstallationError

LIBRARY = "libinchworm_plugins.so"

_lock = threading.Lock()
_loaded: Path | None = None  # the library MuJoCo has registered in this process (loading twice: duplicate names)
_cdll: ctypes.CDLL | None = None
_extracted: dict[str, Path] = {}  # a zipped install's library, copied out once per process (dlopen needs a file)


def config_value(values: Iterable[float] | float) -> str:
    """Numbers as a plugin config attribute's value: space-separated, each exactly (``repr``, read back bit for bit
    by the plugins' ``strtod``)."""
    return " ".join(repr(float(v)) for v in (values if isinstance(values, Iterable) else (values,)))


def library_path() -> Path:
    """The installed plugin library; an :class:`InstallationError` (one line, exit status 1 on the command line) when
    the install did not build it. From a zipped install, a copy in a temporary folder (removed at exit)."""
    try:
        item = resources.files("inchworm_mj.plugin").joinpath(LIBRARY)
    except ModuleNotFoundError:
        item = None
    if item is None or not item.is_file():
        raise InstallationError("the plugin library is not built: reinstall with pip install .")
    if isinstance(item, Path):
        return item
    with _lock:
        if LIBRARY not in _extracted:
            folder = Path(tempfile.mkdtemp(prefix="inchworm_mj-plugin-"))
            atexit.register(shutil.rmtree, folder, True)
            (folder / LIBRARY).write_bytes(item.read_bytes())
            _extracted[LIBRARY] = folder / LIBRARY
        return _extracted[LIBRARY]


def load_plugins() -> Path:
    """Register the project's plugins with MuJoCo (``mujoco.mj_loadPluginLibrary``), once per process however often
    it is called, and return the library's path."""
    global _loaded
    path = library_path() if _loaded is None else _loaded
    with _lock:
        if _loaded is None:
            import mujoco

            mujoco.mj_loadPluginLibrary(str(path))
            _loaded = path
        return _loaded


def library() -> ctypes.CDLL:
    """The plugin library as a ``ctypes.CDLL`` (its exported C functions), after :func:`load_plugins`; the same
    object on every call."""
    global _cdll
    path = load_plugins()
    with _lock:
        if _cdll is None:
            _cdll = ctypes.CDLL(str(path))
        return _cdll


def function(name: str, argtypes: list, restype: object = None) -> ctypes._CFuncPtr:
    """The library's C function ``name`` with its argument and result types set (the same object on every call)."""
    fn = getattr(library(), name)
    fn.argtypes, fn.restype = argtypes, restype
    return fn
