"""Test-only references of the laws the package ships in C (``inchworm_mj/plugin/src``): the Python each was ported
from, kept to check the C against (tests/test_plugin_laws.py). Package code never imports them.

Import with ``from reference.sma import ...`` (pytest puts tests/ on sys.path, see tests/conftest.py)."""
