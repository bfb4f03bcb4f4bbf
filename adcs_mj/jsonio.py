"""Strict JSON for results: numpy values become plain Python, NaN and infinities ``null``."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["to_jsonable", "strict_json"]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy types and non-finite floats to strict-JSON values (NaN/inf -> None).

    Complex numbers become ``[re, im]`` pairs (the contract's pole format).
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (complex, np.complexfloating)):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    return obj


def strict_json(obj: Any, **kwargs) -> str:
    """Serialise to strict JSON: no NaN or Infinity anywhere."""
    return json.dumps(to_jsonable(obj), allow_nan=False, **kwargs)
