"""Scalar-or-array arithmetic: one formula serves a single run (float) and a batch (ndarray).

The cores are written once. A single run (the ROS nodes, ``mpd-sim``) passes Python floats
and takes the fast scalar branch of each helper; a batch of N runs (``mpd-montecarlo``) passes
numpy arrays of shape (N,) for whatever differs between runs and gets the same result per run.
"""

from __future__ import annotations

import math

import numpy as np

_ARRAY = np.ndarray


def is_batch(x: object, y: object = None) -> bool:
    """True if x or y is a numpy array (a batch of runs)."""
    return isinstance(x, _ARRAY) or isinstance(y, _ARRAY)


def clip(x, lo, hi):
    """x limited to [lo, hi], elementwise for arrays (bounds scalar or arrays)."""
    if isinstance(x, _ARRAY) or isinstance(lo, _ARRAY) or isinstance(hi, _ARRAY):
        return np.minimum(np.maximum(x, lo), hi)
    return lo if x < lo else (hi if x > hi else x)


def select(condition, x, y):
    """x where condition holds, else y; elementwise for arrays (np.where)."""
    if isinstance(condition, _ARRAY) or isinstance(x, _ARRAY) or isinstance(y, _ARRAY):
        return np.where(condition, x, y)
    return x if condition else y


def exp(x):
    """e^x, elementwise for arrays with math.exp: numpy's vectorised exp may differ by an ulp,
    which a lightly damped loop amplifies, and a batch run must equal the single run."""
    if isinstance(x, _ARRAY):
        return np.fromiter(map(math.exp, x.ravel()), float, x.size).reshape(x.shape)
    return math.exp(x)


def sqrt(x):
    """√x, elementwise for arrays (both correctly rounded, so a batch equals the single run)."""
    if isinstance(x, _ARRAY):
        return np.sqrt(x)
    return math.sqrt(x)


def all_finite(x) -> bool:
    """True if x (or every element of it) is finite."""
    if isinstance(x, np.ndarray):
        return bool(np.isfinite(x).all())
    return math.isfinite(x)


def smallest(x) -> float:
    """x, or its smallest element for an array (for checks of every run at once)."""
    return float(np.min(x)) if isinstance(x, np.ndarray) else x


def largest(x) -> float:
    """x, or its largest element for an array."""
    return float(np.max(x)) if isinstance(x, np.ndarray) else x
