"""The GPU's SSAO pass against the numpy reference, and the assignment's rules."""

from dataclasses import replace

import numpy as np
import pytest

from gl.scene.loading import parse_scene, scene_for_mesh
from gl.techniques import make_settings
from gl.techniques.hemisphere.twin import hemisphere_visibility, inspect_pixel

from .conftest import MESHES, agreement

pytestmark = pytest.mark.gl


def cpu_visibility(pipeline):
    s, frame = pipeline.settings, pipeline.last_frame
    return hemisphere_visibility(pipeline.read("position"), pipeline.read("normal"),
                                 frame.projection, frame.pattern["rays"], s.radius, s.cosine,
                                 s.interpolate)


@pytest.mark.parametrize("scene_name", ["default", "bunny"])
@pytest.mark.parametrize("cosine", [True, False])
@pytest.mark.parametrize("interpolate", [False, True])
def test_gpu_equals_cpu(make_pipeline, default_scene, scene_name, cosine, interpolate):
    scene = default_scene if scene_name == "default" else scene_for_mesh(MESHES / "bunny.ply")
    settings = make_settings(cosine=cosine, interpolate=interpolate, ray_count=32)
    pipeline = make_pipeline(scene, settings, size=(240, 180))
    pipeline.render(("visibility",))
    gpu = pipeline.read("visibility")
    cpu = cpu_visibility(pipeline)
    # measured here: 100 % of pixels within 1e-3, largest difference 4e-7 (float32 sums)
    assert agreement(gpu, cpu) >= 0.999
    assert np.abs(gpu - cpu).max() < 0.05
    covered = pipeline.read("position")[..., 2] != 0
    assert gpu[covered].min() < 0.5 and gpu[covered].mean() < 0.99  # real occlusion seen


def test_inspect_pixel_matches_the_frame_reference(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, make_settings(ray_count=48), size=(160, 120))
    pipeline.render(("visibility",))
    gpu = pipeline.read("visibility")
    pos, nor, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    occluded = np.argwhere((gpu < 0.8) & (pos[..., 2] != 0))
    for row, col in occluded[:: max(1, len(occluded) // 10)]:
        info = inspect_pixel(pos, nor, frame.projection, frame.pattern["rays"], 0.1, (col, row))
        assert info.status == "ok"
        assert info.visibility == pytest.approx(float(gpu[row, col]), abs=1e-5)
        assert info.visibility == pytest.approx(1 - info.contribution.sum(), abs=1e-5)
        # each blocked sample really lies behind the stored surface at its texel
        for i in np.nonzero(info.blocked)[0]:
            c, r = info.texel[i]
            assert pos[r, c, 2] < 0 and info.sample[i, 2] < pos[r, c, 2]
        assert np.allclose(info.weight, info.rays[:, 2], atol=1e-6)  # dot(N, d) = r.z


def test_background_is_visible_and_treated_as_unblocked(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, size=(160, 120))
    pipeline.render(("visibility",))
    pos, vis = pipeline.read("position"), pipeline.read("visibility")
    background = pos[..., 2] == 0
    assert background.any() and np.all(vis[background] == 1)
    frame = pipeline.last_frame
    row, col = np.argwhere(background)[0]
    info = inspect_pixel(pos, pipeline.read("normal"), frame.projection, frame.pattern["rays"], 0.1,
                         (col, row))
    assert info.status == "background" and info.visibility == 1 and not info.blocked.any()


# The plane tests use the seeded uniform set (its lowest ray has z = 0.03): Fibonacci's
# lowest, z = 1/128, lies so close to the plane that it tests in front of the plane's own
# texels now and then (visibility 0.9998 instead of 1).
def underside_scene(tmp_path):
    return parse_scene(
        {
            "camera": {"eye": [0.3, -1.0, 0.4], "target": [0.0, 0.0, 0.0], "near": 0.05},
            "objects": [{"type": "plane", "size": 20.0, "material": {"id": 1}}],
        },
        tmp_path,
    )


def test_single_sided_plane_seen_from_below_has_visibility_zero(make_pipeline, tmp_path):
    settings = make_settings(radius=0.05, distribution="uniform")
    pipeline = make_pipeline(underside_scene(tmp_path), settings, (160, 120))
    pipeline.render(("visibility",))
    vis, pos, nor = pipeline.read("visibility"), pipeline.read("position"), pipeline.read("normal")
    covered = pos[..., 2] != 0
    assert covered.all()
    world_up = pipeline.camera.view()[:3, :3] @ [0.0, 1.0, 0.0]
    assert np.all(nor @ world_up > 0.999)  # the plane's +y normal, in eye space
    assert np.all(np.einsum("...i,...i", nor, pos) > 0)  # pointing away from the camera
    # Every sample lies behind the plane. Only samples that project off screen count as
    # unblocked, so pixels farther from the border than the projected radius are exactly 0.
    h = vis.shape[0]
    footprint = 0.05 * pipeline.last_frame.projection[1, 1] / np.abs(pos[..., 2]) * h / 2
    margin = int(np.ceil(footprint.max())) + 1
    interior = vis[margin:-margin, margin:-margin]
    assert interior.size > 0.5 * vis.size
    # (a ray of near-zero elevation lies on the plane itself and may test in front of it:
    # its cosine weight is tiny, measured 9e-4 at most)
    assert interior.max() < 0.01
    assert interior.mean() < 1e-3
    assert np.median(vis) == 0.0


def test_open_plane_seen_from_above_is_fully_visible(make_pipeline, tmp_path):
    scene = underside_scene(tmp_path)
    scene = replace(scene, camera=replace(scene.camera, eye=(0.3, 1.0, 0.4)))
    pipeline = make_pipeline(scene, make_settings(radius=0.05, distribution="uniform"), (160, 120))
    pipeline.render(("visibility",))
    covered = pipeline.read("position")[..., 2] != 0
    assert np.all(pipeline.read("visibility")[covered] == 1)


def test_interpolation_changes_visibility_only_near_silhouettes(make_pipeline, default_scene):
    from scipy.ndimage import binary_dilation

    radius, (w, h) = 0.1, (320, 240)
    # the seeded uniform set: the deterministic sets hold rays down to z = 1/(2N), almost in
    # the tangent plane, whose outcome on a sloped surface depends on the filtering anyway
    settings = make_settings(ray_count=64, radius=radius, distribution="uniform")
    pipeline = make_pipeline(default_scene, settings, (w, h))
    pipeline.render(("visibility",))
    nearest = pipeline.read("visibility")
    pipeline.settings = replace(pipeline.settings, interpolate=True)
    pipeline.render(("visibility",))
    change = np.abs(pipeline.read("visibility") - nearest)
    # silhouettes: neighbouring pixels whose stored z (background: far away) differ by more
    # than radius / 5, the depth step that a bilinear read can blend into a false occluder
    z = pipeline.read("position")[..., 2]
    z = np.where(z == 0, -1e3, z)
    step = np.zeros_like(z, dtype=bool)
    dy, dx = np.abs(np.diff(z, axis=0)) > radius / 5, np.abs(np.diff(z, axis=1)) > radius / 5
    step[1:] |= dy
    step[:-1] |= dy
    step[:, 1:] |= dx
    step[:, :-1] |= dx
    # "near" = within the largest projected sample radius, in pixels
    projection, covered = pipeline.last_frame.projection, z > -1e3
    footprint = radius * projection[1, 1] / np.abs(z[covered]) * h / 2
    near = binary_dilation(step, iterations=int(np.ceil(footprint.max())) + 1)
    assert (change[near] > 0.1).sum() > 500  # the halo of linear filtering is real and large
    # away from silhouettes only grazing samples of tiny cosine weight can flip
    # (measured: at most 0.02)
    assert change[~near].max() < 0.03
    assert (~near).mean() > 0.3
