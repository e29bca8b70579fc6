"""OBJ files as their own text says: parts named after the file's objects, materials exactly
as the .mtl writes them, textures resolved against the .mtl's folder (``../`` included), a
texture that cannot be read named in a note; and a scene's per-part settings, the file's
own normals, linear textures without mipmaps, and the back-face rule of a whole file."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from gl.scene.assets import MeshOptions, SceneError, read_asset
from gl.scene.loading import parse_scene
from gl.scene.wavefront import read_library, texture_name

# Two objects: "wall" (one quad, material "brick", textured) and "post" (two materials).
OBJ = """mtllib lib/things.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 3 0 0
v 3 1 0
v 2 1 0
v 2 0 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
vn 0.6 0 0.8
o wall
usemtl brick
f 1/1/1 2/2/1 3/3/1 4/4/1
o post
usemtl steel
f 5/1/2 6/2/2 7/3/2
usemtl paint
f 5/1/1 7/3/1 8/4/1
f 5/1/1 8/4/1 9/1/1
"""

MTL = """# written by hand
newmtl brick
Kd 0.64 0.5 0.25
Ks 0.3 0.3 0.3
Ns 96.078431
map_Kd -s 1 1 1 -o 0 0 ../textures/brick wall.png

newmtl steel
Kd 0.1 0.2 0.3
Ks 0.5 0.5 0.5
Ns 20

newmtl paint
Kd 0.9 0.1 0.1
map_Kd ..\\textures\\missing.png
"""


def _write(tmp_path, texture: bytes | None = None):
    models = tmp_path / "models"
    (models / "lib").mkdir(parents=True)
    (tmp_path / "models" / "textures").mkdir()
    (models / "scene.obj").write_text(OBJ)
    (models / "lib" / "things.mtl").write_text(MTL)
    if texture is None:
        pixels = np.zeros((2, 2, 3), np.uint8)
        pixels[0, 0] = (200, 10, 20)  # the image's top-left texel
        pixels[1, 1] = (5, 250, 60)
        Image.fromarray(pixels).save(models / "textures" / "brick wall.png")
    else:
        (models / "textures" / "brick wall.png").write_bytes(texture)
    return models / "scene.obj"


def test_texture_names_skip_the_options_and_keep_spaces():
    words = ["-s", "1", "1", "1", "-o", "0", "0", "../textures/brick", "wall.png"]
    assert texture_name(words) == "../textures/brick wall.png"
    assert texture_name(["-clamp", "on", "a.png"]) == "a.png"
    assert texture_name(["..\\tex\\b.jpg"]) == "../tex/b.jpg"
    assert texture_name(["-bm", "0.5"]) == "0.5"  # an option's value is not taken from a name


def test_a_library_is_read_exactly(tmp_path):
    _write(tmp_path)
    lib = read_library(tmp_path / "models" / "lib" / "things.mtl")
    brick = lib["brick"]
    assert brick.diffuse == (0.64, 0.5, 0.25) and brick.shininess == pytest.approx(96.078431)
    assert brick.texture_path == tmp_path / "models" / "lib" / "../textures/brick wall.png"
    assert lib["steel"].texture is None


def test_parts_are_the_files_objects_with_their_materials_and_textures(tmp_path):
    asset = read_asset(_write(tmp_path))
    # one material: the part is the object; several: a part per material, the object its group
    assert {p.name: p.group for p in asset.parts} == \
        {"wall": "wall", "post_steel": "post", "post_paint": "post"}
    wall = next(p for p in asset.parts if p.name == "wall").material
    # exactly the .mtl's values, not rounded to 8 bits
    assert wall.diffuse == (0.64, 0.5, 0.25) and wall.specular == pytest.approx(0.3)
    assert wall.shininess == pytest.approx(96.078431)
    # the texture ../textures/... relative to lib/, where trimesh leaves the image empty
    texels = wall.texture.pixels
    assert texels[0, 0].tolist()[:3] == [200, 10, 20] and texels[1, 1].tolist()[:3] == [5, 250, 60]
    assert wall.texture.srgb and wall.texture.mipmaps
    # the one that is missing: a note naming the library, the material and the path
    paint = next(p for p in asset.parts if p.name == "post_paint").material
    assert paint.texture is None and paint.diffuse == (0.9, 0.1, 0.1)
    note = next(n for n in asset.notes if "missing.png" in n)
    assert "things.mtl: material 'paint'" in note and "is missing" in note
    assert "../textures/missing.png" in note


def test_a_texture_that_does_not_decode_is_a_note_not_silence(tmp_path):
    asset = read_asset(_write(tmp_path, texture=b"not a picture at all"))
    wall = next(p for p in asset.parts if p.name == "wall").material
    assert wall.texture is None
    assert any("material 'brick'" in n and "cannot be read" in n for n in asset.notes)


def test_the_files_own_normals_linear_textures_and_one_back_face_rule(tmp_path):
    path = _write(tmp_path)
    options = MeshOptions(normals="file", texture_encoding="linear", mipmaps=False,
                          back_faces="keep")
    asset = read_asset(path, options=options)
    steel = next(p for p in asset.parts if p.name == "post_steel")
    np.testing.assert_allclose(steel.geometry.normals, [[0.6, 0.0, 0.8]] * 3)
    crease = next(p for p in read_asset(path).parts if p.name == "post_steel")
    np.testing.assert_allclose(crease.geometry.normals, [[0.0, 0.0, 1.0]] * 3, atol=1e-12)
    wall = next(p for p in asset.parts if p.name == "wall").material
    assert not wall.texture.srgb and not wall.texture.mipmaps
    assert wall.texture.min_filter == "linear"
    assert {p.material.back_faces for p in asset.parts} == {"keep"}


def _scene(path, parts):
    return parse_scene({"camera": {"eye": [0, 1, 5]},
                        "objects": [{"type": "mesh", "file": path.name, "parts": parts}]},
                       path.parent)


def test_a_part_turns_about_the_mean_of_its_vertices_and_takes_its_own_material(tmp_path):
    path = _write(tmp_path)
    scene = _scene(path, {"post": {"rotate": [0, -45, 0], "pivot": "mean"},
                          "wall": {"material": {"diffuse": [0.2, 0.4, 0.6],
                                                "shading": "lambert"}}})
    objects = {o.name.split("/")[-1]: o for o in scene.objects}
    post = np.concatenate([objects["post_steel"].geometry.positions,
                           objects["post_paint"].geometry.positions])
    centre = post.mean(axis=0)
    c, s = np.cos(np.radians(-45)), np.sin(np.radians(-45))
    turn = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    for name in ("post_steel", "post_paint"):
        o = objects[name]
        expected = (o.geometry.positions - centre) @ turn.T + centre
        np.testing.assert_allclose(o.world_vertices, expected, atol=1e-12)
    wall = objects["wall"]
    np.testing.assert_allclose(wall.world_vertices, wall.geometry.positions)  # not moved
    assert wall.material.diffuse == (0.2, 0.4, 0.6) and wall.material.shading == "lambert"
    assert wall.material.id not in (0, objects["post_steel"].material.id)  # numbered
    assert objects["post_steel"].material.diffuse == (0.1, 0.2, 0.3)  # the file's own


def test_a_part_the_file_lacks_is_named_with_the_parts_it_has(tmp_path):
    path = _write(tmp_path)
    with pytest.raises(SceneError, match=r"parts\.fighter1: the file has no part 'fighter1' "
                       r"\(its parts: post, post_paint, post_steel, wall\)"):
        _scene(path, {"fighter1": {"rotate": [0, 45, 0]}})
    with pytest.raises(SceneError, match=r"parts\.wall: unknown key 'spin'"):
        _scene(path, {"wall": {"spin": 1}})


def test_a_scene_file_says_what_loading_its_meshes_changed(tmp_path):
    scene = _scene(_write(tmp_path), {})
    assert any(n.startswith("scene.obj: ") and "missing.png" in n for n in scene.notes)
