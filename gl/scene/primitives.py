"""Primitive geometry, float64, in object space: per-corner positions and normals (three
corners per triangle) for the plane and the sponge, indexed ``Geometry`` for meshes."""

from __future__ import annotations

import numpy as np
import trimesh

from .model import Geometry
from .normals import smooth_vertices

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


def mesh_geometry(vertices: np.ndarray, faces: np.ndarray, smooth_angle: float,
                  uvs: np.ndarray | None = None, colors: np.ndarray | None = None,
                  split: np.ndarray | None = None) -> Geometry:
    """Indexed geometry with crease-angle normals: smoothed across edges whose dihedral
    angle is below ``smooth_angle`` degrees and split along sharper ones (``normals``), so
    a CAD part keeps its creases while a scanned mesh looks smooth; 0 gives flat facets.
    ``uvs`` and ``colors`` are per input vertex; faces with different ``split`` values
    (per face) share no vertex (a colour per face)."""
    extra = [np.asarray(a, dtype=np.float64) for a in (uvs, colors) if a is not None]
    smooth = smooth_vertices(vertices, faces, np.radians(smooth_angle),
                             attributes=np.concatenate(extra, axis=1) if extra else None,
                             split=split)
    source = smooth.source
    geometry = Geometry(
        positions=np.asarray(vertices, dtype=np.float64)[source],
        normals=smooth.normals,
        indices=smooth.faces.astype(np.uint32).ravel(),
        uvs=None if uvs is None else np.asarray(uvs, dtype=np.float32)[source],
        colors=None if colors is None else np.asarray(colors, dtype=np.float32)[source],
    )
    geometry.closed = smooth.closed  # known from its topology: not worked out again
    geometry.centre  # noqa: B018 (worked out now, where the mesh is made: a worker thread)
    return geometry


def trimesh_geometry(mesh: trimesh.Trimesh, smooth_angle: float) -> Geometry:
    """A trimesh mesh's triangles as indexed geometry (its visual is not read)."""
    return mesh_geometry(mesh.vertices, mesh.faces, smooth_angle)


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
