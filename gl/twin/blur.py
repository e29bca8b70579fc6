"""The blur pass's CPU twin: shaders/blur.glsl in numpy, its depth-aware and box kinds."""

from __future__ import annotations

import numpy as np

_F = np.float32


def depth_aware_blur(visibility: np.ndarray, position: np.ndarray, normal: np.ndarray,
                     depth_tolerance: float) -> np.ndarray:
    """Interleaved SSAO's blur, as shaders/blur.glsl: the mean over the 4x4 window
    (window offsets -2..1 in x and y, so one pixel of each ray rotation) of the neighbours
    on the same surface (eye z within ``depth_tolerance``, normals' dot >= 0.8).
    Arrays top row first; background pixels keep their value."""
    vis = np.asarray(visibility, dtype=_F)[::-1]  # window rows: y up
    z = np.asarray(position, dtype=_F)[::-1, :, 2]
    n = np.asarray(normal, dtype=_F)[::-1]
    h, w = z.shape
    total = np.zeros((h, w), dtype=_F)
    count = np.zeros((h, w), dtype=_F)
    for dy in range(-2, 2):
        for dx in range(-2, 2):
            ys, xs = slice(max(0, -dy), min(h, h - dy)), slice(max(0, -dx), min(w, w - dx))
            yq, xq = slice(ys.start + dy, ys.stop + dy), slice(xs.start + dx, xs.stop + dx)
            qz, qn = z[yq, xq], n[yq, xq]
            with np.errstate(invalid="ignore"):
                same = ((qz != 0) & (np.abs(qz - z[ys, xs]) <= _F(depth_tolerance))
                        & (np.einsum("...i,...i->...", n[ys, xs], qn) >= _F(0.8)))
            total[ys, xs] += np.where(same, vis[yq, xq], _F(0))
            count[ys, xs] += same
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where((z != 0) & (count > 0), total / count, vis)
    return np.ascontiguousarray(out[::-1], dtype=_F)


def box_blur(visibility: np.ndarray, position: np.ndarray) -> np.ndarray:
    """The kernel SSAO's blur, as shaders/blur.glsl with BOX: the mean of all 16 texels of
    the 4x4 window (offsets -2..1), clamped at the edges. Top row first; background pixels
    keep their value."""
    vis = np.asarray(visibility, dtype=_F)[::-1]
    z = np.asarray(position, dtype=_F)[::-1, :, 2]
    h, w = z.shape
    padded = np.pad(vis, ((2, 1), (2, 1)), mode="edge")
    total = np.zeros((h, w), dtype=_F)
    for dy in range(-2, 2):
        for dx in range(-2, 2):
            total += padded[2 + dy:2 + dy + h, 2 + dx:2 + dx + w]
    out = np.where(z != 0, total * _F(1.0 / 16.0), vis)
    return np.ascontiguousarray(out[::-1], dtype=_F)
