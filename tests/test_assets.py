"""The user's own assets: mesh files read as scenes of parts (glTF nodes and instancing,
materials, textures with their samplers, vertex colours, the up axis), crease-angle
normals in numpy, bounded memory, and one line for every kind of bad file."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image
from trimesh.visual.material import PBRMaterial
from trimesh.visual.texture import TextureVisuals

from gl.camera import Camera
from gl.scene.assets import MAX_TEXTURE_SIZE, read_asset
from gl.scene.loading import SceneError, load_scene, parse_scene, scene_for_mesh
from gl.scene.model import MAX_MATERIALS, Scene, SceneObject
from gl.scene.normals import smooth_vertices
from gl.settings import SSAOSettings
from gl.techniques.hemisphere.twin import hemisphere_visibility
from inspector.main import main

from . import assets
from .conftest import MESHES, ROOT, agreement


def srgb_decoded(rgb8) -> np.ndarray:
    c = np.asarray(rgb8, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# --- normals --------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bunny.ply", "fandisk.obj", "teapot.stl", "suzanne.ply"])
def test_smooth_normals_are_trimeshs_smooth_shade_without_its_copies(name):
    """The vectorised crease-angle normals give every corner of every face the normal
    trimesh's smooth_shade (the previous code) gave it, on the bundled meshes. suzanne's
    texture seams split its vertices in the file; the smoothing joins them by position,
    so it is compared with smooth_shade on the mesh merged the same way."""
    raw = trimesh.load(MESHES / name, process=False)
    merged = raw.copy()
    merged.merge_vertices(merge_tex=True, merge_norm=True)
    old = trimesh.graph.smooth_shade(merged, angle=np.radians(30.0))
    order = np.hstack(old.metadata["original_components"])
    expected = np.empty((len(merged.faces), 3, 3))
    expected[order] = old.vertex_normals[old.faces]
    expected_positions = np.empty_like(expected)
    expected_positions[order] = old.vertices[old.faces]
    smooth = smooth_vertices(raw.vertices, raw.faces, np.radians(30.0))
    np.testing.assert_array_equal(raw.vertices[smooth.source][smooth.faces],
                                  expected_positions)
    assert np.abs(smooth.normals[smooth.faces] - expected).max() < 1e-12
    # as many vertices as the split mesh: shared where smooth, split at creases
    assert len(smooth.source) == len(old.vertices)
    assert smooth.closed == merged.is_volume


def test_a_large_flat_face_stays_flat_and_creases_split():
    """A cube smoothed at 100 degrees would round every corner; its faces are large flat
    regions (facets), each kept a component of its own, as smooth_shade does."""
    box = trimesh.creation.box()
    smooth = smooth_vertices(box.vertices, box.faces, np.radians(100.0))
    normals = smooth.normals[smooth.faces]
    face_normals = np.repeat(box.face_normals[:, None], 3, axis=1)
    np.testing.assert_allclose(normals, face_normals, atol=1e-12)
    assert len(smooth.source) == 24 and smooth.closed
    sphere = trimesh.creation.icosphere(2)
    round_ = smooth_vertices(sphere.vertices, sphere.faces, np.radians(180.0))
    assert len(round_.source) == len(sphere.vertices)  # nothing split
    np.testing.assert_allclose(np.linalg.norm(round_.normals, axis=1), 1.0)


def test_an_stl_shares_its_vertices_and_a_colour_per_face_splits_them(tmp_path):
    """An STL repeats every vertex per face: equal positions are one vertex. Faces of
    different colours share no vertex (each keeps its colour), and still smooth together."""
    sphere = trimesh.creation.icosphere(2)
    corners = sphere.vertices[sphere.faces].reshape(-1, 3)
    faces = np.arange(len(corners)).reshape(-1, 3)
    shared = smooth_vertices(corners, faces, np.radians(180.0))
    assert len(shared.source) == len(sphere.vertices)
    half = (np.arange(len(faces)) % 2).astype(np.int64)
    split = smooth_vertices(corners, faces, np.radians(180.0), split=half)
    assert len(split.source) > len(sphere.vertices)
    positions = corners[split.source]
    # vertices at one position (on the colour boundary) keep one normal
    for p in np.unique(positions, axis=0)[:50]:
        at = np.all(positions == p, axis=1)
        assert np.abs(split.normals[at] - split.normals[at][0]).max() < 1e-12


# --- glTF scenes ----------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["glb", "gltf"])
def test_a_gltf_opens_as_its_nodes_with_world_transforms_and_shared_meshes(tmp_path, kind):
    path, expected = assets.textured_scene(tmp_path, kind)
    scene = load_scene(path)
    objects = {o.name.split("/", 1)[-1]: o for o in scene.objects}
    assert set(objects) == {"ground", "checker", "crate", "crate_copy", "painted"}
    fit = objects["checker"].transform  # the checker's node is at the identity
    assert np.allclose(fit[:3, :3], fit[0, 0] * np.eye(3)) and fit[0, 0] > 0
    for node in ("crate", "crate_copy", "painted"):  # the hierarchy composed
        np.testing.assert_allclose(objects[node].transform, fit @ expected["world"][node],
                                   atol=1e-12)
    # instancing kept: one geometry, uploaded once, drawn twice
    assert objects["crate"].geometry is objects["crate_copy"].geometry
    crate = objects["crate"].geometry
    assert len(scene.vertex_data()) == sum(g.vertex_count for g in scene.geometries())
    assert sum(g is crate for g in scene.geometries()) == 1
    # the whole file fits the unit cube and stands on the ground
    lo = np.min([objects[n].bounds[0] for n in objects if n != "ground"], axis=0)
    hi = np.max([objects[n].bounds[1] for n in objects if n != "ground"], axis=0)
    assert np.max(hi - lo) == pytest.approx(1.0) and lo[1] == pytest.approx(0.0, abs=1e-12)
    # each distinct material its own id; the instances share theirs
    ids = {n: o.material.id for n, o in objects.items()}
    assert ids["crate"] == ids["crate_copy"]
    assert len({ids["ground"], ids["checker"], ids["crate"], ids["painted"]}) == 4
    # the factor as the file says it, exactly, times the texture
    assert objects["crate"].material.diffuse == pytest.approx(expected["crate_factor"][:3],
                                                                abs=1e-12)
    checker = objects["checker"].material.texture
    assert checker.size == (4, 4) and checker.wrap == ("repeat", "repeat")
    assert (checker.mag_filter, checker.min_filter, checker.mipmaps) == ("linear", "linear",
                                                                         True)
    # glTF's vertex colours are linear: 8-bit values / 255, not decoded
    painted = objects["painted"].geometry
    np.testing.assert_allclose(np.unique(painted.colors, axis=0),
                               np.unique(expected["painted_colors"][:, :3] / 255.0, axis=0),
                               atol=1e-6)


def _quad_scene(material, geometry, size=64) -> Scene:
    """The unit quad (x, y in [0, 1], z = 0) head-on, filling most of the view."""
    camera = Camera(eye=(0.5, 0.5, 1.4), target=(0.5, 0.5, 0.0), fov=45.0, near=0.1, far=10.0)
    return Scene(camera=camera, objects=[SceneObject("quad", "mesh", geometry, material)])


def _pixel_of(frame, camera, point, size):
    clip = frame.projection @ camera.view() @ np.array([*point, 1.0])
    ndc = clip[:2] / clip[3]
    return int((ndc[0] + 1) / 2 * size[0]), int((1 - ndc[1]) / 2 * size[1])


@pytest.mark.gl
@pytest.mark.parametrize("filtering", ["linear", "nearest"])
def test_the_diffuse_buffer_is_the_textures_decoded_colour_at_known_uvs(
        tmp_path, make_pipeline, filtering):
    """The checker's four colours at the centres of its quadrants (uv 0.25 and 0.75: in a
    4x4 texture, between two texels of one colour, so linear filtering gives the colour
    exactly), sRGB-decoded as glTF says. With the file's sampler set to NEAREST, a point
    inside a texel but off its centre gets the texel's colour exactly too."""
    path, expected = assets.textured_scene(tmp_path, "gltf")
    if filtering == "nearest":
        header = json.loads(path.read_text())
        header["samplers"] = [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071,
                               "wrapT": 33071}]
        for texture in header["textures"]:
            texture["sampler"] = 0
        path.write_text(json.dumps(header))
    checker = next(o for o in load_scene(path).objects if o.name.endswith("checker"))
    texture = checker.material.texture
    if filtering == "nearest":
        assert texture.mag_filter == "nearest" and texture.wrap == ("clamp", "clamp")
        assert not texture.mipmaps
    scene = _quad_scene(checker.material, checker.geometry)
    size = (64, 64)
    pipeline = make_pipeline(scene, SSAOSettings(enabled=False), size)
    pipeline.render(("diffuse",), force=True)
    diffuse = pipeline.read("diffuse")[..., :3].astype(np.float64)
    frame = pipeline.last_frame
    offsets = [(0.0, 0.0)] if filtering == "linear" else [(0.0, 0.0), (0.08, -0.06)]
    for (u, v), rgb8 in expected["checker_uv_colors"].items():
        for du, dv in offsets:
            col, row = _pixel_of(frame, scene.camera, (u + du, v + dv, 0.0), size)
            got = diffuse[row, col]
            want = srgb_decoded(rgb8)
            assert np.abs(got - want).max() <= 1.5 / 255, ((u, v), got * 255, want * 255)
            # decoded, not the file's 8-bit values (200 is 0.58 linear)
            assert np.abs(got - np.asarray(rgb8) / 255.0).max() > 0.1


@pytest.mark.gl
def test_vertex_colours_reach_the_diffuse_buffer_decoded_outside_gltf(tmp_path, make_pipeline):
    """A PLY's 8-bit vertex colours are sRGB (decoded); a material-less mesh with them is
    drawn in them, not in the default material's colour."""
    box = trimesh.creation.box()
    mesh = trimesh.Trimesh(box.vertices, box.faces,
                           vertex_colors=np.tile([200, 100, 50, 255], (len(box.vertices), 1)),
                           process=False)
    path = tmp_path / "painted.ply"
    path.write_bytes(mesh.export(file_type="ply"))
    scene = scene_for_mesh(path)
    pipeline = make_pipeline(scene, SSAOSettings(enabled=False), (96, 72))
    pipeline.render(("diffuse",), force=True)
    diffuse = pipeline.read("diffuse")[..., :3].astype(np.float64) / 1.0
    material = pipeline.read("material")
    painted = diffuse[material == scene.objects[1].material.id]
    assert len(painted) > 100
    np.testing.assert_allclose(painted, np.broadcast_to(srgb_decoded([200, 100, 50]),
                                                        painted.shape), atol=1.5 / 255)


@pytest.mark.gl
def test_gpu_equals_the_cpu_twin_on_a_textured_multi_material_scene(tmp_path, make_pipeline):
    path, _ = assets.textured_scene(tmp_path, "glb")
    scene = load_scene(path)
    for interpolate in (False, True):
        pipeline = make_pipeline(scene, SSAOSettings(interpolate=interpolate), (200, 150))
        pipeline.render(("visibility",), force=True)
        frame, s = pipeline.last_frame, pipeline.settings
        gpu = pipeline.read("visibility")
        cpu = hemisphere_visibility(pipeline.read("position"), pipeline.read("normal"),
                                    frame.projection, frame.pattern["rays"], s.radius, s.cosine,
                                    s.interpolate)
        assert agreement(gpu, cpu) >= 0.999
        ids = np.unique(pipeline.read("material"))
        assert len(ids) >= 5  # background, ground and three file materials on screen


def _many_materials(path: Path, count: int) -> None:
    scene = trimesh.Scene()
    for i in range(count):
        quad = trimesh.creation.box(extents=(0.8, 0.8, 0.1))
        quad.apply_translation((i % 8, i // 8, 0))
        colour = [int(255 * (i + 1) / count), 80 + 40 * (i % 2), 40, 255]
        quad.visual = TextureVisuals(uv=np.zeros((len(quad.vertices), 2)),
                                     material=PBRMaterial(name=f"m{i}", baseColorFactor=colour))
        scene.add_geometry(quad, geom_name=f"q{i}")
    path.write_bytes(scene.export(file_type="glb"))


def test_materials_beyond_the_ids_share_the_last_and_keep_their_colours(tmp_path):
    path = tmp_path / "many.glb"
    count = MAX_MATERIALS + 8
    _many_materials(path, count)
    scene = load_scene(path)
    ids = [o.material.id for o in scene.objects[1:]]
    assert max(ids) == MAX_MATERIALS - 1 and min(ids) == 2
    assert len(set(ids)) == MAX_MATERIALS - 2  # every id from 2 to 255
    colours = {o.material.diffuse for o in scene.objects[1:]}
    assert len(colours) == count
    assert any(f"share id {MAX_MATERIALS - 1}" in note for note in scene.notes)


def test_a_texture_wider_than_the_limit_is_scaled_down_with_a_note(tmp_path):
    wide = Image.fromarray(np.full((4, MAX_TEXTURE_SIZE + 904, 3), 120, dtype=np.uint8))
    quad = trimesh.creation.box()
    quad.visual = TextureVisuals(uv=np.zeros((len(quad.vertices), 2)),
                                 material=PBRMaterial(baseColorTexture=wide))
    path = tmp_path / "wide.glb"
    path.write_bytes(trimesh.Scene(quad).export(file_type="glb"))
    asset = read_asset(path)
    assert asset.parts[0].material.texture.size[0] == MAX_TEXTURE_SIZE
    assert any("scaled" in note for note in asset.notes)


# --- up axis and scene files ----------------------------------------------------------
def test_z_up_stands_a_z_up_file_upright():
    """The teapot STL is Z-up (extents 63 x 39 x 29.5, spout along x): read Y-up it lies
    on its side, 39/63 tall; read Z-up it stands 29.5/63 tall."""
    extents = trimesh.load(MESHES / "teapot.stl").extents
    for up, tall in (("y", extents[1]), ("z", extents[2])):
        teapot = scene_for_mesh(MESHES / "teapot.stl", up=up).objects[1]
        height = teapot.bounds[1, 1] - teapot.bounds[0, 1]
        assert height == pytest.approx(tall / extents.max(), rel=1e-9)
        assert scene_for_mesh(MESHES / "teapot.stl", up=up).up == up
    # a scene's own key, and the command line's over it
    data = {"camera": {"eye": [0, 1, 3]}, "up": "z",
            "objects": [{"type": "mesh", "file": "teapot.stl", "normalize": True}]}
    scene = parse_scene(data, MESHES)
    assert scene.objects[0].bounds[1, 1] - scene.objects[0].bounds[0, 1] == \
        pytest.approx(extents[2] / extents.max())
    assert parse_scene(data, MESHES, up="y").up == "y"


def test_a_scene_file_places_a_gltf_with_its_materials_or_its_own(tmp_path):
    path, _ = assets.textured_scene(tmp_path, "glb")
    base = {"camera": {"eye": [0, 2, 5]},
            "objects": [{"type": "plane", "size": 6, "material": {"id": 3}},
                        {"type": "mesh", "file": path.name, "normalize": True,
                         "translate": [1, 0, 0], "name": "asset"}]}
    scene = parse_scene(base, tmp_path)
    assert [o.name for o in scene.objects][1:] == ["asset/checker", "asset/crate",
                                                   "asset/crate_copy", "asset/painted"]
    ids = [o.material.id for o in scene.objects]
    assert ids[0] == 3 and 3 not in ids[1:]  # the file's materials take the free ids
    assert scene.objects[1].material.texture is not None
    base["objects"][1]["material"] = {"id": 5, "diffuse": [0.2, 0.4, 0.6]}
    scene = parse_scene(base, tmp_path)
    assert {o.material.id for o in scene.objects[1:]} == {5}
    assert all(o.material.texture is None for o in scene.objects[1:])
    with pytest.raises(SceneError, match=r"objects\[0\]: missing key 'material'"):
        parse_scene({"camera": {"eye": [0, 1, 2]}, "objects": [{"type": "box"}]}, tmp_path)


# --- bad files ------------------------------------------------------------------------
BAD_ASSETS = {
    "gltf_missing_bin": r"missing_bin\.gltf: its buffer 'missing_bin\.bin' is missing",
    "gltf_missing_texture": r"materials\[0\] '\w+': its texture images\[0\] "
                            r"'missing_texture\.png' is missing",
    "gltf_undecodable_texture": r"materials\[0\] '\w+': its texture images\[0\] "
                                r"'undecodable_texture\.png' does not decode",
    "point_cloud": r"points\.ply: the file holds no triangles: a point cloud of 1000 points",
    "lines_only": r"lines\.obj: the file holds no triangles: only lines \(12 line elements",
    "truncated_glb": r"truncated\.glb: buffers\[0\] \(the binary chunk\) holds [\d,]+ bytes, "
                     r"the file says [\d,]+ \(the file is cut short\)",
}


@pytest.mark.parametrize("command", ["render", "bench"])
@pytest.mark.parametrize("make", sorted(BAD_ASSETS))
def test_a_bad_asset_is_one_line_and_exit_2(make, command, tmp_path, capsys):
    path = getattr(assets, make)(tmp_path)
    with pytest.raises(SceneError, match=BAD_ASSETS[make]):
        load_scene(path)
    out = tmp_path / "out"
    out.mkdir()
    extra = ["--out", str(out)] if command == "render" else ["--json", str(out / "b.json")]
    assert main([command, str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert re.search(BAD_ASSETS[make], err)
    assert list(out.iterdir()) == []


# --- memory ---------------------------------------------------------------------------
def _peak_rss_mb(args: list[str], env: dict | None = None) -> tuple[int, float, str]:
    """Run the command line in a fresh interpreter: exit status, its peak RSS (MB), stderr."""
    # VmHWM: the high-water mark of this process's own memory since its exec. (Not
    # ru_maxrss, which Linux carries over an exec from the forked copy of the parent: a
    # test process of 380 MB would make every child report at least that.)
    code = ("import sys\nfrom inspector.main import main\nrc = main(sys.argv[1:])\n"
            "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
            "print(int(hwm.split()[1]) / 1024)\nsys.exit(rc)\n")
    import os

    result = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                            text=True, cwd=ROOT, env={**os.environ, **(env or {})},
                            timeout=600)
    peak = float(result.stdout.strip().splitlines()[-1]) if result.stdout.strip() else 0.0
    return result.returncode, peak, result.stderr


@pytest.mark.gl
def test_many_textured_components_load_in_bounded_memory(tmp_path):
    """2000 disjoint quads sharing one 512x512 texture: the old smoothing made a sub-mesh
    per quad, each with its own copy of the texture (about 1 MB each, 2 GB in all; the
    Khronos model of the issue grew to 24 GB). Now the texture is one, whatever the count."""
    path = assets.many_textured_components(tmp_path, components=2000, texture_size=512)
    rc, peak, err = _peak_rss_mb(["render", str(path), "--size", "64x48", "--rays", "4",
                                  "--out", str(tmp_path / "out")])
    assert rc == 0, err
    assert peak < 700, peak  # MB; the process alone is about 250


@pytest.mark.gl
def test_a_file_that_needs_more_than_the_limit_is_refused_before_the_work(tmp_path,
                                                                           monkeypatch):
    from gl.scene import assets as asset_module

    path = assets.noisy_icosphere(tmp_path, subdivisions=7)  # 327,680 triangles
    rc, _, err = _peak_rss_mb(["render", str(path), "--out", str(tmp_path / "out")],
                              env={"SSAO_INSPECTOR_MEMORY_GB": "0.4"})
    assert rc == 2
    line = err.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert str(path) in line and "327,680 triangles" in line
    assert re.search(r"needs about 0\.\d+ GB of memory .* the limit is 0\.4 GB", line)
    assert not (tmp_path / "out").exists()
    # refused before any of the work: nothing is smoothed
    monkeypatch.setenv("SSAO_INSPECTOR_MEMORY_GB", "0.4")
    monkeypatch.setattr(asset_module, "mesh_geometry", lambda *a, **k: pytest.fail("smoothed"))
    with pytest.raises(SceneError, match="needs about"):
        load_scene(path)
    # and a file too big to parse is refused before it is read
    monkeypatch.setattr(asset_module, "_read", lambda p: pytest.fail("read"))
    monkeypatch.setenv("SSAO_INSPECTOR_MEMORY_GB", "0.27")
    with pytest.raises(SceneError, match=r"reading it needs about .* \(6 MB of PLY\)"):
        load_scene(path)
    monkeypatch.undo()
    rc, _, err = _peak_rss_mb(["render", str(path), "--size", "32x24", "--out",
                               str(tmp_path / "out")], env={"SSAO_INSPECTOR_MEMORY_GB": "2"})
    assert rc == 0, err


# --- proxies for a moving camera ------------------------------------------------------
@pytest.mark.gl
def test_a_big_mesh_gets_a_proxy_that_only_a_moving_camera_draws(tmp_path, make_pipeline,
                                                                   monkeypatch):
    """Above PROXY_ABOVE triangles the window's loads give a geometry a decimated proxy;
    the pipeline draws it only with ``proxies`` on (the frames say so), and a frame with
    them off is the mesh's own, pixel for pixel."""
    from gl.scene import assets as asset_module

    monkeypatch.setattr(asset_module, "PROXY_ABOVE", 10_000)
    monkeypatch.setattr(asset_module, "PROXY_TRIANGLES", 2_000)
    path = assets.noisy_icosphere(tmp_path, subdivisions=5)  # 20,480 triangles
    plain = scene_for_mesh(path)
    scene = load_scene(path, proxies=True)
    mesh = scene.objects[1].geometry
    assert plain.objects[1].geometry.proxy is None and mesh.proxy is not None
    assert 1_800 <= mesh.proxy.triangle_count <= 2_200 and mesh.proxy.closed
    np.testing.assert_array_equal(mesh.proxy.centre, mesh.centre)
    pipeline = make_pipeline(scene, SSAOSettings(enabled=False), (160, 120))
    reference = make_pipeline(plain, SSAOSettings(enabled=False), (160, 120))
    reference.render(("final",))
    pipeline.render(("final",))
    full = pipeline.read("final")
    np.testing.assert_array_equal(full, reference.read("final"))
    pipeline.proxies = True
    report = pipeline.render(("final",))
    assert pipeline.last_frame.proxies and [t.name for t in report.ran] == ["forward"]
    drawn, whole = mesh.proxy.triangle_count + 2, mesh.triangle_count + 2  # and the ground
    assert report.notes["forward"] == f"proxy while moving: {drawn:,} of {whole:,} triangles"
    moving = pipeline.read("final").astype(float)
    difference = np.abs(moving - full).mean() / 255
    assert 0 < difference < 0.02  # the same object, other facets
    pipeline.proxies = False
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["forward"] and "forward" not in report.notes
    np.testing.assert_array_equal(pipeline.read("final"), full)


def test_an_embedded_texture_that_does_not_decode_is_named(tmp_path):
    """A GLB's image inside its buffer, damaged: trimesh drops the texture silently; the
    loader says which material's texture does not decode."""
    path, _ = assets.textured_scene(tmp_path, "glb")
    data = bytearray(path.read_bytes())
    start = data.find(b"\x89PNG")
    assert start > 0
    data[start + 16:start + 48] = b"\x00" * 32  # the header chunk's fields and CRC
    path.write_bytes(bytes(data))
    with pytest.raises(SceneError, match=r"textured\.glb: materials\[\d+\] '\w+': its texture "
                                         r"images\[\d+\] \(in bufferViews\[\d+\]\) does not "
                                         r"decode \(UnidentifiedImageError\)$"):
        load_scene(path)
