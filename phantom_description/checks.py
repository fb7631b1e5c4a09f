"""Argument checks shared by every public function: shape and finiteness, with the argument's name."""

from __future__ import annotations

from typing import Literal

import numpy as np

__all__ = ["as_vec3"]

_SHAPES = {"batch": "(..., 3)", "single": "(3,)", "rows": "(N, 3)"}


def as_vec3(x, name: str, kind: Literal["batch", "single", "rows"] = "batch") -> np.ndarray:
    """``x`` as a float array of 3-vectors: shape (..., 3) ('batch'), (3,) ('single') or (N, 3) ('rows').

    Raises ValueError naming ``name`` for a non-numeric value, a wrong shape, NaN or inf.
    """
    desc = _SHAPES[kind]
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real array of shape {desc}, got {type(x).__name__}") from None
    ok = {"batch": a.ndim >= 1 and a.shape[-1:] == (3,), "single": a.shape == (3,),
          "rows": a.ndim == 2 and a.shape[1] == 3}[kind]
    if not ok:
        raise ValueError(f"{name} must have shape {desc}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return a
