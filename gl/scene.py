"""Scenes: TOML files (or a bare mesh file) turned into world-space triangles.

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
from typing import Any

import numpy as np
import tomllib
import trimesh

from .camera import Camera
from .geometry import menger_sponge, plane, triangle_corners

EFFECTS = ("ssao", "silhouette")
SHADING_MODELS = ("lambert", "blinn-phong")
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
MAX_LIGHTS = 4
MAX_MATERIALS = 32
MAX_MENGER_LEVEL = 4

VERTEX_DTYPE = np.dtype([("position", "<f4", 3), ("normal", "<f4", 3)])
VERTEX_FORMAT = "3f 3f"
VERTEX_ATTRIBUTES = ("in_position", "in_normal")


class SceneError(ValueError):
    """A scene or mesh file that cannot be used; the message names the file and the key."""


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


# --- loading -----------------------------------------------------------------------------

_REQUIRED = object()


def _float(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{where}: expected a number, got {type(value).__name__} {value!r}")
    if not np.isfinite(value):
        raise SceneError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _positive(value: Any, where: str) -> float:
    number = _float(value, where)
    if number <= 0:
        raise SceneError(f"{where}: expected a positive number, got {value!r}")
    return number


def _int(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(f"{where}: expected an integer, got {type(value).__name__} {value!r}")
    return value


def _bool(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{where}: expected true or false, got {value!r}")
    return value


def _str(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise SceneError(f"{where}: expected a string, got {type(value).__name__} {value!r}")
    return value


def _vec3(value: Any, where: str) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise SceneError(f"{where}: expected a list of 3 numbers, got {value!r}")
    x, y, z = (_float(v, f"{where}[{i}]") for i, v in enumerate(value))
    return (x, y, z)


def _color(value: Any, where: str) -> tuple[float, float, float]:
    rgb = _vec3(value, where)
    if min(rgb) < 0 or max(rgb) > 1:
        raise SceneError(f"{where}: colour components must lie in [0, 1], got {list(rgb)}")
    return rgb


def _scale(value: Any, where: str) -> tuple[float, float, float]:
    if isinstance(value, list):
        xyz = _vec3(value, where)
        if min(xyz) <= 0:
            raise SceneError(f"{where}: scale factors must be positive, got {list(xyz)}")
        return xyz
    s = _positive(value, where)
    return (s, s, s)


def _effects(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise SceneError(f"{where}: expected a list of effect names, got {value!r}")
    for i, name in enumerate(value):
        if name not in EFFECTS:
            raise SceneError(
                f"{where}[{i}]: unknown effect {name!r} (known: {', '.join(EFFECTS)})"
            )
    return tuple(dict.fromkeys(value))


def _choice(options: tuple[str, ...]):
    def check(value: Any, where: str) -> str:
        text = _str(value, where)
        if text not in options:
            raise SceneError(f"{where}: {text!r} is not one of {', '.join(options)}")
        return text

    return check


def _table(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where}: expected a table, got {type(value).__name__}")
    return value


def _fields(table: Any, spec: dict[str, tuple], where: str) -> dict[str, Any]:
    """Check a TOML table against ``spec`` (key -> (checker, default)); name the bad key."""
    table = _table(table, where)
    for key in table:
        if key not in spec:
            raise SceneError(
                f"{where}: unknown key '{key}' (expected one of: {', '.join(spec)})"
            )
    out = {}
    for key, (check, default) in spec.items():
        if key in table:
            out[key] = check(table[key], f"{where}.{key}")
        elif default is _REQUIRED:
            raise SceneError(f"{where}: missing key '{key}'")
        else:
            out[key] = default
    return out


_CAMERA_SPEC = {
    "eye": (_vec3, _REQUIRED),
    "target": (_vec3, (0.0, 0.0, 0.0)),
    "up": (_vec3, (0.0, 1.0, 0.0)),
    "fov": (_positive, 45.0),
    "near": (_positive, 0.05),
    "far": (_positive, 100.0),
}
_LIGHT_SPEC = {
    "type": (_choice(("directional", "point")), "directional"),
    "direction": (_vec3, (-0.4, -1.0, -0.3)),
    "position": (_vec3, (0.0, 5.0, 0.0)),
    "color": (_color, (1.0, 1.0, 1.0)),
    "intensity": (_float, 1.0),
}
_MATERIAL_SPEC = {
    "diffuse": (_color, (0.8, 0.8, 0.8)),
    "id": (_int, _REQUIRED),
    "shading": (_choice(SHADING_MODELS), "blinn-phong"),
    "specular": (_float, 0.2),
    "shininess": (_positive, 32.0),
}
_OBJECT_SPEC = {
    "type": (_choice(("plane", "box", "sphere", "menger", "mesh")), _REQUIRED),
    "name": (_str, None),
    "translate": (_vec3, (0.0, 0.0, 0.0)),
    "rotate": (_vec3, (0.0, 0.0, 0.0)),
    "scale": (_scale, (1.0, 1.0, 1.0)),
    "material": (_table, _REQUIRED),
    # type-specific
    "size": (_positive, None),
    "extents": (_vec3, None),
    "radius": (_positive, None),
    "subdivisions": (_int, None),
    "level": (_int, None),
    "file": (_str, None),
    "normalize": (_bool, False),
    "smooth_angle": (_float, 30.0),
}
_SCENE_SPEC = {
    "name": (_str, None),
    "camera": (_table, _REQUIRED),
    "background": (_color, (0.9, 0.93, 1.0)),
    "ambient": (_float, 0.35),
    "effects": (_effects, ["ssao"]),
    "lights": (lambda v, w: v, []),
    "objects": (lambda v, w: v, _REQUIRED),
}
_TYPE_KEYS = {
    "plane": {"size"},
    "box": {"extents"},
    "sphere": {"radius", "subdivisions"},
    "menger": {"level", "size"},
    "mesh": {"file", "normalize", "smooth_angle"},
}
_SHARED_TYPE_KEYS = set().union(*_TYPE_KEYS.values())


def euler_matrix(degrees_xyz: tuple[float, float, float]) -> np.ndarray:
    """Rotation about x, then y, then z (degrees), float64 (3, 3)."""
    ax, ay, az = np.radians(degrees_xyz)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def load_mesh(path: Path) -> trimesh.Trimesh:
    """A mesh file as one Trimesh; SceneError (naming the file) if it is unusable."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such mesh file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise SceneError(
            f"{path}: unsupported mesh format '{path.suffix}' (use {', '.join(MESH_SUFFIXES)})"
        )
    try:
        # unprocessed first: processing would silently drop non-finite vertices
        mesh = trimesh.load(path, force="mesh", process=False)
    except ImportError:  # a loader's optional helper, tried only on files it cannot parse
        raise SceneError(f"{path}: cannot read mesh (not a valid {path.suffix} file)") from None
    except Exception as exc:  # trimesh raises many kinds for a corrupt file
        raise SceneError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise SceneError(f"{path}: the file holds no triangles")
    bad = int(np.count_nonzero(~np.isfinite(mesh.vertices).all(axis=1)))
    if bad:
        raise SceneError(f"{path}: {bad} vertices have NaN or infinite coordinates")
    mesh.merge_vertices()
    return mesh


def _fit_unit_cube(positions: np.ndarray) -> np.ndarray:
    """Scale to fit a unit cube, centred in x and z, resting on y = 0."""
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    extent = float(np.max(hi - lo))
    if not extent > 0:
        raise SceneError("the mesh has no extent (all vertices coincide)")
    centre = (lo + hi) / 2.0
    out = (positions - centre) / extent
    out[:, 1] -= out[:, 1].min()
    return out


def _object_geometry(spec: dict, where: str, base: Path) -> tuple[np.ndarray, np.ndarray]:
    kind = spec["type"]
    if kind == "plane":
        return plane(spec["size"] or 10.0)
    if kind == "box":
        return triangle_corners(trimesh.creation.box(extents=spec["extents"] or (1, 1, 1)), 0)
    if kind == "sphere":
        subdivisions = 4 if spec["subdivisions"] is None else spec["subdivisions"]
        if not 0 <= subdivisions <= 6:
            raise SceneError(f"{where}.subdivisions: expected 0 to 6, got {subdivisions}")
        sphere = trimesh.creation.icosphere(subdivisions, radius=spec["radius"] or 0.5)
        return triangle_corners(sphere, 180.0)
    if kind == "menger":
        level = 3 if spec["level"] is None else spec["level"]
        if not 0 <= level <= MAX_MENGER_LEVEL:
            raise SceneError(f"{where}.level: expected 0 to {MAX_MENGER_LEVEL}, got {level}")
        return menger_sponge(level, spec["size"] or 1.0)
    if spec["file"] is None:
        raise SceneError(f"{where}: a mesh needs 'file'")
    try:
        mesh = load_mesh(base / spec["file"])
    except SceneError as exc:
        raise SceneError(f"{where}.file: {exc}") from None
    positions, normals = triangle_corners(mesh, spec["smooth_angle"])
    if spec["normalize"]:
        positions = _fit_unit_cube(positions)
    return positions, normals


def _build_object(table: Any, index: int, base: Path, prefix: str) -> SceneObject:
    where = f"{prefix}objects[{index}]"
    spec = _fields(table, _OBJECT_SPEC, where)
    for key in sorted((set(table) & _SHARED_TYPE_KEYS) - _TYPE_KEYS[spec["type"]]):
        raise SceneError(f"{where}: key '{key}' does not apply to a {spec['type']}")
    material = Material(**_fields(spec["material"], _MATERIAL_SPEC, f"{where}.material"))
    if not 1 <= material.id < MAX_MATERIALS:
        raise SceneError(
            f"{where}.material.id: expected 1 to {MAX_MATERIALS - 1} (0 is the background), "
            f"got {material.id}"
        )
    positions, normals = _object_geometry(spec, where, base)
    linear = euler_matrix(spec["rotate"]) @ np.diag(spec["scale"])
    positions = positions @ linear.T + np.asarray(spec["translate"])
    # normals transform by the inverse transpose; renormalise after a non-uniform scale
    normals = normals @ np.linalg.inv(linear)
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    return SceneObject(
        name=spec["name"] or f"{spec['type']}{index}",
        kind=spec["type"],
        positions=positions,
        normals=normals,
        material=material,
    )


def parse_scene(data: dict, base: Path, prefix: str = "", path: Path | None = None) -> Scene:
    """A Scene from already-parsed TOML data; paths inside are relative to ``base``."""
    spec = _fields(data, _SCENE_SPEC, prefix.rstrip(": ") or "scene")
    camera_spec = _fields(spec["camera"], _CAMERA_SPEC, f"{prefix}camera")
    try:
        camera = Camera(**camera_spec)
    except ValueError as exc:
        raise SceneError(f"{prefix}camera: {exc}") from None
    if not isinstance(spec["lights"], list) or len(spec["lights"]) > MAX_LIGHTS:
        raise SceneError(f"{prefix}lights: expected a list of at most {MAX_LIGHTS} [[lights]]")
    lights = []
    for i, table in enumerate(spec["lights"]):
        fields = _fields(table, _LIGHT_SPEC, f"{prefix}lights[{i}]")
        lights.append(Light(kind=fields.pop("type"), **fields))
    if not isinstance(spec["objects"], list) or not spec["objects"]:
        raise SceneError(f"{prefix}objects: expected at least one [[objects]] table")
    objects = [_build_object(t, i, base, prefix) for i, t in enumerate(spec["objects"])]
    return Scene(
        camera=camera,
        objects=objects,
        lights=lights or [Light()],
        background=spec["background"],
        ambient=spec["ambient"],
        effects=spec["effects"],
        name=spec["name"] or (path.stem if path else "scene"),
        path=path,
    )


def load_scene_file(path: Path) -> Scene:
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    return parse_scene(data, path.parent, prefix=f"{path.name}: ", path=path)


def scene_for_mesh(path: Path) -> Scene:
    """A bare mesh, scaled to fit a unit cube, on a ground plane, framed by the camera."""
    path = Path(path)
    mesh = load_mesh(path)
    positions, normals = triangle_corners(mesh, 30.0)
    positions = _fit_unit_cube(positions)
    ground_p, ground_n = plane(8.0)
    height = float(positions[:, 1].max())
    target = np.array([0.0, height / 2.0, 0.0])
    radius = float(np.linalg.norm(positions - target, axis=1).max())
    fov = 40.0
    distance = 1.15 * radius / np.sin(np.radians(fov) / 2.0)
    direction = np.array([0.55, 0.45, 0.70])
    eye = target + distance * direction / np.linalg.norm(direction)
    camera = Camera(eye=tuple(eye), target=tuple(target), fov=fov, near=0.02, far=50.0)
    return Scene(
        camera=camera,
        objects=[
            SceneObject("ground", "plane", ground_p, ground_n, Material((0.75, 0.75, 0.72), 1)),
            SceneObject(path.stem, "mesh", positions, normals, Material((0.85, 0.62, 0.45), 2)),
        ],
        lights=[Light(direction=(-0.4, -1.0, -0.3))],
        name=path.stem,
        path=path,
    )


def load_scene(path: Path | str | None = None) -> Scene:
    """A scene file (.toml) or a mesh file; the default scene when ``path`` is None."""
    from .resources import default_scene_path

    path = default_scene_path() if path is None else Path(path)
    if path.suffix.lower() == ".toml":
        return load_scene_file(path)
    return scene_for_mesh(path)
