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


def row_ids(rows: np.ndarray) -> np.ndarray:
    """(V,) the index of the first row equal to each row of ``rows`` (V, k) (a vertex's
    first twin at its exact position, or with its exact attributes)."""
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    keys = rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    return first[inverse.ravel()]


def face_geometry(vertices: np.ndarray, faces: np.ndarray):
    """Unit face normals (F, 3) (zero for a degenerate face), areas (F,), and the corner
    angles (F, 3) in radians."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    ab, bc, ca = b - a, c - b, a - c
    cross = np.cross(ab, -ca)
    length = np.sqrt(np.einsum("fi,fi->f", cross, cross))
    normals = np.divide(cross, length[:, None], out=np.zeros_like(cross),
                        where=length[:, None] > 0)
    lengths = [np.sqrt(np.einsum("fi,fi->f", e, e)) for e in (ab, bc, ca)]

    def angle(out, into, out_length, into_length):  # between an edge out and one in
        cosine = -np.einsum("fi,fi->f", out, into)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine /= out_length * into_length
        return np.arccos(np.clip(np.nan_to_num(cosine, nan=1.0), -1.0, 1.0))

    angles = np.stack([angle(ab, ca, lengths[0], lengths[2]),
                       angle(bc, ab, lengths[1], lengths[0]),
                       angle(ca, bc, lengths[2], lengths[1])], axis=1)
    return normals, length / 2.0, angles


class Adjacency(NamedTuple):
    """Faces sharing an edge that exactly two faces use."""

    pairs: np.ndarray  # (P, 2) the two faces
    shared: np.ndarray  # (P, 2) the shared edge's vertices, as the first face runs it
    unshared: np.ndarray  # (P, 2) each face's vertex off that edge
    closed: bool  # every edge in exactly two faces, which run it in opposite directions


def face_adjacency(faces: np.ndarray, vertex_count: int) -> Adjacency:
    """The faces' adjacency (``faces`` (F, 3) into ``vertex_count`` vertices)."""
    starts_at = faces.astype(np.int64)
    ends_at = np.roll(starts_at, -1, axis=1)
    keys = (np.minimum(starts_at, ends_at) * vertex_count
            + np.maximum(starts_at, ends_at)).ravel()  # edge k of face f at 3 f + k
    order = np.argsort(keys)
    ordered = keys[order]
    starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    lengths = np.diff(np.r_[starts, len(ordered)])
    first = order[starts[lengths == 2]]
    second = order[starts[lengths == 2] + 1]
    face_a, edge_a = np.divmod(first, 3)
    face_b, edge_b = np.divmod(second, 3)
    shared = np.stack([starts_at[face_a, edge_a], ends_at[face_a, edge_a]], axis=1)
    opposite = starts_at[face_b, edge_b] == shared[:, 1]
    return Adjacency(
        pairs=np.stack([face_a, face_b], axis=1),
        shared=shared,
        unshared=np.stack([faces[face_a, (edge_a + 2) % 3], faces[face_b, (edge_b + 2) % 3]],
                          axis=1),
        closed=bool(len(faces) and (lengths == 2).all() and opposite.all()),
    )


def encloses_volume(vertices: np.ndarray, faces: np.ndarray, adjacency: Adjacency) -> bool:
    """A closed, consistently wound surface facing outward (trimesh's ``is_volume``): from
    outside it, its back faces are always hidden behind its front faces."""
    if not adjacency.closed:
        return False
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    return float(np.einsum("fi,fi->", a, np.cross(b, c))) > 0.0


def _facets(vertices, pairs, shared, unshared, angles, areas, facet_minarea):
    """Face labels (F,) of the coplanar regions larger than ``1/facet_minarea`` of the
    area, -1 elsewhere (trimesh's ``facets`` test for coplanar neighbours)."""
    count = len(areas)
    parallel = np.ones(len(pairs), dtype=bool)
    bent = angles > PARALLEL_ANGLE
    along = vertices[shared[:, 1]] - vertices[shared[:, 0]]
    along /= np.maximum(np.linalg.norm(along, axis=1, keepdims=True), 1e-300)
    across = vertices[unshared[:, 1]] - vertices[unshared[:, 0]]
    distance = np.linalg.norm(across, axis=1)
    span = np.linalg.norm(across - np.sum(across * along, axis=1)[:, None] * along, axis=1)
    radius = np.full(len(pairs), np.inf)
    radius[bent] = distance[bent] / np.abs(2.0 * np.sin(angles[bent]))
    measurable = span > 1e-12
    parallel[measurable] = (radius[measurable] / span[measurable]) ** 2 > FACET_THRESHOLD
    labels = _components(count, pairs[parallel])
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
    face_normals, areas, corner_angles = face_geometry(vertices, faces)
    adjacency = face_adjacency(topology, len(vertices))
    pairs, shared, unshared = adjacency.pairs, adjacency.shared, adjacency.unshared
    dots = np.sum(face_normals[pairs[:, 0]] * face_normals[pairs[:, 1]], axis=1)
    angles = np.arccos(np.clip(dots, -1.0, 1.0))
    smooth = angles < angle
    labels = None
    if facet_minarea is not None and len(pairs):
        facet = _facets(vertices, pairs, shared, unshared, angles, areas, facet_minarea)
        in_facet = facet >= 0
        if in_facet.any():
            smooth &= ~(in_facet[pairs[:, 0]] | in_facet[pairs[:, 1]])
            labels = _components(count, pairs[smooth])
            # a facet is one component of its own, after every smooth one
            _, facet_index = np.unique(facet[in_facet], return_inverse=True)
            labels[in_facet] = labels.max() + 1 + facet_index
    if labels is None:
        labels = _components(count, pairs[smooth])
    labels = labels.astype(np.int64)
    # one output vertex per (component, split value, vertex), one normal per (component,
    # position): the same groups when no two vertices share a position and nothing splits
    n = len(vertices)
    vertex_labels = labels
    if split is not None:
        _, split_index = np.unique(np.asarray(split), return_inverse=True)
        vertex_labels = labels * (int(split_index.max()) + 1) + split_index.ravel()
    vertex_keys = (vertex_labels[:, None] * n + identity).ravel()
    _, first, vertex_of = np.unique(vertex_keys, return_index=True, return_inverse=True)
    vertex_of = vertex_of.ravel()
    if split is None and identity is topology:
        group_of, group_count = vertex_of, len(first)
    else:
        groups, group_of = np.unique((labels[:, None] * n + topology).ravel(),
                                     return_inverse=True)
        group_of, group_count = group_of.ravel(), len(groups)
    ok = np.einsum("fi,fi->f", face_normals, face_normals) > 0.25
    weights = (corner_angles * ok[:, None]).ravel()
    corner_normals = np.repeat(face_normals, 3, axis=0)
    summed = np.stack([np.bincount(group_of, weights=weights * corner_normals[:, i],
                                   minlength=group_count) for i in range(3)], axis=1)
    length = np.sqrt(np.einsum("gi,gi->g", summed, summed))[:, None]
    group_normals = np.divide(summed, length, out=np.zeros_like(summed), where=length > 0)
    # output vertices in order of first use, so the same mesh gives the same order
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    new_faces = rank[vertex_of].reshape(-1, 3)
    return SmoothMesh(source=identity.ravel()[first[order]],
                      normals=group_normals[group_of[first[order]]], faces=new_faces,
                      closed=encloses_volume(vertices, topology, adjacency))
