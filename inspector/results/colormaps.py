"""Colour maps as numpy tables (inspector/results/colormaps/*.csv): what the pictures of the
buffers are coloured with, on the command line and in the window alike.

A map is N RGB stops evenly spaced on [0, 1], linearly interpolated between. ``to_bytes``
rounds as pyqtgraph's ``ColorMap.map(..., mode="byte")`` does (stops truncated to bytes,
the interpolated value truncated again), so pictures keep the colours they had.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

_FOLDER = Path(__file__).with_name("colormaps")


@cache
def stops(name: str) -> np.ndarray:
    """(N, 3) float64 RGB stops in [0, 1] of the map ``name`` (read-only)."""
    path = _FOLDER / f"{name}.csv"
    if not path.is_file():
        known = sorted(p.stem for p in _FOLDER.glob("*.csv"))
        raise KeyError(f"no colour map {name!r} (known: {', '.join(known)})")
    table = np.loadtxt(path, delimiter=",", comments="#", dtype=np.float64)
    table.setflags(write=False)
    return table


def to_bytes(name: str, values: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 colours of ``values`` in [0, 1] (clipped at the ends)."""
    colors = (stops(name) * 255).astype(np.uint8)
    positions = np.linspace(0.0, 1.0, len(colors))
    values = np.asarray(values)
    out = np.empty((*values.shape, 3), dtype=np.uint8)
    for channel in range(3):
        out[..., channel] = np.interp(values, positions, colors[:, channel])
    return out


def lookup_table(name: str, points: int = 256) -> np.ndarray:
    """(points, 3) float32 RGB in [0, 1] at ``points`` evenly spaced values (a texture for
    the GPU presenter, which interpolates between its entries)."""
    table = stops(name)
    x = np.linspace(0.0, 1.0, points)
    positions = np.linspace(0.0, 1.0, len(table))
    return np.stack([np.interp(x, positions, table[:, c]) for c in range(3)],
                    axis=1).astype(np.float32)
