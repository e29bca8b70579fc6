"""Sample rays: unit vectors on the upper (z >= 0) unit hemisphere, in the local frame
whose +z is the surface normal.

MAX_RAYS is defined here once; the SSAO shader gets it as a define.
"""

from __future__ import annotations

import numpy as np

MAX_RAYS = 128
DEFAULT_RAY_COUNT = MAX_RAYS // 2
DISTRIBUTIONS = ("uniform", "hammersley", "fibonacci")
_GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def _radical_inverse_base2(i: np.ndarray) -> np.ndarray:
    bits = i.astype(np.uint32)
    bits = ((bits << 16) | (bits >> 16)) & 0xFFFFFFFF
    bits = ((bits & 0x55555555) << 1) | ((bits & 0xAAAAAAAA) >> 1)
    bits = ((bits & 0x33333333) << 2) | ((bits & 0xCCCCCCCC) >> 2)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits & 0xF0F0F0F0) >> 4)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits & 0xFF00FF00) >> 8)
    return bits.astype(np.float64) / 2.0**32


def _from_z_phi(z: np.ndarray, phi: np.ndarray) -> np.ndarray:
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def sample_rays(n: int, distribution: str = "uniform", seed: int = 0) -> np.ndarray:
    """Exactly ``n`` (1 to MAX_RAYS) unit vectors with z >= 0 as float32, shape (n, 3):
    the rays the SSAO pass can take. ``hemisphere_rays`` explains the distributions."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"ray count must be an integer, got {n!r}")
    if not 1 <= n <= MAX_RAYS:
        raise ValueError(f"ray count must be between 1 and {MAX_RAYS}, got {n}")
    return hemisphere_rays(n, distribution, seed)


def hemisphere_rays(n: int, distribution: str = "uniform", seed: int = 0) -> np.ndarray:
    """Exactly ``n`` unit vectors with z >= 0 as float32, shape (n, 3), with no upper
    bound on ``n`` (the references use thousands; the shader takes at most MAX_RAYS).

    - ``uniform``: uniform sphere point picking (MathWorld, SpherePointPicking eqs. 6-8:
      u uniform on [-1, 1], theta uniform on [0, 2 pi)), then z -> |z|. Seeded.
    - ``hammersley``: z = (i + 1/2)/n, phi = 2 pi * radical_inverse_2(i).
    - ``fibonacci``: z = 1 - (i + 1/2)/n, phi = i * golden angle.

    Each maps its 2D points with z uniform on [0, 1], which is area-uniform on the
    hemisphere, so every set estimates the same (uniform-hemisphere) integral.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"ray count must be an integer, got {n!r}")
    if n < 1:
        raise ValueError(f"ray count must be at least 1, got {n}")
    i = np.arange(n, dtype=np.float64)
    if distribution == "uniform":
        rng = np.random.default_rng(seed)
        u = rng.uniform(-1.0, 1.0, n)
        theta = rng.uniform(0.0, 2.0 * np.pi, n)
        rays = _from_z_phi(np.abs(u), theta)
    elif distribution == "hammersley":
        rays = _from_z_phi((i + 0.5) / n, 2.0 * np.pi * _radical_inverse_base2(i))
    elif distribution == "fibonacci":
        rays = _from_z_phi(1.0 - (i + 0.5) / n, i * _GOLDEN_ANGLE)
    else:
        raise ValueError(
            f"unknown ray distribution {distribution!r} "
            f"(expected one of {', '.join(DISTRIBUTIONS)})"
        )
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    return rays.astype(np.float32)


# Interleaved sampling: each pixel of a 4x4 tile turns the ray set about the normal by its
# own angle; a depth-aware blur over the tile then averages 16 rotated sets. The angles
# follow a 4x4 Bayer matrix, so that neighbouring pixels get far-apart angles.
INTERLEAVE_TILE = 4
BAYER_4X4 = np.array([[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]])


def interleave_rotations() -> np.ndarray:
    """(16, 2) float32 (cos, sin) per position in the tile, index (y % 4) * 4 + (x % 4)
    with (x, y) the pixel's window coordinates."""
    angle = 2.0 * np.pi * BAYER_4X4.ravel() / BAYER_4X4.size
    return np.stack([np.cos(angle), np.sin(angle)], axis=1).astype(np.float32)
