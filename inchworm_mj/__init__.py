"""inchworm_mj: MuJoCo model of an SMA-spring-driven, inchworm-inspired soft crawling robot.

The Python API (:mod:`inchworm_mj.api`) is here at the top level, loaded on first use (``import inchworm_mj``
imports neither MuJoCo nor matplotlib nor Dask)::

    import inchworm_mj as iw
    run = iw.simulate("sandpaper", current_a=4.0, period_s=240.0, cycles=1)
    run.summary["displacement_mm_per_cycle"], run.trajectory["com_x_mm"]
    iw.compare_surfaces(cycles=1).plot()
"""

import sys as _sys
import types as _types

__version__ = "0.1.0"
__all__ = ["simulate", "compare_surfaces", "tribometer", "tune_friction", "uncertainty", "render", "track",
           "load_params", "surfaces", "Run", "SurfaceComparison", "Uncertainty", "Tracked", "Params", "Surface",
           "ConfigError", "SimulationError", "OverTemperatureWarning",
           "load_plugins", "plugin_path"]


def __getattr__(name: str) -> object:
    """An API name (:data:`__all__`), from :mod:`inchworm_mj.api` (imported on first use)."""
    if name in __all__:
        from inchworm_mj import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(_types.ModuleType):
    """The package's module type: ``inchworm_mj.render``, ``.tribometer`` and ``.uncertainty`` stay the API's
    functions when their submodules of the same name are imported (the import system would bind the submodule
    to the package's attribute; the submodule itself is still ``sys.modules["inchworm_mj.render"]``, what
    ``from inchworm_mj.render import ...`` and ``import inchworm_mj.render`` use)."""

    def __setattr__(self, name: str, value: object) -> None:
        if name in __all__ and isinstance(value, _types.ModuleType):
            return
        super().__setattr__(name, value)


from inchworm_mj import glbackend as _glbackend  # noqa: E402,F401  (must run before anything imports mujoco)
_sys.modules[__name__].__class__ = _Package
