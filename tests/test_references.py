"""The references: analytic cases for the ray-traced truth, agreement with the converged
screen-space result where screen space is exact, error against the converged result as
rays and distributions change, progress, cancellation and the slow fallback."""

import itertools
import sys
import threading

import numpy as np
import pytest
import trimesh

from gl.camera import Camera
from gl.estimate import covered_pixels
from gl.progress import CancelledError
from gl.rays import hemisphere_rays
from gl.references import (
    OcclusionTracer,
    SlowRayBackendWarning,
    error_stats,
    raytraced_visibility,
)
from gl.scene.loading import euler_matrix
from gl.scene.model import Material, Scene, SceneObject
from gl.scene.primitives import plane, trimesh_geometry
from gl.settings import SSAOSettings
from gl.techniques import make_settings
from gl.techniques.hemisphere.twin import converged_visibility

CAMERA = Camera(eye=(-1.2, 1.0, 0.3), target=(0.3, 0.1, 0.0), near=0.05, far=20.0)
UP = (0.0, 1.0, 0.0)


def _scene(*parts, camera=CAMERA):
    objects = [SceneObject.from_corners(f"part{i}", "mesh", p, n, Material(id=i + 1))
               for i, (p, n) in enumerate(parts)]
    return Scene(camera=camera, objects=objects)


def _floor(size=6.0):
    return plane(size)


def _wall(x, size=3.0):
    """A square in the plane x = ``x`` (normal -x), ``size`` across, centred on y = z = 0."""
    p, n = plane(size)
    rotation = euler_matrix((0.0, 0.0, 90.0))
    return p @ rotation.T + (x, 0.0, 0.0), n @ rotation.T


def _box(extents, centre):
    box = trimesh_geometry(trimesh.creation.box(extents=extents), 0)
    return box.positions[box.indices] + centre, box.normals[box.indices]


def _buffers(camera, points, normals):
    """World points and normals as a 1 x N g-buffer (eye space, float32)."""
    view = camera.view()
    points = np.asarray(points, dtype=np.float64)
    normals = np.broadcast_to(np.asarray(normals, dtype=np.float64), points.shape)
    position = points @ view[:3, :3].T + view[:3, 3]
    normal = normals @ view[:3, :3].T
    return position[None].astype(np.float32), normal[None].astype(np.float32)


def _truth(scene, points, normals, radius, rays, cosine, camera=CAMERA, **kw):
    position, normal = _buffers(camera, points, normals)
    return raytraced_visibility(scene, camera, position, normal, radius, rays, cosine, **kw)[0]


# --- analytic cases -----------------------------------------------------------------------

@pytest.mark.parametrize("distribution", ["uniform", "fibonacci"])
@pytest.mark.parametrize("cosine", [False, True])
def test_a_point_on_an_open_floor_sees_everything(distribution, cosine):
    scene = _scene(_floor())
    points = [(x, 0.0, z) for x in (-1.0, 0.0, 0.7) for z in (-0.5, 0.3)]
    vis = _truth(scene, points, UP, 0.5, hemisphere_rays(1024, distribution, 5), cosine)
    # every ray leaves upwards from above the floor: nothing to hit, no rounding to allow
    np.testing.assert_array_equal(vis, 1.0)


R_WALL = 0.4
DISTANCES = np.array([0.02, 0.1, 0.2, 0.3, 0.38])


def _wall_case(rays, cosine):
    # floor points at distance d from a wall at x = 0.5; the wall reaches far beyond R
    scene = _scene(_floor(), _wall(0.5))
    points = np.stack([0.5 - DISTANCES, np.zeros(5), np.zeros(5)], axis=1)
    return 1.0 - _truth(scene, points, UP, R_WALL, rays, cosine)  # blocked fraction


def test_floor_next_to_a_wall_random_rays_block_the_cap():
    # A ray of length R hits the wall iff its component towards the wall is >= d/R: a cap
    # of the hemisphere whose area fraction is (1 - d/R)/2 (Archimedes; the hemisphere's
    # cut through the normal halves the sphere's cap symmetrically).
    k = 16384
    blocked = _wall_case(hemisphere_rays(k, "uniform", 11), cosine=False)
    expected = (1.0 - DISTANCES / R_WALL) / 2.0
    # K independent rays: a binomial fraction, standard deviation sqrt(p(1 - p)/K);
    # 4 sigma (the seed is fixed, so the test is deterministic)
    sigma = np.sqrt(expected * (1.0 - expected) / k)
    assert np.all(np.abs(blocked - expected) <= 4.0 * sigma), (blocked, expected)


def test_floor_next_to_a_wall_fibonacci_rays_block_the_cap():
    k = 1024
    blocked = _wall_case(hemisphere_rays(k, "fibonacci"), cosine=False)
    a = DISTANCES / R_WALL
    expected = (1.0 - a) / 2.0
    # A well spread set of K points (spacing h = sqrt(2 pi / K) on the hemisphere's area
    # 2 pi) can only misclassify points within about h of the cap's boundary, a half circle
    # of length pi sqrt(1 - a^2): at most pi sqrt(1 - a^2) h K / (2 pi) points, a fraction
    # sqrt(pi (1 - a^2) / (2 K)) (0.034 at K = 1024, a = 1/2). Measured: under 0.25 of it.
    bound = np.sqrt(np.pi * (1.0 - a * a) / (2.0 * k))
    assert np.all(np.abs(blocked - expected) <= bound), (blocked, expected)


def test_floor_next_to_a_wall_cosine_weighted():
    # Cosine weighting projects the hemisphere onto the unit disk with uniform density
    # (Nusselt): the blocked fraction is the disk's segment x >= a over the disk's area.
    k = 16384
    blocked = _wall_case(hemisphere_rays(k, "uniform", 12), cosine=True)
    a = DISTANCES / R_WALL
    expected = (np.arccos(a) - a * np.sqrt(1.0 - a * a)) / np.pi
    # The estimate is sum(w b) / sum(w) with E[w] = 1/2 and E[w^2] = 1/3 (w = z, uniform on
    # [0, 1]); by the delta method its deviation is at most
    # sqrt(E[w^2] max(p, 1 - p)^2 / K) / E[w]. 4 of those.
    sigma = 2.0 * np.maximum(expected, 1.0 - expected) / np.sqrt(3.0 * k)
    assert np.all(np.abs(blocked - expected) <= 4.0 * sigma), (blocked, expected)
    # and it is not the unweighted answer (the two differ by 0.04 to 0.05 at these d/R)
    middle = slice(1, 4)
    assert np.all(np.abs(blocked[middle] - (1.0 - a[middle]) / 2.0) > 4.0 * sigma[middle])


def test_a_wall_beyond_the_radius_blocks_nothing():
    scene = _scene(_floor(), _wall(0.5))
    vis = _truth(scene, [(0.5 - 1.01 * R_WALL, 0.0, 0.0)], UP, R_WALL,
                 hemisphere_rays(4096, "fibonacci"), cosine=False)
    np.testing.assert_array_equal(vis, 1.0)


@pytest.mark.parametrize("cosine", [False, True])
def test_inside_a_closed_box_smaller_than_the_radius_everything_is_blocked(cosine):
    scene = _scene(_floor(), _box((0.2, 0.2, 0.2), (0.0, 0.1, 0.0)))
    # on the inside of the box's bottom, looking up; and at its centre, looking anywhere
    points = [(-0.05, 0.0, 0.05), (0.06, 0.0, -0.02), (0.0, 0.1, 0.0), (0.0, 0.1, 0.0)]
    normals = [UP, UP, (0.0, -1.0, 0.0), (0.6, 0.0, 0.8)]
    for rays in (hemisphere_rays(512, "fibonacci"), hemisphere_rays(512, "uniform", 3)):
        # the box's diagonal is 0.35 < 0.5: every segment reaches a wall
        vis = _truth(scene, points, normals, 0.5, rays, cosine)
        np.testing.assert_array_equal(vis, 0.0)


def test_far_from_the_origin_the_answers_hold():
    # a scene 1e4 units away: float32 world coordinates would be 1e-3 apart there; the
    # tracer moves the triangles to their centre first
    shift = np.array([1.0e4, 0.0, -1.0e4])
    camera = Camera(eye=tuple(np.array(CAMERA.eye) + shift),
                    target=tuple(np.array(CAMERA.target) + shift), near=0.05, far=20.0)
    floor_p, floor_n = _floor()
    wall_p, wall_n = _wall(0.5)
    scene = _scene((floor_p + shift, floor_n), (wall_p + shift, wall_n), camera=camera)
    points = np.stack([0.5 - DISTANCES, np.zeros(5), np.zeros(5)], axis=1)
    rays = hemisphere_rays(1024, "fibonacci")
    far = _truth(scene, points + shift, UP, R_WALL, rays, False, camera=camera)
    near = 1.0 - _wall_case(rays, cosine=False)
    # the same rays against the same geometry: only rays grazing the wall's edge or
    # within the origin offset of it could flip, one flip is 1/K
    assert np.abs(far - near).max() <= 2.0 / len(rays)
    open_floor = _truth(scene, [np.array([-2.0, 0.0, 1.0]) + shift], UP, R_WALL, rays, True,
                        camera=camera)
    np.testing.assert_array_equal(open_floor, 1.0)


def test_background_and_invalid_normals_stay_visible():
    scene = _scene(_floor(), _box((0.2, 0.2, 0.2), (0.0, 0.1, 0.0)))
    position, normal = _buffers(CAMERA, [(0.0, 0.0, 0.0)] * 3, UP)
    position[0, 1] = 0.0  # background
    normal[0, 2] = 0.0  # no usable normal
    vis = raytraced_visibility(scene, CAMERA, position, normal, 0.5, 64)
    assert vis[0, 0] == 0.0
    assert vis[0, 1] == 1.0
    assert vis[0, 2] == 1.0


# --- progress, cancel, backends ------------------------------------------------------------

def _many_points(n=400):
    x = np.linspace(-1.0, 0.45, n)
    return np.stack([x, np.zeros(n), np.zeros(n)], axis=1)


def test_progress_is_reported_and_reaches_the_total():
    scene = _scene(_floor(), _wall(0.5))
    calls = []
    _truth(scene, _many_points(), UP, R_WALL, 256, True, batch_rays=256 * 50,
           progress=lambda done, total: calls.append((done, total)))
    assert len(calls) == 8
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert calls[-1] == (400, 400)


def test_cancel_stops_the_truth_in_a_worker_thread():
    scene = _scene(_floor(), _wall(0.5))
    cancel = threading.Event()
    seen, outcome = [], []

    def on_progress(done, total):
        seen.append(done)
        cancel.set()  # as a Cancel button would, after the first batch

    def work():
        try:
            _truth(scene, _many_points(), UP, R_WALL, 256, True, batch_rays=256 * 50,
                   progress=on_progress, cancel=cancel)
            outcome.append("finished")
        except CancelledError:
            outcome.append("cancelled")

    worker = threading.Thread(target=work)
    worker.start()
    worker.join(timeout=60)
    assert outcome == ["cancelled"]
    assert seen == [50]


def test_cancel_accepts_a_callable_and_stops_the_converged_reference():
    position, normal = _buffers(CAMERA, _many_points(), UP)
    projection = CAMERA.projection(1.0)
    with pytest.raises(CancelledError):
        converged_visibility(position, normal, projection, 0.3, cancel=lambda: True)


def test_without_embreex_trimesh_is_used_with_a_warning(monkeypatch):
    floor_p, _ = _floor()
    wall_p, _ = _wall(0.5)
    triangles = np.concatenate([floor_p, wall_p]).reshape(-1, 3, 3)
    monkeypatch.setitem(sys.modules, "embreex", None)  # import embreex now fails
    with pytest.warns(SlowRayBackendWarning, match="embreex is not installed"):
        slow = OcclusionTracer(triangles)
    assert slow.backend == "trimesh"
    monkeypatch.delitem(sys.modules, "embreex")
    fast = OcclusionTracer(triangles, backend="embree")
    rays = hemisphere_rays(64, "fibonacci")
    scene = _scene(_floor(), _wall(0.5))
    points = np.stack([0.5 - DISTANCES, np.zeros(5), np.zeros(5)], axis=1)
    a = _truth(scene, points, UP, R_WALL, rays, False, tracer=slow)
    b = _truth(scene, points, UP, R_WALL, rays, False, tracer=fast)
    # the same segments: only a ray through a triangle's edge might be decided apart
    assert np.abs(a - b).max() <= 1.0 / len(rays)
    assert slow.rays_cast == fast.rays_cast == 5 * 64


def test_error_stats():
    estimate = np.array([[0.5, 1.0], [0.2, 0.9]], dtype=np.float32)
    reference = np.array([[0.4, 1.0], [0.4, 0.0]], dtype=np.float32)
    mask = np.array([[True, True], [True, False]])
    stats = error_stats(estimate, reference, mask)
    errors = np.array([0.1, 0.0, -0.2])
    assert stats.pixels == 3
    assert stats.rmse == pytest.approx(np.sqrt(np.mean(errors**2)), abs=1e-7)
    assert stats.bias == pytest.approx(errors.mean(), abs=1e-7)
    assert stats.p99 == pytest.approx(np.percentile(np.abs(errors), 99), abs=1e-7)
    assert stats.max == pytest.approx(0.2, abs=1e-7)
    assert np.isnan(error_stats(estimate, reference, np.zeros((2, 2), bool)).rmse)


# --- against the GPU ------------------------------------------------------------------------

@pytest.mark.gl
def test_truth_equals_converged_where_screen_space_is_exact(make_pipeline):
    # A floor meeting a wall that faces the camera: a sample on the hemisphere's surface is
    # behind the wall's stored surface exactly when the segment to it crosses the wall, so
    # the two references must agree away from the image border (where screen-space samples
    # fall off the screen and count as unblocked).
    scene = _scene(_floor(), _wall(0.5))
    radius = 0.3
    pipeline = make_pipeline(scene, SSAOSettings(radius=radius), size=(128, 96))
    pipeline.render(("visibility",))
    position, normal = pipeline.read("position"), pipeline.read("normal")
    covered = covered_pixels(position, normal)
    assert covered.all()
    rays = hemisphere_rays(512, "fibonacci")
    truth = raytraced_visibility(scene, pipeline.camera, position, normal, radius, rays)
    converged = converged_visibility(position, normal, pipeline.last_frame.projection, radius,
                                     ray_count=512)
    inner = np.zeros_like(covered)
    inner[24:-24, 24:-24] = True  # the radius spans about 20 pixels here
    assert (truth[inner] < 0.95).mean() > 0.3  # the crease is in the compared region
    diff = np.abs(truth - converged)[inner]
    # Where they differ, a sample within half a texel's depth step of the wall was decided
    # by the texel's centre: one such flip moves a pixel by w / sum(w) <= 2/K = 0.004.
    # Measured: mean 0.0015, largest 0.015 (4 flips); allowed: mean 0.005, 10 flips.
    assert diff.mean() < 0.005
    assert diff.max() <= 10 * 2.0 / len(rays)


@pytest.mark.gl
def test_error_falls_as_rays_grow_and_low_discrepancy_beats_random(make_pipeline,
                                                                   default_scene):
    pipeline = make_pipeline(default_scene, size=(96, 72))
    pipeline.render(("visibility",))
    position, normal = pipeline.read("position"), pipeline.read("normal")
    converged = converged_visibility(position, normal, pipeline.last_frame.projection, 0.1)
    mask = covered_pixels(position, normal)
    counts = (8, 32, 128)

    def rmse(distribution, n, seed=0):
        pipeline.settings = make_settings(ray_count=n, distribution=distribution, seed=seed)
        pipeline.render(("visibility",))
        return error_stats(pipeline.read("visibility"), converged, mask).rmse

    errors = {
        "uniform": [np.mean([rmse("uniform", n, seed) for seed in range(4)]) for n in counts],
        "hammersley": [rmse("hammersley", n) for n in counts],
        "fibonacci": [rmse("fibonacci", n) for n in counts],
    }
    for distribution, e in errors.items():
        # 4x the rays: random error should halve (N^-1/2), low-discrepancy error fall
        # further (measured 0.5 and 0.36-0.4); asking for 0.75 leaves room, not doubt
        assert e[1] < 0.75 * e[0], (distribution, e)
        assert e[2] < 0.75 * e[1], (distribution, e)
    for distribution in ("hammersley", "fibonacci"):
        for i in (1, 2):  # 32 and 128 rays; measured ratio to random 0.4-0.5
            assert errors[distribution][i] < 0.7 * errors["uniform"][i], errors


def test_the_truth_falls_with_the_radius_to_the_unbounded_visibility():
    """The rays' start off the surface is the surface's float precision, not a share of
    the radius (1e-4 of it left the geometry at a radius large against the scene: the
    ground read 1.000 at radius 1e4): the same rays of a longer radius meet all that a
    shorter one meets, and beyond the scene the truth is that of unbounded rays. A floor
    next to a 3 x 3 wall, 6 across: its points 0.5 from the wall see it under a closed form."""
    scene = _scene(_floor(), _wall(1.0))
    points = [(0.5, 0.0, z) for z in (-0.5, 0.0, 0.5)] + [(-2.0, 0.0, 0.0)]
    values = [_truth(scene, points, UP, r, 256, True) for r in (0.3, 1.0, 10.0, 1e4, 1e6)]
    for shorter, longer in itertools.pairwise(values):
        assert np.all(longer <= shorter)  # every ray's hits of the shorter radius, and more
    np.testing.assert_array_equal(values[3], values[4])  # beyond the scene: unbounded
    # the wall covers about a quarter of the floor's hemisphere near it: far below 1
    assert values[4][:3].max() < 0.85 and values[4][3] > values[4][:3].max()
