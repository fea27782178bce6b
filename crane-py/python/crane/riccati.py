"""The project's Riccati solver (structure-preserving doubling, Newton refinement, accepted
only when ``A - S P`` is stable and ``P > 0``)."""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np

from . import _crane
from ._arrays import from_pair, real_array
from ._crane import InputError

__all__ = ["hinf", "MAX_N"]

MAX_N: int = _crane.HINF_MAX_N
"""The largest state dimension ``hinf`` solves for."""


def _matrix(name: str, value: Any, rows: int, cols: int) -> np.ndarray:
    a = real_array(name, value)
    if a.ndim == 1 and cols == 1 and a.shape[0] == rows:
        a = a.reshape(rows, 1)
    if a.shape != (rows, cols):
        raise InputError(f"`{name}` must be {rows} x {cols}, got shape {a.shape}.")
    return a


def hinf(
    A: Any, B: Any, L: Optional[Any], Q: Any, r: float, rho: float
) -> Tuple[np.ndarray, np.ndarray]:
    """The stabilizing ``P > 0`` of the H-infinity algebraic Riccati equation (paper eq. 99)

        ``A'P + PA + Q - P ((2/r) B B' - (1/rho^2) L L') P = 0``

    and the gain ``K = (1/r) B'P`` of ``u = -K x``. ``rho = inf`` is the LQR limit (the CARE
    with ``R = r/2``); ``L = None`` is the identity. Raises ``ComputationError`` when no
    accepted solution exists (``rho`` at or below ``rho_min``, or ``(A, B)`` not
    stabilizable), ``InputError`` for bad shapes, dtypes or values.
    """
    a = real_array("A", A)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise InputError(f"`A` must be a square n x n array, got shape {a.shape}.")
    n = a.shape[0]
    if n > MAX_N:
        raise InputError(f"`A` must be n x n with 1 <= n <= {MAX_N}, got n = {n}.")
    b = real_array("B", B)
    if b.ndim == 1:
        b = b.reshape(-1, 1)
    if b.ndim != 2 or b.shape[0] != n or b.shape[1] == 0:
        raise InputError(f"`B` must be {n} x m, got shape {b.shape}.")
    l = np.eye(n) if L is None else _matrix("L", L, n, n)
    q = _matrix("Q", Q, n, n)
    try:
        r, rho = float(r), float(rho)
    except (TypeError, ValueError):
        raise InputError("`r` and `rho` must be numbers.") from None
    b = np.ascontiguousarray(b)
    p, k = _crane._hinf(n, b.shape[1], a.tobytes(), b.tobytes(), l.tobytes(), q.tobytes(), r, rho)
    return from_pair(p), from_pair(k)
