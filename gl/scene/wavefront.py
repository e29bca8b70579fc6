"""What an OBJ file and its MTL libraries say, read from their own text (as ``gltf.py``
reads a glTF's JSON): the objects (``o``) and the materials each uses, and each material
exactly as its ``.mtl`` writes it.

trimesh reads the geometry, but it resolves a ``map_Kd`` path against the OBJ's folder
and refuses one that climbs out of it (``../textures/tile.jpg``, the CS5625 framework's
paths), leaving the image empty without a word; the MTL format says a texture's path is
relative to the ``.mtl`` file itself. Its colours also come back rounded to 8 bits. Here a
material is what its library says, its texture resolved against the library's folder, and
a texture that cannot be read is a note naming the material and the path.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

# Above this size the OBJ's text is not scanned again (trimesh has read it once): its
# materials are then trimesh's, its parts named as trimesh names them.
MAX_SCANNED_BYTES = 256e6
# map_Kd's options (the MTL specification) and how many values each takes at most; the
# numeric ones (-o, -s, -t, -mm) take one to three (two for -mm) numbers
_TEXTURE_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1,
                    "-imfchan": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1,
                    "-type": 1}
_NUMERIC_OPTIONS = {"-mm", "-o", "-s", "-t"}


@dataclass(frozen=True)
class MtlMaterial:
    """One ``newmtl`` of a library: ``diffuse`` (Kd), ``specular`` (Ks), ``shininess``
    (Ns) as written (None where the library has no such line), the ``texture`` (map_Kd) as
    written and ``texture_path`` resolved against the library's folder."""

    name: str
    library: Path
    diffuse: tuple[float, float, float] | None = None
    specular: tuple[float, float, float] | None = None
    shininess: float | None = None
    texture: str | None = None

    @property
    def texture_path(self) -> Path | None:
        return None if self.texture is None else self.library.parent / self.texture


@dataclass
class ObjText:
    """An OBJ's objects in order, each with the materials its faces use (in order), and
    its libraries' materials by name. ``notes``: what could not be read (a library that is
    missing)."""

    objects: list[tuple[str | None, list[str | None]]] = field(default_factory=list)
    materials: dict[str, MtlMaterial] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def object_of(self, geometry_name: str) -> str | None:
        """The ``o`` object a geometry trimesh made belongs to (trimesh names a geometry
        split by object and material "object_material" when the file has several
        materials, "object" otherwise, and makes a repeated name unique with "_1", "_2").
        None where the file names no object or the name is not one of these."""
        for name in (geometry_name, re.sub(r"_\d+$", "", geometry_name)):
            for obj, materials in self.objects:
                if obj is None:
                    continue
                if name == obj or any(name == f"{obj}_{m}" for m in materials if m):
                    return obj
        return None


def _floats(words: list[str], count: int) -> tuple[float, ...] | None:
    try:
        values = tuple(float(w) for w in words[:count])
    except ValueError:
        return None
    return values if len(values) == count else None


def texture_name(words: list[str]) -> str | None:
    """The file name of a ``map_Kd`` line's words after the keyword: its options skipped,
    the rest (which may hold spaces) joined; backslashes (a Windows export) as slashes."""
    i = 0
    while i < len(words) and words[i].lower() in _TEXTURE_OPTIONS:
        option = words[i].lower()
        i += 1
        most = _TEXTURE_OPTIONS[option]
        taken = 0
        while taken < most and i < len(words) - 1:
            if option in _NUMERIC_OPTIONS:
                try:
                    float(words[i])
                except ValueError:
                    break
            i += 1
            taken += 1
    name = " ".join(words[i:]).strip()
    return name.replace("\\", "/") or None


def read_library(path: Path) -> dict[str, MtlMaterial]:
    """A ``.mtl`` file's materials by name; OSError if it cannot be read."""
    materials: dict[str, MtlMaterial] = {}
    current: dict | None = None

    def close() -> None:
        if current is not None:
            materials[current["name"]] = MtlMaterial(library=path, **current)

    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        words = line.strip().split()
        if not words or words[0].startswith("#"):
            continue
        key = words[0].lower()
        if key == "newmtl":
            close()
            current = {"name": line.strip()[len(words[0]):].strip()}
        elif current is None:
            continue
        elif key == "kd" and (rgb := _floats(words[1:], 3)):
            current["diffuse"] = rgb
        elif key == "ks" and (rgb := _floats(words[1:], 3)):
            current["specular"] = rgb
        elif key == "ns" and (ns := _floats(words[1:], 1)):
            current["shininess"] = ns[0]
        elif key == "map_kd":
            current["texture"] = texture_name(words[1:])
    close()
    return materials


def read_obj_text(path: Path) -> ObjText:
    """The objects and materials of an OBJ (see ``ObjText``); empty for a file too big to
    scan again."""
    out = ObjText()
    if path.stat().st_size > MAX_SCANNED_BYTES:
        return out
    text = path.read_text(encoding="utf-8", errors="replace")
    current: tuple[str | None, list[str | None]] = (None, [])
    material: str | None = None
    seen_faces = False
    for line in text.splitlines():
        words = line.split(maxsplit=1)
        if not words:
            continue
        key = words[0]
        rest = words[1].strip() if len(words) > 1 else ""
        if key == "o":
            if current[0] is not None or current[1]:
                out.objects.append(current)
            current = (rest or None, [])
            seen_faces = False
        elif key == "usemtl":
            material = rest or None
            seen_faces = False
        elif key == "f" and not seen_faces:
            if material not in current[1]:
                current[1].append(material)
            seen_faces = True
        elif key == "mtllib" and rest:
            # one library whose name has spaces, or several separated by them
            whole = rest.replace("\\", "/")
            names = [whole] if (path.parent / whole).is_file() else whole.split()
            for name in names:
                try:
                    for mtl, m in read_library(path.parent / name).items():
                        out.materials.setdefault(mtl, m)
                except OSError as exc:
                    out.notes.append(f"its material library '{name}' cannot be read "
                                     f"({exc.strerror or exc}): its materials are left out")
    if current[0] is not None or current[1]:
        out.objects.append(current)
    return out
