"""Controllers for `fahv.simulate(scenario, controller=...)` and `fahv.Simulator`.

A controller is any callable ``fn(t, x, ref) -> (phi_c, delta_e)``, called once per sample
(the inputs are held over the step, zero-order hold): ``t`` the time in s, ``x`` the 13
measured states (NumPy array, order `fahv.STATE_NAMES`), ``ref`` a dict with the reference
at ``t`` (``V_d``, ``V_d_dot``, ... ``V_d_ddddot``, ``h_d``, ... ``h_d_ddddot``, the keys
of `SimulationResult.references`) and the loop's error integrals ``int_e_V`` and
``int_e_h`` (integrals of V - V_d and h - h_d since t = 0). The scenario's
``controller_options.limits`` clamp what it returns; a non-finite output ends the run with
``success=False`` and a message; an exception raised inside it stops the run and is
re-raised to the caller.

The built-in laws are here as components with the same ``update(t, x, ref)``, so a user
law can wrap or blend them: ``HosmSmdo(scenario).update`` is itself a controller and,
given the loop's ``ref``, reproduces the built-in run's states and inputs bitwise.

A law compiled to a C-ABI function (C through `ctypes`, a Numba ``@cfunc``) runs at native
speed with the GIL released: wrap it as `CFunction` (signature `C_SIGNATURE`, ``ref``
layout `REF_NAMES`).
"""

from __future__ import annotations

import ctypes
import dataclasses
from collections.abc import Mapping

import numpy as np

from . import _core
from .errors import InvalidInputError
from .scenario import Scenario


class BuiltinLaw:
    """A built-in law of `scenario` (its gains, limits, design model and dt), stepped once
    per `update` call. Keep one instance per run: it holds the observer's state."""

    kind: str | None = None

    def __init__(self, scenario: Scenario):
        if not isinstance(scenario, Scenario):
            raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}",
                                    field="scenario")
        if self.kind is not None:
            scenario = dataclasses.replace(scenario, controller=self.kind)
        self.scenario = scenario
        self._native = _core.BuiltinLaw(*scenario.native_args())

    def update(self, t: float, x: np.ndarray, ref: Mapping[str, float]) -> tuple[float, float]:
        """One sample: (phi_c, delta_e). Without ``int_e_V``/``int_e_h`` in `ref` the law
        integrates the errors itself (forward Euler over dt)."""
        return self._native.update(float(t), np.ascontiguousarray(x, dtype=float), ref)

    __call__ = update

    @property
    def d_hat(self) -> tuple[float, float]:
        """The observer's disturbance estimates at the last update (0 without observer)."""
        return self._native.d_hat

    @property
    def surface(self) -> tuple[float, float]:
        """The law's switching variables at the last update."""
        return self._native.surface


class HosmSmdo(BuiltinLaw):
    """The paper's continuous HOSM with the sliding-mode disturbance observer."""

    kind = "hosm_smdo"


class Hosm(BuiltinLaw):
    """The paper's HOSM without the observer."""

    kind = "hosm"


class SmcSat(BuiltinLaw):
    """Traditional sliding-mode control, saturated reaching law."""

    kind = "smc_sat"


class SmcSign(BuiltinLaw):
    """Traditional sliding-mode control, sign reaching law."""

    kind = "smc_sign"


def controller_name(controller, scenario) -> str:
    """What ran, for labels: the scenario's law, a component's kind, or the user's function."""
    if controller is None:
        return scenario.controller
    if isinstance(controller, BuiltinLaw):
        return controller.kind
    name = getattr(controller, "__name__", None) or type(controller).__name__
    return f"user controller {name}"


def as_callable(controller):
    """The callable the loop calls: `controller` itself, or its ``update`` method."""
    # A CFunction goes to the loop as its native function.
    if isinstance(controller, CFunction):
        return controller._native
    if isinstance(controller, ctypes._CFuncPtr) or (hasattr(controller, "address") and hasattr(controller, "ctypes")):
        raise InvalidInputError("controller: a compiled function: pass fahv.controllers.CFunction(function)",
                                field="controller")
    if controller is None or callable(controller):
        return controller
    update = getattr(controller, "update", None)
    if callable(update):
        return update
    raise InvalidInputError(
        f"controller: expected a callable fn(t, x, ref) or an object with update(t, x, ref), "
        f"got {type(controller).__name__}", field="controller")


#: The C prototype of a native controller (see `CFunction`).
C_SIGNATURE = "int32_t controller(double t, const double *x, const double *ref, double *u, void *user_data)"

#: The same as a Numba signature: ``numba.cfunc(NUMBA_SIGNATURE)``.
NUMBA_SIGNATURE = "int32(float64, CPointer(float64), CPointer(float64), CPointer(float64), voidptr)"

#: The same as a ctypes prototype: ``CONTROLLER_CFUNCTYPE(py_function)`` is a native
#: controller calling back into Python (it takes the GIL at each call).
CONTROLLER_CFUNCTYPE = ctypes.CFUNCTYPE(ctypes.c_int32, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                                        ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double),
                                        ctypes.c_void_p)

#: What a native controller's ``ref`` array holds, in order (the keys of a Python
#: controller's ``ref`` mapping): ``V_d`` and its four derivatives, the same for ``h_d``,
#: then ``int_e_V`` and ``int_e_h``.
REF_NAMES: tuple[str, ...] = tuple(_core.NATIVE_REF_NAMES)


class CFunction:
    """A controller compiled to a C-ABI function, for ``controller=`` of `fahv.simulate`
    and `fahv.Simulator`: the step loop calls it once per sample without Python and with
    the GIL released.

    The function's signature is `C_SIGNATURE`::

        int32_t controller(double t,           /* time, s */
                           const double *x,    /* the 13 measured states, order fahv.STATE_NAMES */
                           const double *ref,  /* the 12 values of REF_NAMES */
                           double *u,          /* out: phi_c, delta_e (rad) */
                           void *user_data);   /* the pointer given here, or NULL */

    It returns 0 on success. Any other value stops the run: the result has
    ``success=False`` and a message naming the code and the time. Its outputs pass
    ``controller_options.limits``; ``u`` holds NaN before each call, so an output left
    unwritten (or non-finite) ends the run as a non-finite output does for a Python law.
    The recorded sliding variables, surfaces and estimates are NaN, as for any user law.

    The function must not keep the pointers it gets, must read at most 13 doubles from
    ``x`` and 12 from ``ref``, and write at most 2 to ``u``. It runs on the calling thread
    without the GIL; a ctypes callback of a Python function takes the GIL itself at each
    call (an exception in it is printed by ctypes, not raised: return nonzero instead).
    fahv holds `function` and `user_data` for as long as a run uses them. A run calls the
    function once at a time; runs in several Python threads at once call it concurrently,
    so give each its own `user_data` if the function writes to it.

    Parameters
    ----------
    function : Numba cfunc, ctypes function pointer or int
        A Numba ``@cfunc(NUMBA_SIGNATURE)`` (its ``.address``), a ctypes function (a
        ``CONTROLLER_CFUNCTYPE`` instance, or a function of a ``ctypes.CDLL``), or the
        function's address as an int. A declared ctypes or Numba signature must be the
        one above.
    user_data : None, int, ctypes object or NumPy array, optional
        Passed as ``user_data``: NULL for None, an int as an address, a ctypes object's
        address, a NumPy array's data pointer (gains, a state the function keeps).

    Raises
    ------
    InvalidInputError
        For a NULL address, an address that is not in executable memory (checked where
        the OS tells, on Linux), a wrong declared signature, or an argument of another type.

    Examples
    --------
    >>> import ctypes, fahv
    >>> from fahv.controllers import CONTROLLER_CFUNCTYPE, CFunction
    >>> @CONTROLLER_CFUNCTYPE
    ... def hold(t, x, ref, u, user_data):
    ...     u[0], u[1] = 0.2, 0.0
    ...     return 0
    >>> res = fahv.simulate(fahv.scenarios.case1().copy(duration=0.01), controller=CFunction(hold))
    >>> res.success
    True
    """

    def __init__(self, function, user_data=None):
        self.function = function
        self.user_data = user_data
        self.address = _function_address(function)
        # What ran, for result labels: the function's own name where it has one.
        self.__name__ = getattr(function, "__name__", None) or f"cfunction_{self.address:x}"
        self._native = _core.NativeController(self.address, _data_address(user_data), (function, user_data))

    def __repr__(self) -> str:
        return f"<CFunction at {self.address:#x}>"


def _function_address(function) -> int:
    """The address of `function` (after checking what can be checked of it)."""
    if isinstance(function, ctypes._CFuncPtr):
        _check_prototype(function.restype, function.argtypes, "the ctypes function")
        address = ctypes.cast(function, ctypes.c_void_p).value
    elif isinstance(getattr(function, "address", None), int) and not isinstance(function.address, bool):
        proto = getattr(function, "ctypes", None)  # a Numba cfunc's signature, as ctypes
        if isinstance(proto, ctypes._CFuncPtr):
            _check_prototype(proto.restype, proto.argtypes, "the cfunc")
        address = function.address
    elif isinstance(function, int) and not isinstance(function, bool):
        address = function
    else:
        raise InvalidInputError(
            f"controller: CFunction needs a Numba cfunc, a ctypes function or an int address, "
            f"got {type(function).__name__}", field="controller")
    if not address:
        raise InvalidInputError("controller: the function's address is NULL", field="controller")
    if not 0 < address < 2 ** (8 * ctypes.sizeof(ctypes.c_void_p)):
        raise InvalidInputError(f"controller: {address} is not an address", field="controller")
    if _executable(address) is False:
        raise InvalidInputError(f"controller: address {address:#x} is not in executable memory: not a function",
                                field="controller")
    return address


def _check_prototype(restype, argtypes, what: str) -> None:
    """A declared ctypes signature (None: undeclared, unchecked) is `C_SIGNATURE`'s."""
    if argtypes is None:
        return
    dbl = ctypes.POINTER(ctypes.c_double)
    pointer = (ctypes.c_void_p, ctypes._Pointer)
    ok = (restype is ctypes.c_int32 and len(argtypes) == 5 and argtypes[0] is ctypes.c_double
          and all(a is dbl for a in argtypes[1:4])
          and isinstance(argtypes[4], type) and issubclass(argtypes[4], pointer))
    if not ok:
        names = ", ".join(getattr(a, "__name__", str(a)) for a in argtypes)
        got = f"{getattr(restype, '__name__', restype)}({names})"
        raise InvalidInputError(f"controller: {what} is declared as {got}; a controller is {C_SIGNATURE}",
                                field="controller")


def _data_address(user_data) -> int:
    """The pointer passed as ``user_data``."""
    if user_data is None:
        return 0
    if isinstance(user_data, bool):
        pass
    elif isinstance(user_data, int):
        if user_data >= 0:
            return user_data
    elif isinstance(user_data, ctypes.c_void_p):
        return user_data.value or 0
    elif isinstance(user_data, ctypes._Pointer):
        return ctypes.cast(user_data, ctypes.c_void_p).value or 0
    elif isinstance(user_data, (ctypes._SimpleCData, ctypes.Structure, ctypes.Union, ctypes.Array)):
        return ctypes.addressof(user_data)
    elif isinstance(user_data, np.ndarray):
        return user_data.ctypes.data
    raise InvalidInputError(
        f"user_data: expected None, an address (int >= 0), a ctypes object or a NumPy array, "
        f"got {type(user_data).__name__}", field="user_data")


def _executable(address: int) -> bool | None:
    """Whether `address` lies in an executable mapping of this process (None: unknown)."""
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                span, perms = line.split(maxsplit=2)[:2]
                lo, hi = (int(v, 16) for v in span.split("-"))
                if lo <= address < hi:
                    return "x" in perms
    except (OSError, ValueError):
        return None
    return False
