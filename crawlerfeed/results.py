"""The result table: time and recorded signals, written as CSV with units and read back.

CSV header: ``time [s],screw.v_table [m/s],...``; values in SI. Files are written to a
temporary name and renamed, so a result file is complete or absent, never half-written.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_path
from .errors import UserError


@dataclass
class Result:
    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str | None] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no recorded signal {name!r}; recorded: {', '.join(self.signals)}") from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self.signals

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    def final(self) -> dict[str, float]:
        """The last value of each recorded signal."""
        return {k: float(v[-1]) for k, v in self.signals.items() if len(v)}

    def window(self, t0: float, t1: float | None = None) -> "Result":
        """The rows with t0 <= time <= t1."""
        mask = self.time >= t0 - 1e-12
        if t1 is not None:
            mask &= self.time <= t1 + 1e-12
        return Result(self.time[mask], {k: v[mask] for k, v in self.signals.items()},
                      dict(self.units), dict(self.meta))

    def to_csv(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = ["time [s]"] + [f"{k} [{self.units.get(k) or '1'}]" for k in self.signals]
        data = np.column_stack([self.time] + [self.signals[k] for k in self.signals])
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            f.write(",".join(header) + "\n")
            np.savetxt(f, data, delimiter=",", fmt="%.17g")
        return path

    @classmethod
    def read_csv(cls, path: str | Path) -> "Result":
        path = Path(path)
        try:
            with open(path, newline="") as f:
                header = next(csv.reader(f))
        except (OSError, StopIteration) as exc:
            raise UserError(f"{path}: cannot read a result table ({exc or 'empty file'})") from None
        names, units = [], {}
        for col in header:
            name, _, unit = col.partition(" [")
            names.append(name)
            units[name] = unit.rstrip("]") or None
        if not names or names[0] != "time":
            raise UserError(f"{path}:1: expected the first column to be 'time [s]'")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if data.shape[1] != len(names):
            raise UserError(f"{path}: {data.shape[1]} columns of data but {len(names)} in the header")
        signals = {n: data[:, i + 1].copy() for i, n in enumerate(names[1:])}
        return cls(data[:, 0].copy(), signals, {n: units[n] for n in names[1:]})
