"""What every technique's pixel inspection is made of: the columns of the pixel
inspector's table (``SampleField``) and the texel a sample's window position falls in,
in the one pixel convention of the window (column, row from the top-left)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SampleField:
    """One column of the pixel inspector's table of samples: its title, its raw value for
    sample ``i`` of an inspection, how to show it (``kind``: "index", "vector", "window",
    "texel", "number", "yes/no" or "mark") and what it means."""

    title: str
    value: Callable[[object, int], object]
    kind: str
    tip: str


def as_tuple(a: np.ndarray) -> tuple:
    return tuple(a.tolist())


def window_texels(window: np.ndarray, on_screen: np.ndarray, height: int) -> np.ndarray:
    """(N, 2) int64: the (column, row) from the top-left corner of the texel holding each GL
    window position (origin bottom-left); (-1, -1) where it is not on screen."""
    texel = np.full((len(window), 2), -1, dtype=np.int64)
    texel[on_screen, 0] = np.floor(window[on_screen, 0]).astype(np.int64)
    texel[on_screen, 1] = height - 1 - np.floor(window[on_screen, 1]).astype(np.int64)
    return texel
