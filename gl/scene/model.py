"""What a scene is: a camera, lights and objects whose triangles are in world space.

An object is a geometry (indexed triangles, float64, object space) placed by a transform;
several objects may show one geometry (a glTF mesh instanced in several nodes). The GPU
gets each geometry's vertices once, in float32 relative to the geometry's own centre
(``Scene.vertex_data``), and per frame one object-to-eye matrix per object, composed in
float64 (``Scene.object_to_eye``): a mesh 1e4 units from the origin then renders like the
same mesh at the origin, because the large offset cancels in float64 before anything is
rounded to float32, and a camera move uploads a few matrices instead of every vertex.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from ..camera import Camera
from .normals import encloses_volume, face_adjacency, row_ids

EFFECTS = ("ssao", "silhouette")
SHADING_MODELS = ("lambert", "blinn-phong")
MAX_LIGHTS = 4
# Material ids in the g-buffer's integer target (0 is the background); the final pass looks
# each one's shading parameters up in a uniform array of this size.
MAX_MATERIALS = 256
# What a back face (wound clockwise as seen) is: "keep" drawn with the normal the geometry
# stores (the scene's own primitives: the ground plane seen from below keeps its +y normal
# and reads 0, the assignment's rule); "flip" drawn with its normal turned toward the
# viewer (a glTF material with doubleSided, and mesh formats that have no notion of it:
# OBJ, STL, PLY, OFF; what Cycles does with every face); "cull" not drawn (a glTF
# material without doubleSided).
BACK_FACES = ("keep", "flip", "cull")
# glTF's alphaMode: "mask" drops what is below ``alpha_cutoff``; "blend" is drawn as a mask
# at 0.5 (a g-buffer keeps one surface per pixel; docs/pages/scene-files.md, Alpha masks).
ALPHA_MODES = ("opaque", "mask", "blend")
BLEND_CUTOFF = 0.5

# Per vertex: position relative to its geometry's centre, normal in object space, texture
# coordinate (OpenGL's: v up from the image's bottom row) and a linear colour.
# A tangent (xyz, w the handedness) where the surface is normal-mapped, else zero.
VERTEX_DTYPE = np.dtype([("position", "<f4", 3), ("normal", "<f4", 3), ("uv", "<f4", 2),
                         ("color", "<f4", 3), ("tangent", "<f4", 4)])
VERTEX_FORMAT = "3f 3f 2f 3f 4f"
VERTEX_ATTRIBUTES = ("in_position", "in_normal", "in_uv", "in_color", "in_tangent")
WRAPS = ("repeat", "clamp", "mirror")
FILTERS = ("nearest", "linear")


@dataclass(eq=False)
class Texture:
    """An image and the sampler its file names. ``pixels`` (H, W, 4) or (H, W, 3: no
    material reads its alpha, which is then 1) uint8, top row first,
    sRGB-encoded when ``srgb`` (a base colour: decoded to linear when sampled, as glTF
    specifies), linear otherwise (a normal map); a wrap per axis (s, t) and a filter for
    magnification and for minification (mipmapped). One Texture per image and sampler of a
    file: the materials that use them share it (and its memory).

    ``source`` is the decoded image; a texture with a ``decode`` (the file's encoded image,
    kept, a fifth of the size) may ``forget`` it once the GPU has it, and ``pixels``
    decodes it again when asked (a new upload, the truth's alpha lookups)."""

    source: np.ndarray | None
    wrap: tuple[str, str] = ("repeat", "repeat")
    mag_filter: str = "linear"
    min_filter: str = "linear"
    mipmaps: bool = True
    name: str = ""
    srgb: bool = True
    decode: Callable[[], np.ndarray] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.shape = tuple(np.shape(self.source))

    @property
    def pixels(self) -> np.ndarray:
        return self.source if self.source is not None else self.decode()

    def forget(self) -> None:
        """Drop the decoded image when it can be decoded again."""
        if self.decode is not None:
            self.source = None

    @property
    def size(self) -> tuple[int, int]:
        return int(self.shape[1]), int(self.shape[0])

    @property
    def channels(self) -> int:
        return int(self.shape[2])


@dataclass(frozen=True)
class Material:
    """What an object's surface is. The diffuse colour is linear; with a texture, the
    diffuse buffer gets ``diffuse`` times the texture's decoded colour times the vertex
    colour. Objects that share an ``id`` share its shading parameters in the final pass."""

    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    id: int = 1
    shading: str = "blinn-phong"
    specular: float = 0.2
    shininess: float = 32.0
    texture: Texture | None = None
    name: str = ""
    back_faces: str = "keep"
    alpha_mode: str = "opaque"
    alpha_cutoff: float = 0.5
    alpha: float = 1.0  # the base colour's alpha factor (the texture's alpha times it)
    normal_texture: Texture | None = None  # tangent-space, linear (glTF's normalTexture)
    normal_scale: float = 1.0

    @property
    def cutoff(self) -> float:
        """The alpha below which a fragment is dropped (0: none is)."""
        if self.alpha_mode == "mask":
            return float(self.alpha_cutoff)
        return BLEND_CUTOFF if self.alpha_mode == "blend" else 0.0

    @property
    def masked(self) -> bool:
        """Can its surface have holes (an alpha test that may drop fragments)?"""
        return self.cutoff > 0.0 and (self.alpha < 1.0 or self.texture is not None)

    def content(self) -> Material:
        """Itself without its id and name: equal for two materials that draw the same
        (textures compare by identity; the loader shares one per image and sampler)."""
        return replace(self, id=0, name="")


@dataclass(frozen=True)
class Light:
    """A directional light (``direction`` points from the light into the scene) or a
    point light at ``position``; both in world space."""

    kind: str = "directional"
    direction: tuple[float, float, float] = (-0.4, -1.0, -0.3)
    position: tuple[float, float, float] = (0.0, 5.0, 0.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0


def drawn(geometry: Geometry, proxies: bool) -> Geometry:
    """The geometry drawn: its proxy, when proxies are asked for and it has one."""
    return geometry.proxy if proxies and geometry.proxy is not None else geometry


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0)


@dataclass(eq=False)
class Geometry:
    """Indexed triangles in object space: what the GPU gets once, however many objects
    show it (a glTF mesh in several nodes is one geometry). ``positions`` and ``normals``
    (V, 3) float64, ``indices`` (3 T,) uint32, three per triangle; ``uvs`` (V, 2) and
    ``colors`` (V, 3, linear) float32 or None; ``tangents`` (V, 4) float32 or None (see
    ``primitives.vertex_tangents``)."""

    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    tangents: np.ndarray | None = None
    # a decimated stand-in the window draws while the camera moves (a big mesh), its
    # vertices relative to this geometry's centre
    proxy: Geometry | None = field(default=None, repr=False)

    @classmethod
    def from_corners(cls, positions: np.ndarray, normals: np.ndarray) -> Geometry:
        """From per-corner positions and normals (three corners per triangle): corners
        equal in both are one vertex, in order of first use."""
        rows = np.ascontiguousarray(np.concatenate([positions, normals], axis=1),
                                    dtype=np.float64)
        keys = rows.view(np.dtype((np.void, rows.itemsize * 6))).ravel()
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        unique = rows[first[order]]
        return cls(unique[:, :3].copy(), unique[:, 3:].copy(),
                   rank[inverse.ravel()].astype(np.uint32))

    @property
    def triangle_count(self) -> int:
        return len(self.indices) // 3

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) the object-space box: min and max corner."""
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    @cached_property
    def centre(self) -> np.ndarray:
        """(3,) float64: the centre of the object-space box, what its float32 vertices are
        relative to (so they keep their precision wherever the geometry is)."""
        return self.bounds.mean(axis=0)

    @cached_property
    def closed(self) -> bool:
        """A watertight, consistently wound, outward-facing surface: from outside it, its
        back faces are always hidden behind its front faces, so they need no drawing."""
        faces = self.indices.reshape(-1, 3).astype(np.int64)
        topology = row_ids(self.positions)[faces]
        return encloses_volume(self.positions, topology,
                               face_adjacency(topology, self.vertex_count))


@dataclass
class SceneObject:
    """One geometry placed in the world by ``transform`` ((4, 4) float64, object to world)
    with a material."""

    name: str
    kind: str
    geometry: Geometry
    material: Material
    transform: np.ndarray = field(default_factory=lambda: np.eye(4))

    @classmethod
    def from_corners(cls, name: str, kind: str, positions: np.ndarray, normals: np.ndarray,
                     material: Material) -> SceneObject:
        """World-space per-corner positions and normals, the identity transform."""
        return cls(name, kind, Geometry.from_corners(positions, normals), material)

    @property
    def triangle_count(self) -> int:
        return self.geometry.triangle_count

    @cached_property
    def world_vertices(self) -> np.ndarray:
        """(V, 3) float64 the geometry's vertices in world space."""
        m = np.asarray(self.transform, dtype=np.float64)
        return self.geometry.positions @ m[:3, :3].T + m[:3, 3]

    @cached_property
    def normal_matrix(self) -> np.ndarray:
        """(3, 3) object normals to world normals: the inverse transpose of the linear
        part (a non-uniform scale bends normals the other way)."""
        return np.linalg.inv(np.asarray(self.transform, dtype=np.float64)[:3, :3]).T

    @property
    def positions(self) -> np.ndarray:
        """(3 T, 3) float64, world space, three corners per triangle."""
        return self.world_vertices[self.geometry.indices]

    @property
    def normals(self) -> np.ndarray:
        """(3 T, 3) float64, world space, unit (zero where the geometry's is)."""
        return _unit_rows(self.geometry.normals @ self.normal_matrix.T)[self.geometry.indices]

    @cached_property
    def mirrored(self) -> bool:
        """Does its transform mirror it (turn its winding inside out)? Its front faces are
        then the clockwise ones, as glTF specifies for a negative determinant."""
        return bool(np.linalg.det(np.asarray(self.transform)[:3, :3]) < 0)

    @cached_property
    def closed(self) -> bool:
        """Closed (its back faces always hidden behind its front faces from outside) and
        without holes its material cuts (an alpha mask shows what is behind)."""
        return self.geometry.closed and not self.material.masked

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) world-space box: min and max corner."""
        vertices = self.world_vertices
        return np.stack([vertices.min(axis=0), vertices.max(axis=0)])

    @cached_property
    def box(self) -> np.ndarray:
        """(2, 3) a world-space box around the object: its geometry's box transformed
        (as large as ``bounds`` or larger; no vertex is visited)."""
        lo, hi = self.geometry.bounds
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        m = np.asarray(self.transform, dtype=np.float64)
        world = corners @ m[:3, :3].T + m[:3, 3]
        return np.stack([world.min(axis=0), world.max(axis=0)])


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
    up: str = "y"  # the up axis its mesh files were read with
    normal_maps: bool = True  # its files' normal maps were read (a load option)
    # a frame of another renderer replayed in place of the objects (gl.replay.ReplayFrame,
    # which depends on this module: not named here): its g-buffer, camera and AO pass;
    # the scene then has no objects
    replay: object | None = None
    notes: list[str] = field(default_factory=list)  # what loading changed (one line each)
    # the scene's own AO radius (a replayed frame's AO pass's, a file camera's scale, a
    # scene file's [ssao] radius), or None: the settings' default
    radius: float | None = None
    # a scene file's [ssao] tables, per technique: the parameter values it starts with,
    # and under "most" their upper bounds (the framework's MAX_RAYS), as written: checked
    # by the registry (gl.techniques.scene_values)
    ssao: dict[str, dict] = field(default_factory=dict)

    @property
    def size(self) -> float | None:
        """The diagonal of what the scene shows, planes (a ground) left out; None with no
        such object (a replayed frame)."""
        corners = [o.world_vertices for o in self.objects if o.kind != "plane"]
        if not corners:
            return None
        points = np.concatenate(corners)
        return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))

    @property
    def triangle_count(self) -> int:
        return sum(obj.triangle_count for obj in self.objects)

    def world_triangles(self) -> np.ndarray:
        """All triangles, (T, 3, 3) float64, world space (for ray casting)."""
        return np.concatenate([o.world_vertices[o.geometry.indices]
                               for o in self.objects]).reshape(-1, 3, 3)

    def materials(self) -> dict[int, Material]:
        return {obj.material.id: obj.material for obj in self.objects}

    @property
    def masked(self) -> bool:
        """Has any object an alpha mask (the object passes then test alpha)?"""
        return any(obj.material.masked for obj in self.objects)

    @property
    def normal_mapped(self) -> bool:
        """Has any object a normal map (and the tangents it needs)?"""
        return any(obj.material.normal_texture is not None and obj.geometry.tangents
                   is not None for obj in self.objects)

    def geometries(self) -> list[Geometry]:
        """Each distinct geometry once, in order of first use."""
        return list({id(o.geometry): o.geometry for o in self.objects}.values())

    @property
    def has_proxies(self) -> bool:
        return any(g.proxy is not None for g in self.geometries())

    def uploaded(self) -> list[Geometry]:
        """What the GPU holds: each geometry, then each proxy."""
        geometries = self.geometries()
        return geometries + [g.proxy for g in geometries if g.proxy is not None]

    def textures(self) -> list[Texture]:
        """Each distinct texture once (base colours and normal maps), in order of first
        use."""
        found = {id(t): t for o in self.objects
                 for t in (o.material.texture, o.material.normal_texture)}
        return [t for t in found.values() if t is not None]

    def vertex_data(self) -> np.ndarray:
        """Interleaved vertices (VERTEX_DTYPE) for the object passes: each geometry's once,
        in order (``triangle_indices`` says which make a triangle), positions relative to
        the geometry's ``centre``, rounded to float32 once. They do not depend on the
        camera: uploaded once per scene."""
        geometries = self.uploaded()
        data = np.empty(sum(g.vertex_count for g in geometries), dtype=VERTEX_DTYPE)
        start = 0
        for g in geometries:
            stop = start + g.vertex_count
            data["position"][start:stop] = g.positions - g.centre
            data["normal"][start:stop] = g.normals
            data["uv"][start:stop] = 0.0 if g.uvs is None else g.uvs
            data["color"][start:stop] = 1.0 if g.colors is None else g.colors
            data["tangent"][start:stop] = 0.0 if g.tangents is None else g.tangents
            start = stop
        return data

    def triangle_indices(self) -> np.ndarray:
        """(3 T,) uint32 indices into ``vertex_data``, three per triangle, per geometry."""
        out, start = [], 0
        for g in self.uploaded():
            out.append(g.indices + np.uint32(start))
            start += g.vertex_count
        return np.concatenate(out)

    def index_ranges(self, proxies: bool = False) -> list[tuple[int, int]]:
        """Per object, (first index, index count) of its geometry in ``triangle_indices``
        (of its proxy, with ``proxies``, where it has one)."""
        first, where = 0, {}
        for g in self.uploaded():
            where[id(g)] = (first, len(g.indices))
            first += len(g.indices)
        return [where[id(drawn(o.geometry, proxies))] for o in self.objects]

    def object_to_eye(self, view: np.ndarray) -> list[np.ndarray]:
        """Per object, the (4, 4) float64 matrix from its ``vertex_data`` positions to eye
        space: the view, the object's transform and the move to the geometry's centre,
        composed in float64 (the large terms of a far-away scene cancel here, before the
        GPU's float32)."""
        out = []
        for obj in self.objects:
            to_world = np.asarray(obj.transform, dtype=np.float64).copy()
            to_world[:3, 3] = to_world[:3, :3] @ obj.geometry.centre + to_world[:3, 3]
            out.append(view @ to_world)
        return out

    def normal_to_eye(self, view: np.ndarray) -> list[np.ndarray]:
        """Per object, (3, 3) float64 from its object-space normals to eye space."""
        return [view[:3, :3] @ obj.normal_matrix for obj in self.objects]

    def cullable(self, camera: Camera, aspect: float, proxies: bool = False) -> list[bool]:
        """Per object: are its back faces culled for this camera? Those of a single-sided
        material (``back_faces = "cull"``) always; any other's only when they cannot show:
        a closed object (its proxy closed too, with ``proxies``) whose box the camera is
        outside of, by more than the reach of the near plane (which would otherwise cut
        its front faces open and show the back ones)."""
        t = np.tan(np.radians(camera.fov) / 2.0)
        reach = camera.near * np.sqrt(1.0 + t * t * (1.0 + aspect * aspect)) * 1.01
        eye = np.asarray(camera.eye, dtype=np.float64)
        out = []
        for obj in self.objects:
            lo, hi = obj.box
            inside = bool(np.all(eye > lo - reach) and np.all(eye < hi + reach))
            closed = obj.closed and drawn(obj.geometry, proxies).closed
            out.append(obj.material.back_faces == "cull" or (closed and not inside))
        return out
