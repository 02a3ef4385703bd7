"""The checks every simulator call shares: arrays of a shape, environment indices, thread counts.

Inputs are taken only when they convert to the core's types exactly (integers, float16/32/64, any
memory order); anything else (complex, bool, strings, an environment or thread count beyond the
core's range) is a one-line ValueError naming the argument, and for arrays the index and value.
`devcomp.sim` (the quadruped) and the tasks (`devcomp.tasks`) check their inputs with these.
"""

from __future__ import annotations

import math
import os

import numpy as np

INT32_MAX = 2**31 - 1


def exact_number(where: str, value, kind: str):
    """`value` if it is a real number that the core's `kind` ("int" or "float") holds exactly."""
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{where} must be of type int, got {value!r}")
        if not -INT32_MAX - 1 <= value <= INT32_MAX:
            raise ValueError(f"{where} = {value} is out of the core's int range")
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where} must be of type float, got {value!r}")
    try:
        converted = float(value)
    except OverflowError:
        converted = math.inf
    if not (converted == value or math.isnan(converted)):
        raise ValueError(f"{where} = {value!r} does not convert exactly to a float64")
    return value


def as_float64(name: str, value, shape: str) -> np.ndarray:
    """C-contiguous float64, as the core takes it, if `value` converts to it exactly.

    Integers up to 2**53 and float16/32/64 do, in any memory order; complex,
    bool, strings and objects do not. The core checks the values.
    """
    refusal = f"{name} must be a real float array of shape {shape}, got"
    if value is None:
        raise ValueError(f"{refusal} None")
    try:
        array = np.asarray(value)
    except ValueError as error:  # a ragged nested list
        raise ValueError(f"{refusal} a {type(value).__name__} that is not an array: {error}") from None
    if array.dtype.kind not in "iuf":
        # The dtype for arrays and lists ("complex128", "bool", "str96", "object"), else the type ("dict").
        array_like = isinstance(value, (np.ndarray, list, tuple)) or array.dtype != object
        what = array.dtype.name if array_like else type(value).__name__
        raise ValueError(f"{refusal} {what}")
    converted = np.ascontiguousarray(array, dtype=np.float64)
    if array.dtype.kind in "iu":  # beyond 2**53 not every integer is a float64
        inexact = (array > 2**53) | (array < -(2**53))
        for index in map(tuple, np.argwhere(inexact)):
            inexact[index] = int(converted[index]) != int(array[index])
    elif array.dtype.itemsize > 8:  # long double
        inexact = (converted != array) & ~np.isnan(array)
    else:
        return converted
    if inexact.any():
        index = tuple(int(i) for i in np.argwhere(inexact)[0])
        raise ValueError(f"{name}{list(index)} = {array[index]!s} does not convert exactly to a float64")
    return converted


def shaped(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """`value` as C-contiguous float64 of `shape`, where -1 is a length of any size (N)."""
    expected = "(" + ", ".join("N" if s < 0 else str(s) for s in shape) + ")"
    array = as_float64(name, value, expected)
    if array.ndim != len(shape) or any(s >= 0 and a != s for a, s in zip(array.shape, shape)):
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    return array


def _not_an_environment(what: str, value, names: tuple[str, ...], of: str) -> ValueError:
    # The core's wording (check_environment), for values it could not even receive.
    allowed = ", ".join(f"{i} {name}" for i, name in enumerate(names))
    return ValueError(f"{what} = {value} is not an environment{of} ({allowed})")


def env_index(value, what: str, names: tuple[str, ...], of: str = "") -> int:
    """An environment index among `names`; `of` names whose environments they are in the error
    (" of ant-dir at E = 2")."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{what} must be an integer environment index 0..{len(names) - 1}, got {value!r}")
    if not 0 <= value < len(names):
        raise _not_an_environment(what, value, names, of)
    return int(value)


def env_indices(envs, n: int, names: tuple[str, ...], of: str = "") -> np.ndarray:
    """(n,) int32 environment indices from an int or n integers, each checked before narrowing."""
    if np.ndim(envs) == 0:
        return np.full(n, env_index(envs, "envs", names, of), dtype=np.int32)
    raw = np.asarray(envs)
    if raw.shape != (n,):
        raise ValueError(f"envs must be an int or have shape ({n},), got {raw.shape}")
    if raw.dtype == object:  # e.g. Python ints beyond int64: check each one
        return np.array([env_index(e, f"envs[{k}]", names, of) for k, e in enumerate(raw)], dtype=np.int32)
    if raw.size and not np.issubdtype(raw.dtype, np.integer):
        raise ValueError(f"envs must hold integer environment indices, got dtype {raw.dtype}")
    bad = np.flatnonzero((raw < 0) | (raw >= len(names)))
    if bad.size:
        raise _not_an_environment(f"envs[{bad[0]}]", raw[bad[0]], names, of)
    return np.ascontiguousarray(raw, dtype=np.int32)


def default_threads() -> int:
    """Cores this process may run on (respects CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def thread_count(threads) -> int:
    """A positive thread count the core takes; None: every core this process may run on."""
    if threads is None:
        return default_threads()
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer)):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    if threads < 1:
        raise ValueError(f"threads = {threads} must be at least 1")
    if threads > INT32_MAX:
        raise ValueError(f"threads = {threads} is more than the core takes ({INT32_MAX})")
    return int(threads)


def flag(name: str, value) -> bool:
    """`value` if it is a bool (numpy's too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)
