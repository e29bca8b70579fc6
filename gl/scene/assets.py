"""Mesh files read as what they hold: parts, each a geometry, a world transform and the
file's material.

A glTF/GLB file (or an OBJ with its MTL, a PLY with colours, anything trimesh reads)
becomes one part per node that shows a mesh, with the node's world transform: a mesh that
several nodes show is one ``Geometry``, drawn several times. trimesh reads the geometry; a
glTF's materials, images and cameras are read from its own JSON (``gl.scene.gltf``):
factors, alpha mode and cutoff, doubleSided, the specular-glossiness extension, texture
transforms, normal maps. Each image becomes one ``Texture`` per sampler, shared by every
material that uses it; each glTF material one ``Material`` (the scene numbers them by
content). Back faces: a glTF material's doubleSided decides ("flip" or "cull"); the other
formats are double-sided ("flip"); a double-sided face at the corners of an earlier one is
drawn once. Normals are the crease-angle rule of ``gl.scene.normals`` for every file.

Bounded work: a file whose parsing or rendering would need more memory than the limit
(``SSAO_INSPECTOR_MEMORY_GB``, default 2) is refused before the work starts, with the
estimate (each image counted once); textures wider than MAX_TEXTURE_SIZE are scaled down.
A file the loader cannot use is one ``SceneError`` line naming it and the part (a missing
or cut-short buffer, an accessor past its buffer, a texture missing or not decoding, a
point cloud, lines only); a part not used (a normal map with normal maps off) is not read.

Conventions: texture coordinates are OpenGL's (v up from the image's bottom row; trimesh
flips glTF's); colours are linear (glTF's vertex colours are; 8-bit colours of other
formats are sRGB and decoded); ``up = "z"`` turns a Z-up file to the renderer's Y-up
(glTF is Y-up by its specification, so "y" is right for it: "z" gets a note).
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from ..progress import Cancel, CancelledError, Progress, is_cancelled
from .gltf import GltfCamera, GltfError, GltfFile, material_name, primitive_materials
from .gltf import cameras as gltf_cameras
from .gltf import material as gltf_material
from .model import Geometry, Material, Texture
from .normals import row_ids
from .primitives import mesh_geometry
from .wavefront import MtlMaterial, ObjText, read_obj_text

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
UP_AXES = ("y", "z")
# Edges whose faces meet at less than this (degrees) are smoothed over: a scanned mesh looks
# smooth and a CAD part keeps its creases (``smooth_angle`` of a scene's mesh object).
DEFAULT_SMOOTH_ANGLE = 30.0
MEMORY_VARIABLE = "SSAO_INSPECTOR_MEMORY_GB"
DEFAULT_MEMORY_GB = 2.0
# The estimate, from peaks measured on this project's machines (2 cores, llvmpipe): the
# process before any mesh; per triangle through smoothing and upload (about 600 B measured
# at 1.3 and 2.6 M triangles); per texel of a texture trimesh decoded (OBJ, PLY), its
# image, the texture's copy and the GPU's mipmapped RGBA copy; per texel of a glTF's
# texture, the GPU's copy alone (its decoded copy is dropped once uploaded, one texture at
# a time, and the file's encoded bytes are kept: counted as they are), plus the largest
# image in flight (decoded, converted, padded to RGBA); per byte of file while trimesh
# parses it (a text format much more). The sum is taken MARGIN times: peaks vary by a few
# percent from run to run (llvmpipe's threads, the allocator).
BASE_BYTES = 280e6
BYTES_PER_TRIANGLE = 800.0
MARGIN = 1.1
BYTES_PER_TEXEL = 4 * (1 + 1 + 4 / 3)
GPU_BYTES_PER_TEXEL = 4 * 4 / 3
IN_FLIGHT_BYTES_PER_TEXEL = 12.0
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


NORMAL_SOURCES = ("crease", "file")
TEXTURE_ENCODINGS = ("srgb", "linear")


@dataclass(frozen=True)
class MeshOptions:
    """How a scene reads one mesh file, beyond its geometry (a scene's mesh object's keys).

    ``normals``: "crease" (the crease-angle rule, every file alike) or
    "file" (the normals the file stores, where it has them: what a renderer that reads them
    draws, the CS5625 framework among them). ``texture_encoding``: "srgb" (a base colour's
    texels are sRGB-encoded and decoded to linear, as glTF specifies) or "linear" (used as
    they are, as renderers of the assignment's time did). ``mipmaps``: minify textures
    through mipmaps (else linear filtering of the full image, which aliases far away).
    ``back_faces``: the rule of every part's material (``Material.back_faces``), None for
    the file's own."""

    normals: str = "crease"
    texture_encoding: str = "srgb"
    mipmaps: bool = True
    back_faces: str | None = None


@dataclass
class Part:
    """One node's geometry, its world transform in the file, and the file's material for
    it (``id`` 0 until the scene numbers it; None where the file names none)."""

    name: str
    geometry: Geometry
    transform: np.ndarray
    material: Material | None
    # the file's object it belongs to (an OBJ's ``o``, whose materials are parts of their
    # own; a glTF node's name): what a scene's per-part settings name
    group: str | None = None


@dataclass
class Asset:
    path: Path
    parts: list[Part]
    notes: list[str] = field(default_factory=list)
    # the back-face rule of a part the file gives no material (Material.back_faces)
    back_faces: str = "flip"
    # a glTF's perspective cameras, their matrices in the asset's coordinates (turned as
    # its parts are)
    cameras: list[GltfCamera] = field(default_factory=list)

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
    # an OBJ's objects (``o``) are parts of their own, each material of one a part of it,
    # as renderers that read the format (the CS5625 framework) make them
    split = {"split_objects": True} if suffix == ".obj" else {}
    try:
        # unprocessed: processing would silently drop non-finite vertices, and the
        # vertices a file repeats are merged by the smoothing (``normals.row_ids``)
        with _quiet_trimesh():
            return trimesh.load(path, process=False, **split)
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
    if not instances:  # trimesh made nothing of the file at all: not a mesh of its kind
        return SceneError(f"{path}: cannot read mesh (no geometry found in this "
                          f"{path.suffix.lower()} file)")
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


def _unique_faces(vertices: np.ndarray, faces: np.ndarray, transform: np.ndarray | None,
                  seen: list[np.ndarray]) -> tuple[np.ndarray, int]:
    """The faces without those at the same three corner positions (either winding) as an
    earlier one: of this geometry, or (``transform`` given: the geometry's one node) of the
    geometries before it, whose corner keys ``seen`` collects. And how many were left out."""
    v = np.asarray(vertices, dtype=np.float64)
    if transform is not None:
        v = v @ transform[:3, :3].T + transform[:3, 3]
    corners = np.ascontiguousarray(v[np.asarray(faces)] + 0.0)  # -0.0 and 0.0 are one
    rows = corners.view(np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8")]))[..., 0]
    keys = np.ascontiguousarray(np.sort(rows, axis=1)).view(np.dtype((np.void, 72)))[:, 0]
    _, first = np.unique(keys, return_index=True)
    keep = np.zeros(len(keys), dtype=bool)
    keep[first] = True
    if transform is not None and seen:
        keep &= ~np.isin(keys, np.concatenate(seen))
        seen.append(keys[keep])
    elif transform is not None:
        seen.append(keys[keep])
    dropped = int(len(keys) - keep.sum())
    return (np.asarray(faces)[keep], dropped) if dropped else (faces, 0)


def _short_faces(path: Path) -> int:
    """Faces of an OBJ with fewer than three corners (trimesh drops them without a word)."""
    if path.suffix.lower() != ".obj" or path.stat().st_size > 256e6:
        return 0
    faces = re.findall(rb"^f[ \t]+([^\n#]*)", path.read_bytes(), re.MULTILINE)
    return sum(1 for f in faces if len(f.split()) < 3)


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


def _decoded(image: Image.Image, alpha: bool) -> np.ndarray:
    """An image as the texture keeps it: at most MAX_TEXTURE_SIZE wide, RGBA or RGB."""
    if max(image.size) > MAX_TEXTURE_SIZE:
        with contextlib.suppress(Exception):  # a JPEG decodes at a fraction of its size
            image.draft("RGB", (MAX_TEXTURE_SIZE, MAX_TEXTURE_SIZE))
        image = image.copy()
        image.thumbnail((MAX_TEXTURE_SIZE, MAX_TEXTURE_SIZE), Image.Resampling.LANCZOS)
    return np.asarray(image.convert("RGBA" if alpha else "RGB"), dtype=np.uint8)


def _texture(image: Image.Image, sampler: dict, name: str, notes: list[str],
             srgb: bool = True, alpha: bool = True, encoded: bytes | None = None,
             mipmaps: bool = True) -> Texture:
    """The image as a Texture: RGBA, or RGB where no material reads its alpha (a quarter
    less memory). With the file's ``encoded`` image, the texture can decode it again (and
    forget the decoded one once the GPU has it). Without ``mipmaps`` it is minified by
    linear filtering of the whole image, whatever the sampler says."""
    if max(image.size) > MAX_TEXTURE_SIZE:
        notes.append(f"texture '{name}' scaled from {image.size[0]}x{image.size[1]} to at "
                     f"most {MAX_TEXTURE_SIZE}")
    min_filter, mipmapped = _GL_MIN_FILTER.get(sampler.get("minFilter"), ("linear", True))
    if not mipmaps:
        min_filter, mipmapped = "linear", False

    def decode() -> np.ndarray:
        return _decoded(Image.open(io.BytesIO(encoded)), alpha)

    return Texture(
        _decoded(image, alpha),
        wrap=(_GL_WRAP.get(sampler.get("wrapS"), "repeat"),
              _GL_WRAP.get(sampler.get("wrapT"), "repeat")),
        mag_filter=_GL_FILTER.get(sampler.get("magFilter"), "linear"),
        min_filter=min_filter, mipmaps=mipmapped, name=name, srgb=srgb,
        decode=None if encoded is None else decode,
    )


def _shading(roughness: float) -> dict:
    """Blinn-Phong parameters for a PBR roughness: the highlight's strength falls and its
    spread grows with roughness (shininess 2 / r^2 - 2, the usual Blinn-Phong to GGX match),
    a fully rough surface has none."""
    r = float(np.clip(roughness, 0.05, 1.0))
    return {"specular": 0.5 * (1.0 - r), "shininess": float(np.clip(2.0 / r**2 - 2.0, 1.0, 512.0))}


def _linear_colors(geometry, gltf: bool) -> tuple[np.ndarray | None, bool]:
    """A geometry's linear colours (None, or per vertex, or per face when ``per_face``)."""
    visual = geometry.visual
    colors, per_face = None, False
    kind = getattr(visual, "kind", None)
    if kind in ("vertex", "face"):
        rgba = np.asarray(visual.vertex_colors if kind == "vertex" else visual.face_colors)
        colors = rgba[:, :3] / 255.0 if gltf else _srgb_to_linear(rgba[:, :3])
        per_face = kind == "face"
    attributes = getattr(visual, "vertex_attributes", {}) or {}
    if "color" in attributes and len(attributes["color"]) == len(geometry.vertices):
        raw = np.asarray(attributes["color"])  # glTF's COLOR_0: float, or normalised
        scale = np.iinfo(raw.dtype).max if raw.dtype.kind in "ui" else 1.0
        colors, per_face = raw[:, :3].astype(np.float64) / scale, False
    return colors, per_face


def _uv_transform(uvs: np.ndarray, matrix) -> np.ndarray:
    """OpenGL-convention texture coordinates through a glTF texture transform (which acts
    on glTF's convention, v down from the image's top)."""
    m = np.asarray(matrix, dtype=np.float64)
    u, v = uvs[:, 0], 1.0 - uvs[:, 1]
    out = np.stack([m[0, 0] * u + m[0, 1] * v + m[0, 2],
                    1.0 - (m[1, 0] * u + m[1, 1] * v + m[1, 2])], axis=1)
    return out


class _Materials:
    """The file's materials as ``Material``s, each distinct one made once, and each image
    made a ``Texture`` once (per sampler), however many materials use it."""

    def __init__(self, path: Path, gltf: GltfFile | None, notes: list[str],
                 normal_maps: bool = True, obj: ObjText | None = None,
                 options: MeshOptions = MeshOptions()):
        self.path, self.gltf, self.notes = path, gltf, notes
        self.normal_maps = normal_maps
        self.obj = obj
        self.options = options
        self.srgb = options.texture_encoding == "srgb"  # of base colours (normal maps: never)
        self.made: dict[object, tuple[Material, tuple | None]] = {}
        self.textures: dict[object, Texture] = {}
        # the rule for a part the file gives no material: glTF's default material is
        # single-sided; the mesh formats have no notion of sides (drawn double-sided)
        self.back_faces = options.back_faces or ("cull" if gltf is not None else "flip")

    def of(self, geometry, header_index: int | None):
        """A geometry's material, its linear colours (None, or per vertex, or per face
        when ``per_face``) and its texture transform: (material, colors, per_face,
        transform)."""
        colors, per_face = _linear_colors(geometry, self.gltf is not None)
        if colors is not None and not np.isfinite(colors).all():
            bad = int(np.count_nonzero(~np.isfinite(colors).all(axis=1)))
            self.notes.append(f"{bad} {'face' if per_face else 'vertex'} colours are NaN or "
                              "infinite: drawn white")
            colors = np.where(np.isfinite(colors), colors, 1.0)
        if self.gltf is not None:
            if header_index is None:
                return self._colours_only(colors), colors, per_face, None
            key = ("gltf", header_index)
            if key not in self.made:
                self.made[key] = self._from_gltf(header_index)
            material, transform = self.made[key]
            return material, colors, per_face, transform
        material = getattr(geometry.visual, "material", None)
        if material is None or _placeholder(material):
            return self._colours_only(colors), colors, per_face, None
        key = id(material)
        if key not in self.made:
            self.made[key] = (self._from_trimesh(material), None)
        return self.made[key][0], colors, per_face, None

    def _colours_only(self, colors) -> Material | None:
        if colors is None:
            return None
        key = "the file's colours"
        if key not in self.made:
            self.made[key] = (Material(diffuse=(1.0, 1.0, 1.0), id=0, name=key,
                                       back_faces=self.back_faces), None)
        return self.made[key][0]

    def _texture(self, key, image_of, sampler: dict, name: str, srgb: bool,
                 alpha: bool = True, encoded=None) -> Texture:
        key = (key, srgb, alpha)
        if key not in self.textures:
            self.textures[key] = _texture(image_of(), sampler, name, self.notes, srgb, alpha,
                                          None if encoded is None else encoded(),
                                          self.options.mipmaps)
        return self.textures[key]

    def _from_gltf(self, index: int) -> tuple[Material, tuple | None]:
        try:
            spec = gltf_material(self.gltf, index)
            texture = None
            if spec.base is not None:
                ref = spec.base
                texture = self._texture(("gltf", ref.image, ref.sampler_key),
                                        lambda: self.gltf.image(ref.image), ref.sampler,
                                        self.gltf.image_name(ref.image), self.srgb,
                                        alpha=spec.alpha_mode != "opaque",
                                        encoded=lambda: self.gltf.encoded(ref.image))
        except GltfError as exc:
            raise SceneError(f"{self.path}: {material_name(self.gltf.header, index)}: "
                             f"{exc}") from None
        bumps = None
        if self.normal_maps and spec.normal is not None:
            ref = spec.normal
            try:
                bumps = self._texture(("gltf", ref.image, ref.sampler_key),
                                      lambda: self.gltf.image(ref.image), ref.sampler,
                                      self.gltf.image_name(ref.image), False, alpha=False,
                                      encoded=lambda: self.gltf.encoded(ref.image))
            except GltfError as exc:
                raise SceneError(f"{self.path}: {material_name(self.gltf.header, index)}: "
                                 f"its normal map: {exc} (--no-normal-maps reads the file "
                                 "without them)") from None
        self.notes.extend(spec.notes)
        alpha = float(np.clip(spec.factor[3], 0.0, 1.0))
        material = Material(
            diffuse=tuple(float(c) for c in np.clip(spec.factor[:3], 0.0, 1.0)), id=0,
            texture=texture, name=spec.name,
            back_faces=self.options.back_faces or ("flip" if spec.double_sided else "cull"),
            alpha_mode=spec.alpha_mode, alpha_cutoff=spec.alpha_cutoff, alpha=alpha,
            normal_texture=bumps, normal_scale=spec.normal_scale, **_shading(spec.roughness))
        return material, None if spec.base is None else spec.base.transform

    def _from_library(self, entry: MtlMaterial) -> Material:
        """An OBJ's material as its .mtl library writes it: Kd, Ks (their mean: the
        highlight is grey), Ns, and map_Kd read from the path relative to the library (a
        texture that cannot be read is a note, and the material is drawn without it)."""
        texture = None
        path = entry.texture_path
        if path is not None:
            where = f"{entry.library.name}: material '{entry.name}': its texture " \
                    f"'{entry.texture}' ({path})"
            try:
                image = Image.open(path)
                image.load()
            except FileNotFoundError:
                self.notes.append(f"{where} is missing: drawn without it")
            except (OSError, ValueError, Image.DecompressionBombError) as exc:
                self.notes.append(f"{where} cannot be read ({type(exc).__name__}: {exc}): "
                                  "drawn without it")
            else:
                # an OBJ's material has no alpha mode: the texture is kept RGB
                texture = self._texture(("file", path.resolve()), lambda: image, {},
                                        entry.texture, self.srgb, alpha=False)
        specular = 0.0 if entry.specular is None else float(np.mean(entry.specular))
        shininess = 1.0 if entry.shininess is None else float(np.clip(entry.shininess, 1.0,
                                                                         512.0))
        diffuse = (0.8, 0.8, 0.8) if entry.diffuse is None else entry.diffuse
        return Material(diffuse=tuple(float(np.clip(c, 0.0, 1.0)) for c in diffuse), id=0,
                        texture=texture, name=entry.name, back_faces=self.back_faces,
                        specular=float(np.clip(specular, 0.0, 1.0)), shininess=shininess)

    def _from_trimesh(self, material) -> Material:
        name = getattr(material, "name", None) or "material"
        if self.obj is not None and name in self.obj.materials:
            return self._from_library(self.obj.materials[name])
        if isinstance(material, trimesh.visual.material.PBRMaterial):
            base = material.baseColorFactor
            factor = [1.0, 1.0, 1.0] if base is None else np.asarray(base)[:3] / 255.0
            image = material.baseColorTexture
            shading = _shading(material.roughnessFactor or 1.0)
        else:  # SimpleMaterial (OBJ's MTL, a PLY's texture)
            factor = np.asarray(material.diffuse)[:3] / 255.0
            image = material.image
            glossiness = float(getattr(material, "glossiness", None) or 1.0)
            shading = {"specular": float(np.mean(np.asarray(material.specular)[:3]) / 255.0),
                       "shininess": float(np.clip(glossiness, 1.0, 512.0))}
        texture = None if image is None else \
            self._texture(("image", id(image)), lambda: image, {}, name, self.srgb)
        diffuse = tuple(float(c) for c in np.clip(np.asarray(factor, float)[:3], 0.0, 1.0))
        return Material(diffuse=diffuse, id=0, texture=texture, name=name,
                        back_faces=self.back_faces, **shading)


def _geometry_materials(header: dict | None, loaded) -> dict[str, int | None]:
    """The glTF material index of each of trimesh's geometries: trimesh keeps the
    file's meshes and primitives in order, one geometry each."""
    if header is None or not isinstance(loaded, trimesh.Scene):
        return {}
    primitives = primitive_materials(header)
    names = list(loaded.geometry)
    if len(primitives) != len(names):
        return {}
    return dict(zip(names, primitives, strict=True))


def _estimate(path: Path, instances, gltf: GltfFile | None,
              header_materials: dict[str, int | None],
              normal_maps: bool = True, obj: ObjText | None = None) -> tuple[float, str]:
    """Bytes the file's scene needs, and what it counts: each image the materials use
    counted once (the materials share it)."""
    geometries = {name: g for _, name, _, g in instances}
    triangles = sum(len(g.faces) for g in geometries.values())
    images = {}  # key -> (texels kept, texels decoded, bytes kept per texel, encoded bytes)

    def count(key, size, per_texel=BYTES_PER_TEXEL, encoded=0) -> None:
        kept = min(size[0], MAX_TEXTURE_SIZE) * min(size[1], MAX_TEXTURE_SIZE)
        images[key] = (kept, size[0] * size[1], per_texel, encoded)

    if gltf is not None:
        for name in geometries:
            index = header_materials.get(name)
            if index is None:
                continue
            try:
                spec = gltf_material(gltf, index)
                for ref in (spec.base, spec.normal if normal_maps else None):
                    if ref is not None:
                        count(ref.image, gltf.image_size(ref.image), GPU_BYTES_PER_TEXEL,
                              len(gltf.encoded(ref.image)))
            except GltfError:
                continue  # said when the material is made, with what uses the image
    else:
        for g in geometries.values():
            material = getattr(g.visual, "material", None)
            entry = None if obj is None else obj.materials.get(getattr(material, "name", None))
            if entry is not None:  # read from the library's path (its header: the size)
                if entry.texture_path is not None:
                    with contextlib.suppress(OSError, ValueError, Image.DecompressionBombError), \
                            Image.open(entry.texture_path) as image:
                        count(("file", entry.texture_path.resolve()), image.size)
                continue
            for image in (getattr(material, "baseColorTexture", None),
                          getattr(material, "image", None)):
                if isinstance(image, Image.Image):  # decoded whole once, then kept capped
                    count(id(image), image.size)
    texels = sum(kept for kept, *_ in images.values())
    kept = sum(k * per_texel + encoded for k, _, per_texel, encoded in images.values())
    in_flight = max((whole for _, whole, *_ in images.values()), default=0) * \
        IN_FLIGHT_BYTES_PER_TEXEL
    need = MARGIN * (BASE_BYTES + triangles * BYTES_PER_TRIANGLE + kept + in_flight)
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


def _file_normals(mesh: trimesh.Trimesh) -> np.ndarray | None:
    """The per-vertex normals the file stores (trimesh keeps what it read in its cache;
    asking ``vertex_normals`` of a mesh without them would compute some), unit; None
    where the file has none or they are not usable (wrong count, zero or not finite)."""
    if "vertex_normals" not in getattr(mesh, "_cache", {}):
        return None
    normals = np.asarray(mesh.vertex_normals, dtype=np.float64)
    if normals.shape != (len(mesh.vertices), 3):
        return None
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    if not (np.all(np.isfinite(length)) and np.all(length > 0)):
        return None
    return normals / length


def read_asset(path: Path | str, smooth_angle: float = DEFAULT_SMOOTH_ANGLE, up: str = "y",
               progress: Progress | None = None, cancel: Cancel | None = None,
               proxies: bool = False, normal_maps: bool = True,
               options: MeshOptions | None = None) -> Asset:
    """The parts of a mesh file (see the module's docstring); SceneError if unusable.
    ``progress(done, total)`` counts the distinct geometries made (the file read is the
    first step); ``cancel`` is looked at between them (``gl.progress``). ``proxies``:
    give each untextured geometry above PROXY_ABOVE triangles a decimated proxy.
    ``normal_maps``: read a glTF's normal maps (tangents are made for their surfaces).
    ``options``: the normals, textures and back faces a scene asks for (``MeshOptions``)."""
    path = Path(path)
    options = options or MeshOptions()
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
    gltf = None
    notes = []
    if suffix in (".gltf", ".glb"):
        try:
            gltf = GltfFile(path)
            gltf.check_buffers()
        except GltfError as exc:
            raise SceneError(f"{path}: {exc}") from None
        notes += gltf.extension_notes()
        if up == "z":
            notes.append("glTF is Y-up by its specification: read as Z-up (--up z), it is "
                         "turned on its side")
    loaded = _read(path)
    obj = read_obj_text(path) if suffix == ".obj" else None
    if obj is not None:
        notes += obj.notes
    instances = _instances(path, loaded)
    meshes = [i for i in instances if isinstance(i[3], trimesh.Trimesh) and len(i[3].faces)]
    if not meshes:
        raise _no_triangles(path, instances)
    short = _short_faces(path)
    if short:
        notes.append(f"{short} face{'s' if short > 1 else ''} with fewer than 3 corners left "
                     "out")
    skipped = len(instances) - len(meshes)
    if skipped:
        notes.append(f"{skipped} part{'s' if skipped > 1 else ''} without triangles "
                     "(points or lines) left out")
    header_materials = _geometry_materials(None if gltf is None else gltf.header, loaded)
    need, what = _estimate(path, meshes, gltf, header_materials, normal_maps, obj)
    if need > limit:
        raise SceneError(f"{path}: needs about {_gb(need)} of memory ({what}); the limit is "
                         f"{_gb(limit)} (set {MEMORY_VARIABLE} to change it)")
    materials = _Materials(path, gltf, notes, normal_maps, obj, options)
    # an OBJ object's part is named after it, where it has one material (one part)
    groups = {name: obj.object_of(name) if obj is not None else node
              for node, name, _, _ in meshes}
    per_group = {}
    for group in groups.values():
        per_group[group] = per_group.get(group, 0) + 1
    made: dict[str, tuple[Geometry, Material | None] | None] = {}
    parts = []
    turn = _Z_UP if up == "z" else np.eye(4)
    big = {name for _, name, _, g in meshes if len(g.faces) > PROXY_ABOVE} if proxies else ()
    # faces of double-sided geometries shown by one node each, world space: a face that one
    # of them repeats from another is drawn once (an OBJ group copied into another)
    shows = {}
    for _, name, transform, _ in meshes:
        shows.setdefault(name, []).append(transform)
    shown_once = {name: t[0] for name, t in shows.items() if len(t) == 1}
    seen_faces: list[np.ndarray] = []
    steps[1] = 2 + len({name for _, name, _, _ in meshes}) + len(big)
    step()
    for node, name, transform, mesh in meshes:
        if name not in made:
            bad = int(np.count_nonzero(~np.isfinite(mesh.vertices).all(axis=1)))
            if bad:
                raise SceneError(f"{path}: {bad} vertices have NaN or infinite coordinates")
            material, colors, per_face, uv_transform = \
                materials.of(mesh, header_materials.get(name))
            uv = getattr(mesh.visual, "uv", None)
            textured = material is not None and (material.texture is not None
                                                 or material.normal_texture is not None)
            uvs = None if not textured or uv is None \
                or len(uv) != len(mesh.vertices) else np.asarray(uv, dtype=np.float64)
            if uvs is not None and uv_transform is not None:
                uvs = _uv_transform(uvs, uv_transform)
            vertices, faces = mesh.vertices, mesh.faces
            stored = _file_normals(mesh) if options.normals == "file" else None
            if options.normals == "file" and stored is None:
                notes.append(f"'{name}' has no usable normals in the file: crease-angle "
                             "normals")
            if per_face:  # a colour per face: each face's corners carry it
                vertices = vertices[faces].reshape(-1, 3)
                stored = None if stored is None else stored[faces].reshape(-1, 3)
                faces = np.arange(len(vertices)).reshape(-1, 3)
                colors = np.repeat(colors, 3, axis=0)
                uvs = None if uvs is None else uvs[mesh.faces].reshape(-1, 2)
            sides = material.back_faces if material is not None else materials.back_faces
            if sides == "flip":  # drawn from both sides: a face twice is one face too many
                placed = shown_once.get(name)  # its node's transform, if only one shows it
                faces, twins = _unique_faces(vertices, faces, placed, seen_faces)
                if len(faces) == 0:  # all of it repeats another part
                    notes.append(f"'{name}' repeats another part face for face: drawn once")
                    made[name] = None
                    step()
                    continue
                if twins:
                    notes.append(f"'{name}': {twins} faces repeat another at the same corners "
                                 "(a sheet modelled once per side, or a part copied): drawn "
                                 "once, from both sides")
            bumpy = material is not None and material.normal_texture is not None
            if bumpy and uvs is None:
                notes.append(f"'{name}' has a normal map but no texture coordinates: drawn "
                             "without it")
            geometry = mesh_geometry(vertices, faces, smooth_angle, uvs=uvs, colors=colors,
                                     tangents=bumpy, normals=stored)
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
        if made[name] is None:
            continue
        geometry, material = made[name]
        group = groups[name]
        own = group if obj is not None and group is not None and per_group[group] == 1 \
            else node
        parts.append(Part(own, geometry, turn @ transform, material, group or node))
    views = []
    if gltf is not None:
        found, camera_notes = gltf_cameras(gltf.header)
        notes += camera_notes
        views = [replace(c, matrix=turn @ c.matrix) for c in found]
    return Asset(path, parts, list(dict.fromkeys(notes)), materials.back_faces, views)
