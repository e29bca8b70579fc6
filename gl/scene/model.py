"""What a scene is: a camera, lights and objects whose triangles are in world space.

World-space geometry is kept in float64. The GPU gets each object's vertices once, in
float32 relative to the object's own centre (``Scene.vertex_data``), and per frame one
object-to-eye matrix per object, composed in float64 (``Scene.object_to_eye``): a mesh 1e4
units from the origin then renders like the same mesh at the origin, because the large
offset cancels in float64 before anything is rounded to float32, and a camera move uploads
a few matrices instead of every vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import trimesh

from ..camera import Camera

EFFECTS = ("ssao", "silhouette")
SHADING_MODELS = ("lambert", "blinn-phong")
MAX_LIGHTS = 4
MAX_MATERIALS = 32

VERTEX_DTYPE = np.dtype([("position", "<f4", 3), ("normal", "<f4", 3)])
VERTEX_FORMAT = "3f 3f"
VERTEX_ATTRIBUTES = ("in_position", "in_normal")


@dataclass(frozen=True)
class Material:
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    id: int = 1
    shading: str = "blinn-phong"
    specular: float = 0.2
    shininess: float = 32.0


@dataclass(frozen=True)
class Light:
    """A directional light (``direction`` points from the light into the scene) or a
    point light at ``position``; both in world space."""

    kind: str = "directional"
    direction: tuple[float, float, float] = (-0.4, -1.0, -0.3)
    position: tuple[float, float, float] = (0.0, 5.0, 0.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0


@dataclass
class SceneObject:
    name: str
    kind: str
    positions: np.ndarray  # (V, 3) float64, world space, three corners per triangle
    normals: np.ndarray  # (V, 3) float64, world space
    material: Material

    @property
    def triangle_count(self) -> int:
        return len(self.positions) // 3

    @cached_property
    def closed(self) -> bool:
        """A watertight, consistently wound, outward-facing surface: from outside it, its
        back faces are always hidden behind its front faces, so they need no drawing."""
        mesh = trimesh.Trimesh(self.positions, np.arange(len(self.positions)).reshape(-1, 3))
        return bool(mesh.is_volume)

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) world-space box: min and max corner."""
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    @cached_property
    def origin(self) -> np.ndarray:
        """(3,) float64: the centre of the object's box, what its float32 vertices are
        relative to (so they keep their precision wherever the object is)."""
        return self.bounds.mean(axis=0)

    @cached_property
    def indexed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unique (position, normal) corners, float64, and each triangle corner's index
        into them (uint32): shared corners are transformed and shaded once."""
        rows = np.ascontiguousarray(np.concatenate([self.positions, self.normals], axis=1))
        keys = rows.view(np.dtype((np.void, rows.itemsize * 6))).ravel()
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        # in order of first use (not of np.unique's byte order), so that the same mesh
        # anywhere in the world gives its vertices in the same order
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        unique = rows[first[order]]
        return unique[:, :3], unique[:, 3:], rank[inverse.ravel()].astype(np.uint32)


@dataclass
class Scene:
    camera: Camera
    objects: list[SceneObject]
    lights: list[Light] = field(default_factory=lambda: [Light()])
    background: tuple[float, float, float] = (0.9, 0.93, 1.0)
    ambient: float = 0.35
    effects: tuple[str, ...] = ("ssao",)
    name: str = "scene"
    path: Path | None = None

    @property
    def triangle_count(self) -> int:
        return sum(obj.triangle_count for obj in self.objects)

    def world_triangles(self) -> np.ndarray:
        """All triangles, (T, 3, 3) float64, world space (for ray casting)."""
        return np.concatenate([o.positions for o in self.objects]).reshape(-1, 3, 3)

    def materials(self) -> dict[int, Material]:
        return {obj.material.id: obj.material for obj in self.objects}

    def vertex_data(self) -> np.ndarray:
        """Interleaved vertices (VERTEX_DTYPE) for the g-buffer pass: the unique corners of
        every object in order (``triangle_indices`` says which make a triangle), positions
        relative to the object's ``origin`` and world-space normals, rounded to float32
        once. They do not depend on the camera: uploaded once per scene."""
        count = sum(len(o.indexed[0]) for o in self.objects)
        data = np.empty(count, dtype=VERTEX_DTYPE)
        start = 0
        for obj in self.objects:
            positions, normals, _ = obj.indexed
            stop = start + len(positions)
            data["position"][start:stop] = positions - obj.origin
            data["normal"][start:stop] = normals
            start = stop
        return data

    def object_to_eye(self, view: np.ndarray) -> list[np.ndarray]:
        """Per object, the (4, 4) float64 matrix from its ``vertex_data`` positions to eye
        space: the view composed with the move to the object's origin, in float64 (the
        large terms of a far-away scene cancel here, before the GPU's float32)."""
        out = []
        for obj in self.objects:
            m = view.copy()
            m[:3, 3] = view[:3, :3] @ obj.origin + view[:3, 3]
            out.append(m)
        return out

    def cullable(self, camera: Camera, aspect: float) -> list[bool]:
        """Per object: may its back faces be culled for this camera? Only a closed object
        whose box the camera is outside of, by more than the reach of the near plane
        (which would otherwise cut its front faces open and show the back ones)."""
        t = np.tan(np.radians(camera.fov) / 2.0)
        reach = camera.near * np.sqrt(1.0 + t * t * (1.0 + aspect * aspect)) * 1.01
        eye = np.asarray(camera.eye, dtype=np.float64)
        out = []
        for obj in self.objects:
            lo, hi = obj.bounds
            inside = bool(np.all(eye > lo - reach) and np.all(eye < hi + reach))
            out.append(obj.closed and not inside)
        return out

    def index_ranges(self) -> list[tuple[int, int]]:
        """Per object, (first index, index count) in ``triangle_indices``."""
        out, first = [], 0
        for obj in self.objects:
            out.append((first, len(obj.positions)))
            first += len(obj.positions)
        return out

    def triangle_indices(self) -> np.ndarray:
        """(3 T,) uint32 indices into ``vertex_data``, three per triangle."""
        out, start = [], 0
        for obj in self.objects:
            positions, _, indices = obj.indexed
            out.append(indices + np.uint32(start))
            start += len(positions)
        return np.concatenate(out)
