"""The MuJoCo engine plugins in C (``src/*.c``), built at install time into ``libinchworm_plugins.so`` here (setup.py,
build_backend/inchworm_build.py). Python loads them through :mod:`inchworm_mj.core.plugin`; this package holds only
the library."""
