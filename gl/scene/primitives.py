"""Primitive geometry as per-corner positions and normals (three corners per triangle),
float64, in object space."""

from __future__ import annotations

import numpy as np
import trimesh

# One quad per cube face, counter-clockwise seen from outside, in unit-cube corners.
_FACE_QUADS = {
    (0, +1): [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)],
    (0, -1): [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)],
    (1, +1): [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)],
    (1, -1): [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)],
    (2, +1): [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
    (2, -1): [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)],
}
_QUAD_TRIANGLES = [0, 1, 2, 0, 2, 3]


def plane(size: float) -> tuple[np.ndarray, np.ndarray]:
    """A single-sided square in y = 0 with normal +y, ``size`` across, centred."""
    h = size / 2.0
    quad = np.array([(-h, 0, -h), (-h, 0, h), (h, 0, h), (h, 0, -h)], dtype=np.float64)
    positions = quad[_QUAD_TRIANGLES]
    return positions, np.tile([0.0, 1.0, 0.0], (6, 1))


def triangle_corners(mesh: trimesh.Trimesh, smooth_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-corner positions and normals of a mesh.

    Normals are smoothed across edges whose dihedral angle is below ``smooth_angle``
    degrees (trimesh splits the vertices along sharper ones), so a CAD part keeps its
    creases while a scanned mesh looks smooth; 0 gives flat facets.
    """
    if smooth_angle > 0:
        mesh = trimesh.graph.smooth_shade(mesh, angle=np.radians(smooth_angle))
        normals = mesh.vertex_normals[mesh.faces]
    else:
        normals = np.repeat(mesh.face_normals[:, None, :], 3, axis=1)
    return mesh.vertices[mesh.faces].reshape(-1, 3), normals.reshape(-1, 3)


def menger_solid(level: int) -> np.ndarray:
    """Occupancy of the level-``level`` Menger sponge on a 3^level grid (bool, [x, y, z]).

    A cell is removed when, at any digit of its base-3 coordinates, two or more of the
    three digits are 1 (the centre cross of that sub-cube).
    """
    n = 3**level
    idx = np.arange(n)
    i, j, k = np.meshgrid(idx, idx, idx, indexing="ij")
    solid = np.ones((n, n, n), dtype=bool)
    for _ in range(level):
        ones = (i % 3 == 1).astype(int) + (j % 3 == 1) + (k % 3 == 1)
        solid &= ones < 2
        i, j, k = i // 3, j // 3, k // 3
    return solid


def menger_sponge(level: int, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The sponge's boundary faces only (no faces between two solid cells), flat normals,
    ``size`` across, centred at the origin."""
    solid = menger_solid(level)
    n = solid.shape[0]
    cell = size / n
    padded = np.pad(solid, 1)
    positions, normals = [], []
    for (axis, sign), quad in _FACE_QUADS.items():
        neighbour = np.roll(padded, -sign, axis=axis)[1:-1, 1:-1, 1:-1]
        cells = np.argwhere(solid & ~neighbour).astype(np.float64)
        corners = np.asarray(quad, dtype=np.float64)[_QUAD_TRIANGLES]
        face = (cells[:, None, :] + corners[None, :, :]).reshape(-1, 3)
        positions.append(face * cell - size / 2.0)
        normal = np.zeros(3)
        normal[axis] = sign
        normals.append(np.tile(normal, (len(face), 1)))
    return np.concatenate(positions), np.concatenate(normals)
