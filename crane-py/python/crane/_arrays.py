"""Arrays and options in: shapes, dtypes and finiteness checked before anything reaches Rust."""

from __future__ import annotations

import json
import math
from typing import Any, Mapping, Optional

import numpy as np

from ._crane import InputError


def real_array(name: str, value: Any) -> np.ndarray:
    """`value` as a C-contiguous float64 array; refuses non-real dtypes and non-finite
    entries with an `InputError` naming `name`."""
    if isinstance(value, np.ndarray):
        a = value
    else:
        try:
            a = np.asarray(value)
        except (TypeError, ValueError) as e:
            raise InputError(f"`{name}` must be an array of real numbers: {e}.") from None
    if a.dtype == np.bool_ or a.dtype.kind not in "fiu":
        raise InputError(
            f"`{name}` must be an array of real numbers, got dtype {a.dtype}."
        )
    a = np.ascontiguousarray(a, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)].flat[0]
        raise InputError(f"`{name}` must be finite, got {bad}.")
    return a


def vector_or_batch(name: str, value: Any, width: int) -> tuple[np.ndarray, bool]:
    """`value` as an `(n, width)` array, and whether it was a single vector `(width,)`."""
    a = real_array(name, value)
    if a.ndim == 1:
        if a.shape[0] != width:
            raise InputError(f"`{name}` must have {width} entries, got {a.shape[0]}.")
        return a.reshape(1, width), True
    if a.ndim == 2:
        if a.shape[1] != width:
            raise InputError(
                f"`{name}` must have {width} entries per row (shape (n, {width})), got shape {a.shape}."
            )
        if a.shape[0] == 0:
            raise InputError(f"`{name}` must have at least one row.")
        return a, False
    raise InputError(
        f"`{name}` must be a vector of {width} entries or an (n, {width}) array, got shape {a.shape}."
    )


def vector(name: str, value: Any, width: int) -> np.ndarray:
    """`value` as a `(width,)` float64 vector."""
    a = real_array(name, value)
    if a.shape != (width,):
        raise InputError(f"`{name}` must be a vector of {width} entries, got shape {a.shape}.")
    return a


def _json(name: str, value: Any) -> Optional[str]:
    if value is None:
        return None
    if isinstance(value, str):
        return value
    try:
        return json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise InputError(f"--{name}: invalid JSON: {e}.") from None


def _numbers(name: str, value: Optional[Mapping[str, Any]]) -> Optional[dict]:
    if value is None:
        return None
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError as e:
            raise InputError(f"--{name} must be a JSON object of numbers: {e}.") from None
    if not isinstance(value, Mapping):
        raise InputError(
            f"--{name} must be a JSON object of numbers: got a {type(value).__name__}."
        )
    out = {}
    for k, v in value.items():
        if isinstance(v, (np.floating, np.integer)) and not isinstance(v, np.bool_):
            v = float(v)
        if isinstance(v, float) and not math.isfinite(v):
            raise InputError(f"--{name}: `{k}` must be finite, got {v}.")
        out[k] = v
    return out


def run_options(
    study: Optional[str] = None,
    default_study: bool = False,
    controller: Any = None,
    filter: Any = None,
    params: Optional[Mapping[str, float]] = None,
    plant_params: Optional[Mapping[str, float]] = None,
    disturbance: Optional[Mapping[str, float]] = None,
    sensor_fault: Any = None,
    wind: Any = None,
    delay: int = 0,
    seed: int = 1,
    delta_mass: float = 0.0,
) -> dict:
    """The command line's run options as the extension takes them: a plain (picklable) dict."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise InputError(f"--seed must be an integer from 0 to 2^64 - 1, got {seed!r}.")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise InputError(f"--delay must be a whole number of sampling periods >= 0, got {delay!r}.")
    try:
        delta = float(delta_mass)
    except (TypeError, ValueError):
        raise InputError(f"--delta-mass must be a number, got {delta_mass!r}.") from None
    return {
        "study": None if study is None else str(study),
        "default_study": bool(default_study),
        "controller": _json("controller", controller),
        "filter": _json("filter", filter),
        "params": _numbers("params", params),
        "plant_params": _numbers("plant-params", plant_params),
        "disturbance": _numbers("disturbance", disturbance),
        "sensor_fault": _json("sensor-fault", sensor_fault),
        "wind": _json("wind", wind),
        "delay": int(delay),
        "seed": int(seed),
        "delta_mass": delta,
    }


def from_pair(pair) -> np.ndarray:
    """An array from the extension's ``(bytes, shape)``: the doubles exactly, writable."""
    data, shape = pair
    return np.frombuffer(data, dtype=np.float64).reshape(shape).copy()
