"""Mesh files read as what they hold: parts, each a geometry, a world transform and the
file's material.

A glTF/GLB file (or an OBJ with its MTL, a PLY with colours, anything trimesh reads)
becomes one part per node that shows a mesh, with the node's world transform: a mesh that
several nodes show is one ``Geometry``, drawn several times. Each distinct material of the
file becomes a ``Material`` (numbered by the scene that places the file): glTF's
base-colour factor (read from the file itself, exact), its base-colour texture with the
sampler the file names (trimesh reads neither the sampler nor the exact factor), and
vertex colours. Normals are the crease-angle rule of ``gl.scene.normals`` for every file.

Bounded work: a file whose parsing or rendering would need more memory than the limit
(``SSAO_INSPECTOR_MEMORY_GB``, default 2) is refused before the work starts, with the
estimate; textures wider than MAX_TEXTURE_SIZE are scaled down. A file the loader cannot
use is one ``SceneError`` line naming it and why (a missing buffer or texture, a texture
that does not decode, a point cloud, lines only).

Conventions: texture coordinates are OpenGL's (v up from the image's bottom row; trimesh
flips glTF's); colours are linear (glTF's vertex colours are; 8-bit colours of other
formats are sRGB and decoded); ``up = "z"`` turns a Z-up file to the renderer's Y-up
(glTF is Y-up by its specification, so "y" is right for it).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from ..progress import Cancel, CancelledError, Progress, is_cancelled
from .model import Geometry, Material, Texture
from .normals import row_ids
from .primitives import mesh_geometry

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
UP_AXES = ("y", "z")
# Edges whose faces meet at less than this (degrees) are smoothed over: a scanned mesh looks
# smooth and a CAD part keeps its creases (``smooth_angle`` of a scene's mesh object).
DEFAULT_SMOOTH_ANGLE = 30.0
MEMORY_VARIABLE = "SSAO_INSPECTOR_MEMORY_GB"
DEFAULT_MEMORY_GB = 2.0
# The estimate, from peaks measured on this project's machines (2 cores, llvmpipe): the
# process before any mesh; per triangle through smoothing and upload (about 600 B measured
# at 1.3 and 2.6 M triangles); per texel, the decoded image, its RGBA copy and the GPU's
# mipmapped copy; per byte of file while trimesh parses it (a text format much more).
BASE_BYTES = 260e6
BYTES_PER_TRIANGLE = 650.0
BYTES_PER_TEXEL = 4 * (1 + 1 + 4 / 3)
PARSE_BYTES_PER_BYTE = {".obj": 12.0, ".off": 12.0, ".gltf": 4.0, ".glb": 4.0, ".ply": 6.0,
                        ".stl": 4.0}
MAX_TEXTURE_SIZE = 4096
# The window draws a geometry above PROXY_ABOVE triangles by a decimated proxy of about
# PROXY_TRIANGLES while the camera moves (quadric decimation through trimesh, with the
# fast-simplification package); references, the pixel inspector and render use the mesh.
PROXY_ABOVE = 400_000
PROXY_TRIANGLES = 150_000
_Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])  # z -> y
_GL_WRAP = {33071: "clamp", 33648: "mirror", 10497: "repeat"}
_GL_FILTER = {9728: "nearest", 9729: "linear"}
_GL_MIN_FILTER = {9728: ("nearest", False), 9729: ("linear", False),
                  9984: ("nearest", True), 9985: ("linear", True),
                  9986: ("nearest", True), 9987: ("linear", True)}


class SceneError(ValueError):
    """A scene or mesh file that cannot be used; the message names the file and the key."""


@dataclass
class Part:
    """One node's geometry, its world transform in the file, and the file's material for
    it (``id`` 0 until the scene numbers it; None where the file names none)."""

    name: str
    geometry: Geometry
    transform: np.ndarray
    material: Material | None


@dataclass
class Asset:
    path: Path
    parts: list[Part]
    notes: list[str] = field(default_factory=list)

    @property
    def triangle_count(self) -> int:
        return sum(p.geometry.triangle_count for p in self.parts)

    def bounds(self) -> np.ndarray:
        """(2, 3) the box of every part in world space."""
        corners = []
        for part in self.parts:
            m = part.transform
            world = part.geometry.positions @ m[:3, :3].T + m[:3, 3]
            corners += [world.min(axis=0), world.max(axis=0)]
        corners = np.array(corners)
        return np.stack([corners.min(axis=0), corners.max(axis=0)])


def memory_limit() -> float:
    """Bytes a file may need: ``SSAO_INSPECTOR_MEMORY_GB`` (default 2) GB."""
    text = os.environ.get(MEMORY_VARIABLE, "")
    try:
        gb = float(text) if text else DEFAULT_MEMORY_GB
    except ValueError:
        raise SceneError(f"{MEMORY_VARIABLE}={text!r}: expected a number of GB") from None
    if not gb > 0:
        raise SceneError(f"{MEMORY_VARIABLE}={text!r}: expected a positive number of GB")
    return gb * 1e9


def _gb(value: float) -> str:
    return f"{value / 1e9:.2g} GB"


# --- glTF's own JSON: what trimesh drops ------------------------------------------------
def gltf_header(path: Path) -> dict:
    """The JSON of a .gltf file, or of a .glb's first chunk."""
    data = path.read_bytes()
    try:
        if path.suffix.lower() == ".glb":
            magic, _, _ = struct.unpack_from("<4sII", data, 0)
            length, kind = struct.unpack_from("<I4s", data, 12)
            if magic != b"glTF" or kind != b"JSON":
                raise ValueError("no glTF binary header")
            return json.loads(data[20:20 + length])
        return json.loads(data)
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not a valid {path.suffix} file ({exc})") from None


def _check_gltf_files(path: Path, header: dict) -> None:
    """The files a .gltf names next to it exist, and its images decode."""
    for kind in ("buffers", "images"):
        for entry in header.get(kind, []):
            uri = entry.get("uri")
            if not isinstance(uri, str) or uri.startswith("data:"):
                continue
            file = path.parent / uri
            what = "buffer" if kind == "buffers" else "texture"
            if not file.is_file():
                raise SceneError(f"{path}: its {what} '{uri}' is missing (looked in "
                                 f"{file.parent})")
            if kind == "images":
                try:
                    with Image.open(file) as image:
                        image.verify()
                except Exception as exc:  # Pillow raises many kinds for a bad image
                    raise SceneError(f"{path}: its texture '{uri}' does not decode "
                                     f"({type(exc).__name__})") from None


def _header_primitives(header: dict) -> list[dict]:
    return [p for mesh in header.get("meshes", []) for p in mesh.get("primitives", [])]


def _gltf_material(header: dict, index: int | None) -> dict:
    """Base-colour factor, texture index, sampler and roughness of material ``index``."""
    materials = header.get("materials", [])
    if index is None or not 0 <= index < len(materials):
        return {}
    pbr = materials[index].get("pbrMetallicRoughness", {})
    out = {"factor": pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0]),
           "roughness": pbr.get("roughnessFactor", 1.0),
           "name": materials[index].get("name", f"material {index}")}
    texture = pbr.get("baseColorTexture")
    if texture is not None:
        textures = header.get("textures", [])
        t = textures[texture["index"]] if 0 <= texture.get("index", -1) < len(textures) else {}
        samplers = header.get("samplers", [])
        s = t.get("sampler")
        out["texture"] = texture.get("index")
        out["sampler"] = samplers[s] if isinstance(s, int) and 0 <= s < len(samplers) else {}
    return out


# --- reading ------------------------------------------------------------------------------
@contextlib.contextmanager
def _quiet_trimesh():
    """trimesh logs what it cannot use (a texture it drops) and goes on: the checks here
    say it instead, in one line."""
    logger = logging.getLogger("trimesh")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def _read(path: Path):
    suffix = path.suffix.lower()
    try:
        # unprocessed: processing would silently drop non-finite vertices, and the
        # vertices a file repeats are merged by the smoothing (``normals.row_ids``)
        with _quiet_trimesh():
            return trimesh.load(path, process=False)
    except FileNotFoundError as exc:
        raise SceneError(f"{path}: a file it refers to is missing ({exc})") from None
    except ImportError:  # a loader's optional helper, tried only on files it cannot parse
        raise SceneError(f"{path}: cannot read mesh (not a valid {suffix} file)") from None
    except Exception as exc:  # trimesh raises many kinds for a corrupt file
        raise SceneError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None


def _instances(path: Path, loaded) -> list[tuple[str, str, np.ndarray, object]]:
    """(node, geometry name, world transform, geometry) per node showing a geometry, in
    the order of the file's geometries."""
    if isinstance(loaded, trimesh.Scene):
        order = {name: i for i, name in enumerate(loaded.geometry)}
        found = []
        for node in loaded.graph.nodes_geometry:
            transform, name = loaded.graph[node]
            found.append((node, name, np.asarray(transform, dtype=np.float64),
                          loaded.geometry[name]))
        return sorted(found, key=lambda f: (order[f[1]], f[0]))
    return [(path.stem, path.stem, np.eye(4), loaded)]


def _no_triangles(path: Path, instances) -> SceneError:
    points = sum(len(g.vertices) for *_, g in instances if hasattr(g, "vertices"))
    lines = 0
    if path.suffix.lower() == ".obj" and path.stat().st_size < 256e6:
        lines = len(re.findall(rb"^l\s", path.read_bytes(), re.MULTILINE))
    if lines:
        what = f"only lines ({lines} line elements, {points} vertices)"
    elif points:
        what = f"a point cloud of {points} points, no faces"
    else:
        what = "nothing to draw"
    return SceneError(f"{path}: the file holds no triangles: {what}")


def _srgb_to_linear(values: np.ndarray) -> np.ndarray:
    c = np.asarray(values, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _placeholder(material) -> bool:
    """trimesh's stand-in for a file that names no material (a PLY with texture
    coordinates and no texture gets a grey 2x2 image)."""
    image = getattr(material, "image", None)
    return (isinstance(material, trimesh.visual.material.SimpleMaterial)
            and material.name in (None, "material_0")
            and (image is None or max(image.size) <= 2)
            and np.array_equal(np.asarray(material.diffuse)[:3], [102, 102, 102]))


def _texture(image: Image.Image, sampler: dict, name: str, notes: list[str]) -> Texture:
    if max(image.size) > MAX_TEXTURE_SIZE:
        notes.append(f"texture '{name}' scaled from {image.size[0]}x{image.size[1]} to at "
                     f"most {MAX_TEXTURE_SIZE}")
        with contextlib.suppress(Exception):  # a JPEG decodes at a fraction of its size
            image.draft("RGB", (MAX_TEXTURE_SIZE, MAX_TEXTURE_SIZE))
        image = image.copy()
        image.thumbnail((MAX_TEXTURE_SIZE, MAX_TEXTURE_SIZE), Image.Resampling.LANCZOS)
    min_filter, mipmaps = _GL_MIN_FILTER.get(sampler.get("minFilter"), ("linear", True))
    return Texture(
        pixels=np.asarray(image.convert("RGBA"), dtype=np.uint8),
        wrap=(_GL_WRAP.get(sampler.get("wrapS"), "repeat"),
              _GL_WRAP.get(sampler.get("wrapT"), "repeat")),
        mag_filter=_GL_FILTER.get(sampler.get("magFilter"), "linear"),
        min_filter=min_filter, mipmaps=mipmaps, name=name,
    )


def _shading(roughness: float) -> dict:
    """Blinn-Phong parameters for a PBR roughness: the highlight's strength falls and its
    spread grows with roughness (shininess 2 / r^2 - 2, the usual Blinn-Phong to GGX match),
    a fully rough surface has none."""
    r = float(np.clip(roughness, 0.05, 1.0))
    return {"specular": 0.5 * (1.0 - r), "shininess": float(np.clip(2.0 / r**2 - 2.0, 1.0, 512.0))}


class _Materials:
    """The file's materials as ``Material``s, each distinct one made once."""

    def __init__(self, path: Path, header: dict | None, notes: list[str]):
        self.path, self.header, self.notes = path, header, notes
        self.made: dict[object, Material] = {}

    def of(self, geometry, header_index: int | None):
        """A geometry's material, and its linear colours (None, or per vertex, or per
        face when ``per_face``): (material, colors, per_face)."""
        visual = geometry.visual
        colors, per_face = None, False
        gltf = self.header is not None  # glTF's colours are linear, others' sRGB
        kind = getattr(visual, "kind", None)
        if kind in ("vertex", "face"):
            rgba = np.asarray(visual.vertex_colors if kind == "vertex" else visual.face_colors)
            colors = rgba[:, :3] / 255.0 if gltf else _srgb_to_linear(rgba[:, :3])
            per_face = kind == "face"
        attributes = getattr(visual, "vertex_attributes", {}) or {}
        if "color" in attributes and len(attributes["color"]) == len(geometry.vertices):
            raw = np.asarray(attributes["color"])  # glTF's COLOR_0: float, or normalised
            scale = np.iinfo(raw.dtype).max if raw.dtype.kind in "ui" else 1.0
            colors = raw[:, :3].astype(np.float64) / scale
        material = getattr(visual, "material", None)
        if material is None or _placeholder(material):
            if colors is None:
                return None, None, False
            key = "the file's colours"
            if key not in self.made:
                self.made[key] = Material(diffuse=(1.0, 1.0, 1.0), id=0, name=key)
            return self.made[key], colors, per_face
        key = (id(material), header_index)
        if key not in self.made:
            self.made[key] = self._convert(material, header_index)
        return self.made[key], colors, per_face

    def _convert(self, material, header_index: int | None) -> Material:
        gltf = _gltf_material(self.header, header_index) if self.header else {}
        name = gltf.get("name") or getattr(material, "name", None) or "material"
        if isinstance(material, trimesh.visual.material.PBRMaterial):
            factor = gltf.get("factor")
            if factor is None:
                base = material.baseColorFactor
                factor = [1.0, 1.0, 1.0] if base is None else np.asarray(base)[:3] / 255.0
            image = material.baseColorTexture
            roughness = gltf.get("roughness", material.roughnessFactor or 1.0)
            shading = _shading(1.0 if roughness is None else roughness)
        else:  # SimpleMaterial (OBJ's MTL, a PLY's texture)
            factor = np.asarray(material.diffuse)[:3] / 255.0
            image = material.image
            glossiness = float(getattr(material, "glossiness", None) or 1.0)
            shading = {"specular": float(np.mean(np.asarray(material.specular)[:3]) / 255.0),
                       "shininess": float(np.clip(glossiness, 1.0, 512.0))}
        if "texture" in gltf and image is None:
            raise SceneError(f"{self.path}: the texture of material '{name}' does not decode")
        texture = None if image is None else \
            _texture(image, gltf.get("sampler", {}), name, self.notes)
        diffuse = tuple(float(c) for c in np.clip(np.asarray(factor, float)[:3], 0.0, 1.0))
        return Material(diffuse=diffuse, id=0, texture=texture, name=name, **shading)


def _geometry_materials(header: dict | None, loaded) -> dict[str, int | None]:
    """The glTF material index of each of trimesh's geometries: trimesh keeps the
    file's meshes and primitives in order, one geometry each."""
    if header is None or not isinstance(loaded, trimesh.Scene):
        return {}
    primitives = _header_primitives(header)
    names = list(loaded.geometry)
    if len(primitives) != len(names):
        return {}
    return {name: p.get("material") for name, p in zip(names, primitives, strict=True)}


def _estimate(path: Path, instances) -> tuple[float, str]:
    """Bytes the file's scene needs, and what it counts."""
    geometries = {name: g for _, name, _, g in instances}
    triangles = sum(len(g.faces) for g in geometries.values())
    images = {}
    for g in geometries.values():
        material = getattr(g.visual, "material", None)
        for image in (getattr(material, "baseColorTexture", None),
                      getattr(material, "image", None)):
            if isinstance(image, Image.Image):  # decoded whole once, then kept capped
                kept = min(image.size[0], MAX_TEXTURE_SIZE) * min(image.size[1], MAX_TEXTURE_SIZE)
                images[id(image)] = (kept, image.size[0] * image.size[1])
    texels = sum(kept for kept, _ in images.values())
    decoded = max((whole for _, whole in images.values()), default=0) * 4
    need = BASE_BYTES + triangles * BYTES_PER_TRIANGLE + texels * BYTES_PER_TEXEL + decoded
    what = f"{triangles:,} triangles"
    if images:
        what += f", {len(images)} texture{'s' if len(images) > 1 else ''} of " \
                f"{texels / 1e6:.1f} M texels"
    return need, what


def proxy_geometry(vertices: np.ndarray, faces: np.ndarray, smooth_angle: float,
                   notes: list[str]) -> Geometry | None:
    """A decimated stand-in of about PROXY_TRIANGLES triangles (None, with a note, when
    the decimation is not installed or fails)."""
    position = row_ids(vertices)
    used, faces = np.unique(position[faces], return_inverse=True)
    mesh = trimesh.Trimesh(vertices[used], faces.reshape(-1, 3), process=False)
    try:
        small = mesh.simplify_quadric_decimation(face_count=PROXY_TRIANGLES)
    except Exception as exc:  # ImportError without fast-simplification, or its own failure
        notes.append(f"no proxy for moving the camera ({type(exc).__name__}: {exc})")
        return None
    return mesh_geometry(small.vertices, small.faces, smooth_angle)


def read_asset(path: Path | str, smooth_angle: float = DEFAULT_SMOOTH_ANGLE, up: str = "y",
               progress: Progress | None = None, cancel: Cancel | None = None,
               proxies: bool = False) -> Asset:
    """The parts of a mesh file (see the module's docstring); SceneError if unusable.
    ``progress(done, total)`` counts the distinct geometries made (the file read is the
    first step); ``cancel`` is looked at between them (``gl.progress``). ``proxies``:
    give each untextured geometry above PROXY_ABOVE triangles a decimated proxy."""
    path = Path(path)
    steps = [0, 1]

    def step() -> None:
        if is_cancelled(cancel):
            raise CancelledError(str(path))
        if progress is not None:
            progress(*steps)
        steps[0] += 1

    if not path.is_file():
        raise SceneError(f"{path}: no such mesh file")
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise SceneError(
            f"{path}: unsupported mesh format '{path.suffix}' (use {', '.join(MESH_SUFFIXES)})"
        )
    if up not in UP_AXES:
        raise SceneError(f"{path}: up must be one of {', '.join(UP_AXES)}, got {up!r}")
    limit = memory_limit()
    parse = path.stat().st_size * PARSE_BYTES_PER_BYTE[suffix] + BASE_BYTES
    if parse > limit:
        raise SceneError(f"{path}: reading it needs about {_gb(parse)} of memory "
                         f"({path.stat().st_size / 1e6:.0f} MB of {suffix[1:].upper()}); "
                         f"the limit is {_gb(limit)} (set {MEMORY_VARIABLE} to change it)")
    step()
    header = gltf_header(path) if suffix in (".gltf", ".glb") else None
    if header is not None:
        _check_gltf_files(path, header)
    loaded = _read(path)
    instances = _instances(path, loaded)
    meshes = [i for i in instances if isinstance(i[3], trimesh.Trimesh) and len(i[3].faces)]
    if not meshes:
        raise _no_triangles(path, instances)
    notes = []
    skipped = len(instances) - len(meshes)
    if skipped:
        notes.append(f"{skipped} part{'s' if skipped > 1 else ''} without triangles "
                     "(points or lines) left out")
    need, what = _estimate(path, meshes)
    if need > limit:
        raise SceneError(f"{path}: needs about {_gb(need)} of memory ({what}); the limit is "
                         f"{_gb(limit)} (set {MEMORY_VARIABLE} to change it)")
    materials = _Materials(path, header, notes)
    header_materials = _geometry_materials(header, loaded)
    made: dict[str, tuple[Geometry, Material | None]] = {}
    parts = []
    turn = _Z_UP if up == "z" else np.eye(4)
    big = {name for _, name, _, g in meshes if len(g.faces) > PROXY_ABOVE} if proxies else ()
    steps[1] = 2 + len({name for _, name, _, _ in meshes}) + len(big)
    step()
    for node, name, transform, mesh in meshes:
        if name not in made:
            bad = int(np.count_nonzero(~np.isfinite(mesh.vertices).all(axis=1)))
            if bad:
                raise SceneError(f"{path}: {bad} vertices have NaN or infinite coordinates")
            material, colors, per_face = materials.of(mesh, header_materials.get(name))
            uv = getattr(mesh.visual, "uv", None)
            uvs = None if material is None or material.texture is None or uv is None \
                or len(uv) != len(mesh.vertices) else np.asarray(uv, dtype=np.float64)
            vertices, faces = mesh.vertices, mesh.faces
            if per_face:  # a colour per face: each face's corners carry it
                vertices = vertices[faces].reshape(-1, 3)
                faces = np.arange(len(vertices)).reshape(-1, 3)
                colors = np.repeat(colors, 3, axis=0)
                uvs = None if uvs is None else uvs[mesh.faces].reshape(-1, 2)
            geometry = mesh_geometry(vertices, faces, smooth_angle, uvs=uvs, colors=colors)
            if proxies and geometry.triangle_count > PROXY_ABOVE:
                if uvs is None and colors is None:
                    step()
                    geometry.proxy = proxy_geometry(np.asarray(vertices, dtype=np.float64),
                                                    np.asarray(faces), smooth_angle, notes)
                    if geometry.proxy is not None:  # drawn relative to the same centre
                        geometry.proxy.centre = geometry.centre
                else:
                    notes.append(f"no proxy for '{name}' (textured or coloured): the camera "
                                 "moves it whole")
            made[name] = (geometry, material)
            step()
        geometry, material = made[name]
        parts.append(Part(node, geometry, turn @ transform, material))
    return Asset(path, parts, notes)
