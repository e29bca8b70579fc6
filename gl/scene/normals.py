"""Crease-angle vertex normals, in numpy: a mesh's corners smoothed across the edges whose
faces meet at less than an angle, split along the sharper ones.

The result is trimesh's ``smooth_shade`` (which the project used before) without its cost:
``smooth_shade`` makes one sub-mesh per smooth component and copies the mesh's visual
(a texture included) into each, 670,793 sub-meshes for a noisy 1.31 M-triangle scan. Here
the components are labels from one connected-components pass, and a smooth vertex is a
(component, vertex) pair: the same normals (angle-weighted face normals summed over the
component's faces around the vertex, as trimesh's vertex normals), with the mesh's own
vertex order and face order kept.

Conventions, as ``smooth_shade``'s: two faces are smoothed together when they share an
edge that exactly two faces use and their normals are less than ``angle`` apart; a
coplanar region larger than ``1/facet_minarea`` of the mesh's area is its own component
(a large flat face of a CAD part stays exactly flat). Vertices at the same position are
one vertex for the topology even when the file splits them (a texture seam), so that a
seam is smooth where the surface is; each keeps its own attributes.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

# trimesh's test for two adjacent faces being coplanar (``graph.facets``):
# (radius / span) ** 2 above this
FACET_THRESHOLD = 5000.0
PARALLEL_ANGLE = np.radians(0.01)  # below it, faces are parallel (trimesh's radius is inf)


def _components(count: int, pairs: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``count`` nodes joined by ``pairs`` (P, 2)."""
    if len(pairs) == 0:
        return np.arange(count)
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])),
                       shape=(count, count))
    return connected_components(graph, directed=False)[1]


def group(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equal ``keys`` (N,) as groups: each group's first index (in order of the groups'
    smallest keys) and each key's group. ``np.unique``'s ``return_index`` and
    ``return_inverse``, without its stable sort (a quicker one, then the least index of
    each run)."""
    order = np.argsort(keys)
    ordered = keys[order]
    new_run = np.empty(len(keys), dtype=bool)
    new_run[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=new_run[1:])
    del ordered
    starts = np.flatnonzero(new_run)
    run_of = np.cumsum(new_run, dtype=np.int64) - 1
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = run_of
    first = np.minimum.reduceat(order, starts) if len(starts) else starts
    return first, inverse


def row_ids(rows: np.ndarray) -> np.ndarray:
    """(V,) the index of the first row equal to each row of ``rows`` (V, k) (a vertex's
    first twin at its exact position, or with its exact attributes). Rows are grouped by a
    hash of their bits and then compared whole: a hash collision falls back to an exact
    grouping."""
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    rows = rows + 0.0  # -0.0 and 0.0 are one position
    bits = rows.view(np.uint64)
    key = np.zeros(len(rows), dtype=np.uint64)
    for column in range(rows.shape[1]):  # FNV-style mixing of each column's bits
        key ^= bits[:, column]
        key *= np.uint64(0x100000001B3)
        key ^= key >> np.uint64(29)
    first, inverse = group(key.view(np.int64))
    ids = first[inverse]
    if not np.array_equal(rows[ids], rows):  # two different rows with one hash
        keys = rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel()
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        ids = first[inverse.ravel()]
    return ids


CHUNK = 1 << 18  # faces or face pairs worked on at a time: the temporaries stay small


def _chunks(count: int):
    return (slice(i, min(i + CHUNK, count)) for i in range(0, count, CHUNK))


def face_geometry(vertices: np.ndarray, faces: np.ndarray):
    """Unit face normals (F, 3) (zero for a degenerate face), areas (F,), and the corner
    angles (F, 3) in radians."""
    normals = np.empty((len(faces), 3))
    areas = np.empty(len(faces))
    angles = np.empty((len(faces), 3))

    def angle(u, v):  # between two edge vectors leaving a corner
        cosine = np.einsum("fi,fi->f", u, v)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine /= np.sqrt(np.einsum("fi,fi->f", u, u) * np.einsum("fi,fi->f", v, v))
        np.nan_to_num(cosine, copy=False, nan=1.0)
        return np.arccos(np.clip(cosine, -1.0, 1.0, out=cosine), out=cosine)

    for part in _chunks(len(faces)):
        f = faces[part]
        a = vertices[f[:, 0]]
        ab = vertices[f[:, 1]] - a
        ac = vertices[f[:, 2]] - a
        cross = np.cross(ab, ac)
        length = np.sqrt(np.einsum("fi,fi->f", cross, cross))
        with np.errstate(invalid="ignore", divide="ignore"):
            normals[part] = np.where(length[:, None] > 0, cross / length[:, None], 0.0)
        areas[part] = length / 2.0
        bc = ac - ab
        angles[part, 0] = angle(ab, ac)
        angles[part, 1] = angle(-ab, bc)
        angles[part, 2] = angle(-ac, -bc)
    return normals, areas, angles


class Adjacency(NamedTuple):
    """Faces sharing an edge that exactly two faces use: ``pairs`` (P, 2) the two faces,
    ``edges`` (P, 2) which edge of each (edge k runs from corner k to corner k + 1)."""

    pairs: np.ndarray
    edges: np.ndarray
    closed: bool  # every edge in exactly two faces, which run it in opposite directions

    def shared(self, faces: np.ndarray, part=slice(None)) -> np.ndarray:
        """(P, 2) the shared edge's vertices, as the first face runs it."""
        face, edge = self.pairs[part, 0], self.edges[part, 0].astype(np.int64)
        return np.stack([faces[face, edge], faces[face, (edge + 1) % 3]], axis=1)

    def unshared(self, faces: np.ndarray, part=slice(None)) -> np.ndarray:
        """(P, 2) each face's vertex off the shared edge."""
        edges = self.edges[part].astype(np.int64)
        return np.stack([faces[self.pairs[part, 0], (edges[:, 0] + 2) % 3],
                         faces[self.pairs[part, 1], (edges[:, 1] + 2) % 3]], axis=1)


def face_adjacency(faces: np.ndarray, vertex_count: int) -> Adjacency:
    """The faces' adjacency (``faces`` (F, 3) into ``vertex_count`` vertices)."""
    index = np.int32 if len(faces) * 3 < 2**31 else np.int64
    starts_at = faces.astype(np.int64)
    ends_at = np.roll(starts_at, -1, axis=1)
    keys = np.minimum(starts_at, ends_at)
    keys *= vertex_count
    keys += np.maximum(starts_at, ends_at)
    keys = keys.ravel()  # edge k of face f at 3 f + k
    order = np.argsort(keys).astype(index)
    ordered = keys[order]
    del keys
    boundary = np.empty(len(ordered), dtype=bool)
    boundary[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=boundary[1:])
    del ordered
    starts = np.flatnonzero(boundary).astype(index)
    del boundary
    lengths = np.diff(starts, append=index(len(order)))
    twos = starts[lengths == 2]
    face_a, edge_a = np.divmod(order[twos], 3)
    face_b, edge_b = np.divmod(order[twos + 1], 3)
    # the second face runs the shared edge the other way: its start is the first's end
    opposite = starts_at[face_b, edge_b] == ends_at[face_a, edge_a]
    return Adjacency(
        pairs=np.stack([face_a, face_b], axis=1),
        edges=np.stack([edge_a, edge_b], axis=1).astype(np.int8),
        closed=bool(len(faces) and (lengths == 2).all() and opposite.all()),
    )


def encloses_volume(vertices: np.ndarray, faces: np.ndarray, adjacency: Adjacency) -> bool:
    """A closed, consistently wound surface facing outward (trimesh's ``is_volume``): from
    outside it, its back faces are always hidden behind its front faces."""
    if not adjacency.closed:
        return False
    volume = 0.0
    for part in _chunks(len(faces)):
        f = faces[part]
        volume += float(np.einsum("fi,fi->", vertices[f[:, 0]],
                                  np.cross(vertices[f[:, 1]], vertices[f[:, 2]])))
    return volume > 0.0


def _facets(vertices, faces, adjacency, angles, areas, facet_minarea):
    """Face labels (F,) of the coplanar regions larger than ``1/facet_minarea`` of the
    area, -1 elsewhere (trimesh's ``facets`` test for coplanar neighbours)."""
    count = len(areas)
    parallel = np.ones(len(angles), dtype=bool)
    for part in _chunks(len(angles)):
        shared = adjacency.shared(faces, part)
        unshared = adjacency.unshared(faces, part)
        along = vertices[shared[:, 1]] - vertices[shared[:, 0]]
        along /= np.maximum(np.linalg.norm(along, axis=1, keepdims=True), 1e-300)
        across = vertices[unshared[:, 1]] - vertices[unshared[:, 0]]
        span = np.linalg.norm(across - np.einsum("pi,pi->p", across, along)[:, None] * along,
                              axis=1)
        bent = angles[part] > PARALLEL_ANGLE
        radius = np.full(len(span), np.inf)
        radius[bent] = np.linalg.norm(across[bent], axis=1) / np.abs(
            2.0 * np.sin(angles[part][bent]))
        measurable = span > 1e-12
        chunk = parallel[part]
        chunk[measurable] = (radius[measurable] / span[measurable]) ** 2 > FACET_THRESHOLD
    labels = _components(count, adjacency.pairs[parallel])
    sizes = np.bincount(labels, minlength=count)
    region_area = np.bincount(labels, weights=areas, minlength=count)
    large = (sizes >= 2) & (region_area > areas.sum() / facet_minarea)
    return np.where(large[labels], labels, -1)


class SmoothMesh(NamedTuple):
    source: np.ndarray  # (N,) the input vertex each output vertex copies
    normals: np.ndarray  # (N, 3) float64, unit (zero where every face around is degenerate)
    faces: np.ndarray  # (F, 3) into the output vertices, in the input's face order
    closed: bool  # the input encloses a volume (``encloses_volume``)


def smooth_vertices(vertices: np.ndarray, faces: np.ndarray, angle: float,
                    facet_minarea: float | None = 10.0, attributes: np.ndarray | None = None,
                    split: np.ndarray | None = None) -> SmoothMesh:
    """Split and smooth a mesh's vertices along its creases.

    ``vertices`` (V, 3), ``faces`` (F, 3) integer, ``angle`` in radians. An output vertex
    copies an input vertex's position and ``attributes`` (V, k) (``source``); input
    vertices equal in both are one (a file need not share its vertices: an STL never
    does). Faces whose ``split`` values (F,) differ share no output vertex (their normals
    are still smoothed together).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    count = len(faces)
    position = row_ids(vertices)
    topology = position[faces]
    identity = topology if attributes is None else \
        row_ids(np.concatenate([vertices, attributes], axis=1))[faces]
    # independent steps side by side, two at a time: numpy lets go of the GIL in them
    with ThreadPoolExecutor(max_workers=1) as pool:
        geometry = pool.submit(face_geometry, vertices, faces)
        adjacency = face_adjacency(topology, len(vertices))
        face_normals, areas, corner_angles = geometry.result()
        closed = pool.submit(encloses_volume, vertices, topology, adjacency)
        pairs = adjacency.pairs
        angles = np.empty(len(pairs))
        for part in _chunks(len(pairs)):
            dots = np.einsum("pi,pi->p", face_normals[pairs[part, 0]],
                             face_normals[pairs[part, 1]])
            angles[part] = np.arccos(np.clip(dots, -1.0, 1.0))
        smooth = angles < angle
        plain = pool.submit(_components, count, pairs[smooth])  # if there is no facet
        labels = None
        if facet_minarea is not None and len(pairs):
            facet = _facets(vertices, topology, adjacency, angles, areas, facet_minarea)
            in_facet = facet >= 0
            if in_facet.any():
                smooth &= ~(in_facet[pairs[:, 0]] | in_facet[pairs[:, 1]])
                labels = _components(count, pairs[smooth])
                # a facet is one component of its own, after every smooth one
                _, facet_index = np.unique(facet[in_facet], return_inverse=True)
                labels[in_facet] = labels.max() + 1 + facet_index
        if labels is None:
            labels = plain.result()
        closed = closed.result()
    labels = labels.astype(np.int64)
    # one output vertex per (component, split value, vertex), one normal per (component,
    # position): the same groups when no two vertices share a position and nothing splits
    n = len(vertices)
    vertex_labels = labels
    if split is not None:
        _, split_index = np.unique(np.asarray(split), return_inverse=True)
        vertex_labels = labels * (int(split_index.max()) + 1) + split_index.ravel()
    first, vertex_of = group((vertex_labels[:, None] * n + identity).ravel())
    if split is None and identity is topology:
        group_of, group_count = vertex_of, len(first)
    else:
        groups, group_of = group((labels[:, None] * n + topology).ravel())
        group_count = len(groups)
    ok = np.einsum("fi,fi->f", face_normals, face_normals) > 0.25
    corner_angles *= ok[:, None]  # a degenerate face adds nothing
    group_normals = np.empty((group_count, 3))
    for i in range(3):
        weights = (corner_angles * face_normals[:, [i]]).ravel()
        group_normals[:, i] = np.bincount(group_of, weights=weights, minlength=group_count)
    length = np.sqrt(np.einsum("gi,gi->g", group_normals, group_normals))
    length[length == 0] = 1.0  # a zero sum stays zero
    group_normals /= length[:, None]
    # output vertices in order of first use, so the same mesh gives the same order: a
    # group's rank is the number of groups first used before it
    used_first = np.zeros(len(vertex_of), dtype=bool)
    used_first[first] = True
    rank = (np.cumsum(used_first) - 1)[first]
    order = np.empty_like(rank)
    order[rank] = np.arange(len(rank))
    new_faces = rank[vertex_of].reshape(-1, 3)
    return SmoothMesh(source=identity.ravel()[first[order]],
                      normals=group_normals[group_of[first[order]]], faces=new_faces,
                      closed=closed)
