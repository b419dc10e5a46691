"""The run's time-series columns (:data:`COLUMNS`) and their CSV: one header row, SI units as the
paper."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

#: columns of a run's time series (the offline run, the live monitor's CSV, a recorded bag), all
#: SI as the paper: bar, m³/s, s, opening in [0, 1]
COLUMNS = ("t", "r", "p_bit", "p_bit_est", "q_bit", "q_bit_est", "u_c", "z_c", "q_pump",
           "p_choke", "p_pump", "q_choke", "q_back", "zeta_est", "p_bit_correction",
           "p_bit_hat", "omega_hat", "theta_hat", "sigma_hat", "eta_hat", "saturated", "mode")
#: the extra column of a run with an excitation (benchmark T6/T7): what it added to the held
#: command u_c at each sample, before the input delay (opening)
EXCITATION_COLUMN = "u_exc"

_FORMAT = "%.17g"  # full float64 precision


def write_csv(path: str | Path, data: dict[str, np.ndarray]) -> None:
    """Write columns to CSV with full float precision."""
    names = list(data)
    table = np.column_stack([data[n] for n in names])
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt=_FORMAT)


class CsvWriter:
    """Writes a CSV block by block as a run goes: the header row at once, then rows appended.

    The file has the same bytes as :func:`write_csv` of all the blocks joined, so
    :func:`read_csv` reads it. Use it as a context manager or call :meth:`close`.
    """

    def __init__(self, path: str | Path, names: Sequence[str]) -> None:
        if not names:
            raise ValueError(f"{path}: a CSV needs at least one column")
        self.path = Path(path)
        self.names = tuple(names)
        self.rows = 0  #: rows written so far
        self._line = ",".join([_FORMAT] * len(self.names)) + "\n"
        self._file = self.path.open("w", encoding="utf-8", newline="\n")
        self._file.write(",".join(self.names) + "\n")

    def append(self, data: Mapping[str, np.ndarray]) -> int:
        """Append rows given as columns (exactly the header's names); return how many."""
        if set(data) != set(self.names):
            raise ValueError(f"{self.path}: columns {sorted(data)} do not match the header "
                             f"{list(self.names)}")
        table = np.column_stack([data[n] for n in self.names])
        line = self._line
        self._file.writelines(line % tuple(row) for row in table.tolist())
        self.rows += len(table)
        return len(table)

    def close(self) -> None:
        """Flush and close the file (again: nothing)."""
        self._file.close()

    def __enter__(self) -> CsvWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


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
