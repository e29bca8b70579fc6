"""The radius against the scene: the share of pixels whose samples reach past the
picture's edge (a closed form on a wall facing the camera), a view's own radius for a file
seen through its own camera, and the note render prints when the radius is too large."""

import math

import numpy as np
import pytest

from gl.camera import Camera
from gl.reach import TOO_LARGE_SHARE, off_screen_share, radius_note
from gl.scene.loading import load_scene, view_radius
from inspector.main import main

from .test_real_scenes import _with_camera


def wall(size=100, depth=2.0):
    position = np.zeros((size, size, 3), np.float32)
    position[..., 2] = -depth
    return position


@pytest.mark.parametrize(("radius", "reach_px"), [(0.4, 10.0), (0.8, 20.0), (0.02, 0.5)])
def test_the_share_past_the_edge_on_a_wall_facing_the_camera(radius, reach_px):
    """A 90-degree square view of a wall at distance 2, 100x100: the radius reaches
    radius * 50 / 2 pixels; a pixel centre closer than that to an edge reaches past it."""
    projection = np.diag([1.0, 1.0, -1.0, 0.0])
    centres = np.arange(100) + 0.5
    inside = ((centres - reach_px >= 0) & (centres + reach_px <= 100)).sum()
    expected = 1.0 - (inside / 100.0) ** 2
    assert off_screen_share(wall(), projection, radius) == pytest.approx(expected, abs=1e-12)
    background = np.zeros((10, 10, 3))
    assert off_screen_share(background, projection, radius) is None


def test_a_radius_note_only_when_most_pixels_reach_past_the_edge():
    assert radius_note(0.1, TOO_LARGE_SHARE, 2.0) is None
    note = radius_note(0.1, 0.84, 1.25, "a smaller radius (r)")
    assert note.startswith("radius 0.1, 8% of the scene's size: the samples of 84% of the")
    assert note.endswith("a smaller radius (r) suits this view")


def test_a_view_gets_a_thirtieth_of_its_distance_as_its_radius(tmp_path):
    assert view_radius(Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0))) == 0.1
    assert view_radius(Camera(eye=(0.0, 0.0, 0.5), target=(0.0, 0.0, 0.0))) == 0.017
    # a glTF seen through its own camera: 2 from the square it looks at
    scene = load_scene(_with_camera(tmp_path))
    distance = math.dist(scene.camera.eye, scene.camera.target)
    assert distance == pytest.approx(2.0)
    assert scene.radius == 0.067
    assert any("AO radius 0.067 for the file's own view" in n for n in scene.notes)
    assert load_scene(_with_camera(tmp_path), camera="fit").radius is None  # fitted: 0.1


def test_render_takes_the_views_radius_and_says_when_a_radius_is_too_large(tmp_path, capsys):
    path = _with_camera(tmp_path)
    out = tmp_path / "out"
    assert main(["render", str(path), "--size", "64x48", "--rays", "4", "--out", str(out),
                 "--npz"]) == 0
    assert float(np.load(next(out.glob("*.npz")))["radius"]) == pytest.approx(0.067)
    assert "reach past the picture's edge" not in capsys.readouterr().err
    assert main(["render", str(path), "--size", "64x48", "--rays", "4", "--out", str(out),
                 "--radius", "1.5"]) == 0
    err = capsys.readouterr().err
    line = next(t for t in err.splitlines() if "reach past" in t)
    assert line.startswith("note: radius 1.5, ") and "a smaller --radius suits" in line


def test_a_radius_far_larger_than_the_scene_is_said_in_times():
    from gl.reach import of_scene

    assert of_scene(0.1, 1.25) == "8% of the scene's size"
    assert of_scene(2.0, 0.5) == "400% of the scene's size"
    assert of_scene(0.025, 1.0) == "2.5% of the scene's size"
    assert of_scene(1e6, 3.35) == "3e+05 times the scene's size"
    assert of_scene(30.0, 3.0, "the scene") == "10 times the scene"
