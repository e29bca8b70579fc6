"""How the AO shaders read the eye-z buffer, in numpy: the buffer in window rows, and its
bilinear read written out as the shaders write it (texelFetch and float32 weights)."""

from __future__ import annotations

import numpy as np

_F = np.float32


def window_z(position: np.ndarray) -> np.ndarray:
    """(H, W) float32 eye z in window rows (row 0 at the bottom), from a top-row-first
    position buffer."""
    return np.ascontiguousarray(position[::-1, :, 2], dtype=_F)


def pad_edges(z_window: np.ndarray) -> np.ndarray:
    """The image padded by its edge texels (clamp-to-edge, as the shader clamps)."""
    return np.pad(z_window, 1, mode="edge")


def stored_z_linear(padded: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Bilinear z at on-screen window positions; ``padded`` from pad_edges, so the four
    neighbours of any on-screen position are in range without clamping each index."""
    w = padded.shape[1] - 2
    padded = padded.ravel()
    ux, uy = px - _F(0.5), py - _F(0.5)
    bx, by = np.floor(ux), np.floor(uy)
    fx, fy = ux - bx, uy - by
    stride = w + 2
    i00 = (by.astype(np.int32) + 1) * stride + (bx.astype(np.int32) + 1)
    one = _F(1.0)
    gx = one - fx
    bottom = padded[i00] * gx + padded[i00 + 1] * fx
    i00 += stride
    top = padded[i00] * gx + padded[i00 + 1] * fx
    return bottom * (one - fy) + top * fy
