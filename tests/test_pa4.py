"""The CS5625 PA4 framework's scene (scenes/pa4.toml) against the framework's own code: the
camera its SSAOSceneController places, the fighter its OBJ loader centres and turns, the
Menger sponge its MengerSponge class builds from cube.obj, the starting values of its
Renderer; and a folder that is not the framework's named for what it lacks.

The framework's algorithms are written out here from its Java (quoted), independently of
the project's code, and the project's scene must agree with them."""

from __future__ import annotations

import numpy as np
import pytest

from gl.camera import Orbit
from gl.scene.assets import SceneError
from gl.scene.loading import load_scene
from gl.settings import SSAOSettings
from gl.techniques import make_settings, technique, with_scene

from .pa4_files import FRAMEWORK, needs_pa4

pytestmark = needs_pa4


@pytest.fixture(scope="module")
def pa4():
    return load_scene(FRAMEWORK)


def _quaternion(axis, angle):
    axis = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    return np.array([*(axis * np.sin(angle / 2)), np.cos(angle / 2)])  # x, y, z, w


def _mul(a, b):
    (x1, y1, z1, w1), (x2, y2, z2, w2) = a, b
    return np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])


def framework_eye(radius, longitude, latitude):
    """SSAOSceneController.updateCamera: orientation = longitudeQuat * latitudeQuat; the
    position (0, 0, radius) rotated by it (Util.rotateTuple: q * v * q^-1)."""
    q = _mul(_quaternion((0, 1, 0), np.radians(longitude)),
             _quaternion((1, 0, 0), np.radians(latitude)))
    v = _mul(_mul(q, [0.0, 0.0, radius, 0.0]), q * [-1, -1, -1, 1])
    return v[:3]


def test_the_camera_is_the_frameworks_orbit(pa4):
    cam = pa4.camera
    np.testing.assert_allclose(cam.eye, framework_eye(15, 50, -40), atol=1e-12)
    np.testing.assert_allclose(cam.eye, (8.80, 9.64, 7.38), atol=0.01)  # the README's words
    assert cam.target == (0.0, 0.0, 0.0) and (cam.fov, cam.near, cam.far) == (45.0, 0.1, 100.0)
    assert cam.orbit_about == Orbit(15.0, 50.0, -40.0)


def test_a_drag_and_the_wheel_turn_it_as_the_framework_does(pa4):
    orbit = pa4.camera.orbit_about
    # mouseDragged: deltaX = -(x - lastX): longitude += deltaX, wrapped to [0, 360]
    turned = orbit.dragged(70.0, 0.0)
    assert turned.longitude == 340.0 and turned.latitude == -40.0
    assert orbit.dragged(-320.0, 0.0).longitude == 10.0
    # latitude += deltaY unless |latitude + deltaY| > 89: then 89 on its own side
    assert orbit.dragged(0.0, 30.0).latitude == -70.0
    assert orbit.dragged(0.0, 60.0).latitude == -89.0
    assert orbit.dragged(0.0, -200.0).latitude == -89.0  # the framework's sign rule
    camera = pa4.camera.placed(orbit.dragged(12.0, -7.0))
    np.testing.assert_allclose(camera.eye, framework_eye(15, 38, -33), atol=1e-12)
    assert camera.orbit_about is not None  # still an orbit camera: the wheel changes radius


def _framework_object_mean(name: str) -> np.ndarray:
    """Geometry.load(..., centerObjects=true): each object's position is the mean of its
    meshes' unique v/vt/vn index triplets' positions."""
    text = (FRAMEWORK / "models" / "default-scene.obj").read_text().splitlines()
    vertices, current, triplets = [], None, {}
    for line in text:
        words = line.split()
        if not words:
            continue
        if words[0] == "v":
            vertices.append([float(w) for w in words[1:4]])
        elif words[0] == "o":
            current = words[1]
        elif words[0] == "usemtl":
            mesh = (current, words[1])
        elif words[0] == "f" and current == name:
            for corner in words[1:]:
                triplets.setdefault(mesh, set()).add(corner)
    points = [vertices[int(t.split("/")[0]) - 1] for mesh in triplets.values() for t in mesh]
    return np.mean(points, axis=0)


def test_the_fighter_turns_about_the_centre_the_frameworks_loader_gives_it(pa4):
    fighter = next(o for o in pa4.objects if o.name.endswith("/fighter1"))
    centre = _framework_object_mean("fighter1")
    # AxisAngle4f(0, 1, 0, -pi/4) about that centre
    c, s = np.cos(-np.pi / 4), np.sin(-np.pi / 4)
    turn = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    expected = (fighter.geometry.positions - centre) @ turn.T + centre
    np.testing.assert_allclose(fighter.world_vertices, expected, atol=1e-9)
    others = [o for o in pa4.objects if o.kind == "mesh" and o is not fighter]
    for o in others:
        np.testing.assert_array_equal(o.transform, np.eye(4))


def test_the_materials_lights_and_background_are_the_frameworks(pa4):
    by_name = {o.name.split("/")[-1]: o for o in pa4.objects}
    assert len(by_name) == 8 and {"Cylinder", "fighter1", "Torus", "Monkey", "Icosphere",
                                  "Cube", "Plane", "MengerSponge"} == set(by_name)
    cylinder = by_name["Cylinder"].material
    assert cylinder.shading == "lambert" and cylinder.diffuse == (0.64, 0.47, 0.26)
    floor = by_name["Plane"].material  # Blinn-Phong, as default-scene.mtl writes it
    assert floor.diffuse == (0.64, 0.64, 0.64) and floor.specular == pytest.approx(0.2)
    assert floor.shininess == 30.0 and floor.texture.name == "../textures/brick1.png"
    assert not floor.texture.srgb and not floor.texture.mipmaps  # 8-bit values, GL_LINEAR
    fighter = by_name["fighter1"].material
    assert fighter.texture.name == "../textures/fighter1.jpg"
    assert by_name["Cube"].material.texture.name == "../textures/tile.jpg"
    sponge = by_name["MengerSponge"].material  # BlinnPhongMaterial(0.1, 0.7, 0.1)
    assert sponge.diffuse == (0.1, 0.7, 0.1) and (sponge.specular, sponge.shininess) == (1, 50)
    assert {o.material.back_faces for o in pa4.objects} == {"keep"}  # nothing culled
    (light,) = pa4.lights
    assert light.kind == "point" and light.position == (50.0, 180.0, 100.0)
    assert pa4.ambient == 0.0 and pa4.background == pytest.approx((76 / 255,) * 3, abs=1e-6)
    assert pa4.notes == []


def _framework_sponge_quads() -> np.ndarray:
    """new MengerSponge(3): mengerStep's centres (a cube kept where at most one of x, y, z
    is 0, at 2 x newScale), each a copy of cube.obj's quads scaled by (1/3)^3, float32 as the
    Java; then the faces two cubes share (one quad at the corners of another) left out."""
    lines = (FRAMEWORK / "models" / "cube.obj").read_text().splitlines()
    corners = np.array([[float(w) for w in line.split()[1:4]] for line in lines
                        if line.startswith("v ")], dtype=np.float32)
    quads = [[int(c.split("/")[0]) - 1 for c in line.split()[1:]] for line in lines
             if line.startswith("f ")]
    centres = []

    def step(center, scale, left):
        if left <= 0:
            centres.append(center)
            return
        new = np.float32(scale / np.float32(3.0))
        for x in (-1, 0, 1):
            for y in (-1, 0, 1):
                for z in (-1, 0, 1):
                    if (x and y) or (x and z) or (y and z):
                        step(center + np.float32(2.0) * np.array([x, y, z], np.float32) * new,
                             new, left - 1)

    step(np.zeros(3, np.float32), np.float32(1.0), 3)
    final = np.float32((1.0 / 3.0) ** 3)
    faces = np.array([[corners[i] * final + c for i in quad] for c in centres for quad in quads])
    keys = {}
    for face in faces:
        key = tuple(sorted(map(tuple, np.round(face.astype(np.float64), 5))))
        keys[key] = keys.get(key, 0) + 1
    return {k for k, n in keys.items() if n == 1}


def test_the_sponge_has_the_frameworks_faces_to_the_vertex(pa4):
    sponge = next(o for o in pa4.objects if o.name == "MengerSponge")
    corners = sponge.positions.reshape(-1, 6, 3)  # two triangles a quad (primitives.py)
    ours = set()
    for quad in corners:
        unique = np.unique(np.round(quad - [4.0, 1.0, 0.0], 5), axis=0)
        assert len(unique) == 4
        ours.add(tuple(sorted(map(tuple, unique))))
    theirs = _framework_sponge_quads()
    assert len(ours) == len(theirs) == len(corners)  # every quad once, none missing
    assert ours == theirs
    # and to float32's precision, not just to the rounding of the keys
    exact = np.unique(sponge.world_vertices - [4.0, 1.0, 0.0], axis=0)
    grid = np.arange(28) * (2.0 / 27.0) - 1.0
    assert np.abs(exact[:, :, None] - grid).min(axis=2).max() < 1e-12


def test_it_starts_as_the_renderer_does(pa4):
    settings = with_scene(SSAOSettings(enabled=False), pa4)
    spec = technique("hemisphere")
    assert settings.radius == 0.1 and spec.values(settings).ray_count == 50
    assert not settings.enabled
    # e / E stop at the shader's MAX_RAYS, 100
    at_most = make_settings("hemisphere", ray_count=99)
    up = spec.step_samples(at_most, 5, most=100)
    assert spec.values(up).ray_count == 100
    with pytest.raises(ValueError, match=r"--rays 120: pa4 takes at most 100"):
        with_scene(make_settings("hemisphere", ray_count=120), pa4,
                   lambda name, param: param == "ray_count")


def test_the_folder_must_hold_the_frameworks_files(tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "cube.obj").write_text((FRAMEWORK / "models" / "cube.obj").read_text())
    with pytest.raises(SceneError, match=r"lacks models/default-scene.obj, "
                       r"models/default-scene.mtl"):
        load_scene(tmp_path)
    # the framework's checkout, PA4Student/, holds it in src/
    (tmp_path / "src").symlink_to(FRAMEWORK, target_is_directory=True)
    assert load_scene(tmp_path).name == "pa4"
