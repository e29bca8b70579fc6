"""Orthonormal basis from a unit normal alone.

Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (JCGT 6(1)). Unlike Frisvad's 2012
version it keeps float32 precision near n.z = -1. The sign uses n.z >= 0, not sign(n.z): GLSL's
sign(0.0) is 0, which would divide by zero. shaders/hemisphere/hemisphere.glsl computes exactly
the same expressions in the same order.
"""

from __future__ import annotations

import numpy as np


def duff_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent for unit normals of shape (..., 3), in float32.

    (T, B, N) is right-handed and orthonormal: T x B = N.
    """
    n = np.asarray(normal, dtype=np.float32)
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    one = np.float32(1.0)
    s = np.where(nz >= 0, one, -one).astype(np.float32)
    a = -one / (s + nz)
    b = nx * ny * a
    tangent = np.stack([one + s * nx * nx * a, s * b, -s * nx], axis=-1)
    bitangent = np.stack([b, s + ny * ny * a, -ny], axis=-1)
    return tangent.astype(np.float32), bitangent.astype(np.float32)
