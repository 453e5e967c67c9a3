"""Plain JSON data from the project's objects (the one converter of every results file)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["jsonable"]


def jsonable(obj: Any, inf_as_string: bool = False) -> Any:
    """``obj`` as JSON data: dataclasses and dicts -> dicts (string keys), tuples and arrays ->
    lists, numpy scalars -> Python numbers, paths -> strings, complex -> [real, imag].

    ``inf_as_string``: write an infinite float as ``"inf"`` (strict JSON has no infinity).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name), inf_as_string) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): jsonable(v, inf_as_string) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v, inf_as_string) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), inf_as_string)
    if isinstance(obj, np.generic):
        return jsonable(obj.item(), inf_as_string)
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if inf_as_string and isinstance(obj, float) and math.isinf(obj):
        return "inf"
    return obj
