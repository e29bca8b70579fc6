"""Scene files: a TOML scene, or a bare mesh file, turned into a ``Scene``.

Every key is checked and a bad one is named (``default.toml: objects[2].material: unknown key
'colour' (expected one of: ...)``). Defaults are those of the model's dataclasses
(``gl.scene.model``), stated once there.
"""

from __future__ import annotations

from dataclasses import MISSING, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import tomllib
import trimesh

from ..camera import Camera, Orbit
from ..resources import default_scene_path, scene_dir
from .assets import (
    DEFAULT_SMOOTH_ANGLE,
    NORMAL_SOURCES,
    TEXTURE_ENCODINGS,
    UP_AXES,
    Asset,
    MeshOptions,
    SceneError,
    read_asset,
)
from .model import (
    BACK_FACES,
    EFFECTS,
    MAX_LIGHTS,
    MAX_MATERIALS,
    SHADING_MODELS,
    Geometry,
    Light,
    Material,
    Scene,
    SceneObject,
)
from .primitives import menger_sponge, plane, trimesh_geometry

MAX_MENGER_LEVEL = 4
MESH_MATERIAL = Material((0.85, 0.62, 0.45), 2)  # a part whose file names no material
GROUND_MATERIAL = Material((0.75, 0.75, 0.72), 1)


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


def _spec_of(cls, checks: dict[str, Any], required: tuple[str, ...] = (),
             keys: dict[str, str] | None = None) -> dict[str, tuple]:
    """A key -> (checker, default) spec whose defaults are ``cls``'s field defaults; a key
    in ``required`` has none. ``keys`` maps a TOML key to its field where they differ."""
    keys = keys or {}
    defaults = {f.name: f.default for f in fields(cls) if f.default is not MISSING}
    return {key: (check, _REQUIRED if key in required else defaults[keys.get(key, key)])
            for key, check in checks.items()}


_CAMERA_SPEC = {**_spec_of(Camera, {"eye": _vec3, "target": _vec3, "up": _vec3,
                                    "fov": _positive, "near": _positive, "far": _positive}),
                "eye": (_vec3, None), "orbit": (_table, None)}
_ORBIT_SPEC = {"radius": (_positive, _REQUIRED), "longitude": (_float, _REQUIRED),
               "latitude": (_float, _REQUIRED)}
check_table = _fields  # a TOML table checked against a spec, the bad key named


def camera_from_table(table: Any, where: str = "camera") -> Camera:
    """A camera from a [camera] table: an ``eye`` looking at ``target`` (``up``), or an
    ``orbit = {radius, longitude, latitude}`` about ``target`` (the CS5625 framework's
    orbit camera, gl.camera.Orbit); ``fov`` (vertical, degrees), ``near``, ``far``.
    SceneError naming the bad key."""
    spec = _fields(table, _CAMERA_SPEC, where)
    orbit_table = spec.pop("orbit")
    try:
        if orbit_table is None:
            if spec["eye"] is None:
                raise SceneError(f"{where}: missing key 'eye' (or an 'orbit' about the target)")
            return Camera(**spec)
        for key in ("eye", "up"):
            if key in _table(table, where):
                raise SceneError(f"{where}: '{key}' and 'orbit' both given (an orbit camera's "
                                 "eye is where its orbit puts it, +y up)")
        orbit = Orbit(**_fields(orbit_table, _ORBIT_SPEC, f"{where}.orbit"))
        return Camera.orbiting(orbit, spec["target"], fov=spec["fov"], near=spec["near"],
                               far=spec["far"])
    except SceneError:
        raise
    except ValueError as exc:  # the camera's own checks (fov, near and far, the orbit)
        # its words start "camera ...": after "file: camera:" they would say it twice
        raise SceneError(f"{where}: {str(exc).removeprefix('camera ')}") from None


# the value checkers of a spec: a string, a positive number, one of some names
check_text, check_positive, check_choice, check_bool = _str, _positive, _choice, _bool
_LIGHT_SPEC = _spec_of(Light, {"type": _choice(("directional", "point")), "direction": _vec3,
                               "position": _vec3, "color": _color, "intensity": _float},
                       keys={"type": "kind"})
_MATERIAL_SPEC = {**_spec_of(Material, {"diffuse": _color, "id": _int,
                                        "shading": _choice(SHADING_MODELS),
                                        "specular": _float, "shininess": _positive},
                              required=("id",)),
                  # a primitive's default is "keep", a mesh file's that of its format
                  "back_faces": (_choice(BACK_FACES), None)}
_OBJECT_SPEC = {
    "type": (_choice(("plane", "box", "sphere", "menger", "mesh")), _REQUIRED),
    "name": (_str, None),
    "translate": (_vec3, (0.0, 0.0, 0.0)),
    "rotate": (_vec3, (0.0, 0.0, 0.0)),
    "scale": (_scale, (1.0, 1.0, 1.0)),
    "material": (_table, None),  # a mesh file's own materials when absent
    # type-specific
    "size": (_positive, None),
    "extents": (_vec3, None),
    "radius": (_positive, None),
    "subdivisions": (_int, None),
    "level": (_int, None),
    "file": (_str, None),
    "normalize": (_bool, False),
    "smooth_angle": (_float, DEFAULT_SMOOTH_ANGLE),
    "normals": (_choice(NORMAL_SOURCES), "crease"),
    "texture_encoding": (_choice(TEXTURE_ENCODINGS), "srgb"),
    "mipmaps": (_bool, True),
    "back_faces": (_choice(BACK_FACES), None),
    "parts": (_table, None),
}
# A mesh file's part, by its name in the file (an OBJ's object, a glTF node): moved about
# its ``pivot`` (a point in the file's coordinates, or "mean": the mean of its vertices,
# about which the CS5625 framework's OBJ loader turns an object), given a material of its
# own (its id is then numbered by content, unless given).
_PART_SPEC = {
    "translate": (_vec3, (0.0, 0.0, 0.0)),
    "rotate": (_vec3, (0.0, 0.0, 0.0)),
    "scale": (_scale, (1.0, 1.0, 1.0)),
    "pivot": (lambda v, w: v if v == "mean" else _vec3(v, f"{w} (or \"mean\")"),
              (0.0, 0.0, 0.0)),
    "material": (_table, None),
}
# A scene's [input]: the folder of files it reads, in words, and the files it needs there
# (load_scene_file).
_INPUT_SPEC = {"what": (_str, _REQUIRED), "files": (lambda v, w: v, _REQUIRED)}
_SCENE_SPEC = {
    "name": (_str, None),  # the file's stem
    "camera": (_table, _REQUIRED),
    "ssao": (_table, None),
    "input": (_table, None),  # the folder of files the scene reads (see load_scene_file)
    "lights": (lambda v, w: v, []),  # none: the model's default light
    "objects": (lambda v, w: v, _REQUIRED),
    "ground": (_bool, False),  # a ground plane added under the objects (add_ground)
    **_spec_of(Scene, {"background": _color, "ambient": _float, "effects": _effects,
                       "up": _choice(UP_AXES)}),
}
_TYPE_KEYS = {
    "plane": {"size"},
    "box": {"extents"},
    "sphere": {"radius", "subdivisions"},
    "menger": {"level", "size"},
    "mesh": {"file", "normalize", "smooth_angle", "normals", "texture_encoding", "mipmaps",
             "back_faces", "parts"},
}
_SHARED_TYPE_KEYS = set().union(*_TYPE_KEYS.values())


def camera_from_toml(text: str, where: str = "camera") -> Camera:
    """A camera from a [camera] table's text (``Camera.as_toml``); SceneError if bad."""
    try:
        table = tomllib.loads(text).get("camera")
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{where}: not valid TOML ({exc})") from None
    return camera_from_table(table, where)


def euler_matrix(degrees_xyz: tuple[float, float, float]) -> np.ndarray:
    """Rotation about x, then y, then z (degrees), float64 (3, 3)."""
    ax, ay, az = np.radians(degrees_xyz)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


OUTLIER_RATIO = 1e3  # a box this many times the bulk of the vertices: said


def outlier_note(vertices: np.ndarray) -> str | None:
    """One line when a few vertices lie far from the rest (a stray vertex at 1e30): the
    box the camera and the fit go by is then OUTLIER_RATIO or more times what 95 % of the
    vertices span, and the mesh a speck in it; None otherwise."""
    v = np.asarray(vertices, dtype=np.float64)
    v = v[np.isfinite(v).all(axis=1)]
    if len(v) < 8:
        return None
    # how far each vertex lies from the median one (the largest axis), and what 95 % of
    # them stay within: a few strays (a vertex shared by several faces comes several
    # times) do not move either
    distance = np.abs(v - np.median(v, axis=0)).max(axis=1)
    bulk = 2.0 * float(np.percentile(distance, 95.0))
    box = float(np.max(v.max(axis=0) - v.min(axis=0)))
    if not (bulk > 0 and box > OUTLIER_RATIO * bulk):
        return None
    far = distance > 10.0 * bulk
    return (f"{int(far.sum())} of {len(v)} vertices lie far from the rest (the box is "
            f"{box / bulk:.2g} times what 95 % of them span): the fit and the camera go by "
            "the box, so the mesh is a speck in it; remove them from the file")


def fit_unit_cube(asset: Asset) -> np.ndarray:
    """(4, 4) the move that fits the file's parts into a unit cube, centred in x and z,
    resting on y = 0."""
    lo, hi = asset.bounds()
    extent = float(np.max(hi - lo))
    if not extent > 0:
        raise SceneError(f"{asset.path}: the mesh has no extent (all vertices coincide)")
    fit = np.eye(4)
    fit[:3, :3] /= extent
    fit[:3, 3] = -np.array([(lo[0] + hi[0]) / 2, lo[1], (lo[2] + hi[2]) / 2]) / extent
    return fit


def _object_geometry(spec: dict, where: str) -> Geometry:
    kind = spec["type"]
    if kind == "plane":
        return Geometry.from_corners(*plane(spec["size"] or 10.0))
    if kind == "box":
        return trimesh_geometry(trimesh.creation.box(extents=spec["extents"] or (1, 1, 1)), 0)
    if kind == "sphere":
        subdivisions = 4 if spec["subdivisions"] is None else spec["subdivisions"]
        if not 0 <= subdivisions <= 6:
            raise SceneError(f"{where}.subdivisions: expected 0 to 6, got {subdivisions}")
        sphere = trimesh.creation.icosphere(subdivisions, radius=spec["radius"] or 0.5)
        return trimesh_geometry(sphere, 180.0)
    level = 3 if spec["level"] is None else spec["level"]
    if not 0 <= level <= MAX_MENGER_LEVEL:
        raise SceneError(f"{where}.level: expected 0 to {MAX_MENGER_LEVEL}, got {level}")
    return Geometry.from_corners(*menger_sponge(level, spec["size"] or 1.0))


def object_transform(translate, rotate, scale) -> np.ndarray:
    """(4, 4) float64: scale, then rotate (degrees about x, y, z), then translate."""
    m = np.eye(4)
    m[:3, :3] = euler_matrix(rotate) @ np.diag(scale)
    m[:3, 3] = translate
    return m


def _material(table: Any, where: str, numbered: bool = False) -> tuple[Material, bool]:
    """The material of a TOML table, and whether it names its back-face rule. With
    ``numbered`` its id may be left out: the scene numbers it by content."""
    spec = _fields(table, {**_MATERIAL_SPEC, "id": (_int, 0)} if numbered else _MATERIAL_SPEC,
                   where)
    named = spec["back_faces"] is not None
    if not named:
        del spec["back_faces"]
    material = Material(**spec)
    if not (1 <= material.id < MAX_MATERIALS or (numbered and material.id == 0)):
        raise SceneError(
            f"{where}.id: expected 1 to {MAX_MATERIALS - 1} (0 is the background), "
            f"got {material.id}"
        )
    return material, named


def number_materials(objects: list[SceneObject], notes: list[str]) -> list[SceneObject]:
    """Give the file materials (id 0) the ids no other object uses, one per distinct
    material in order: materials that draw the same (``Material.content``: texture,
    factors, sampler, alpha mode, sides) share one, whatever their names; beyond
    MAX_MATERIALS those left share the last id (they keep their own colours and textures:
    an id picks the final pass's shading parameters)."""
    taken = {o.material.id for o in objects if o.material.id}
    free = [i for i in range(1, MAX_MATERIALS) if i not in taken]
    ids: dict[Material, int] = {}
    for obj in objects:
        if obj.material.id == 0 and obj.material.content() not in ids:
            ids[obj.material.content()] = free[min(len(ids), len(free) - 1)] if free else \
                MAX_MATERIALS - 1
    if len(ids) > len(free):
        last = free[-1] if free else MAX_MATERIALS - 1
        notes.append(f"{len(ids) - len(free) + 1} materials share id {last} (ids go up to "
                     f"{MAX_MATERIALS - 1}); each keeps its colour and texture")
    numbered: dict[int, Material] = {}
    out = []
    for obj in objects:
        material = obj.material
        if material.id == 0:
            key = id(material)
            if key not in numbered:
                numbered[key] = replace(material, id=ids[material.content()])
            material = numbered[key]
        out.append(replace(obj, material=material) if material is not obj.material else obj)
    return out


# What a scene sets for one part of a mesh file: its move in the file's coordinates, and
# a material of its own (with whether it names its back-face rule), or None.
PartSetting = tuple[np.ndarray, Material | None, bool]


def _part_settings(table: dict, asset: Asset, where: str) -> dict[str, PartSetting]:
    """A mesh object's ``parts`` table: per part name (a part's ``group``, an OBJ object,
    or its own name), its move about its pivot and its material; SceneError naming a part
    the file does not have."""
    out = {}
    names = sorted({n for p in asset.parts for n in (p.group, p.name) if n})
    for key, value in table.items():
        at = f"{where}.parts.{key}"
        parts = [p for p in asset.parts if key in (p.group, p.name)]
        if not parts:
            raise SceneError(f"{at}: the file has no part '{key}' (its parts: "
                             f"{', '.join(names)})")
        spec = _fields(value, _PART_SPEC, at)
        pivot = spec["pivot"]
        if pivot == "mean":  # of the part's vertices, in the file's coordinates
            pivot = np.concatenate([p.geometry.positions @ p.transform[:3, :3].T
                                    + p.transform[:3, 3] for p in parts]).mean(axis=0)
        about = np.eye(4)
        about[:3, 3] = pivot
        back = np.eye(4)
        back[:3, 3] = -np.asarray(pivot, dtype=np.float64)
        move = about @ object_transform(spec["translate"], spec["rotate"], spec["scale"]) @ back
        material, named = (None, False) if spec["material"] is None else \
            _material(spec["material"], f"{at}.material", numbered=True)
        out[key] = (move, material, named)
    return out


def asset_objects(asset: Asset, transform: np.ndarray, material: Material | None,
                  default: Material, name: str, sides_named: bool = False,
                  parts: dict[str, PartSetting] | None = None) -> list[SceneObject]:
    """The file's parts as objects placed by ``transform``, with ``material`` for all of
    them when given, else each with its file's material (id 0 until numbered) or
    ``default``; a part named in ``parts`` (``_part_settings``) is moved and given its
    material first. A given material that does not name its back-face rule
    (``sides_named``) takes the part's (the file's material's, or its format's)."""
    single = len(asset.parts) == 1
    default = replace(default, back_faces=asset.back_faces)
    objects = []
    for part in asset.parts:
        own = part.material or default
        move, given, named = np.eye(4), material, sides_named
        setting = (parts or {}).get(part.group) or (parts or {}).get(part.name)
        if setting is not None:
            move = setting[0]
            if setting[1] is not None:
                given, named = setting[1], setting[2]
        chosen = own if given is None else given if named else \
            replace(given, back_faces=own.back_faces)
        objects.append(SceneObject(
            name=name if single else f"{name}/{part.name}", kind="mesh",
            geometry=part.geometry, material=chosen,
            transform=transform @ move @ part.transform))
    return objects


def _build_objects(table: Any, index: int, base: Path, prefix: str, up: str,
                   progress=None, cancel=None, proxies=False,
                   normal_maps: bool = True, notes: list[str] | None = None
                   ) -> list[SceneObject]:
    """The objects of ``objects[index]``; a mesh file's notes go to ``notes``, each
    naming the file."""
    where = f"{prefix}objects[{index}]"
    spec = _fields(table, _OBJECT_SPEC, where)
    for key in sorted((set(table) & _SHARED_TYPE_KEYS) - _TYPE_KEYS[spec["type"]]):
        raise SceneError(f"{where}: key '{key}' does not apply to a {spec['type']}")
    kind = spec["type"]
    if spec["material"] is None and kind != "mesh":
        raise SceneError(f"{where}: missing key 'material'")
    material, sides_named = (None, False) if spec["material"] is None else \
        _material(spec["material"], f"{where}.material")
    transform = object_transform(spec["translate"], spec["rotate"], spec["scale"])
    name = spec["name"] or f"{kind}{index}"
    if kind != "mesh":
        return [SceneObject(name, kind, _object_geometry(spec, where), material, transform)]
    if spec["file"] is None:
        raise SceneError(f"{where}: a mesh needs 'file'")
    options = MeshOptions(normals=spec["normals"], texture_encoding=spec["texture_encoding"],
                          mipmaps=spec["mipmaps"], back_faces=spec["back_faces"])
    try:
        asset = read_asset(base / spec["file"], spec["smooth_angle"], up, progress, cancel,
                           proxies, normal_maps, options)
        if spec["normalize"]:
            transform = transform @ fit_unit_cube(asset)
    except SceneError as exc:
        raise SceneError(f"{where}.file: {exc}") from None
    parts = None if spec["parts"] is None else _part_settings(spec["parts"], asset, where)
    if notes is not None:
        notes.extend(f"{asset.path.name}: {note}" for note in asset.notes)
    return asset_objects(asset, transform, material, replace(MESH_MATERIAL, id=0), name,
                         sides_named, parts)


def parse_scene(data: dict, base: Path, prefix: str = "", path: Path | None = None,
                up: str | None = None, progress=None, cancel=None,
                proxies: bool = False, ground: bool | None = None,
                normal_maps: bool = True) -> Scene:
    """A Scene from already-parsed TOML data; paths inside are relative to ``base``.
    ``up`` overrides the scene's own (for its mesh files), ``ground`` its ``ground`` key
    (a ground plane added under its objects)."""
    spec = _fields(data, _SCENE_SPEC, prefix.rstrip(": ") or "scene")
    up = up or spec["up"]
    camera = camera_from_table(spec["camera"], f"{prefix}camera")
    radius, ssao = (None, {}) if spec["ssao"] is None else \
        _ssao_table(spec["ssao"], f"{prefix}ssao")
    if not isinstance(spec["lights"], list) or len(spec["lights"]) > MAX_LIGHTS:
        raise SceneError(f"{prefix}lights: expected a list of at most {MAX_LIGHTS} [[lights]]")
    lights = []
    for i, table in enumerate(spec["lights"]):
        fields = _fields(table, _LIGHT_SPEC, f"{prefix}lights[{i}]")
        lights.append(Light(kind=fields.pop("type"), **fields))
    if not isinstance(spec["objects"], list) or not spec["objects"]:
        raise SceneError(f"{prefix}objects: expected at least one [[objects]] table")
    notes: list[str] = []
    objects = [obj for i, t in enumerate(spec["objects"])
               for obj in _build_objects(t, i, base, prefix, up, progress, cancel, proxies,
                                         normal_maps, notes)]
    wanted = spec["ground"] if ground is None else ground
    objects = number_materials(add_ground(objects, notes, wanted), notes)
    return Scene(
        camera=camera,
        objects=objects,
        up=up,
        notes=notes,
        normal_maps=normal_maps,
        **({"lights": lights} if lights else {}),
        background=spec["background"],
        ambient=spec["ambient"],
        effects=spec["effects"],
        name=spec["name"] or (path.stem if path else "scene"),
        path=path,
        radius=radius,
        ssao=ssao,
    )


def _ssao_table(table: Any, where: str) -> tuple[float | None, dict[str, dict[str, Any]]]:
    """A scene's [ssao] table: its own AO radius, and per technique (a table named after
    it) the parameter values it starts with and, in its ``most`` table, their upper bounds
    (the framework's MAX_RAYS), as written: the techniques' registry checks the names and
    values (gl.techniques.scene_tables)."""
    radius, techniques = None, {}
    for key, value in _table(table, where).items():
        if key == "radius":
            radius = _positive(value, f"{where}.radius")
            continue
        if not isinstance(value, dict):
            raise SceneError(f"{where}.{key}: expected 'radius' or a technique's table of "
                             f"parameter values, got {value!r}")
        values = {}
        for name, v in value.items():
            if name == "most":
                values["most"] = {n: _float(b, f"{where}.{key}.most.{n}")
                                  for n, b in _table(v, f"{where}.{key}.most").items()}
            elif isinstance(v, (bool, int, float, str)):
                values[name] = v
            else:
                raise SceneError(f"{where}.{key}.{name}: expected a value, got {v!r}")
        techniques[key] = values
    return radius, techniques


def _read_toml(path: Path) -> dict:
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None


def scene_input(data: dict, path: Path) -> tuple[str, list[str]] | None:
    """A scene file's [input]: what folder it reads, in words, and the files (relative to
    that folder) it needs; None for a scene that reads none."""
    if "input" not in data:
        return None
    where = f"{path.name}: input"
    spec = _fields(data["input"], _INPUT_SPEC, where)
    files = spec["files"]
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise SceneError(f"{where}.files: expected a list of file names")
    return spec["what"], files


def missing_inputs(folder: Path, files: list[str]) -> list[str]:
    return [f for f in files if not (folder / f).is_file()]


def load_scene_file(path: Path, up: str | None = None, progress=None, cancel=None,
                    proxies: bool = False, ground: bool | None = None,
                    normal_maps: bool = True, folder: Path | None = None) -> Scene:
    """A scene file. One with an [input] (``what``, ``files``) reads the files of
    ``folder`` (its mesh files' paths are relative to it); the scene is then the folder's:
    its ``path`` is the folder, so that it opens again as it was opened."""
    path = Path(path)
    data = _read_toml(path)
    needs = scene_input(data, path)
    if needs is None:
        if folder is not None:
            raise SceneError(f"{path.name}: reads no folder (it has no [input]), got {folder}")
        return parse_scene(data, path.parent, prefix=f"{path.name}: ", path=path, up=up,
                           progress=progress, cancel=cancel, proxies=proxies, ground=ground,
                           normal_maps=normal_maps)
    what, files = needs
    if folder is None:
        raise SceneError(f"{path.name} reads {what}: open that folder "
                         "(ssao-inspector gui FOLDER)")
    folder = Path(folder)
    missing = missing_inputs(folder, files)
    if missing:
        raise SceneError(f"{folder}: not {what} ({path.name}): it lacks "
                         f"{', '.join(missing)}")
    scene = parse_scene(data, folder, prefix=f"{path.name}: ", path=folder, up=up,
                        progress=progress, cancel=cancel, proxies=proxies, ground=ground,
                        normal_maps=normal_maps)
    return scene if "name" in data else replace(scene, name=path.stem)


# Where, inside a folder given as the scene, the files a scene reads may also lie (the
# framework's checkout holds its source folder as src/)
FOLDER_PLACES = (".", "src")


def scene_for_folder(folder: Path, **options) -> Scene:
    """The project's scene (scenes/*.toml with an [input]) that reads the files ``folder``
    holds, read from it (or from its ``src`` folder, as the framework's checkout holds
    them). SceneError naming what the folder lacks for each such scene otherwise."""
    folder = Path(folder)
    lacking = []
    for path in sorted(scene_dir().glob("*.toml")):
        try:
            needs = scene_input(_read_toml(path), path)
        except SceneError:
            continue
        if needs is None:
            continue
        what, files = needs
        for place in FOLDER_PLACES:
            if not missing_inputs(folder / place, files):
                return load_scene_file(path, folder=(folder / place).resolve(), **options)
        lacking.append(f"{what} ({path.name}) lacks {', '.join(missing_inputs(folder, files))}")
    raise SceneError(f"{folder}: a folder opens as the scene that reads its files, and "
                     f"this one is none of them: " + ("; ".join(lacking) or "no scene reads a "
                                                     "folder"))


# A file has its own floor when faces facing up (wound so, normals within 18 degrees of +y)
# lying within FLOOR_BAND of its height above its lowest point cover FLOOR_COVER of its
# footprint (Sponza's floor, a slab's thickness above its underside): no ground plane is
# added under it. A ground plane that is added sits GROUND_GAP of the extent below faces
# lying flat at the lowest point (within FLOOR_TOLERANCE of the extent): never coplanar.
FLOOR_BAND = 0.02
FLOOR_TOLERANCE = 1e-4
FLOOR_COVER = 0.25
GROUND_GAP = 1e-3
CAMERA_CHOICES = "N (a glTF camera, from 0) or 'fit'"


def _bottom_faces(objects: list[SceneObject]) -> tuple[float, float, float, float]:
    """(lowest y, the area of the faces lying flat there, the area of the faces facing up
    near it (FLOOR_BAND), the footprint's area) of the objects, world space."""
    vertices = np.concatenate([o.world_vertices for o in objects])
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    extent = float(np.max(hi - lo))
    band = max(FLOOR_BAND * float(hi[1] - lo[1]), FLOOR_TOLERANCE * extent)
    flat = floor = 0.0
    for obj in objects:
        corners = obj.world_vertices[obj.geometry.indices].reshape(-1, 3, 3)
        near = np.all(corners[:, :, 1] <= lo[1] + band, axis=1)
        if not near.any():
            continue
        c = corners[near]
        cross = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
        area = 0.5 * np.linalg.norm(cross, axis=1)
        level = np.abs(cross[:, 1]) >= 0.95 * 2.0 * np.maximum(area, 1e-300)
        lowest = np.all(c[:, :, 1] <= lo[1] + FLOOR_TOLERANCE * extent, axis=1)
        flat += float(area[level & lowest].sum())
        floor += float(area[level & (cross[:, 1] > 0)].sum())  # a box's bottom faces down
    footprint = float((hi[0] - lo[0]) * (hi[2] - lo[2]))
    return float(lo[1]), flat, floor, footprint


def add_ground(objects: list[SceneObject], notes: list[str], wanted: bool | None,
               whole_scene: str | None = None) -> list[SceneObject]:
    """The objects on a ground plane (the assignment's: single-sided, normal +y, 8 times
    their extent across), when ``wanted``; when None (a bare mesh file), unless the file
    has its own floor or is a whole scene (``whole_scene`` says why), with a note."""
    vertices = np.concatenate([o.world_vertices for o in objects])
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    extent = float(np.max(hi - lo)) or 1.0
    low, flat, floor, footprint = _bottom_faces(objects)
    if wanted is None:
        if whole_scene is not None:
            notes.append(f"no ground plane added: {whole_scene} (--ground adds one)")
            return objects
        if footprint > 0 and floor >= FLOOR_COVER * footprint:
            notes.append(f"no ground plane added: the file has its own floor (faces facing "
                         f"up at its bottom cover {floor / footprint:.0%} of its footprint; "
                         "--ground adds one)")
            return objects
    elif not wanted:
        return objects
    height = low - (GROUND_GAP * extent if flat > 0 else 0.0)
    if flat > 0:
        notes.append(f"ground plane {GROUND_GAP * extent:.3g} below the file's lowest faces, "
                     "which lie flat there (never coplanar with them)")
    positions, normals = plane(8.0 * extent)
    centre = (lo + hi) / 2.0
    positions = positions + np.array([centre[0], height, centre[2]])
    ground = SceneObject.from_corners("ground", "plane", positions, normals,
                                      replace(GROUND_MATERIAL, id=0))
    return [ground, *objects]


def file_camera(asset: Asset, fit: np.ndarray, index: int, vertices: np.ndarray) -> Camera:
    """The file's camera ``index``, in the fitted scene's coordinates: at its node, looking
    down the node's -z with its +y up, the target where the view axis passes closest to
    the scene's centre (at least 1.5 near planes ahead)."""
    view = asset.cameras[index]
    m = fit @ view.matrix
    scale = float(np.cbrt(abs(np.linalg.det(fit[:3, :3]))))
    eye = m[:3, 3]
    forward = -m[:3, 2] / np.linalg.norm(m[:3, 2])
    up = m[:3, 1] / np.linalg.norm(m[:3, 1])
    near = view.near * scale
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2.0
    ahead = max(float((centre - eye) @ forward), 1.5 * near)
    reach = float(np.linalg.norm(vertices - eye, axis=1).max())
    far = view.far * scale if view.far is not None else max(4.0 * reach, 10.0 * near)
    return Camera(eye=tuple(eye), target=tuple(eye + forward * ahead), up=tuple(up),
                  fov=view.fov, near=near, far=max(far, 2.0 * near))


def _camera_index(asset: Asset, camera: int | str | None) -> int | None:
    """Which of the file's cameras frames the scene (None: the fitted view)."""
    if camera == "fit" or (camera is None and not asset.cameras):
        return None
    index = 0 if camera is None else camera
    if not isinstance(index, int) or not 0 <= index < len(asset.cameras):
        names = ", ".join(f"{i} '{c.name}'" for i, c in enumerate(asset.cameras)) or "none"
        raise SceneError(f"{asset.path}: --camera {camera}: the file's cameras are {names} "
                         "('fit' frames the scene)")
    return index


# A file seen through its own camera (a room, a building) gets an AO radius of this part of
# the distance from the camera to where it looks: the fitted view of an object is about 3
# away from it, which gives the default radius, 0.1; inside Sponza's atrium, about 0.02.
VIEW_RADIUS_SHARE = 1.0 / 30.0


def view_radius(camera: Camera) -> float:
    """The AO radius for a view: VIEW_RADIUS_SHARE of the eye's distance to the target, to
    two significant digits."""
    distance = float(np.linalg.norm(np.subtract(camera.target, camera.eye)))
    return float(f"{max(distance * VIEW_RADIUS_SHARE, 1e-6):.2g}")


def scene_for_mesh(path: Path, up: str = "y", progress=None, cancel=None,
                   proxies: bool = False, ground: bool | None = None,
                   camera: int | str | None = None, normal_maps: bool = True) -> Scene:
    """A mesh file's parts, fitted as a whole into a unit cube, on a ground plane (see
    ``add_ground``), seen through the file's first camera (a glTF's; ``camera``: which,
    or "fit") or framed by a fitted one."""
    path = Path(path)
    asset = read_asset(path, DEFAULT_SMOOTH_ANGLE, up, progress, cancel, proxies, normal_maps)
    fit = fit_unit_cube(asset)
    index = _camera_index(asset, camera)
    notes = list(asset.notes)
    objects = asset_objects(asset, fit, None, MESH_MATERIAL, path.stem)
    outliers = outlier_note(np.concatenate([o.world_vertices for o in objects]))
    if outliers:
        notes.append(outliers)
    whole = None if not asset.cameras else "the file is a whole scene with its own camera"
    objects = number_materials(add_ground(objects, notes, ground, whole), notes)
    vertices = np.concatenate([o.world_vertices for o in objects if o.kind == "mesh"])
    ao_radius = None
    if index is not None:
        view = file_camera(asset, fit, index, vertices)
        ao_radius = view_radius(view)
        notes.append(f"AO radius {ao_radius:g} for the file's own view (a thirtieth of the "
                     "distance to what it looks at; --radius sets another)")
        if len(asset.cameras) > 1:
            notes.append(f"seen through camera {index} '{asset.cameras[index].name}' of "
                         f"{len(asset.cameras)} (--camera N picks another)")
    else:
        height = float(vertices[:, 1].max())
        target = np.array([0.0, height / 2.0, 0.0])
        radius = float(np.linalg.norm(vertices - target, axis=1).max())
        fov = 40.0
        distance = 1.15 * radius / np.sin(np.radians(fov) / 2.0)
        direction = np.array([0.55, 0.45, 0.70])
        eye = target + distance * direction / np.linalg.norm(direction)
        view = Camera(eye=tuple(eye), target=tuple(target), fov=fov, near=0.02, far=50.0)
    return Scene(
        camera=view,
        objects=objects,
        lights=[Light(direction=(-0.4, -1.0, -0.3))],
        name=path.stem,
        path=path,
        up=up,
        notes=notes,
        normal_maps=normal_maps,
        radius=ao_radius,
    )


def load_scene(path: Path | str | None = None, up: str | None = None, progress=None,
               cancel=None, proxies: bool = False, ground: bool | None = None,
               camera: int | str | None = None, normal_maps: bool = True) -> Scene:
    """A scene file (.toml) or a mesh file; the default scene when ``path`` is None.
    ``up`` ("y" or "z") is the up axis of the mesh files, the scene's own by default
    (its ``up`` key; "y" for a bare mesh file). ``progress`` and ``cancel`` as in
    ``gl.progress``, over the mesh files' parts. ``proxies``: give big meshes a
    decimated proxy for a moving camera (the window). ``ground``: add a ground plane (True),
    not (False), or by the rule (None: a scene file's ``ground`` key, ``add_ground`` for a
    mesh file). ``camera``: a mesh file's camera (N, or "fit"; a scene file has its own).
    ``normal_maps``: read the files' normal maps."""
    path = default_scene_path() if path is None else Path(path)
    if path.is_dir():
        if camera is not None:
            raise SceneError(f"{path}: --camera picks a glTF file's camera; a folder's scene "
                             "has its own [camera] (--eye, --target and --fov change it)")
        return scene_for_folder(path, up=up, progress=progress, cancel=cancel,
                                proxies=proxies, ground=ground, normal_maps=normal_maps)
    if path.suffix.lower() == ".toml":
        if camera is not None:
            raise SceneError(f"{path}: --camera picks a glTF file's camera; a scene file "
                             "has its own [camera] (--eye, --target and --fov change it)")
        return load_scene_file(path, up, progress, cancel, proxies, ground, normal_maps)
    return scene_for_mesh(path, up or "y", progress, cancel, proxies, ground, camera,
                          normal_maps)
