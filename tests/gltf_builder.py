"""A small glTF writer for the tests of what a file says (materials, sides, alpha, cameras,
extensions): every part of the JSON is the test's to choose, which trimesh's exporter does
not allow. One buffer, embedded as a data URI (or written beside the file); images as PNG,
embedded or as files."""

from __future__ import annotations

import base64
import io
import json
from pathlib import Path

import numpy as np
from PIL import Image


def quad(z: float = 0.0, size: float = 1.0, facing: int = 1) -> tuple[np.ndarray, np.ndarray,
                                                                     np.ndarray]:
    """A square in the plane z, ``size`` across, centred, wound counter-clockwise seen
    from +z (``facing`` 1) or from -z (-1): positions, indices, uvs (OpenGL's: v up)."""
    h = size / 2.0
    positions = np.array([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]], dtype=np.float32)
    indices = np.array([0, 1, 2, 0, 2, 3] if facing > 0 else [0, 2, 1, 0, 3, 2],
                       dtype=np.uint32)
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    return positions, indices, uvs


class GltfBuilder:
    def __init__(self):
        self.data = bytearray()
        self.json: dict = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [],
                           "accessors": [], "meshes": [], "nodes": [], "materials": [],
                           "images": [], "textures": [], "samplers": [],
                           "scenes": [{"nodes": []}], "scene": 0}

    def _accessor(self, array: np.ndarray, kind: str, component: int, target=None) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": array.nbytes}
        if target:
            view["target"] = target
        self.data += array.tobytes()
        self.json["bufferViews"].append(view)
        accessor = {"bufferView": len(self.json["bufferViews"]) - 1, "componentType": component,
                    "count": len(array), "type": kind}
        if kind == "VEC3" and component == 5126:
            accessor["min"] = array.min(axis=0).tolist()
            accessor["max"] = array.max(axis=0).tolist()
        self.json["accessors"].append(accessor)
        return len(self.json["accessors"]) - 1

    def mesh(self, positions, indices, uvs=None, material: int | None = None,
             colors=None) -> int:
        attributes = {"POSITION": self._accessor(np.asarray(positions, np.float32), "VEC3",
                                                 5126, 34962)}
        if uvs is not None:
            uv = np.asarray(uvs, np.float32).copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # glTF's v runs down from the image's top
            attributes["TEXCOORD_0"] = self._accessor(uv, "VEC2", 5126, 34962)
        if colors is not None:
            attributes["COLOR_0"] = self._accessor(np.asarray(colors, np.float32), "VEC3",
                                                   5126, 34962)
        primitive = {"attributes": attributes,
                     "indices": self._accessor(np.asarray(indices, np.uint32), "SCALAR", 5125,
                                               34963)}
        if material is not None:
            primitive["material"] = material
        self.json["meshes"].append({"primitives": [primitive]})
        return len(self.json["meshes"]) - 1

    def node(self, root: bool = True, **node) -> int:
        self.json["nodes"].append(node)
        index = len(self.json["nodes"]) - 1
        if root:
            self.json["scenes"][0]["nodes"].append(index)
        return index

    def material(self, **material) -> int:
        self.json["materials"].append(material)
        return len(self.json["materials"]) - 1

    def image(self, pixels: np.ndarray, uri: str | None = None, folder: Path | None = None
              ) -> int:
        """An image from (H, W, 3|4) uint8 pixels, top row first: embedded, or as the file
        ``uri`` in ``folder``."""
        png = io.BytesIO()
        Image.fromarray(np.asarray(pixels, np.uint8)).save(png, format="PNG")
        if uri is None:
            entry = {"uri": "data:image/png;base64," + base64.b64encode(png.getvalue()).decode()}
        else:
            (folder / uri).write_bytes(png.getvalue())
            entry = {"uri": uri}
        self.json["images"].append(entry)
        return len(self.json["images"]) - 1

    def texture(self, image: int, sampler: dict | None = None) -> int:
        entry = {"source": image}
        if sampler is not None:
            self.json["samplers"].append(sampler)
            entry["sampler"] = len(self.json["samplers"]) - 1
        self.json["textures"].append(entry)
        return len(self.json["textures"]) - 1

    def save(self, path: Path, bin_file: str | None = None) -> Path:
        """Write the .gltf (the buffer embedded, or as ``bin_file`` beside it)."""
        header = json.loads(json.dumps(self.json))
        for key in ("images", "textures", "samplers", "materials"):
            if not header[key]:
                del header[key]
        if bin_file is None:
            uri = "data:application/octet-stream;base64," + base64.b64encode(self.data).decode()
        else:
            (path.parent / bin_file).write_bytes(bytes(self.data))
            uri = bin_file
        header["buffers"] = [{"byteLength": len(self.data), "uri": uri}]
        path.write_text(json.dumps(header))
        return path


def tilted_normal_map_square(degrees: float = 30.0) -> tuple[GltfBuilder, np.ndarray]:
    """A double-sided square 1.5 across whose constant tangent-space normal map tilts its
    normal ``degrees`` toward +u (its texel, 8-bit, returned too)."""
    angle = np.radians(degrees)
    texel = np.round(255 * (0.5 + 0.5 * np.array([np.sin(angle), 0.0, np.cos(angle)])))
    g = GltfBuilder()
    bumps = g.texture(g.image(np.tile(texel.astype(np.uint8), (4, 4, 1))))
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]},
                   normalTexture={"index": bumps}, doubleSided=True)
    positions, indices, uvs = quad(size=1.5)
    g.node(mesh=g.mesh(positions, indices, uvs, material=m))
    return g, texel
