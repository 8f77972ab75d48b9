"""Per-MjData step hooks on MuJoCo's one global ``mjcb_control``: Python callables or native rows.

MuJoCo calls ``mjcb_control`` inside ``mj_step`` after collision detection and constraint
construction, before actuation and the constraint solve: the place where the feet's sole
state is advanced and its force applied for the step. The callback is global, so this module
keeps the hooks per MjData and installs the callback while any is registered. Data with no hook
(e.g. one still being set up) steps untouched.

Two kinds of hook:

* a Python callable (:func:`install`), called once per step: the tribometer's foot block;
* native rows (:func:`install_rows`): a compiled function ``step_rows(registry, address)`` that
  advances the rows of :data:`REGISTRY` whose ``ADDRESS`` is this data's and whose ``ARMED``
  count is positive (decrementing it). With only native rows registered, the callback is a
  numba ``cfunc`` that calls ``step_rows`` without entering Python (one compile per process,
  because it holds the registry's address); otherwise (a Python hook is also registered, or
  numba's JIT is disabled) a Python callback calls the same ``step_rows``. Either way the same
  rule runs, once per armed step: :func:`arm` before ``mj_step(m, d, n)``, so an ``mj_forward``
  from outside (which also calls the callback) advances nothing.
"""

from __future__ import annotations

import ctypes
from typing import Callable

import mujoco
import numpy as np

try:
    import numba
    from numba import types
    from numba.extending import intrinsic, overload
except ImportError:  # pragma: no cover - numba is a dependency
    numba = None

MAX_ROWS = 256  # native rows open at once (a robot uses 3: its feet and its force-law ramp)
ROW_WORDS = 32  # int64 words per row
ADDRESS, ARMED = 0, 1  # the columns every row starts with: its MjData's address, steps left to run
REGISTRY = np.zeros((MAX_ROWS, ROW_WORDS), dtype=np.int64)  # fixed buffer: the native callback holds its address

StepRows = Callable[[np.ndarray, int], None]

_HOOKS: dict[int, Callable[[], None]] = {}
_NATIVE: dict[int, tuple[object, StepRows, list[int]]] = {}  # address -> (objects kept alive, step_rows, rows)
_CALLBACKS: dict[StepRows, object] = {}  # step_rows -> its compiled cfunc (kept alive while installed)


def float_array(address: int, shape: tuple[int, ...]) -> np.ndarray:
    """The float64 buffer at ``address`` as an array of ``shape`` (no copy); compiled code gets it natively."""
    return np.ctypeslib.as_array(ctypes.cast(int(address), ctypes.POINTER(ctypes.c_double)), shape)


if numba is not None:
    def _pointer_to(dtype: "types.Type"):
        """An intrinsic that turns an int64 address into a pointer to ``dtype``."""
        @intrinsic
        def pointer(typingctx, address):
            def codegen(context, builder, signature, args):
                return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
            return types.CPointer(dtype)(address), codegen
        return pointer

    _float_pointer, _int_pointer = _pointer_to(types.float64), _pointer_to(types.int64)

    @intrinsic
    def _pointer_address(typingctx, pointer):
        def codegen(context, builder, signature, args):
            return builder.ptrtoint(args[0], context.get_value_type(types.int64))
        return types.int64(pointer), codegen

    @overload(float_array)
    def _float_array_native(address, shape):
        def impl(address, shape):
            return numba.carray(_float_pointer(address), shape)
        return impl


def _control(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    address = d._address
    hook = _HOOKS.get(address)
    if hook is not None:
        hook()
    native = _NATIVE.get(address)
    if native is not None:
        native[1](REGISTRY, address)


def _native_callback(step_rows: StepRows) -> object | None:
    """The cfunc ``mjcb_control`` that runs ``step_rows`` on the registry; None where numba cannot compile."""
    if numba is None or numba.config.DISABLE_JIT:
        return None
    if step_rows not in _CALLBACKS:
        table, shape = REGISTRY.ctypes.data, REGISTRY.shape

        @numba.cfunc(types.void(types.voidptr, types.voidptr))
        def control(m, d):  # pragma: no cover - runs as native code
            step_rows(numba.carray(_int_pointer(table), shape), _pointer_address(d))

        _CALLBACKS[step_rows] = control
    return _CALLBACKS[step_rows]


def _refresh() -> None:
    """Install the fastest callback that serves every registered hook (or none)."""
    steppers = {v[1] for v in _NATIVE.values()}
    if not _HOOKS and len(steppers) == 1:
        native = _native_callback(next(iter(steppers)))
        if native is not None:
            mujoco.set_mjcb_control(ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(native.address))
            return
    mujoco.set_mjcb_control(_control if _HOOKS or _NATIVE else None)


def install(data: mujoco.MjData, hook: Callable[[], None]) -> None:
    """Call ``hook()`` once per step of ``data``, inside ``mj_step`` before the solve."""
    _HOOKS[data._address] = hook
    _refresh()


def install_rows(data: mujoco.MjData, payloads: list[list[int]], step_rows: StepRows, keep: object) -> None:
    """Register native rows for ``data`` (each payload fills a row after ADDRESS and ARMED); ``keep``
    (whatever owns the buffers the payloads point into) is held until :func:`remove`."""
    free = [i for i in range(MAX_ROWS) if REGISTRY[i, ADDRESS] == 0]
    if len(free) < len(payloads):
        raise RuntimeError(f"more than {MAX_ROWS} native hook rows open at once: close finished simulations")
    rows = free[:len(payloads)]
    for i, payload in zip(rows, payloads):
        REGISTRY[i, 2:2 + len(payload)] = payload
        REGISTRY[i, ARMED] = 0
        REGISTRY[i, ADDRESS] = data._address
    _NATIVE[data._address] = (keep, step_rows, rows)
    _refresh()


def arm(data: mujoco.MjData, steps: int) -> None:
    """Let ``data``'s native rows run for the next ``steps`` calls of the callback."""
    for i in _NATIVE[data._address][2]:
        REGISTRY[i, ARMED] = steps


def remove(data: mujoco.MjData) -> None:
    """Stop calling the hooks of ``data`` (the callback goes when no hook is left)."""
    _HOOKS.pop(data._address, None)
    native = _NATIVE.pop(data._address, None)
    if native is not None:
        REGISTRY[native[2]] = 0
    _refresh()


def compile_with_hooks_off(compile_model: Callable[[], mujoco.MjModel]) -> mujoco.MjModel:
    """Run ``compile_model()`` with the callback off: MuJoCo runs it on compile-time data Python cannot wrap."""
    mujoco.set_mjcb_control(None)
    try:
        return compile_model()
    finally:
        _refresh()
