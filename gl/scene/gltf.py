"""What a glTF file says that trimesh drops or changes, read from its own JSON: materials
(factors, alpha mode and cutoff, double-sidedness, the specular-glossiness extension,
texture transforms, normal maps), the images they use (decoded here, once per image),
cameras, and the checks that name the broken part of a bad file.

trimesh still reads the geometry (accessors, nodes, transforms); this module reads only
what decides how a surface is drawn. Names used in messages: ``images[3] 'wall.jpg'``,
``buffers[0] 'scene.bin'``, ``accessors[12]``, ``materials[5] 'leaves'``.
"""

from __future__ import annotations

import base64
import io
import json
import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

# Extensions this loader follows (what they change is drawn), and those trimesh decodes
# for it (geometry, image formats). Any other one the file uses gets a note naming it.
FOLLOWED = ("KHR_materials_pbrSpecularGlossiness", "KHR_texture_transform")
DECODED_BY_TRIMESH = ("KHR_mesh_quantization", "KHR_draco_mesh_compression",
                      "EXT_texture_webp", "KHR_materials_emissive_strength")
_COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_TYPE_COUNT = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9,
               "MAT4": 16}


class GltfError(ValueError):
    """A part of a glTF file that cannot be used; the message names the part."""


def read_header(path: Path) -> tuple[dict, bytes | None]:
    """The JSON of a .gltf file, or of a .glb's first chunk, and a .glb's binary chunk."""
    data = path.read_bytes()
    try:
        if path.suffix.lower() == ".glb":
            magic, _, _ = struct.unpack_from("<4sII", data, 0)
            length, kind = struct.unpack_from("<I4s", data, 12)
            if magic != b"glTF" or kind != b"JSON":
                raise ValueError("no glTF binary header")
            header = json.loads(data[20:20 + length])
            binary = None
            start = 20 + length
            if start + 8 <= len(data):
                size, kind = struct.unpack_from("<I4s", data, start)
                if kind == b"BIN\x00":
                    binary = data[start + 8:start + 8 + size]
            return _checked_json(header), binary
        return _checked_json(json.loads(data)), None
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise GltfError(f"not a valid {path.suffix} file ({exc})") from None


def _checked_json(header) -> dict:
    if not isinstance(header, dict):
        raise ValueError("its JSON is not an object")
    return header


def _name(kind: str, index: int, entry: dict) -> str:
    label = entry.get("uri") if kind in ("images", "buffers") else entry.get("name")
    if kind == "buffers" and label is None:
        return f"buffers[{index}] (the binary chunk)"
    if isinstance(label, str) and label.startswith("data:"):
        return f"{kind}[{index}] (embedded)"
    return f"{kind}[{index}]" + (f" '{label}'" if isinstance(label, str) else "")


def _entry(header: dict, kind: str, index, what: str) -> dict:
    entries = header.get(kind, [])
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(entries):
        raise GltfError(f"{what} names {kind}[{index}], which the file does not have "
                        f"({len(entries)} {kind})")
    entry = entries[index]
    if not isinstance(entry, dict):
        raise GltfError(f"{kind}[{index}] is not a JSON object")
    return entry


class GltfFile:
    """A glTF file's JSON, its buffers' sizes checked, and its images read on demand."""

    def __init__(self, path: Path):
        self.path = path
        self.header, self.binary = read_header(path)

    # --- buffers and accessors: a truncated or inconsistent file is named here ----------
    def _buffer_size(self, index: int) -> int:
        buffer = _entry(self.header, "buffers", index, "a bufferView")
        uri = buffer.get("uri")
        name = _name("buffers", index, buffer)
        if uri is None:
            if self.binary is None:
                raise GltfError(f"{name} has no uri and the file no binary chunk")
            return len(self.binary)
        if not isinstance(uri, str):
            raise GltfError(f"{name}: its uri is not a string")
        if uri.startswith("data:"):
            return len(_data_uri(uri, name))
        file = self.path.parent / uri
        if not file.is_file():
            raise GltfError(f"its buffer '{uri}' is missing (looked in {file.parent})")
        return file.stat().st_size

    def check_buffers(self) -> None:
        """Every buffer as long as the file says, every bufferView inside its buffer and
        every accessor inside its bufferView."""
        sizes = {}
        for i, buffer in enumerate(self.header.get("buffers", [])):
            size = self._buffer_size(i)
            wanted = buffer.get("byteLength", 0) if isinstance(buffer, dict) else 0
            if isinstance(wanted, int) and size < wanted:
                raise GltfError(f"{_name('buffers', i, buffer)} holds {size:,} bytes, the "
                                f"file says {wanted:,} (the file is cut short)")
            sizes[i] = size
        views = self.header.get("bufferViews", [])
        for i, view in enumerate(views):
            where = f"bufferViews[{i}]"
            buffer = view.get("buffer")
            if buffer not in sizes:
                raise GltfError(f"{where} names buffers[{buffer}], which the file does not "
                                "have")
            end = view.get("byteOffset", 0) + view.get("byteLength", 0)
            if end > sizes[buffer]:
                raise GltfError(f"{where} ends at byte {end:,}, past the end of "
                                f"{_name('buffers', buffer, self.header['buffers'][buffer])} "
                                f"({sizes[buffer]:,} bytes)")
        for i, accessor in enumerate(self.header.get("accessors", [])):
            if "bufferView" not in accessor:
                continue  # all zeros (or sparse, or draco): nothing to read past
            view = _entry(self.header, "bufferViews", accessor["bufferView"],
                          f"accessors[{i}]")
            size = _COMPONENT_BYTES.get(accessor.get("componentType"), 4) * \
                _TYPE_COUNT.get(accessor.get("type"), 1)
            stride = view.get("byteStride") or size
            count = accessor.get("count", 0)
            end = accessor.get("byteOffset", 0) + (stride * (count - 1) + size if count else 0)
            if end > view.get("byteLength", 0):
                raise GltfError(f"accessors[{i}] ({count:,} x {accessor.get('type')}) ends at "
                                f"byte {end:,} of bufferViews[{accessor['bufferView']}], which "
                                f"holds {view.get('byteLength', 0):,}")

    def _view_bytes(self, index: int, what: str) -> bytes:
        view = _entry(self.header, "bufferViews", index, what)
        buffer_index = view.get("buffer")
        buffer = _entry(self.header, "buffers", buffer_index, f"bufferViews[{index}]")
        uri = buffer.get("uri")
        if uri is None:
            data = self.binary or b""
        elif uri.startswith("data:"):
            data = _data_uri(uri, _name("buffers", buffer_index, buffer))
        else:
            data = (self.path.parent / uri).read_bytes()
        start = view.get("byteOffset", 0)
        return data[start:start + view.get("byteLength", 0)]

    # --- images --------------------------------------------------------------------------
    def image_name(self, index: int) -> str:
        entry = _entry(self.header, "images", index, "a texture")
        if "uri" not in entry and "bufferView" in entry:
            return f"images[{index}] (in bufferViews[{entry['bufferView']}])"
        return _name("images", index, entry)

    def image_size(self, index: int) -> tuple[int, int]:
        """Width and height from the image's header, without decoding it."""
        with self._open(index) as image:
            return image.size

    def encoded(self, index: int) -> bytes:
        """The image's bytes as the file stores them (PNG, JPEG, ...)."""
        entry = _entry(self.header, "images", index, "a texture")
        name = self.image_name(index)
        uri = entry.get("uri")
        if isinstance(uri, str) and uri.startswith("data:"):
            return _data_uri(uri, name)
        if isinstance(uri, str):
            file = self.path.parent / uri
            if not file.is_file():
                raise GltfError(f"its texture {name} is missing (looked in {file.parent})")
            return file.read_bytes()
        if "bufferView" in entry:
            return self._view_bytes(entry["bufferView"], name)
        raise GltfError(f"its texture {name} has neither a uri nor a bufferView")

    def _open(self, index: int) -> Image.Image:
        data = self.encoded(index)
        try:
            return Image.open(io.BytesIO(data))
        except Exception as exc:  # Pillow raises many kinds for a bad image
            raise GltfError(f"its texture {self.image_name(index)} does not decode "
                            f"({_why(exc)})") from None

    def image(self, index: int) -> Image.Image:
        """The decoded image (not kept: the caller makes its texture from it and lets it
        go, so that one image at a time is in flight)."""
        image = self._open(index)
        try:
            image.load()  # a valid header over corrupt data fails here, not later
        except Exception as exc:
            raise GltfError(f"its texture {self.image_name(index)} does not decode "
                            f"({_why(exc)})") from None
        return image

    def texture_source(self, texture_index: int, what: str) -> tuple[int, dict]:
        """(image index, sampler) of textures[texture_index]."""
        texture = _entry(self.header, "textures", texture_index, what)
        source = texture.get("source")
        extensions = texture.get("extensions", {}) or {}
        for key in ("EXT_texture_webp", "KHR_texture_basisu", "MSFT_texture_dds"):
            if source is None and isinstance(extensions.get(key), dict):
                source = extensions[key].get("source")
        _entry(self.header, "images", source, f"textures[{texture_index}]")
        samplers = self.header.get("samplers", [])
        s = texture.get("sampler")
        sampler = samplers[s] if isinstance(s, int) and 0 <= s < len(samplers) else {}
        return source, sampler

    # --- what the file uses that the loader does not follow ------------------------------
    def extension_notes(self) -> list[str]:
        used = set(self.header.get("extensionsUsed", []) or [])
        required = set(self.header.get("extensionsRequired", []) or [])
        notes = []
        for name in sorted((used | required) - set(FOLLOWED) - set(DECODED_BY_TRIMESH)):
            kind = "requires" if name in required else "uses"
            notes.append(f"the file {kind} the glTF extension {name}, which is not "
                         "followed: drawn without it")
        return notes


def _why(exc: Exception) -> str:
    """An exception in a few words: its kind, and its text unless that is noise."""
    text = str(exc)
    return type(exc).__name__ if not text or "<_io." in text else \
        f"{type(exc).__name__}: {text[:120]}"


def material_name(header: dict, index: int) -> str:
    """``materials[3] 'leaves'``, as messages name a material."""
    return _name("materials", index, _entry(header, "materials", index, "a primitive"))


def _data_uri(uri: str, name: str) -> bytes:
    head, _, body = uri.partition(",")
    try:
        return base64.b64decode(body) if head.endswith(";base64") else body.encode()
    except ValueError:
        raise GltfError(f"{name}: its data URI is not valid base64") from None


@dataclass(frozen=True)
class TextureRef:
    """A material's use of one texture: which image, with which sampler, its texture
    transform (a 3x3 matrix on (u, v, 1), glTF's convention: v down from the top) and
    the texture-coordinate set it reads."""

    image: int
    sampler: dict = field(compare=False, hash=False)
    sampler_key: str = ""
    transform: tuple | None = None
    tex_coord: int = 0


@dataclass
class GltfMaterial:
    """What a glTF material says, in the file's own terms."""

    name: str
    factor: tuple[float, float, float, float]
    roughness: float
    base: TextureRef | None
    alpha_mode: str
    alpha_cutoff: float
    double_sided: bool
    normal: TextureRef | None = None
    normal_scale: float = 1.0
    notes: list[str] = field(default_factory=list)


def _transform(info: dict) -> tuple | None:
    """KHR_texture_transform as a 3x3 matrix (translation * rotation * scale, on glTF's
    (u, v) with v down), or None."""
    ext = (info.get("extensions") or {}).get("KHR_texture_transform")
    if not isinstance(ext, dict):
        return None
    ox, oy = ext.get("offset", [0.0, 0.0])
    sx, sy = ext.get("scale", [1.0, 1.0])
    r = float(ext.get("rotation", 0.0))
    c, s = math.cos(r), math.sin(r)
    t = np.array([[1, 0, ox], [0, 1, oy], [0, 0, 1]], dtype=np.float64)
    # the extension's GLSL builds mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1), column by column
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)
    scale = np.diag([sx, sy, 1.0])
    return tuple(map(tuple, t @ rot @ scale))


def _texture_ref(file: GltfFile, info, what: str) -> TextureRef | None:
    if not isinstance(info, dict) or "index" not in info:
        return None
    image, sampler = file.texture_source(info["index"], what)
    ext = (info.get("extensions") or {}).get("KHR_texture_transform") or {}
    tex_coord = int(ext.get("texCoord", info.get("texCoord", 0)))
    return TextureRef(image, sampler, json.dumps(sampler, sort_keys=True), _transform(info),
                      tex_coord)


def material(file: GltfFile, index: int) -> GltfMaterial:
    """materials[index] as drawn: the specular-glossiness extension's diffuse factor and
    texture are its base colour (its glossiness g is roughness 1 - g)."""
    entry = _entry(file.header, "materials", index, "a mesh primitive")
    where = _name("materials", index, entry)
    name = entry.get("name") or f"material {index}"
    pbr = entry.get("pbrMetallicRoughness", {}) or {}
    gloss = (entry.get("extensions") or {}).get("KHR_materials_pbrSpecularGlossiness")
    if isinstance(gloss, dict):
        factor = gloss.get("diffuseFactor", [1.0, 1.0, 1.0, 1.0])
        base = _texture_ref(file, gloss.get("diffuseTexture"), where)
        roughness = 1.0 - float(gloss.get("glossinessFactor", 1.0))
    else:
        factor = pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])
        base = _texture_ref(file, pbr.get("baseColorTexture"), where)
        roughness = float(pbr.get("roughnessFactor", 1.0))
    factor = [float(v) for v in (list(factor) + [1.0] * 4)[:4]]
    mode = str(entry.get("alphaMode", "OPAQUE")).lower()
    notes = []
    if mode not in ("opaque", "mask", "blend"):
        notes.append(f"{where}: unknown alphaMode {entry.get('alphaMode')!r}, drawn opaque")
        mode = "opaque"
    normal_info = entry.get("normalTexture")
    normal = _texture_ref(file, normal_info, where)
    out = GltfMaterial(
        name=name, factor=tuple(factor), roughness=roughness, base=base, alpha_mode=mode,
        alpha_cutoff=float(entry.get("alphaCutoff", 0.5)),
        double_sided=bool(entry.get("doubleSided", False)), normal=normal,
        normal_scale=float(normal_info.get("scale", 1.0)) if normal else 1.0, notes=notes)
    for ref, what in ((base, "base colour"), (normal, "normal map")):
        if ref is not None and ref.tex_coord != 0:
            notes.append(f"{where}: its {what} reads TEXCOORD_{ref.tex_coord}; drawn with "
                         "TEXCOORD_0")
    if base and normal and base.transform != normal.transform:
        notes.append(f"{where}: its normal map's texture transform differs from its base "
                     "colour's; drawn with the base colour's")
    return out


def primitive_materials(header: dict) -> list:
    """The material index of each mesh primitive, in the file's order (trimesh keeps one
    geometry per primitive, in that order)."""
    return [p.get("material") for mesh in header.get("meshes", [])
            for p in mesh.get("primitives", [])]


@dataclass(frozen=True)
class GltfCamera:
    """A perspective camera of the file: the world matrix of its node (4, 4, file
    coordinates: it looks down its -z with +y up), vertical field of view in degrees,
    near and far (None: infinite)."""

    name: str
    matrix: np.ndarray = field(compare=False)
    fov: float
    near: float
    far: float | None


def _node_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
    x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = rotation @ np.diag(node.get("scale", [1.0, 1.0, 1.0]))
    m[:3, 3] = node.get("translation", [0.0, 0.0, 0.0])
    return m


def cameras(header: dict) -> tuple[list[GltfCamera], list[str]]:
    """The perspective cameras placed by the nodes of the file's scene, in the order of the
    file's cameras, and notes on those left out (orthographic ones)."""
    nodes, specs = header.get("nodes", []), header.get("cameras", [])
    scenes = header.get("scenes", [])
    chosen = header.get("scene", 0)
    roots = scenes[chosen].get("nodes", []) if isinstance(chosen, int) and \
        0 <= chosen < len(scenes) else range(len(nodes))
    placed: dict[int, tuple[np.ndarray, str]] = {}
    stack = [(i, np.eye(4)) for i in roots]
    seen = set()
    while stack:
        index, parent = stack.pop()
        if not isinstance(index, int) or not 0 <= index < len(nodes) or index in seen:
            continue
        seen.add(index)
        node = nodes[index]
        world = parent @ _node_matrix(node)
        camera = node.get("camera")
        if isinstance(camera, int) and 0 <= camera < len(specs) and camera not in placed:
            placed[camera] = (world, node.get("name") or f"nodes[{index}]")
        stack += [(child, world) for child in node.get("children", [])]
    out, notes = [], []
    for index in sorted(placed):
        spec = specs[index]
        world, node_name = placed[index]
        name = spec.get("name") or node_name
        if spec.get("type") != "perspective":
            notes.append(f"cameras[{index}] '{name}' is {spec.get('type')}: left out (the "
                         "inspector draws perspective views)")
            continue
        p = spec.get("perspective", {})
        try:
            fov = math.degrees(float(p["yfov"]))
            near = float(p["znear"])
        except (KeyError, TypeError, ValueError):
            notes.append(f"cameras[{index}] '{name}' lacks yfov or znear: left out")
            continue
        far = p.get("zfar")
        out.append(GltfCamera(name, world, fov, near, None if far is None else float(far)))
    return out, notes
