"""Numerical hard cases: every one gives finite visibility in [0, 1], and the GPU equals
the CPU twin wherever both compute it, for each AO technique (``technique_name``)."""

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from gl.camera import perspective
from gl.capture import Capture
from gl.estimate import covered_pixels
from gl.rays import MAX_RAYS, sample_rays
from gl.scene.loading import parse_scene, scene_for_mesh
from gl.settings import SSAOSettings
from gl.techniques import TECHNIQUES, changed, make_settings, technique
from gl.techniques.gtao.twin import gtao_visibility
from gl.techniques.hemisphere.twin import hemisphere_visibility

from .conftest import MESHES, agreement

pytestmark = pytest.mark.gl


def sane(v):
    return bool(np.all(np.isfinite(v)) and v.min() >= 0 and v.max() <= 1)


@pytest.fixture(params=list(TECHNIQUES))
def technique_name(request):
    return request.param


def gpu_and_cpu(pipeline):
    pipeline.render(("visibility",))
    frame, s = pipeline.last_frame, pipeline.settings
    gpu = pipeline.read("visibility")
    cpu = technique(s.technique).visibility(pipeline.read("position"), pipeline.read("normal"),
                                            frame.projection, s, frame.pattern)
    return gpu, cpu


def wall_capture(w=96, h=64, z=-2.0, normal=(0.0, 0.0, 1.0), rays=None, bumps=True,
                 bump_height=0.15):
    """A wall at eye-space depth z filling the view, with boxes ``bump_height`` high
    standing on it, as a g-buffer made in code. Normals are set per pixel by the caller."""
    proj = perspective(60.0, w / h, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    ndc_x = (cols + 0.5) / w * 2 - 1
    ndc_y = (h - rows - 0.5) / h * 2 - 1
    depth = np.full((h, w), z, dtype=np.float64)
    if bumps:  # raised squares, so that there is something to occlude
        depth[(rows // 16 + cols // 16) % 2 == 0] += bump_height
    position = np.stack([ndc_x * -depth / proj[0, 0], ndc_y * -depth / proj[1, 1], depth], -1)
    normals = np.broadcast_to(np.asarray(normal, dtype=np.float32), (h, w, 3)).copy()
    return Capture(position.astype(np.float32), normals, proj,
                   pattern=None if rays is None else {"rays": rays})


TROUBLE_NORMALS = [
    (0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (np.sqrt(2e-7), 0.0, -1.0 + 1e-7), (1.0, 0.0, 0.0),
    (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.6, 0.0, 0.8), (0.0, 0.6, -0.8),
    (np.sqrt(0.5), np.sqrt(0.5), 0.0),
]


def test_normals_at_the_basis_trouble_spots(make_pipeline, default_scene, technique_name):
    capture = wall_capture()
    normal = capture.normal.copy()
    w = normal.shape[1]
    for i, n in enumerate(TROUBLE_NORMALS):  # a band of columns per normal
        n = np.asarray(n, dtype=np.float64)
        normal[:, i * w // len(TROUBLE_NORMALS):(i + 1) * w // len(TROUBLE_NORMALS)] = (
            n / np.linalg.norm(n))
    capture = replace(capture, normal=normal)
    for cosine in (True, False):
        pipeline = make_pipeline(default_scene, SSAOSettings(radius=0.3, cosine=cosine,
                                                            technique=technique_name))
        pipeline.replay(capture)
        gpu, cpu = gpu_and_cpu(pipeline)
        assert sane(gpu) and sane(cpu)
        assert agreement(gpu, cpu) >= 0.999
        assert gpu.min() < 0.9  # the bumps really occlude


def test_zero_and_non_finite_normals_get_one_and_do_not_poison_neighbours(
        make_pipeline, default_scene, technique_name):
    good = wall_capture()
    normal = good.normal.copy()
    normal[10:14, 20:24] = 0.0
    normal[30, 40] = np.nan
    normal[31, 41] = (np.inf, 0, 0)
    normal[40:42, 60:62] = (1e-8, 0, 0)  # a denormalised, nearly zero normal
    bad = replace(good, normal=normal)
    unusable = ~covered_pixels(bad.position, bad.normal)
    assert unusable.sum() == 16 + 1 + 1 + 4
    pipeline = make_pipeline(default_scene, SSAOSettings(radius=0.3, technique=technique_name))
    pipeline.replay(good)
    reference, _ = gpu_and_cpu(pipeline)
    pipeline.replay(bad)
    gpu, cpu = gpu_and_cpu(pipeline)
    assert np.all(gpu[unusable] == 1) and np.all(cpu[unusable] == 1)
    np.testing.assert_array_equal(gpu[~unusable], reference[~unusable])
    assert agreement(gpu, cpu) == 1.0


def test_weights_that_sum_to_zero(make_pipeline, default_scene):
    rays = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], dtype=np.float32)  # in the tangent plane
    capture = wall_capture(rays=rays)
    pipeline = make_pipeline(default_scene, SSAOSettings(radius=0.5))
    pipeline.replay(capture)
    gpu, cpu = gpu_and_cpu(pipeline)
    assert np.all(gpu == 1) and np.all(cpu == 1)  # no weight: 1, not 0/0
    pipeline.settings = replace(pipeline.settings, cosine=False)
    gpu, cpu = gpu_and_cpu(pipeline)
    assert gpu.min() < 1 and agreement(gpu, cpu) == 1.0  # unweighted, the same rays do count


@pytest.mark.parametrize("count", [1, MAX_RAYS])
@pytest.mark.parametrize("distribution", ["uniform", "fibonacci"])
def test_one_ray_and_the_maximum(make_pipeline, default_scene, count, distribution):
    pipeline = make_pipeline(default_scene, make_settings(ray_count=count,
                                                         distribution=distribution))
    gpu, cpu = gpu_and_cpu(pipeline)
    assert sane(gpu) and agreement(gpu, cpu) >= 0.999
    if count == 1:  # one ray: each pixel is either fully open or fully blocked
        assert set(np.unique(gpu)) <= {0.0, 1.0}


def flat_ground(tmp_path, eye=(0.4, 1.0, 2.5)):
    return parse_scene({"camera": {"eye": list(eye), "target": [0, 0, 0], "near": 0.01},
                        "objects": [{"type": "plane", "size": 30.0, "material": {"id": 1}}]},
                       tmp_path)


@pytest.mark.parametrize("interpolate", [False, True])
def test_tiny_radius_on_a_flat_plane_stays_at_one(make_pipeline, tmp_path, default_scene,
                                                  interpolate, technique_name):
    pipeline = make_pipeline(flat_ground(tmp_path),
                             SSAOSettings(radius=1e-6, interpolate=interpolate,
                                          technique=technique_name), (200, 150))
    gpu, cpu = gpu_and_cpu(pipeline)
    covered = pipeline.read("position")[..., 2] != 0
    assert covered.mean() > 0.5
    assert np.all(gpu == 1) and np.all(cpu == 1)  # no self-occlusion acne
    # The default scene: its flat ground stays at 1 as well; the only pixels below 1 are
    # silhouette pixels of curved objects whose interpolated normal faces away from the
    # camera (measured: 7 of 76,800 pixels at 320x240).
    pipeline = make_pipeline(default_scene, SSAOSettings(radius=1e-6, interpolate=interpolate,
                                                         technique=technique_name), (320, 240))
    gpu, cpu = gpu_and_cpu(pipeline)
    material, n, p = (pipeline.read(b) for b in ("material", "normal", "position"))
    assert np.all(gpu[material == 1] == 1)
    below = gpu < 1
    assert below.sum() < 20 and np.all(np.einsum("...i,...i", n, p)[below] > 0)
    assert agreement(gpu, cpu) == 1.0


def test_huge_radius_throws_samples_behind_the_camera_and_off_screen(make_pipeline,
                                                                     default_scene):
    gtao = make_pipeline(default_scene, SSAOSettings(radius=100.0, technique="gtao"), (160, 120))
    gpu, cpu = gpu_and_cpu(gtao)
    assert sane(gpu) and agreement(gpu, cpu) >= 0.999
    pipeline = make_pipeline(default_scene, SSAOSettings(radius=100.0), (160, 120))
    gpu, cpu = gpu_and_cpu(pipeline)
    assert sane(gpu) and agreement(gpu, cpu) >= 0.999
    frame = pipeline.last_frame
    p, n = pipeline.read("position"), pipeline.read("normal")
    row, col = np.argwhere(p[..., 2] != 0)[len(np.argwhere(p[..., 2] != 0)) // 2]
    from gl.techniques.hemisphere.twin import inspect_pixel

    info = inspect_pixel(p, n, frame.projection, frame.pattern["rays"], 100.0, (col, row))
    assert (~info.on_screen).sum() > len(info.rays) // 2  # most samples leave the screen
    assert (info.clip[:, 3] <= 0).any()  # some go behind the camera
    assert not info.blocked[info.clip[:, 3] <= 0].any()


def _scaled_object(obj, scale, offset):
    """The object with its world-space vertices scaled and moved, in its own coordinates
    (a mesh whose file puts it far from the origin), the identity transform."""
    geometry = obj.geometry
    normals = geometry.normals @ obj.normal_matrix.T
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    moved = replace(geometry, positions=obj.world_vertices * scale + offset, normals=normals)
    return replace(obj, geometry=moved, transform=np.eye(4))


def _scaled_scene(scene, scale, offset=(0.0, 0.0, 0.0)):
    offset = np.asarray(offset)
    objects = [_scaled_object(o, scale, offset) for o in scene.objects]
    cam = scene.camera
    camera = replace(cam, eye=tuple(np.asarray(cam.eye) * scale + offset),
                     target=tuple(np.asarray(cam.target) * scale + offset),
                     near=cam.near * scale, far=cam.far * scale)
    return replace(scene, objects=objects, camera=camera)


def test_far_from_the_origin_renders_like_at_the_origin(make_pipeline, default_scene,
                                                       technique_name):
    base = make_pipeline(default_scene, SSAOSettings(technique=technique_name), (200, 150))
    near_gpu, _ = gpu_and_cpu(base)
    far = make_pipeline(_scaled_scene(default_scene, 1.0, (1e4, -1e4, 1e4)),
                        SSAOSettings(technique=technique_name), (200, 150))
    far_gpu, far_cpu = gpu_and_cpu(far)
    assert agreement(far_gpu, far_cpu) >= 0.999
    assert agreement(far_gpu, near_gpu) >= 0.995  # float64 composition keeps eye space exact
    assert np.abs(far.read("position") - base.read("position")).max() < 1e-4


def scaled_settings(name, scale):
    """The technique's default settings with every length (the radius, a thickness) scaled
    like the scene (gl/params: ``Parameter.length``)."""
    spec = technique(name)
    lengths = {p.name: p.default * scale for p in spec.parameters if p.length}
    return make_settings(name, radius=0.1 * scale, **lengths)


def test_tiny_scale_renders_like_unit_scale(make_pipeline, default_scene, technique_name):
    unit = make_pipeline(default_scene, SSAOSettings(radius=0.1, technique=technique_name),
                         (200, 150))
    unit_gpu, _ = gpu_and_cpu(unit)
    tiny = make_pipeline(_scaled_scene(default_scene, 1e-4),
                         scaled_settings(technique_name, 1e-4), (200, 150))
    tiny_gpu, tiny_cpu = gpu_and_cpu(tiny)
    assert sane(tiny_gpu) and agreement(tiny_gpu, tiny_cpu) >= 0.999
    assert agreement(tiny_gpu, unit_gpu) >= 0.99


def test_huge_scale_renders_like_unit_scale(make_pipeline, default_scene, technique_name):
    """A scene 1e4 times larger, with the radius and every length parameter scaled along
    (the kernel's bias was capped at 1, so its proportional 250 was refused)."""
    unit = make_pipeline(default_scene, SSAOSettings(radius=0.1, technique=technique_name),
                         (200, 150))
    unit_gpu, _ = gpu_and_cpu(unit)
    huge = make_pipeline(_scaled_scene(default_scene, 1e4),
                         scaled_settings(technique_name, 1e4), (200, 150))
    huge_gpu, huge_cpu = gpu_and_cpu(huge)
    assert sane(huge_gpu) and agreement(huge_gpu, huge_cpu) >= 0.999
    assert agreement(huge_gpu, unit_gpu) >= 0.99


def test_extreme_near_and_far_planes(make_pipeline, default_scene, technique_name):
    extreme = replace(default_scene, camera=replace(default_scene.camera, near=1e-4, far=1e5))
    ao = SSAOSettings(technique=technique_name)
    base_gpu, _ = gpu_and_cpu(make_pipeline(default_scene, ao, size=(200, 150)))
    gpu, cpu = gpu_and_cpu(make_pipeline(extreme, ao, size=(200, 150)))
    assert sane(gpu) and agreement(gpu, cpu) >= 0.999
    # SSAO reads eye-space positions, not depth, so only depth-test ties can differ
    assert agreement(gpu, base_gpu) >= 0.99


def test_camera_inside_geometry(make_pipeline, default_scene, technique_name):
    crate = next(o for o in default_scene.objects if o.name == "crate")
    centre = crate.positions.mean(axis=0)
    inside = replace(default_scene, camera=replace(
        default_scene.camera, eye=tuple(centre), target=tuple(centre + [1.0, 0.1, 0.3]),
        near=0.01))
    ao = SSAOSettings(technique=technique_name)
    if "bias" in {p.name for p in technique(technique_name).parameters}:
        # a depth bias (the kernel's 0.025 at radius 0.1) counts only samples at least that
        # far behind the wall: 0.87 at the default (tests/test_kernel.py); without it the
        # walls close in
        ao = changed(ao, bias=0.0)
    pipeline = make_pipeline(inside, ao, size=(160, 120))
    gpu, cpu = gpu_and_cpu(pipeline)
    assert (pipeline.read("position")[..., 2] != 0).all()  # we see only the box's inside
    assert sane(gpu) and agreement(gpu, cpu) >= 0.999
    assert gpu.mean() < 0.5  # its inner faces are back-facing: their hemispheres are walled in
    if technique_name == "gtao":
        # a face seen from behind has its hemisphere behind itself: every horizon its own
        # plane's, an empty visible arc (gl/techniques/gtao/twin.py), except where a step
        # reaches the next face at the box's edges
        assert np.mean(gpu == 0) > 0.9


def _mesh_variants(tmp_path):
    rng = np.random.default_rng(5)
    soup = trimesh.Trimesh(rng.uniform(-1, 1, (300, 3)), np.arange(300).reshape(100, 3),
                           process=False)
    soup.export(tmp_path / "soup.obj")
    flipped = trimesh.load(MESHES / "fandisk.obj")
    flipped.invert()
    flipped.export(tmp_path / "flipped.ply")
    degenerate = trimesh.load(MESHES / "bunny.ply")
    faces = degenerate.faces.copy()
    faces[::50, 2] = faces[::50, 1]  # some zero-area triangles
    trimesh.Trimesh(degenerate.vertices, faces, process=False).export(tmp_path / "degen.ply")
    return {"soup": tmp_path / "soup.obj", "flipped": tmp_path / "flipped.ply",
            "degenerate": tmp_path / "degen.ply", "no normals": MESHES / "teapot.stl"}


def test_soups_flipped_degenerate_and_normal_less_meshes(make_pipeline, tmp_path,
                                                        technique_name):
    for name, path in _mesh_variants(tmp_path).items():
        for interpolate in (False, True):
            pipeline = make_pipeline(scene_for_mesh(path), SSAOSettings(
                interpolate=interpolate, technique=technique_name), (160, 120))
            gpu, cpu = gpu_and_cpu(pipeline)
            assert sane(gpu), name
            assert agreement(gpu, cpu) >= 0.999, name


# --- property-based -----------------------------------------------------------------------

@given(w=st.integers(1, 400), h=st.integers(1, 400), fov=st.floats(5, 170),
       col=st.floats(0, 1, exclude_max=True), row=st.floats(0, 1, exclude_max=True),
       depth=st.floats(0.2, 90))
@settings(max_examples=300, deadline=None)
def test_projection_round_trip(w, h, fov, col, row, depth):
    """A point on the view ray through a pixel centre projects back into that pixel."""
    proj = perspective(fov, w / h, 0.1, 100.0)
    c, r = int(col * w), int(row * h)
    ndc = np.array([(c + 0.5) / w * 2 - 1, (h - r - 0.5) / h * 2 - 1])
    point = np.array([ndc[0] * depth / proj[0, 0], ndc[1] * depth / proj[1, 1], -depth, 1.0])
    clip = proj.astype(np.float32) @ point.astype(np.float32)
    x, y = (clip[:2] / clip[3] * 0.5 + 0.5) * [w, h]
    assert int(np.floor(x)) == c and h - 1 - int(np.floor(y)) == r


@given(seed=st.integers(0, 2**31), rays=st.integers(1, MAX_RAYS),
       radius=st.floats(1e-6, 1e3), cosine=st.booleans(), interpolate=st.booleans())
@settings(max_examples=60, deadline=None)
def test_reference_on_garbage_buffers_stays_in_range(seed, rays, radius, cosine, interpolate):
    rng = np.random.default_rng(seed)
    position = rng.normal(size=(12, 10, 3)).astype(np.float32) * 3
    position[..., 2] = -np.abs(position[..., 2])
    position[rng.random((12, 10)) < 0.2] = 0
    normal = rng.normal(size=(12, 10, 3)).astype(np.float32)
    normal[rng.random((12, 10)) < 0.1] = np.nan
    vis = hemisphere_visibility(position, normal, perspective(50, 10 / 12, 0.1, 100), sample_rays(
        rays, "uniform", seed), radius, cosine, interpolate)
    assert sane(vis)
    assert np.all(vis[position[..., 2] == 0] == 1)


@given(seed=st.integers(0, 1000), k=st.integers(-20, 20), interpolate=st.booleans())
@settings(max_examples=40, deadline=None)
def test_reference_is_exactly_scale_invariant_by_powers_of_two(seed, k, interpolate):
    """Scaling positions and radius by 2^k is exact in float32, so visibility is identical."""
    capture = wall_capture(48, 32)
    rays = sample_rays(32, "uniform", seed)
    args = (capture.projection, rays)
    vis = hemisphere_visibility(capture.position, capture.normal, *args, 0.3, True, interpolate)
    scaled = hemisphere_visibility(capture.position * np.float32(2.0**k), capture.normal, *args,
                            0.3 * 2.0**k, True, interpolate)
    np.testing.assert_array_equal(vis, scaled)
    assert vis.min() < 1


@given(seed=st.integers(0, 2**31), slices=st.integers(1, 16), steps=st.integers(1, 32),
       radius=st.floats(1e-6, 1e3), cosine=st.booleans(), interpolate=st.booleans(),
       falloff=st.sampled_from([0.0, 0.615, 1.0]))
@settings(max_examples=60, deadline=None)
def test_gtao_on_garbage_buffers_stays_in_range(seed, slices, steps, radius, cosine,
                                                interpolate, falloff):
    rng = np.random.default_rng(seed)
    position = rng.normal(size=(12, 10, 3)).astype(np.float32) * 3
    position[..., 2] = -np.abs(position[..., 2])
    position[rng.random((12, 10)) < 0.2] = 0
    normal = rng.normal(size=(12, 10, 3)).astype(np.float32)
    normal[rng.random((12, 10)) < 0.1] = np.nan
    ao = make_settings("gtao", slices=slices, steps=steps, radius=radius,
                      cosine=cosine, interpolate=interpolate, falloff=falloff)
    vis = gtao_visibility(position, normal, perspective(50, 10 / 12, 0.1, 100), ao)
    assert sane(vis)
    assert np.all(vis[position[..., 2] == 0] == 1)


@given(k=st.integers(-20, 20), interpolate=st.booleans(), slices=st.integers(1, 6))
@settings(max_examples=40, deadline=None)
def test_gtao_is_exactly_scale_invariant_by_powers_of_two(k, interpolate, slices):
    """Positions and radius scaled by 2^k: the pixel radius, every difference, distance
    and cosine scale exactly in float32, so the visibility is identical."""
    capture = wall_capture(48, 32)
    ao = make_settings("gtao", slices=slices, radius=0.3, interpolate=interpolate)
    vis = gtao_visibility(capture.position, capture.normal, capture.projection, ao)
    scaled = gtao_visibility(capture.position * np.float32(2.0**k), capture.normal,
                             capture.projection, replace(ao, radius=0.3 * 2.0**k))
    np.testing.assert_array_equal(vis, scaled)
    assert vis.min() < 1


@pytest.mark.parametrize("technique_name", list(TECHNIQUES))
def test_a_frames_normals_of_any_length_give_the_unit_normals_answer(make_pipeline,
                                                                      default_scene,
                                                                      technique_name):
    """One normalisation for every frame a capture brings: normals scaled by 3 or 1e-3 (an
    npz of another tool's) give the unit normals' visibility, for every technique (the
    hemisphere pass used them as stored: RMSE 0.138 / 0.188)."""
    pipeline = make_pipeline(default_scene, SSAOSettings(technique=technique_name))
    position, normal = _native_gbuffer(pipeline)
    answers = []
    for scale in (1.0, 3.0, 1e-3):
        pipeline.replay(Capture(position, normal * scale, pipeline.last_frame.projection))
        pipeline.render(("visibility",), force=True)
        answers.append(pipeline.read("visibility"))
    np.testing.assert_allclose(answers[1], answers[0], atol=1e-5)
    np.testing.assert_allclose(answers[2], answers[0], atol=1e-5)


def _native_gbuffer(pipeline):
    pipeline.render(("visibility", "position", "normal"), force=True)
    return pipeline.read("position")[..., :3], pipeline.read("normal")[..., :3]
