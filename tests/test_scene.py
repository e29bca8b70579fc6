"""Scene files, primitives, mesh loading and the float64 eye-space transform."""

from pathlib import Path

import numpy as np
import pytest

from gl.resources import default_scene_path
from gl.scene.loading import SceneError, load_scene, parse_scene, scene_for_mesh
from gl.scene.primitives import menger_solid, menger_sponge

from .conftest import MESHES
from .pa4_files import FRAMEWORK


def minimal(**extra):
    data = {
        "camera": {"eye": [0.0, 2.0, 4.0], "target": [0.0, 0.0, 0.0]},
        "objects": [{"type": "plane", "size": 4.0, "material": {"id": 1}}],
    }
    data.update(extra)
    return data


def test_default_scene_is_the_assignment_scene(default_scene):
    kinds = {o.kind for o in default_scene.objects}
    assert {"menger", "plane"} <= kinds and len(default_scene.objects) >= 3
    sponge = next(o for o in default_scene.objects if o.kind == "menger")
    plane = next(o for o in default_scene.objects if o.kind == "plane")
    assert sponge.triangle_count == menger_sponge(3)[0].shape[0] // 3
    np.testing.assert_array_equal(plane.normals, np.tile([0, 1, 0], (6, 1)))
    assert plane.triangle_count == 2  # single-sided
    assert "ssao" in default_scene.effects
    assert min(default_scene.background) > 0.8  # bright
    assert default_scene_path().name == "default.toml"


def test_menger_level_3_has_8000_cubes_and_no_inner_faces():
    solid = menger_solid(3)
    assert solid.shape == (27, 27, 27) and solid.sum() == 20**3
    positions, normals = menger_sponge(3)
    # Each face of a solid cell is emitted iff its neighbour is empty: count that directly.
    padded = np.pad(solid, 1)
    expected = sum(
        int((solid & ~np.roll(padded, -s, axis=a)[1:-1, 1:-1, 1:-1]).sum())
        for a in range(3) for s in (-1, 1)
    )
    assert len(positions) == expected * 6
    assert np.allclose(np.abs(normals).sum(axis=1), 1)
    assert positions.min() == -0.5 and positions.max() == 0.5
    # every triangle's winding agrees with its normal (counter-clockwise seen from outside)
    tri = positions.reshape(-1, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", cross, normals[::3]) > 0)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (minimal(colour=[1, 1, 1]), "unknown key 'colour'"),
        (minimal(ambient="bright"), "ambient: expected a number"),
        (minimal(effects=["ssao", "bloom"]), "unknown effect 'bloom'"),
        (minimal(background=[2, 0, 0]), "must lie in"),
        ({"objects": minimal()["objects"]}, "missing key 'camera'"),
        (minimal(objects=[]), "at least one"),
        (minimal(objects=[{"type": "torus", "material": {"id": 1}}]), "'torus' is not one of"),
        (minimal(objects=[{"type": "sphere", "material": {}}]), "missing key 'id'"),
        (minimal(objects=[{"type": "sphere", "material": {"id": 0}}]), "0 is the background"),
        (minimal(objects=[{"type": "sphere", "level": 2, "material": {"id": 1}}]),
         "'level' does not apply to a sphere"),
        (minimal(objects=[{"type": "menger", "level": 9, "material": {"id": 1}}]),
         "expected 0 to 4"),
        (minimal(objects=[{"type": "box", "scale": [1, 0, 1], "material": {"id": 1}}]),
         "scale factors must be positive"),
        (minimal(camera={"eye": [0, 0, 1], "target": [0, 0, 1]}), "camera"),
        (minimal(camera={"eye": [0, 1, 1], "near": 10.0, "far": 1.0}), "near < far"),
        (minimal(objects=[{"type": "mesh", "material": {"id": 1}}]), "needs 'file'"),
    ],
)
def test_bad_scene_names_the_key(data, message, tmp_path):
    with pytest.raises(SceneError, match=message):
        parse_scene(data, tmp_path)


def test_a_cameras_error_names_it_once(tmp_path):
    with pytest.raises(SceneError) as caught:
        parse_scene(minimal(camera={"eye": [0, 1, 1], "near": 10.0, "far": 1.0}), tmp_path)
    assert str(caught.value).count("camera") == 1, str(caught.value)


def test_not_toml_says_so(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("camera = [1, 2\n")
    with pytest.raises(SceneError, match=r"broken\.toml: not valid TOML"):
        load_scene(path)


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"", "no triangles|cannot read"), (b"ply\nformat ascii 1.0\nelement vertex 3\n",
                                          "cannot read|no triangles")],
)
def test_empty_or_truncated_mesh_is_a_scene_error(content, message, tmp_path):
    path = tmp_path / "bad.ply"
    path.write_bytes(content)
    with pytest.raises(SceneError, match=message):
        load_scene(path)


def test_missing_mesh_and_nan_vertices(tmp_path):
    with pytest.raises(SceneError, match="no such mesh file"):
        load_scene(tmp_path / "nothing.obj")
    nan = tmp_path / "nan.obj"
    nan.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    with pytest.raises(SceneError, match="1 vertices have NaN or infinite"):
        load_scene(nan)


@pytest.mark.parametrize("name", ["bunny.ply", "teapot.stl", "fandisk.obj", "suzanne.ply"])
def test_mesh_is_fitted_to_a_unit_cube_on_the_ground(name):
    scene = scene_for_mesh(MESHES / name)
    mesh = next(o for o in scene.objects if o.kind == "mesh")
    extent = mesh.positions.max(axis=0) - mesh.positions.min(axis=0)
    assert extent.max() == pytest.approx(1.0)
    assert mesh.positions[:, 1].min() == pytest.approx(0.0, abs=1e-12)
    centre = (mesh.positions.max(axis=0) + mesh.positions.min(axis=0)) / 2
    assert centre[0] == pytest.approx(0, abs=1e-12) and centre[2] == pytest.approx(0, abs=1e-12)
    # the camera frames it: every vertex projects inside the view
    view, proj = scene.camera.view(), scene.camera.projection(4 / 3)
    clip = np.c_[mesh.positions, np.ones(len(mesh.positions))] @ (proj @ view).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.all(clip[:, 3] > 0) and np.abs(ndc[:, :2]).max() < 1.0


def test_far_from_origin_gives_the_same_eye_space_vertices(tmp_path):
    def scene_at(offset):
        o = np.array(offset)
        return parse_scene(
            {
                "camera": {"eye": list(o + [0.3, 0.4, 1.2]), "target": list(o + [0, 0.1, 0])},
                "objects": [{"type": "sphere", "radius": 0.2, "translate": list(o + [0, 0.1, 0]),
                             "material": {"id": 1}}],
            },
            tmp_path,
        )

    near, far = scene_at([0.0, 0.0, 0.0]), scene_at([1e4, -1e4, 1e4])
    a, b = near.vertex_data(), far.vertex_data()
    assert a["position"].dtype == np.float32
    # relative to the object's centre, the float32 vertices do not see the 1e4 offset
    # (float32 world positions at 1e4 would be off by about 1e-3, a whole sample radius)
    assert np.abs(a["position"] - b["position"]).max() < 1e-6
    np.testing.assert_array_equal(a["normal"], b["normal"])
    # and the float64 object-to-eye matrices cancel it before anything is rounded
    (ma,), (mb,) = near.object_to_eye(near.camera.view()), far.object_to_eye(far.camera.view())
    assert np.abs(ma - mb).max() < 1e-9

    def eye(scene, m):
        p = scene.vertex_data()["position"].astype(np.float32)
        return (p @ m[:3, :3].T.astype(np.float32)) + m[:3, 3].astype(np.float32)

    assert np.abs(eye(near, ma) - eye(far, mb)).max() < 1e-6
    # the eye-space vertices are the world-space ones seen by the camera
    view = far.camera.view()
    world = far.objects[0].world_vertices
    expected = world @ view[:3, :3].T + view[:3, 3]
    assert np.abs(eye(far, mb) - expected).max() < 1e-6


def test_bundled_scenes_load():
    for path in sorted(Path(default_scene_path()).parent.glob("*.toml")):
        if "[input]" in path.read_text(encoding="utf-8"):  # reads a folder of its own
            with pytest.raises(SceneError, match=rf"{path.name} reads .*: open that folder"):
                load_scene(path)
            if FRAMEWORK is None:
                continue
            scene = load_scene(FRAMEWORK)
        else:
            scene = load_scene(path)
        assert scene.triangle_count > 0, path


def test_indexed_corners_rebuild_every_triangle(default_scene):
    for obj in default_scene.objects:
        geometry = obj.geometry
        indices = geometry.indices
        assert len(indices) == len(obj.positions) and indices.dtype == np.uint32
        np.testing.assert_array_equal(obj.world_vertices[indices], obj.positions)
        assert len(geometry.positions) <= len(obj.positions)
    total = sum(o.geometry.vertex_count for o in default_scene.objects)
    assert total < 0.4 * sum(len(o.positions) for o in default_scene.objects)  # shared
    indices = default_scene.triangle_indices()
    assert indices.max() == total - 1


def test_a_stray_vertex_far_from_the_mesh_is_said(tmp_path):
    """One vertex at 1e30 makes the box the fit and the camera go by: the mesh would be a
    speck, silently. The real meshes are silent."""
    import trimesh

    from gl.scene.loading import outlier_note, scene_for_mesh

    sphere = trimesh.creation.icosphere(3)
    vertices = sphere.vertices.copy()
    vertices[0] = (1e30, 0.0, 0.0)
    trimesh.Trimesh(vertices, sphere.faces, process=False).export(tmp_path / "stray.obj")
    notes = scene_for_mesh(tmp_path / "stray.obj").notes
    assert any("vertices lie far from the rest" in n and "remove them" in n for n in notes)
    for name in ("bunny.ply", "fandisk.obj", "teapot.stl", "suzanne.ply"):
        scene = scene_for_mesh(MESHES / name)
        assert not any("far from the rest" in n for n in scene.notes), name
    assert outlier_note(sphere.vertices) is None
