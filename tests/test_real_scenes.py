"""Real scenes drawn as their files say: back faces by the material's rule, alpha masks in
the object passes and the truth, materials by content, shared textures, glTF cameras and
extensions, normal maps, the ground plane's rule and the bad parts of a file named."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from gl.camera import Camera
from gl.references import OcclusionTracer, raytraced_visibility
from gl.scene.assets import SceneError, read_asset
from gl.scene.loading import load_scene, parse_scene
from gl.scene.model import Geometry, Material, Scene, SceneObject, Texture
from gl.settings import SSAOSettings
from inspector.main import main

from .conftest import render_buffers
from .gltf_builder import GltfBuilder, quad, tilted_normal_map_square

CAMERA = {"eye": [0.0, 0.0, 3.0], "target": [0.0, 0.0, 0.0], "fov": 40.0, "near": 0.1,
          "far": 20.0}
SIZE = (64, 48)


def scene_of(folder, file: str, **options) -> Scene:
    """The file alone, unmoved, seen from (0, 0, 3) looking down -z."""
    data = {"camera": CAMERA, "objects": [{"type": "mesh", "file": file}]}
    return parse_scene(data, folder, **options)


def covered(buffers) -> np.ndarray:
    return buffers["position"][..., 2] != 0


# --- back faces ---------------------------------------------------------------------------
@pytest.mark.gl
def test_a_mesh_file_back_face_is_drawn_facing_the_viewer_and_the_truth_agrees(
        tmp_path, make_pipeline):
    """An OBJ square wound clockwise seen from the camera: OBJ has no notion of sides, so
    it is double-sided, its normal turned toward the viewer (as Cycles does): open, 1.
    Kept as stored (the rule of the scene's own primitives), SSAO's samples go behind it."""
    (tmp_path / "q.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 3 2\nf 1 4 3\n")
    scene = scene_of(tmp_path, "q.obj")
    assert scene.objects[0].material.back_faces == "flip"
    b = render_buffers(make_pipeline(scene, SSAOSettings(), SIZE))
    on = covered(b)
    assert on.sum() > 600
    assert np.all(b["normal"][on][:, 2] > 0.999)  # eye space: toward the viewer
    assert b["visibility"][on].min() > 0.99
    truth = raytraced_visibility(scene, scene.camera, b["position"][..., :3],
                                 b["normal"][..., :3], 0.1, 64)
    assert truth[on].min() > 0.99
    # the same square with the primitives' rule: the normal as stored, away from the viewer
    kept = parse_scene({"camera": CAMERA, "objects": [
        {"type": "mesh", "file": "q.obj", "material": {"id": 3, "back_faces": "keep"}}]},
        tmp_path)
    b = render_buffers(make_pipeline(kept, SSAOSettings(), SIZE))
    assert np.all(b["normal"][covered(b)][:, 2] < -0.999)
    assert b["visibility"][covered(b)].mean() < 0.5  # its samples behind the square


def _sided_quads(tmp_path, double_sided: bool, facing: int, scale=None):
    g = GltfBuilder()
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]},
                   doubleSided=double_sided)
    node = {"mesh": g.mesh(*quad(size=1.5, facing=facing)[:2], material=m)}
    if scale is not None:
        node["scale"] = scale
    g.node(**node)
    return g.save(tmp_path / f"sided_{double_sided}_{facing}_{scale is not None}.gltf")


@pytest.mark.gl
@pytest.mark.parametrize(("double_sided", "facing", "scale", "drawn", "normal_z"), [
    (False, -1, None, False, None),  # single-sided, seen from behind: culled
    (True, -1, None, True, 1.0),  # double-sided, seen from behind: normal toward the viewer
    (False, 1, None, True, 1.0),  # single-sided, seen from the front
    (False, 1, [-1.0, 1.0, 1.0], True, 1.0),  # mirrored by its node: clockwise is its front
])
def test_a_gltf_material_decides_its_back_faces(tmp_path, make_pipeline, double_sided,
                                                facing, scale, drawn, normal_z):
    path = _sided_quads(tmp_path, double_sided, facing, scale)
    scene = scene_of(tmp_path, path.name)
    assert scene.objects[0].material.back_faces == ("flip" if double_sided else "cull")
    b = render_buffers(make_pipeline(scene, SSAOSettings(), SIZE))
    on = covered(b)
    assert (on.sum() > 600) == drawn
    if drawn:
        assert np.all(b["normal"][on][:, 2] > 0.999 * normal_z)


# --- alpha masks --------------------------------------------------------------------------
def _half_cut_card(mode: str | None, cutoff: float | None = None) -> GltfBuilder:
    """A card in z = 0 whose texture is transparent (alpha 0) on its left half, opaque on
    its right, in front of a red wall in z = -1."""
    g = GltfBuilder()
    pixels = np.zeros((8, 8, 4), dtype=np.uint8)
    pixels[..., 1] = 220
    pixels[:, 4:, 3] = 255
    texture = g.texture(g.image(pixels), {"magFilter": 9728, "minFilter": 9728,
                                          "wrapS": 33071, "wrapT": 33071})
    card = {"pbrMetallicRoughness": {"baseColorTexture": {"index": texture}},
            "doubleSided": True}
    if mode is not None:
        card["alphaMode"] = mode
    if cutoff is not None:
        card["alphaCutoff"] = cutoff
    positions, indices, uvs = quad(size=1.0)
    g.node(mesh=g.mesh(positions, indices, uvs, material=g.material(**card)))
    wall = g.material(pbrMetallicRoughness={"baseColorFactor": [0.9, 0.1, 0.1, 1]})
    g.node(mesh=g.mesh(*quad(z=-1.0, size=4.0)[:2], material=wall))
    return g


@pytest.mark.gl
@pytest.mark.parametrize("mode", ["MASK", "BLEND", "OPAQUE"])
def test_an_alpha_mask_cuts_the_card_in_the_gbuffer_and_the_forward_pass(
        tmp_path, make_pipeline, mode):
    path = _half_cut_card(mode).save(tmp_path / f"card_{mode}.gltf")
    scene = scene_of(tmp_path, path.name)
    assert scene.masked == (mode != "OPAQUE")
    b = render_buffers(make_pipeline(scene, SSAOSettings(), SIZE),
                       ("position", "normal", "visibility", "diffuse"))
    row, left, right = 24, 27, 37  # through the card's transparent and opaque halves
    z = b["position"][row, :, 2]
    assert z[right] == pytest.approx(-3.0, abs=1e-3)
    assert z[left] == pytest.approx(-3.0 if mode == "OPAQUE" else -4.0, abs=1e-3)
    # the forward pass (SSAO off, only the final image) cuts it the same way
    forward = make_pipeline(scene, SSAOSettings(enabled=False), SIZE)
    report = forward.render(("final",), force=True)
    assert "forward" in [t.name for t in report.ran]
    final = forward.read("final")[row].astype(np.float64)
    assert final[right, 1] > final[right, 0]  # the card's green
    assert (final[left, 0] > final[left, 1]) == (mode != "OPAQUE")  # the wall's red


def _two_point_truth(scene: Scene, tracer: OcclusionTracer) -> np.ndarray:
    """The truth at two points of a wall just behind the card (z = -0.05), facing it:
    behind its transparent half (x = -0.25) and its opaque half (x = +0.25)."""
    position = np.array([[[-0.25, 0.0, -3.05], [0.25, 0.0, -3.05]]], dtype=np.float32)
    normal = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]], dtype=np.float32)
    return raytraced_visibility(scene, scene.camera, position, normal, 0.1, 1024,
                                tracer=tracer)[0]


@pytest.mark.parametrize("backend", ["embree", "trimesh"])
def test_the_truth_sees_through_a_cut_out_texel(tmp_path, backend):
    """Behind the card's opaque half, at 0.05 from it with radius 0.1, cosine rays within
    60 degrees of the normal meet it: visibility 1 - sin^2(60) = 0.25. Behind the cut-out
    half nothing is within reach: 1. Without the mask, both 0.25."""
    for mode, expected in (("MASK", (1.0, 0.25)), ("OPAQUE", (0.25, 0.25))):
        path = _half_cut_card(mode).save(tmp_path / f"truth_{mode}.gltf")
        scene = scene_of(tmp_path, path.name)
        got = _two_point_truth(scene, OcclusionTracer.for_scene(scene, backend))
        assert got == pytest.approx(expected, abs=0.01), mode


def test_a_segment_goes_on_through_cut_out_texels_only():
    """A direct check of the tracer: a masked square in z = 1, alpha 0 on x < 0."""
    pixels = np.zeros((4, 4, 4), dtype=np.uint8)
    pixels[:, 2:, 3] = 255
    geometry = Geometry(np.array([[-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1.0]]),
                        np.tile([0, 0, -1.0], (4, 1)), np.array([0, 1, 2, 0, 2, 3], np.uint32),
                        uvs=np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32))
    material = Material(texture=Texture(pixels, wrap=("clamp", "clamp")), alpha_mode="mask")
    scene = Scene(Camera(eye=(0, 0, 5)), [SceneObject("q", "mesh", geometry, material)])
    xs = np.linspace(-0.95, 0.95, 20)
    origins = np.stack([xs, np.zeros(20), np.zeros(20)], axis=1)
    up = np.tile([0.0, 0.0, 1.0], (20, 1))
    for backend in ("embree", "trimesh"):
        tracer = OcclusionTracer.for_scene(scene, backend)
        np.testing.assert_array_equal(tracer.occluded(origins, up, 2.0), xs > 0)
        assert not tracer.occluded(origins, up, 0.5).any()  # short of the square


# --- materials and textures ---------------------------------------------------------------
def test_materials_that_draw_the_same_share_an_id_and_an_image_is_one_texture(tmp_path):
    g = GltfBuilder()
    image = g.image(np.full((4, 4, 3), 150, dtype=np.uint8))
    texture = g.texture(image)
    other_texture = g.texture(image)  # the same image and sampler through another texture
    contents = [
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": texture}}},
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": other_texture}}},
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": texture},
                                  "baseColorFactor": [0.5, 0.5, 0.5, 1]}},
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": texture}},
         "alphaMode": "MASK"},
        {"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.3, 0.4, 1]}},
    ]
    for i, content in enumerate(contents * 2):  # each twice, under another name
        m = g.material(name=f"m{i}", **content)
        positions, indices, uvs = quad(size=0.4)
        g.node(mesh=g.mesh(positions + [i % 5, i // 5, 0], indices, uvs, material=m))
    scene = load_scene(g.save(tmp_path / "many.gltf"))
    objects = [o for o in scene.objects if o.kind == "mesh"]
    ids = [o.material.id for o in objects]
    assert ids[:5] == ids[5:]  # the same content under another name: the same id
    assert len(set(ids[:5])) == 4  # the first two draw the same (one image, one sampler)
    # one texture for the image; the masked material reads its alpha: an RGBA copy
    assert objects[0].material.texture is objects[1].material.texture
    assert objects[0].material.texture is objects[2].material.texture
    assert len({id(t) for t in scene.textures()}) == 2
    assert objects[0].material.texture.pixels.shape[2] == 3
    assert objects[3].material.texture.pixels.shape[2] == 4


def test_specular_glossiness_draws_its_diffuse_and_texture_transforms_move_the_uvs(tmp_path):
    g = GltfBuilder()
    image = g.texture(g.image(np.full((2, 2, 3), 200, dtype=np.uint8)))
    gloss = g.material(
        pbrMetallicRoughness={"baseColorFactor": [0, 0, 0, 1]},  # the fallback for others
        extensions={"KHR_materials_pbrSpecularGlossiness": {
            "diffuseFactor": [0.2, 0.5, 0.8, 1.0], "diffuseTexture": {"index": image},
            "glossinessFactor": 0.75}})
    moved = g.material(pbrMetallicRoughness={"baseColorTexture": {
        "index": image, "extensions": {"KHR_texture_transform": {
            "offset": [0.5, 0.25], "scale": [0.5, 2.0], "rotation": math.pi / 2}}}})
    positions, indices, uvs = quad()
    g.node(mesh=g.mesh(positions, indices, uvs, material=gloss))
    g.node(mesh=g.mesh(positions + [2, 0, 0], indices, uvs, material=moved))
    g.json["extensionsUsed"] = ["KHR_materials_pbrSpecularGlossiness",
                                "KHR_texture_transform", "KHR_materials_sheen"]
    g.json["extensionsRequired"] = ["KHR_draco_mesh_compression_not_real"]
    asset = read_asset(g.save(tmp_path / "ext.gltf"))
    first, second = asset.parts
    assert first.material.diffuse == pytest.approx((0.2, 0.5, 0.8))
    assert first.material.texture is not None
    # glTF's (u, v), v down: u' = 0.5 - 2 v, v' = 0.25 + 0.5 u (scale, then rotate by 90
    # degrees, then offset, as the extension's GLSL does)
    gl_uv = second.geometry.uvs.astype(np.float64)
    u, v = uvs[:, 0], 1.0 - uvs[:, 1]
    expected = np.stack([0.5 - 2.0 * v, 0.25 + 0.5 * u], axis=1)
    got = np.stack([gl_uv[:, 0], 1.0 - gl_uv[:, 1]], axis=1)
    assert sorted(map(tuple, np.round(got, 6))) == sorted(map(tuple, np.round(expected, 6)))
    assert any("requires the glTF extension KHR_draco_mesh_compression_not_real" in n
               for n in asset.notes)
    assert any("uses the glTF extension KHR_materials_sheen" in n for n in asset.notes)


# --- normal maps --------------------------------------------------------------------------
@pytest.mark.gl
def test_a_normal_map_bends_the_gbuffer_normal_and_the_toggle_turns_it_off(tmp_path,
                                                                          make_pipeline):
    """A constant normal map tilted 30 degrees toward +u: the square's eye-space normal
    turns 30 degrees toward +x (its u runs along x), exactly, and the truth and SSAO read
    that normal (they take the g-buffer's)."""
    g, texel = tilted_normal_map_square(30.0)
    path = g.save(tmp_path / "bumpy.gltf")
    stored = (texel / 255.0) * 2 - 1
    expected = stored / np.linalg.norm(stored)
    for normal_maps, want in ((True, expected), (False, np.array([0.0, 0.0, 1.0]))):
        scene = scene_of(tmp_path, path.name, normal_maps=normal_maps)
        b = render_buffers(make_pipeline(scene, SSAOSettings(), SIZE))
        n = b["normal"][covered(b)][:, :3]
        assert np.abs(n - want).max() < 2e-3, normal_maps
    g.json["images"][0] = {"uri": "gone.png"}
    g.save(tmp_path / "gone.gltf")
    with pytest.raises(SceneError, match=r"its normal map: its texture images\[0\] .*"
                                         r"--no-normal-maps"):
        scene_of(tmp_path, "gone.gltf")
    scene_of(tmp_path, "gone.gltf", normal_maps=False)  # a part not used never stops it


# --- cameras and the ground ---------------------------------------------------------------
def _with_camera(tmp_path) -> tuple:
    g = GltfBuilder()
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]})
    g.node(mesh=g.mesh(*quad(size=2.0)[:2], material=m))
    g.json["cameras"] = [{"type": "perspective", "name": "front",
                          "perspective": {"yfov": math.radians(50), "znear": 0.5,
                                          "zfar": 40.0}},
                         {"type": "orthographic", "orthographic": {}}]
    # camera 0 at (0, 0, 4) looking down -z; its parent scales the scene by 2
    child = g.node(root=False, camera=0, translation=[0.0, 0.0, 2.0])
    g.node(scale=[2.0, 2.0, 2.0], children=[child])
    g.node(camera=1, translation=[0.0, 0.0, 5.0])
    return g.save(tmp_path / "camera.gltf")


def test_a_gltf_camera_frames_the_scene_in_its_place(tmp_path):
    path = _with_camera(tmp_path)
    scene = load_scene(path)
    cam = scene.camera
    # the file is fitted into a unit cube: the square (2 across) becomes 1 across
    assert cam.fov == pytest.approx(50.0)
    assert cam.eye == pytest.approx((0.0, 0.5, 2.0))  # (0, 0, 4) halved, lifted to rest on y=0
    assert np.subtract(cam.target, cam.eye) / np.linalg.norm(
        np.subtract(cam.target, cam.eye)) == pytest.approx((0.0, 0.0, -1.0))
    assert cam.near == pytest.approx(0.25) and cam.far == pytest.approx(20.0)
    assert not any(o.kind == "plane" for o in scene.objects)  # a whole scene: no ground
    assert any("orthographic" in n for n in scene.notes)
    fitted = load_scene(path, camera="fit")
    assert fitted.camera.eye != cam.eye
    with pytest.raises(SceneError, match=r"--camera 3: the file's cameras are 0 'front'"):
        load_scene(path, camera=3)


def test_the_command_line_moves_the_camera_and_says_a_bad_one_in_a_line(tmp_path, capsys):
    path = _with_camera(tmp_path)
    out = tmp_path / "out"
    assert main(["render", str(path), "--size", "32x24", "--rays", "4", "--out", str(out),
                 "--eye", "-1,0.5,2", "--target", "0,0.5,0", "--fov", "30", "--npz"]) == 0
    projection = np.load(next(out.glob("*.npz")))["projection"]
    assert projection[1, 1] == pytest.approx(1.0 / math.tan(math.radians(15.0)), rel=1e-5)
    for bad, words in ((["--camera", "5"], "--camera 5: the file's cameras are"),
                       (["--eye", "0,0"], "expected X,Y,Z"),
                       (["--eye", "0,0.5,0", "--target", "0,0.5,0"], "--eye/--target/--fov")):
        capsys.readouterr()
        assert main(["render", str(path), "--out", str(tmp_path / "bad"), *bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and words in err, err
    assert not (tmp_path / "bad").exists()


def test_the_ground_rule(tmp_path):
    """A flat mesh lying at its lowest point is its own floor (no plane under it, which
    would z-fight); a box resting on its bottom gets the plane just below (never coplanar);
    --ground and --no-ground decide over the rule; a scene file's key adds one."""
    (tmp_path / "flat.obj").write_text("v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n"
                                       "f 1 3 2\nf 1 4 3\n")  # facing up
    flat = load_scene(tmp_path / "flat.obj")
    assert [o.kind for o in flat.objects] == ["mesh"]
    assert any("its own floor" in n for n in flat.notes)
    assert [o.kind for o in load_scene(tmp_path / "flat.obj", ground=True).objects] == \
        ["plane", "mesh"]
    import trimesh

    trimesh.creation.box().export(tmp_path / "box.obj")
    box = load_scene(tmp_path / "box.obj")
    assert [o.kind for o in box.objects] == ["plane", "mesh"]
    assert box.objects[0].bounds[1, 1] == pytest.approx(-1e-3)  # below the box's bottom
    assert [o.kind for o in load_scene(tmp_path / "box.obj", ground=False).objects] == ["mesh"]
    data = {"camera": CAMERA, "ground": True, "objects": [{"type": "mesh", "file": "box.obj"}]}
    assert [o.kind for o in parse_scene(data, tmp_path).objects] == ["plane", "mesh"]


# --- bad files and what loading says ------------------------------------------------------
def test_the_bad_parts_of_a_file_are_named_and_what_is_dropped_gets_a_note(tmp_path, capsys):
    g = GltfBuilder()
    texture = g.texture(g.image(np.full((4, 4, 3), 90, dtype=np.uint8), "wall.png", tmp_path))
    m = g.material(name="wall", pbrMetallicRoughness={"baseColorTexture": {"index": texture}})
    positions, indices, uvs = quad()
    g.node(mesh=g.mesh(positions, indices, uvs, material=m,
                       colors=np.array([[1, 0, 0], [np.nan, 0, 0], [0, 1, 0], [0, 0, 1]])))
    path = g.save(tmp_path / "scene.gltf", bin_file="scene.bin")
    notes = load_scene(path, up="z").notes
    assert any("1 vertex colours are NaN" in n for n in notes)
    assert any("glTF is Y-up by its specification" in n for n in notes)
    # a JPEG whose header is valid and whose data is not
    import io

    from PIL import Image

    jpeg = io.BytesIO()
    Image.new("RGB", (64, 64), (90, 90, 90)).save(jpeg, format="JPEG")
    data = bytearray(jpeg.getvalue())
    data[400:-2] = bytes(len(data) - 402)
    (tmp_path / "wall.png").write_bytes(bytes(data))
    with pytest.raises(SceneError, match=r"scene\.gltf: materials\[0\] 'wall': its texture "
                                         r"images\[0\] 'wall\.png' does not decode"):
        load_scene(path)
    # a buffer cut short
    (tmp_path / "scene.bin").write_bytes((tmp_path / "scene.bin").read_bytes()[:50])
    assert main(["render", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert re.fullmatch(r"error: .*scene\.gltf: buffers\[0\] 'scene\.bin' holds 50 bytes, the "
                        r"file says [\d,]+ \(the file is cut short\)", err), err
    # an OBJ face with two corners
    (tmp_path / "short.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n")
    assert any("1 face with fewer than 3 corners left out" in n
               for n in load_scene(tmp_path / "short.obj").notes)


def test_render_and_bench_print_the_notes_and_render_writes_the_truth(tmp_path, capsys):
    import trimesh

    trimesh.creation.box().export(tmp_path / "q.obj")
    with open(tmp_path / "q.obj", "a") as f:
        f.write("f 1 2\n")
    out = tmp_path / "out"
    assert main(["render", str(tmp_path / "q.obj"), "--size", "40x30", "--rays", "8",
                 "--out", str(out), "--truth", "--npz"]) == 0
    captured = capsys.readouterr()
    assert "note: q: 1 face with fewer than 3 corners left out" in captured.err
    assert "truth: 1024 rays a pixel" in captured.out
    arrays = np.load(next(out.glob("*.npz")))
    scene = load_scene(tmp_path / "q.obj")
    again = raytraced_visibility(scene, scene.camera, arrays["position"][..., :3],
                                 arrays["normal"][..., :3], float(arrays["radius"]))
    np.testing.assert_allclose(arrays["truth"], again, atol=1e-6)
    assert (arrays["truth"] < 0.9).any()  # the box's foot on the ground
    assert list(out.glob("truth_*.png"))


# --- memory -------------------------------------------------------------------------------
@pytest.mark.gl
def test_textures_are_shared_and_the_estimate_bounds_the_peak(tmp_path):
    """60 materials over 3 base-colour images and 3 normal maps of 1024 x 1024 (Sponza's
    shape: 103 materials over 25 images): memory follows the images, not the materials, and
    a run allowed just its estimate stays under it."""
    from gl.scene import assets as asset_module
    from gl.scene.gltf import GltfFile

    from .test_assets import _peak_rss_mb

    rng = np.random.default_rng(0)
    g = GltfBuilder()
    base = [g.texture(g.image(rng.integers(0, 255, (1024, 1024, 3), dtype=np.uint8),
                              f"base{i}.png", tmp_path)) for i in range(3)]
    bumps = [g.texture(g.image(rng.integers(100, 155, (1024, 1024, 3), dtype=np.uint8),
                               f"bump{i}.png", tmp_path)) for i in range(3)]
    positions, indices, uvs = quad(size=0.8)
    for i in range(60):
        m = g.material(name=f"m{i}", doubleSided=True,
                       pbrMetallicRoughness={"baseColorTexture": {"index": base[i % 3]},
                                             "baseColorFactor": [1, 1, 1 - i / 120, 1]},
                       normalTexture={"index": bumps[i % 3]})
        g.node(mesh=g.mesh(positions + [i % 8, i // 8, 0], indices, uvs, material=m))
    path = g.save(tmp_path / "shared.gltf", bin_file="shared.bin")
    scene = load_scene(path)
    assert len(scene.textures()) == 6
    import trimesh

    loaded = trimesh.load(path, process=False)
    gltf = GltfFile(path)
    need, what = asset_module._estimate(
        path, asset_module._instances(path, loaded), gltf,
        asset_module._geometry_materials(gltf.header, loaded))
    assert "6 textures of 6.3 M texels" in what
    limit_gb = need / 1e9 * 1.001
    args = ["render", str(path), "--size", "160x120", "--rays", "8",
            "--out", str(tmp_path / "out")]
    rc, peak_mb, err = _peak_rss_mb(args, env={"SSAO_INSPECTOR_MEMORY_GB": f"{limit_gb:.4f}"})
    assert rc == 0, err
    assert peak_mb * 2**20 < limit_gb * 1e9, (peak_mb, limit_gb)
    rc, _, err = _peak_rss_mb(args, env={"SSAO_INSPECTOR_MEMORY_GB":
                                         f"{need / 1e9 * 0.9:.4f}"})
    assert rc == 2 and "needs about" in err


def test_faces_repeated_by_another_part_are_drawn_once(tmp_path):
    """chair_model.obj repeats its frame's 2684 faces in a second part, and its seat's
    faces once per side: Cycles' AO rays (which skip only their own triangle) are blocked
    by the twin, at distance 0. A double-sided face at the corners of an earlier one is
    drawn once; a part that repeats another face for face is left out."""
    g = GltfBuilder()
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]},
                   doubleSided=True)
    positions, indices, _ = quad()
    two = np.concatenate([positions, positions + [1.0, 0.0, 0.0]])
    g.node(mesh=g.mesh(two, np.concatenate([indices, indices + 4]), material=m))
    g.node(mesh=g.mesh(positions, indices.reshape(-1, 3)[:, ::-1].ravel(), material=m))
    g.node(mesh=g.mesh(two + [0.0, 0.0, 0.0], np.concatenate([indices, indices + 4]),
                       material=m), translation=[0.0, 2.0, 0.0])  # moved: not a repeat
    asset = read_asset(g.save(tmp_path / "twins.gltf"))
    assert [p.geometry.triangle_count for p in asset.parts] == [4, 4]
    assert any("repeats another part face for face" in n for n in asset.notes)
    single = GltfBuilder()  # single-sided twins are a sheet's two sides: both drawn
    m = single.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]})
    single.node(mesh=single.mesh(positions, np.concatenate(
        [indices, indices.reshape(-1, 3)[:, ::-1].ravel()]), material=m))
    assert read_asset(single.save(tmp_path / "sides.gltf")).parts[0].geometry.triangle_count \
        == 4
