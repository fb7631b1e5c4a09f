"""Argument checks of both packages: type, shape, finiteness and magnitude, with the argument's name.

The one argument-checking module of phantom_description and phantom_pin (docs/conventions.md): a wrong kind of
value (a boolean, None, a string where numbers are expected) raises
:class:`~phantom_description.errors.ArgumentTypeError` (a TypeError and a ValueError); a wrong shape, NaN, inf
or a magnitude beyond :data:`BOUNDS` raises :class:`~phantom_description.errors.ArgumentError` (a ValueError);
both messages name the argument, the value and what is expected. Every check takes ``error=``: a module whose
inputs have their own error kind (phantom_pin.errors.TeleopError) gets the same message in that kind.

The magnitude bounds are far beyond any state of the Premium 1.5 (joint speeds below 50 rad/s, motor
torques below 2 N m) and keep every result of the dynamics finite: with |M| < 1e-2 kg m^2 the largest
term, C dtheta ~ |M| |dtheta|^2 <= 1e6 N m, and M^-1 tau <= 1e4 / 1e-6 are far from overflow. A value
beyond them is a slip (wrong unit, wrong variable, uninitialised memory), not a state.
"""

from __future__ import annotations

import functools
import math
import operator
from typing import Callable, Literal, TypeVar

import numpy as np

from .errors import ArgumentError, ArgumentTypeError

__all__ = ["MAX_BATCH_STATES", "as_vec3", "as_bool", "as_positive_int", "as_nonnegative_float", "as_positive_float", "as_real",
           "as_per_joint", "as_unit_vector", "BOUNDS", "MAX_ANGLE", "MAX_SPEED", "MAX_ACCELERATION", "MAX_TORQUE",
           "MAX_CURRENT", "MAX_POSITION", "MAX_FORCE", "as_torque_command"]

#: Largest accepted |angle| [rad] (limits policy 'ignore' included): beyond it, sin and cos lose all digits.
MAX_ANGLE = 1e3
#: Largest accepted |joint speed| [rad/s].
MAX_SPEED = 1e4
#: Largest accepted |joint acceleration| [rad/s^2].
MAX_ACCELERATION = 1e7
#: Largest accepted |joint torque| [N m].
MAX_TORQUE = 1e4
#: Largest accepted |motor current| [A] (the motors' peak is a few A; 1e3 is a wrong unit, e.g. mA).
MAX_CURRENT = 1e3
#: Largest accepted |coordinate| of a point [m] (the arm reaches 0.4 m).
MAX_POSITION = 1e3
#: Largest accepted |force| [N] at the tool (the motors render at most about 8.5 N).
MAX_FORCE = 1e4
#: Most states of one batch call (arrays (..., 3) of the closed form, the kernels, the model's ``*_batch`` methods,
#: inverse kinematics, the capability): checked before anything is allocated. 1e7 states of the regressor are
#: 4.3 GB; split larger batches.
MAX_BATCH_STATES = 10_000_000
#: Bound and unit by argument name (names of the paper's quantities and their initial values).
BOUNDS: dict[str, tuple[float, str]] = {
    "theta": (MAX_ANGLE, "rad"), "theta0": (MAX_ANGLE, "rad"), "q": (MAX_ANGLE, "rad"),
    "dtheta": (MAX_SPEED, "rad/s"), "dtheta0": (MAX_SPEED, "rad/s"),
    "ddtheta": (MAX_ACCELERATION, "rad/s^2"), "tau": (MAX_TORQUE, "N m"), "gimbal": (MAX_ANGLE, "rad"),
    "current": (MAX_CURRENT, "A"), "p": (MAX_POSITION, "m"), "tool_force": (MAX_FORCE, "N"),
    "anchor": (MAX_POSITION, "m"), "point": (MAX_POSITION, "m"),
}


F = TypeVar("F", bound=Callable)


def _with_error(check: F) -> F:
    """``check(..., error=E)``: the same check, its ArgumentError (ArgumentTypeError included) raised as ``E``."""

    @functools.wraps(check)
    def checked(*args, error: type[Exception] | None = None, **kwargs):
        if error is None:
            return check(*args, **kwargs)
        try:
            return check(*args, **kwargs)
        except ArgumentError as e:
            raise error(str(e)) from None

    return checked  # type: ignore[return-value]


_SHAPES = {"batch": "(..., 3)", "single": "(3,)", "rows": "(N, 3)"}
_F64 = np.dtype(float)


def _describe(x) -> str:
    r = repr(x)
    return r if len(r) <= 80 else r[:77] + "..."


def _leaves(x):
    if isinstance(x, (list, tuple)):
        for v in x:
            yield from _leaves(v)
    else:
        yield x


_KIND_NAMES = {"b": "booleans", "c": "complex numbers", "m": "timedelta64 values", "M": "datetime64 values",
               "U": "strings", "S": "bytes", "V": "records"}


def _as_float_array(x, name: str, desc: str) -> np.ndarray:
    """``x`` as a float array, refusing what numpy would convert silently or wrongly: booleans, None, strings,
    complex numbers (the imaginary part dropped), datetime64 and timedelta64 (taken as their integer ticks),
    masked arrays (the mask dropped) and objects that are not real numbers."""
    if isinstance(x, (bool, np.bool_)) or x is None or isinstance(x, (str, bytes)):
        raise ArgumentTypeError(f"{name} must be a real array of shape {desc}, got {type(x).__name__} {_describe(x)}")
    if isinstance(x, np.ma.MaskedArray):
        raise ArgumentTypeError(f"{name} must be a plain real array of shape {desc}, got a masked array (its mask "
                                f"would be dropped: fill or compress it first)")
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"{name} must be a real array of shape {desc}, got {type(x).__name__}") from None
    if raw.size > 3 * MAX_BATCH_STATES:  # before any copy or conversion: a broadcast view costs no memory, a copy would
        raise ArgumentError(f"{name} holds {raw.size} numbers, more than one call takes ({MAX_BATCH_STATES} states of "
                            "3, phantom_description.checks.MAX_BATCH_STATES): split the batch")
    if raw.dtype.kind in _KIND_NAMES:
        raise ArgumentTypeError(f"{name} must be real numbers of shape {desc}, got {_KIND_NAMES[raw.dtype.kind]} "
                                f"{_describe(x)}")
    if raw.dtype.kind == "O" or (not isinstance(x, np.ndarray) and raw.dtype.kind in "iuf" and raw.size <= 10**6):
        # Python sequences: numpy turns True into 1 and None into nan silently; look at the elements.
        flat = raw.ravel().tolist() if raw.dtype.kind == "O" else list(_leaves(x))
        bad = next((v for v in flat if not _real_scalar(v)), _OK)
        if bad is not _OK:
            raise ArgumentTypeError(f"{name} must be real numbers of shape {desc}, got an element {bad!r} in "
                                    f"{_describe(x)}")
    try:
        return raw.astype(float, copy=False)
    except (TypeError, ValueError, OverflowError):
        raise ArgumentTypeError(f"{name} must be a real array of shape {desc}, got {type(x).__name__} {_describe(x)}") from None


_OK = object()


def _real_scalar(v) -> bool:
    """A real number: int, float or a numpy integer or floating scalar (not bool, None, str, complex, datetime)."""
    return (isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))) \
        or (isinstance(v, np.ndarray) and not isinstance(v, np.ma.MaskedArray) and v.dtype.kind in "iuf")


@_with_error
def as_vec3(x, name: str, kind: Literal["batch", "single", "rows"] = "batch", bound: float | None = None,
            unit: str = "") -> np.ndarray:
    """``x`` as a float array of 3-vectors: shape (..., 3) ('batch'), (3,) ('single') or (N, 3) ('rows').

    Raises TypeError naming ``name`` for booleans, None, strings or other non-numbers; ValueError for a wrong
    shape, NaN, inf or an entry with magnitude above ``bound`` (default: :data:`BOUNDS` of ``name``, if any).
    A float array of shape (3,) takes a fast path of scalar comparisons (no numpy reductions).
    """
    if bound is None and name in BOUNDS:
        bound, unit = BOUNDS[name]
    if kind == "single" and type(x) is np.ndarray and x.dtype == _F64 and x.shape == (3,):
        a, b, c = x.tolist()
        top = math.inf if bound is None else bound
        if -top <= a <= top and -top <= b <= top and -top <= c <= top and a - a == 0.0 and b - b == 0.0 and c - c == 0.0:
            return x
        _raise_not_finite(x, name, bound, unit)
    desc = _SHAPES[kind]
    a = _as_float_array(x, name, desc)
    ok = {"batch": a.ndim >= 1 and a.shape[-1:] == (3,), "single": a.shape == (3,),
          "rows": a.ndim == 2 and a.shape[1] == 3}[kind]
    if not ok:
        raise ArgumentError(f"{name} must have shape {desc}, got {a.shape}")
    if not np.all(np.isfinite(a)) or (bound is not None and a.size and np.max(np.abs(a)) > bound):
        _raise_not_finite(a, name, bound, unit)
    return a


def _raise_not_finite(a: np.ndarray, name: str, bound: float | None, unit: str) -> None:
    flat = np.asarray(a, dtype=float).reshape(-1)
    bad = ~np.isfinite(flat)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ArgumentError(f"{name} must be finite (no NaN or inf), got {flat[i]!r} at flat index {i}")
    i = int(np.argmax(np.abs(flat)))
    raise ArgumentError(f"{name} has |{name}| = {abs(flat[i]):.6g} {unit} at flat index {i}, beyond the bound {bound:g} "
                     f"{unit} of any state of this arm (phantom_description.checks.BOUNDS): wrong unit or variable?")


@_with_error
def as_bool(x, name: str) -> bool:
    """``x`` checked as a bool (True/False, numpy bools); anything else raises TypeError naming ``name``."""
    if x is True or x is False:
        return x
    if isinstance(x, np.bool_):
        return bool(x)
    raise ArgumentTypeError(f"{name} must be True or False, got {type(x).__name__} {_describe(x)}")


@_with_error
def as_positive_int(x, name: str, maximum: int | None = None, what: str = "") -> int:
    """``x`` as an int >= 1 (and <= ``maximum``); booleans, floats and strings raise TypeError, others ValueError."""
    if isinstance(x, (bool, np.bool_)):
        raise ArgumentTypeError(f"{name} must be a positive integer{what}, got bool {x!r}")
    try:
        n = operator.index(x)
    except TypeError:
        raise ArgumentTypeError(f"{name} must be a positive integer{what}, got {type(x).__name__} {_describe(x)}") from None
    if n < 1:
        raise ArgumentError(f"{name} must be a positive integer{what}, got {n}")
    if maximum is not None and n > maximum:
        raise ArgumentError(f"{name} = {n} is above the limit {maximum}{what}")
    return n


@_with_error
def as_nonnegative_float(x, name: str, maximum: float | None = None, unit: str = "") -> float:
    """``x`` as a finite float in [0, maximum]; booleans and non-numbers raise TypeError, others ValueError."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(f"{name} must be a non-negative number{' [' + unit + ']' if unit else ''}, got "
                        f"{type(x).__name__} {_describe(x)}")
    v = float(x)
    if maximum is not None and not 0.0 <= v <= maximum:
        raise ArgumentError(f"{name} must be in [0, {maximum:g}]{' ' + unit if unit else ''}, got {x!r}")
    if not 0.0 <= v < math.inf:
        raise ArgumentError(f"{name} must be a non-negative finite number{' [' + unit + ']' if unit else ''}, got {x!r}")
    return v


def _number(x, name: str, what: str, unit: str) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(f"{name} must be {what}{' [' + unit + ']' if unit else ''}, got "
                                f"{type(x).__name__} {_describe(x)}")
    return float(x)


@_with_error
def as_positive_float(x, name: str, unit: str = "", maximum: float | None = None) -> float:
    """``x`` as a finite float in (0, maximum]; booleans and non-numbers raise ArgumentTypeError, others ArgumentError."""
    v = _number(x, name, "a positive finite number", unit)
    if not 0.0 < v <= (math.inf if maximum is None else maximum):
        top = f" up to {maximum:g}" if maximum is not None else ""
        raise ArgumentError(f"{name} must be a positive finite number{top}{' [' + unit + ']' if unit else ''}, got {x!r}")
    return v


@_with_error
def as_real(x, name: str, unit: str = "") -> float:
    """``x`` as a finite float of any sign; booleans and non-numbers raise ArgumentTypeError, NaN and inf ArgumentError."""
    v = _number(x, name, "a finite number", unit)
    if not math.isfinite(v):
        raise ArgumentError(f"{name} must be a finite number{' [' + unit + ']' if unit else ''}, got {x!r}")
    return v


@_with_error
def as_per_joint(x, name: str, unit: str = "", nonnegative: bool = False, bound: float = 1e6) -> np.ndarray:
    """``x`` as one finite value per theta joint: a scalar (the same for all three) or a (3,) vector; returned as a
    read-only float array (3,). ``nonnegative``: every value >= 0; every |value| <= ``bound`` (far beyond any gain,
    friction or torque of this arm: beyond it, a wrong unit)."""
    what = f"a {'non-negative ' if nonnegative else ''}finite scalar or (3,) vector{' [' + unit + ']' if unit else ''}"
    a = np.array(_as_float_array(x, name, "() or (3,)"), dtype=float)
    if a.shape == ():
        a = np.full(3, float(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or (nonnegative and np.any(a < 0.0)):
        raise ArgumentError(f"{name} must be {what}, got {_describe(x)}")
    if np.max(np.abs(a)) > bound:
        raise ArgumentError(f"{name} = {a.tolist()} is beyond {bound:g}{' ' + unit if unit else ''}, far from any value "
                            "of this arm: wrong unit?")
    a.setflags(write=False)
    return a


@_with_error
def as_unit_vector(x, name: str, tol: float = 1e-9) -> np.ndarray:
    """``x`` as a unit 3-vector (norm 1 to ``tol``), renormalised; a fresh array (3,)."""
    n = as_vec3(x, name, "single", bound=2.0)  # a unit vector's entries are within 1: no overflow in its norm
    norm = float(np.linalg.norm(n))
    if not abs(norm - 1.0) <= tol:
        raise ArgumentError(f"{name} must be a unit vector in {{s}}, got {n.tolist()} (norm {norm:.6g})")
    return n / norm


@_with_error
def as_torque_command(x, name: str) -> np.ndarray:
    """A controller's output ``x`` as a torque command (3,) float [N m]: what numpy would turn into numbers silently
    (booleans, None, complex numbers, datetime64 or timedelta64, masked or object arrays) and a wrong shape are
    refused, naming ``name`` (say, the controller and the time). NaN and inf pass: the saturation that drives the
    motors zeroes and records them (phantom_pin.control.Saturation), a simulation refuses them. A float array (3,)
    is returned as it is (the 1 kHz path: no copy)."""
    if type(x) is np.ndarray and x.dtype == _F64 and x.shape == (3,):
        return x
    a = _as_float_array(x, name, "(3,)")
    if a.shape != (3,):
        raise ArgumentError(f"{name} must be a torque of shape (3,) [N m on theta], got shape {a.shape}")
    return a
