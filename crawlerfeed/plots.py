"""Plots of result tables with matplotlib (Agg backend: no screen needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .atomic import atomic_path  # noqa: E402
from .results import Result  # noqa: E402
from .units import from_si  # noqa: E402

# micro-feed signals read best in millimetres
DISPLAY_UNITS = {"m": "mm", "m/s": "mm/s", "m/s^2": "mm/s^2", "m/s**2": "mm/s^2"}


def display(unit: str | None) -> str | None:
    return DISPLAY_UNITS.get(unit or "", unit)


def save_figure(fig, path: str | Path) -> Path:
    """Write a figure completely or not at all (temporary file, then rename)."""
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format=path.suffix[1:] or "png")
    finally:
        plt.close(fig)
    return path


def plot_signals(result: Result, signals: Sequence[str], path: str | Path, title: str = "") -> Path:
    """One axis per unit; each signal in its display unit (m -> mm, m/s -> mm/s)."""
    groups: dict[str | None, list[str]] = {}
    for s in signals:
        groups.setdefault(result.units.get(s), []).append(s)
    fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(8, 2.2 + 2.0 * len(groups)), squeeze=False)
    for ax, (unit, names) in zip(axes[:, 0], groups.items()):
        shown = display(unit)
        for s in names:
            values = from_si(result[s], shown) if unit and shown else result[s]
            ax.plot(result.time, values, label=s, lw=1.0)
        ax.set_ylabel(f"[{shown or '1'}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return save_figure(fig, path)
