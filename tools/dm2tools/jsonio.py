"""metrics.json and the other JSON files of the package: numpy values made JSON-ready."""

import json
import math
from pathlib import Path

import numpy as np


def json_ready(obj):
    """``obj`` with numpy scalars and arrays made JSON-ready (NaN/inf -> None)."""
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_json(obj, path):
    """``obj`` (made :func:`json_ready`) into ``path``, indented; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(json_ready(obj), indent=2) + "\n")
    return path
