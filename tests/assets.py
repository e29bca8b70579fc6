"""Generators of test assets: real-world-shaped mesh and scene files for the loader's tests.

Every function writes into a folder the caller gives (pytest's ``tmp_path``) and returns the
path of the file to load, plus, where stated, a dict of what a test should expect after
loading it. The files are written with trimesh's own exporters (``Scene.export``,
``Trimesh.export``, ``PointCloud.export``), numpy and Pillow; the only hand edits are to the
glTF JSON where trimesh cannot write something (an image in a separate file) and the
deliberate damage of the bad files.

Facts about trimesh (checked against 5.2.5) the generators rely on:

* trimesh's UVs have their origin at the image's lower left (OpenGL): UV ``(u, v)`` samples
  the image row ``(1 - v) * height`` counted from the top. The glTF exporter writes
  ``v' = 1 - v`` (glTF's origin is the image's upper left) and the loader flips it back, so
  the UVs of a loaded ``TextureVisuals`` equal the ones exported.
* The glTF exporter embeds every image in a buffer (``"bufferView"``), never as a file or
  data URI, and writes no ``"samplers"``; textures are ``{"source": i}`` alone.
* ``PBRMaterial`` keeps ``baseColorFactor`` as uint8 RGBA, so 0.5 is written as 128/255.
* ``Scene.export(file_type="gltf")`` returns ``{file name: bytes}``: ``model.gltf`` plus
  ``gltf_buffer_{i}.bin`` per buffer item, or one ``gltf_buffer.bin`` with
  ``merge_buffers=True``. Those names are the same for every scene, so ``_write_gltf`` renames
  them after the asset (``textured.gltf`` + ``textured.bin``) to let several share a folder.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from PIL import Image
from trimesh.visual.material import PBRMaterial
from trimesh.visual.texture import TextureVisuals

TEAPOT = Path(__file__).resolve().parent.parent / "scenes" / "meshes" / "teapot.stl"

# the checker's four 8-bit sRGB colours, one per 2x2 block of the 4x4 image, listed by the
# block's place in the image as stored (row 0 is the image's top)
CHECKER_TOP_LEFT = (200, 40, 40)
CHECKER_TOP_RIGHT = (40, 200, 40)
CHECKER_BOTTOM_LEFT = (40, 40, 200)
CHECKER_BOTTOM_RIGHT = (220, 220, 60)
# the crate's two stripes (left half and right half of a 4x4 image)
CRATE_STRIPES = ((230, 120, 30), (30, 120, 230))
CRATE_FACTOR = (0.5, 1.0, 1.0, 1.0)


def _checker_image() -> Image.Image:
    """The 4x4 RGB checker: one known colour per 2x2 quadrant."""
    pixels = np.zeros((4, 4, 3), dtype=np.uint8)
    pixels[:2, :2] = CHECKER_TOP_LEFT
    pixels[:2, 2:] = CHECKER_TOP_RIGHT
    pixels[2:, :2] = CHECKER_BOTTOM_LEFT
    pixels[2:, 2:] = CHECKER_BOTTOM_RIGHT
    return Image.fromarray(pixels, mode="RGB")


def _stripe_image() -> Image.Image:
    """A 4x4 RGB image of two vertical stripes, a texture unlike the checker."""
    pixels = np.zeros((4, 4, 3), dtype=np.uint8)
    pixels[:, :2] = CRATE_STRIPES[0]
    pixels[:, 2:] = CRATE_STRIPES[1]
    return Image.fromarray(pixels, mode="RGB")


def _png_bytes(image: Image.Image) -> bytes:
    from io import BytesIO

    with BytesIO() as buffer:
        image.save(buffer, format="PNG")
        return buffer.getvalue()


def _unit_quad(material: PBRMaterial) -> trimesh.Trimesh:
    """The unit square in z=0, facing +z, UVs equal to its (x, y) so they span [0, 1]."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)
    faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    visual = TextureVisuals(uv=vertices[:, :2].copy(), material=material)
    return trimesh.Trimesh(vertices=vertices, faces=faces, visual=visual, process=False)


def _textured_box(material: PBRMaterial) -> trimesh.Trimesh:
    """A unit box with one quad of UVs per face (24 vertices, so UVs are not shared)."""
    box = trimesh.creation.box()
    vertices = box.vertices[box.faces].reshape(-1, 3)
    faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    # each face's three corners get the UVs of a triangle of the unit square
    corners = np.array([[0, 0], [1, 0], [1, 1]], dtype=np.float64)
    uv = np.tile(corners, (len(box.faces), 1))
    visual = TextureVisuals(uv=uv, material=material)
    return trimesh.Trimesh(vertices=vertices, faces=faces, visual=visual, process=False)


def _painted_mesh() -> trimesh.Trimesh:
    """An icosphere with per-vertex colours (ColorVisuals) and no texture or material."""
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.5)
    unit = (sphere.vertices - sphere.vertices.min(axis=0)) / np.ptp(sphere.vertices, axis=0)
    colors = np.column_stack([unit * 255, np.full(len(unit), 255)]).astype(np.uint8)
    return trimesh.Trimesh(
        vertices=sphere.vertices, faces=sphere.faces, vertex_colors=colors, process=False
    )


def _rotation_z(degrees: float) -> np.ndarray:
    return trimesh.transformations.rotation_matrix(np.radians(degrees), [0, 0, 1])


def _translation(x: float, y: float, z: float) -> np.ndarray:
    return trimesh.transformations.translation_matrix([x, y, z])


def _write_gltf(scene: trimesh.Scene, folder: Path, stem: str) -> tuple[Path, dict[str, Any]]:
    """Export ``scene`` as ``stem.gltf`` with one external ``stem.bin`` into ``folder``.

    trimesh names its files ``model.gltf`` and ``gltf_buffer.bin`` whatever the scene, so two
    exports into one folder would overwrite each other: the header is renamed and its buffer's
    URI rewritten to ``stem.bin``. Returns the header's path and its parsed JSON.
    """
    files = scene.export(file_type="gltf", merge_buffers=True)
    header = json.loads(files.pop("model.gltf"))
    (buffer_name,) = files
    header["buffers"][0]["uri"] = f"{stem}.bin"
    (folder / f"{stem}.bin").write_bytes(files[buffer_name])
    path = folder / f"{stem}.gltf"
    path.write_text(json.dumps(header))
    return path, header


def textured_scene(folder: Path, kind: str = "glb") -> tuple[Path, dict[str, Any]]:
    """A small glTF scene holding every feature the loader must carry: textures, factors,
    instancing, vertex colours and a node hierarchy. ``kind`` is ``"glb"`` (one file) or
    ``"gltf"`` (``textured.gltf`` plus ``textured.bin``, which also holds the images: trimesh's
    exporter embeds images in the buffer).

    Nodes (node name -> geometry name):

    * ``checker`` -> ``checker``: the unit quad in z=0 (x, y in [0, 1]) at identity, UVs equal
      to (x, y), a PBR material whose baseColorTexture is a 4x4 checker of four known colours
      (one per 2x2 quadrant) and baseColorFactor (1, 1, 1, 1). Exercises texture decoding,
      the UV convention and the sRGB decode (the colours' 8-bit values differ from their
      linear ones visibly).
    * ``crate`` and ``crate_copy`` -> ``crate``: one textured unit box (a two-stripe texture,
      baseColorFactor (0.5, 1, 1, 1), written as 128/255) instanced twice with different
      transforms; the exporter keeps the instancing (one glTF mesh, two nodes). Exercises
      sharing one GPU mesh between nodes and the factor multiplying the texture.
    * ``painted`` -> ``painted``: an icosphere with per-vertex colours and no texture
      (ColorVisuals). The exporter writes them as COLOR_0 (VEC4 uint8, normalised) and gives
      the primitive no ``"material"`` at all (glTF's default material); trimesh reads them back
      as ColorVisuals, ``visual.kind == "vertex"``, the same uint8 RGBA.
    * ``arm`` (no geometry) is the parent of ``painted``: world(painted) = world(arm) @ local.

    The dict says what loading must give:

    * ``parts``: the geometry names, ``["checker", "crate", "painted"]`` (also the glTF mesh
      order, which is the order of trimesh's ``scene.geometry``).
    * ``nodes``: node name -> geometry name, or None for ``arm``.
    * ``world``: node name -> its 4x4 world transform (numpy).
    * ``shared``: geometry name -> the nodes that draw it, where more than one does.
    * ``parent``: child node -> parent node (``{"painted": "arm"}``).
    * ``materials``: the number of distinct materials in the file, 2 (checker and crate; the
      painted primitive has none).
    * ``checker_uv_colors``: (u, v) in trimesh's UV convention (origin at the image's lower
      left, what ``visual.uv`` holds after loading) -> the 8-bit RGB at that point.
    * ``checker_file_uv_colors``: the same in the file's glTF convention (origin upper left).
    * ``uv_v_flipped``: True, the file stores ``1 - v`` and trimesh flips it back on load.
    * ``crate_factor``: the crate's RGBA baseColorFactor as floats in the file (128/255, 1,
      1, 1); ``crate_stripes``: the RGB of the stripe texture's left and right halves.
    * ``painted_colors``: the painted mesh's (n, 4) uint8 vertex colours.
    """
    if kind not in ("glb", "gltf"):
        raise ValueError(f"kind must be 'glb' or 'gltf', not {kind!r}")
    folder = Path(folder)

    checker = _unit_quad(
        PBRMaterial(
            name="checker",
            baseColorTexture=_checker_image(),
            baseColorFactor=[1.0, 1.0, 1.0, 1.0],
            metallicFactor=0.0,
            roughnessFactor=1.0,
        )
    )
    crate = _textured_box(
        PBRMaterial(
            name="crate",
            baseColorTexture=_stripe_image(),
            baseColorFactor=list(CRATE_FACTOR),
            metallicFactor=0.0,
            roughnessFactor=1.0,
        )
    )
    painted = _painted_mesh()

    crate_world = _translation(3.0, 0.0, 0.5)
    crate_copy_world = _translation(-3.0, 1.0, 0.5) @ _rotation_z(30.0)
    arm_world = _translation(0.0, 4.0, 0.0) @ _rotation_z(90.0)
    painted_local = _translation(2.0, 0.0, 1.0)

    scene = trimesh.Scene()
    scene.add_geometry(checker, geom_name="checker", node_name="checker")
    scene.add_geometry(crate, geom_name="crate", node_name="crate", transform=crate_world)
    # the same geometry key under a second node: an instance, not a copy
    scene.graph.update(
        frame_from=scene.graph.base_frame,
        frame_to="crate_copy",
        matrix=crate_copy_world,
        geometry="crate",
    )
    scene.graph.update(frame_from=scene.graph.base_frame, frame_to="arm", matrix=arm_world)
    scene.add_geometry(
        painted,
        geom_name="painted",
        node_name="painted",
        parent_node_name="arm",
        transform=painted_local,
    )

    if kind == "glb":
        path = folder / "textured.glb"
        path.write_bytes(scene.export(file_type="glb"))
    else:
        path, _ = _write_gltf(scene, folder, "textured")

    expected: dict[str, Any] = {
        "parts": ["checker", "crate", "painted"],
        "nodes": {
            "checker": "checker",
            "crate": "crate",
            "crate_copy": "crate",
            "arm": None,
            "painted": "painted",
        },
        "world": {
            "checker": np.eye(4),
            "crate": crate_world,
            "crate_copy": crate_copy_world,
            "arm": arm_world,
            "painted": arm_world @ painted_local,
        },
        "shared": {"crate": ["crate", "crate_copy"]},
        "parent": {"painted": "arm"},
        "materials": 2,
        "checker_uv_colors": {
            (0.25, 0.25): CHECKER_BOTTOM_LEFT,
            (0.75, 0.25): CHECKER_BOTTOM_RIGHT,
            (0.25, 0.75): CHECKER_TOP_LEFT,
            (0.75, 0.75): CHECKER_TOP_RIGHT,
        },
        "checker_file_uv_colors": {
            (0.25, 0.25): CHECKER_TOP_LEFT,
            (0.75, 0.25): CHECKER_TOP_RIGHT,
            (0.25, 0.75): CHECKER_BOTTOM_LEFT,
            (0.75, 0.75): CHECKER_BOTTOM_RIGHT,
        },
        "uv_v_flipped": True,
        "crate_factor": (128 / 255, 1.0, 1.0, 1.0),
        "crate_stripes": CRATE_STRIPES,
        "painted_colors": np.asarray(painted.visual.vertex_colors).copy(),
    }
    return path, expected


def _components_scene(components: int, texture_size: int) -> trimesh.Scene:
    """A scene of one mesh: ``components`` disjoint quads on a grid, one noise texture."""
    side = int(np.ceil(np.sqrt(components)))
    index = np.arange(components)
    origins = np.column_stack([index % side, index // side, np.zeros(components)]) * 1.5
    corners = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)
    vertices = (origins[:, None, :] + corners[None, :, :]).reshape(-1, 3)
    quad_faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    faces = (quad_faces[None, :, :] + 4 * index[:, None, None]).reshape(-1, 3)
    # each quad samples its own cell of the texture
    cell = 1.0 / side
    uv_origins = np.column_stack([index % side, index // side]) * cell
    uv = (uv_origins[:, None, :] + corners[None, :, :2] * cell).reshape(-1, 2)

    rng = np.random.default_rng(0)
    pixels = rng.integers(0, 256, size=(texture_size, texture_size, 3), dtype=np.uint8)
    material = PBRMaterial(
        name="noise",
        baseColorTexture=Image.fromarray(pixels, mode="RGB"),
        baseColorFactor=[1.0, 1.0, 1.0, 1.0],
    )
    mesh = trimesh.Trimesh(
        vertices=vertices,
        faces=faces,
        visual=TextureVisuals(uv=uv, material=material),
        process=False,
    )
    scene = trimesh.Scene()
    scene.add_geometry(mesh, geom_name="components", node_name="components")
    return scene


def many_textured_components(folder: Path, components: int = 2000, texture_size: int = 512) -> Path:
    """``many_components.glb``: ONE mesh (one glTF mesh, one primitive, geometry and node
    both named ``components``) of ``components`` disconnected quads (two triangles each,
    four vertices of their own, on a grid in z=0, 1.5 apart) sharing one material whose
    baseColorTexture is a ``texture_size`` squared RGB noise image (noise, so the PNG stays
    about ``3 * texture_size**2`` bytes: 0.79 MB at 512).

    The input on which ``trimesh.graph.smooth_shade`` copies the texture once per connected
    piece (``submesh`` calls ``visual.face_subset(copy_material=True)`` per piece): measured
    on trimesh 5.2.5, about 1 MB of peak memory per piece at 512 (400 pieces: +404 MB), so the
    default 2000 would need about 2 GB. A loader must not smooth-shade textured meshes that
    way. Writing it takes well under a second.
    """
    path = Path(folder) / "many_components.glb"
    path.write_bytes(_components_scene(components, texture_size).export(file_type="glb"))
    return path


def noisy_icosphere(
    folder: Path,
    subdivisions: int = 8,
    noise: float = 0.05,
    seed: int = 0,
    name: str = "scan.ply",
) -> Path:
    """A binary PLY of an icosphere whose vertices are each moved radially by a factor
    ``1 + noise * N(0, 1)``: a bumpy closed surface like a scan, for benchmarks and for
    occlusion that varies everywhere. ``20 * 4**subdivisions`` faces: subdivision 8 is
    1,310,720 faces (about 25 MB, about 0.5 s to write), subdivision 5 is 20,480.
    """
    folder = Path(folder)
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    rng = np.random.default_rng(seed)
    scale = 1.0 + noise * rng.standard_normal(len(sphere.vertices))
    mesh = trimesh.Trimesh(
        vertices=sphere.vertices * scale[:, None], faces=sphere.faces, process=False
    )
    path = folder / name
    path.write_bytes(mesh.export(file_type="ply", encoding="binary"))
    return path


def _external_texture_gltf(folder: Path, stem: str) -> tuple[Path, Path]:
    """A one-quad ``stem.gltf`` + ``stem.bin`` whose checker texture is the separate file
    ``stem.png`` next to it (the image's ``"uri"``; trimesh's exporter would embed it in the
    buffer, so the header is edited to point at the file instead). Returns (gltf, png)."""
    quad = _unit_quad(
        PBRMaterial(
            name="checker", baseColorTexture=_checker_image(), baseColorFactor=[1.0, 1.0, 1.0, 1.0]
        )
    )
    scene = trimesh.Scene()
    scene.add_geometry(quad, geom_name="checker", node_name="checker")
    path, header = _write_gltf(scene, folder, stem)
    png = folder / f"{stem}.png"
    png.write_bytes(_png_bytes(_checker_image()))
    # the bytes stay in the .bin unused: only the image's reference moves to the file
    (image,) = header["images"]
    image.pop("bufferView")
    image["uri"] = png.name
    image["mimeType"] = "image/png"
    path.write_text(json.dumps(header))
    return path, png


def gltf_missing_bin(folder: Path) -> Path:
    """``missing_bin.gltf`` whose only buffer, the external ``missing_bin.bin``, is gone: the
    header parses but none of the geometry can be read. trimesh raises ``FileNotFoundError``
    naming the .bin (the loader must turn it into a readable error, not a crash)."""
    folder = Path(folder)
    quad = _unit_quad(PBRMaterial(name="plain", baseColorFactor=[0.8, 0.8, 0.8, 1.0]))
    scene = trimesh.Scene()
    scene.add_geometry(quad, geom_name="quad", node_name="quad")
    path, _ = _write_gltf(scene, folder, "missing_bin")
    (folder / "missing_bin.bin").unlink()
    return path


def gltf_external_texture(folder: Path) -> Path:
    """``external_texture.gltf``: the checker quad whose texture is the separate PNG
    ``external_texture.png`` (present): trimesh loads it through the file's resolver into
    ``material.baseColorTexture``. The good twin of the two files below."""
    path, _ = _external_texture_gltf(Path(folder), "external_texture")
    return path


def gltf_missing_texture(folder: Path) -> Path:
    """``missing_texture.gltf``: the checker quad whose external ``missing_texture.png`` is
    gone. trimesh loads the mesh anyway, with ``material.baseColorTexture`` None and only a
    DEBUG log line ("unable to load image from: ...") to say so: a silent loss the loader
    must detect itself (the header's image has a "uri" that did not resolve)."""
    path, png = _external_texture_gltf(Path(folder), "missing_texture")
    png.unlink()
    return path


def gltf_undecodable_texture(folder: Path) -> Path:
    """``undecodable_texture.gltf``: the checker quad whose external
    ``undecodable_texture.png`` holds ``b"not a png" * 100``. trimesh finds the file, Pillow
    cannot identify it, and trimesh loads the mesh with ``material.baseColorTexture`` None
    after a DEBUG log line ("failed to load image!"): again a silent loss."""
    path, png = _external_texture_gltf(Path(folder), "undecodable_texture")
    png.write_bytes(b"not a png" * 100)
    return path


def point_cloud(folder: Path, count: int = 1000, seed: int = 0) -> Path:
    """``points.ply``: ``count`` random points in the unit cube and no faces, written by
    ``trimesh.PointCloud.export``. trimesh loads it as a ``PointCloud``, not a Trimesh: a
    file with nothing to shade, which the loader must refuse with a clear message."""
    folder = Path(folder)
    rng = np.random.default_rng(seed)
    cloud = trimesh.PointCloud(rng.random((count, 3)))
    path = folder / "points.ply"
    path.write_bytes(cloud.export(file_type="ply"))
    return path


def lines_only(folder: Path) -> Path:
    """``lines.obj``: eight vertices of a cube and its twelve edges as OBJ ``l`` elements, no
    faces. trimesh's OBJ reader ignores ``l`` lines: ``trimesh.load`` silently returns a
    ``PointCloud`` of the 8 vertices (no log record). Another file without surfaces that the
    loader must refuse clearly."""
    folder = Path(folder)
    corners = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    edges = [
        (a + 1, b + 1)
        for a in range(8)
        for b in range(a + 1, 8)
        if sum(p != q for p, q in zip(corners[a], corners[b], strict=True)) == 1
    ]
    text = ["# a cube's edges: vertices and line elements only"]
    text += [f"v {x} {y} {z}" for x, y, z in corners]
    text += [f"l {a} {b}" for a, b in edges]
    path = folder / "lines.obj"
    path.write_text("\n".join(text) + "\n")
    return path


def truncated_glb(folder: Path) -> Path:
    """``truncated.glb``: a valid .glb (16 textured quads, a 64x64 noise texture: about
    13 kB, of which the JSON chunk is about 1 kB) with its second half cut off, as an
    interrupted download or copy leaves it. The 12-byte header and the JSON chunk survive,
    the binary chunk is short: trimesh raises ``ValueError("chunk was not expected
    length!")``. (Cutting a .glb inside its JSON chunk raises ``json.JSONDecodeError``, a
    ``ValueError`` too.)"""
    data = _components_scene(16, 64).export(file_type="glb")
    path = Path(folder) / "truncated.glb"
    path.write_bytes(data[: len(data) // 2])
    return path


def z_up_teapot(folder: Path) -> Path:
    """``teapot.stl``: a copy of the project's teapot, an STL whose up axis is +Z (most
    glTF files are +Y up), for the tests of the up-axis handling."""
    folder = Path(folder)
    path = folder / TEAPOT.name
    shutil.copyfile(TEAPOT, path)
    return path
