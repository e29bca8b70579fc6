"""The CPU twin of the framework g-buffer's precision (shaders/framework_gbuffer.glsl): the
CS5625 framework's RGBA16F targets, values rounded to half floats toward zero, and its
two-component normal encoding."""

from __future__ import annotations

import numpy as np

_HALF_MAX = 65504.0
_HALF_SMALLEST_NORMAL = 2.0 ** -14
_SUBNORMAL_STEP = 2.0 ** -24


def half_toward_zero(values) -> np.ndarray:
    """float32 values as half floats rounded toward zero, float32 (shaders/
    framework_gbuffer.glsl: the largest finite half beyond its range, subnormals on their
    grid of 2^-24, normal numbers with 10 of their 23 mantissa bits)."""
    x = np.asarray(values, dtype=np.float32)
    a = np.abs(x)
    kept = (x.view(np.uint32) & np.uint32(0xFFFFE000)).view(np.float32)
    small = np.sign(x) * (np.floor(a * np.float32(1 / _SUBNORMAL_STEP)) *
                          np.float32(_SUBNORMAL_STEP))
    out = np.where(a < _HALF_SMALLEST_NORMAL, small, kept)
    return np.where(a >= _HALF_MAX, np.sign(x) * np.float32(_HALF_MAX), out).astype(np.float32)


def half_nearest(values) -> np.ndarray:
    """float32 values as half floats rounded to nearest (numpy's), float32: the other way a
    GPU may write an RGBA16F target (tests/assignment_check.py sets it against the
    examples)."""
    return np.asarray(values, dtype=np.float32).astype(np.float16).astype(np.float32)


ROUNDINGS = {"toward_zero": half_toward_zero, "nearest": half_nearest}


def framework_position(positions, rounding: str = "toward_zero") -> np.ndarray:
    """Eye-space positions as the framework's RGBA16F target keeps them."""
    return ROUNDINGS[rounding](positions)


def framework_normal(normals, rounding: str = "toward_zero") -> np.ndarray:
    """(..., 3) unit normals through the framework's encoding, its two values stored as half
    floats (toward zero, as shaders/framework_gbuffer.glsl; or ``rounding`` "nearest"), and
    decoded (along +-z exactly: the limit, n itself)."""
    n = np.asarray(normals, dtype=np.float32)
    length = np.linalg.norm(n[..., :2], axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(length > 0, n[..., :2] / length, np.float32([1.0, 0.0]))
        e = ROUNDINGS[rounding](direction * np.sqrt(np.maximum(0.5 * n[..., 2:3] + 0.5,
                                                               0.0)))
        z = 2.0 * (e * e).sum(axis=-1, keepdims=True) - 1.0
        le = np.linalg.norm(e, axis=-1, keepdims=True)
        xy = np.where(le > 0, e / le, 0.0) * np.sqrt(np.maximum(1.0 - z * z, 0.0))
    out = np.concatenate([xy, z], axis=-1).astype(np.float32)
    zero = ~(np.abs(n).sum(axis=-1, keepdims=True) > 0)
    return np.where(zero, n, out)
