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


def vertex_tangents(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                    faces: np.ndarray) -> np.ndarray:
    """(V, 4) float32 per-vertex tangents for tangent-space normal maps: xyz the direction
    of increasing u, orthogonal to the vertex normal, w = +-1 the handedness (the bitangent,
    toward increasing v, is w * cross(n, t)). Each face's tangent and bitangent from its
    texture-coordinate derivatives (Lengyel's method), summed per vertex weighted by the
    face's area in uv space, then made orthogonal to the normal (as MikkTSpace, without its
    splitting of vertices); a vertex with none gets any direction orthogonal to n."""
    p = np.asarray(positions, dtype=np.float64)
    uv = np.asarray(uvs, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
    d1, d2 = uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    sign = np.where(det < 0, -1.0, 1.0)[:, None]  # area weights: the uv determinant's size
    face_t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * sign
    face_b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * sign
    t, b = np.zeros_like(p), np.zeros_like(p)
    for corner in range(3):
        np.add.at(t, f[:, corner], face_t)
        np.add.at(b, f[:, corner], face_b)
    n = np.asarray(normals, dtype=np.float64)
    t -= n * np.einsum("ij,ij->i", n, t)[:, None]
    length = np.linalg.norm(t, axis=1)
    missing = ~(length > 1e-20)
    if missing.any():  # any direction orthogonal to n
        other = np.where(np.abs(n[missing, 0:1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        t[missing] = np.cross(n[missing], other)
        length[missing] = np.linalg.norm(t[missing], axis=1)
    t /= np.maximum(length, 1e-300)[:, None]
    w = np.where(np.einsum("ij,ij->i", np.cross(n, t), b) < 0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1).astype(np.float32)


def mesh_geometry(vertices: np.ndarray, faces: np.ndarray, smooth_angle: float,
                  uvs: np.ndarray | None = None, colors: np.ndarray | None = None,
                  split: np.ndarray | None = None, tangents: bool = False,
                  normals: np.ndarray | None = None) -> Geometry:
    """Indexed geometry with crease-angle normals: smoothed across edges whose dihedral
    angle is below ``smooth_angle`` degrees and split along sharper ones (``normals``), so
    a CAD part keeps its creases while a scanned mesh looks smooth; 0 gives flat facets.
    ``uvs`` and ``colors`` are per input vertex; faces with different ``split`` values
    (per face) share no vertex (a colour per face). ``tangents``: give it per-vertex
    tangents from its ``uvs`` (a normal-mapped surface). Given ``normals`` (per input
    vertex, unit: the file's own), the vertices keep them and nothing is smoothed."""
    if normals is not None:
        geometry = Geometry(
            positions=np.asarray(vertices, dtype=np.float64),
            normals=np.asarray(normals, dtype=np.float64),
            indices=np.asarray(faces, dtype=np.uint32).ravel(),
            uvs=None if uvs is None else np.asarray(uvs, dtype=np.float32),
            colors=None if colors is None else np.asarray(colors, dtype=np.float32),
        )
        if tangents and geometry.uvs is not None:
            geometry.tangents = vertex_tangents(geometry.positions, geometry.normals,
                                                geometry.uvs, geometry.indices)
        geometry.centre  # noqa: B018 (worked out now, where the mesh is made: a worker thread)
        return geometry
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
    if tangents and geometry.uvs is not None:
        geometry.tangents = vertex_tangents(geometry.positions, geometry.normals,
                                            geometry.uvs, geometry.indices)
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
