"""Reading and writing run time series as CSV (one header row, SI units as the paper)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_csv(path: str | Path, data: dict[str, np.ndarray]) -> None:
    """Write columns to CSV with full float precision."""
    names = list(data)
    table = np.column_stack([data[n] for n in names])
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv`; raise ValueError if it is malformed."""
    path = Path(path)
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip()
    if not header:
        raise ValueError(f"{path}: empty file, expected a header row")
    names = header.split(",")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if table.shape[1] != len(names):
        raise ValueError(f"{path}: {table.shape[1]} columns of data but {len(names)} names")
    return {n: table[:, i] for i, n in enumerate(names)}
