"""What every estimate of visibility shares (the AO shaders, their CPU twins and the
references): which pixels are computed, and visibility from weighted blocked samples."""

from __future__ import annotations

import math

import numpy as np

_F = np.float32


def check_radius(radius: float) -> float:
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be a positive finite number, got {radius!r}")
    return radius


def valid_normal(normal: np.ndarray) -> np.ndarray:
    len2 = np.einsum("...i,...i->...", normal, normal)
    with np.errstate(invalid="ignore"):
        return (len2 > _F(1e-12)) & (len2 < _F(1e12))


def covered_pixels(position: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixels the SSAO pass computes (a surface with a usable normal).
    Every other pixel has visibility 1."""
    return (np.asarray(position)[..., 2] != 0) & valid_normal(np.asarray(normal, dtype=_F))


def visibility_from_samples(blocked: np.ndarray, weight: np.ndarray, cosine: bool) -> np.ndarray:
    """1 - (weighted blocked samples) / (all weights) over the last axis, in float32, as
    the shader sums it; ``weight`` is dot(N, d), used only when ``cosine``."""
    w = weight if cosine else np.ones_like(weight)
    total = w.sum(axis=-1, dtype=_F)
    hit = np.where(blocked, w, _F(0)).sum(axis=-1, dtype=_F)
    with np.errstate(divide="ignore", invalid="ignore"):
        vis = np.clip(_F(1) - hit / total, 0, 1)
    return np.where(total > 0, vis, _F(1)).astype(_F)


def checked_pixel(position: np.ndarray, pixel: tuple[int, int]) -> tuple[int, int]:
    """(column, row) of a pixel of the (H, W, ...) buffer, top row first; IndexError
    naming the image's size when it is outside."""
    h, w = np.shape(position)[:2]
    col, row = int(pixel[0]), int(pixel[1])
    if not (0 <= col < w and 0 <= row < h):
        raise IndexError(f"pixel ({col}, {row}) is outside the {w}x{h} image")
    return col, row
