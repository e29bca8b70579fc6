"""The kernel SSAO (shaders/kernel/kernel.glsl, gl/techniques/kernel/twin.py) beyond the
contract tests: an independent implementation straight from LearnOpenGL's formulas recomputes
what ``render --npz`` wrote, the pattern (offsets and noise), the cases with a closed form, the
inspection of one pixel, the uniform-loop stand-in, the converged reference, and the command
line of render and bench."""

import json
from dataclasses import replace

import numpy as np
import pytest

from gl.camera import perspective
from gl.capture import Capture
from gl.estimate import covered_pixels
from gl.floor import time_against_floor
from gl.techniques import changed, make_settings, technique
from gl.techniques.kernel.pattern import kernel_offsets, noise_vectors
from gl.techniques.kernel.twin import converged_visibility, inspect_pixel, kernel_visibility
from inspector.main import main

from .conftest import agreement
from .test_hard_cases import wall_capture

KERNEL = make_settings("kernel")
SPEC = technique("kernel")
SMOOTHSTEP_QUARTER = 0.15625  # smoothstep(0, 1, 1/4) = (1/4)^2 (3 - 2/4)


# --- an independent implementation --------------------------------------------------------

def learnopengl_ssao(position, normal, projection, offsets, noise, radius, bias, noise_on):
    """LearnOpenGL's SSAO fragment shader in plain float64 numpy, written from the chapter
    (not from gl/techniques/kernel/twin.py), with the project's documented departures: a sample off
    screen, behind the camera or on a background texel occludes nothing, and the frame
    without noise is Duff et al.'s basis (JCGT 2017, listing 3). Nearest reads."""
    position = position.astype(np.float64)
    h, w = position.shape[:2]
    out = np.ones((h, w))
    n_raw = normal.astype(np.float64)
    len2 = np.sum(n_raw * n_raw, axis=-1)
    with np.errstate(invalid="ignore"):
        covered = (position[..., 2] != 0) & (len2 > 1e-12) & (len2 < 1e12)
    rows, cols = np.nonzero(covered)
    p = position[rows, cols]
    n = n_raw[rows, cols] / np.sqrt(len2[rows, cols])[:, None]
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    tangent = np.stack([1 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    bitangent = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    if noise_on:
        x, y = cols, h - 1 - rows  # window coordinates: the noise texture repeats on them
        random_vec = noise.astype(np.float64)[(y % 4) * 4 + (x % 4)]
        t = random_vec - n * np.sum(random_vec * n, axis=1, keepdims=True)
        t2 = np.sum(t * t, axis=1, keepdims=True)
        ok = t2 > 1e-12
        t = t / np.sqrt(np.where(ok, t2, 1.0))
        tangent = np.where(ok, t, tangent)
        bitangent = np.where(ok, np.cross(n, t), bitangent)
    occlusion = np.zeros(len(p))
    for o in offsets.astype(np.float64):
        sample = p + (tangent * o[0] + bitangent * o[1] + n * o[2]) * radius
        clip = np.concatenate([sample, np.ones((len(p), 1))], axis=1) @ projection.T
        in_front = clip[:, 3] > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = clip[:, :2] / clip[:, 3:4]
        wx, wy = (ndc[:, 0] * 0.5 + 0.5) * w, (ndc[:, 1] * 0.5 + 0.5) * h
        on = in_front & (wx >= 0) & (wx < w) & (wy >= 0) & (wy < h)
        tx = np.where(on, np.floor(np.where(on, wx, 0)), 0).astype(int)
        ty = np.where(on, np.floor(np.where(on, wy, 0)), 0).astype(int)
        sample_depth = position[h - 1 - ty, tx, 2]
        hit = on & (sample_depth != 0) & (sample_depth >= sample[:, 2] + bias)
        with np.errstate(divide="ignore"):
            x = np.clip(radius / np.abs(p[:, 2] - sample_depth), 0.0, 1.0)
        range_check = x * x * (3 - 2 * x)
        occlusion += np.where(hit, range_check, 0.0)
    out[rows, cols] = 1.0 - occlusion / len(offsets)
    return out


@pytest.mark.gl
@pytest.mark.parametrize("interleave", [False, True])
def test_an_independent_implementation_recomputes_the_written_visibility(tmp_path, interleave):
    argv = ["render", "--technique", "kernel", "--size", "160x120", "--out", str(tmp_path),
            "--npz"] + (["--interleave"] if interleave else [])
    assert main(argv) == 0
    with np.load(tmp_path / "buffers_radius0_1_kernel64.npz") as data:
        assert bool(data["interleave"]) == interleave
        ours = learnopengl_ssao(data["position"], data["normal"], data["projection"],
                                data["offsets"], data["noise"], float(data["radius"]),
                                float(data["bias"]), bool(data["interleave"]))
        written = data["visibility"]
        covered = covered_pixels(data["position"], data["normal"])
    assert agreement(written, ours) >= 0.999
    assert written[covered].min() < 0.6 and written[covered].mean() < 0.99  # it occludes


# --- the pattern ---------------------------------------------------------------------------

@pytest.mark.parametrize("count", [1, 8, 64, 128])
def test_the_offsets_are_learnopengls_kernel(count):
    o = kernel_offsets(count, 3)
    assert o.shape == (count, 3) and o.dtype == np.float32
    assert np.all(o[:, 2] > 0)  # inside the normal's hemisphere, never on its base
    length = np.linalg.norm(o.astype(np.float64), axis=1)
    scale = 0.1 + 0.9 * (np.arange(count) / count) ** 2  # lerp(0.1, 1, (i / N)^2)
    assert np.all(length > 0) and np.all(length <= scale * (1 + 1e-6))
    np.testing.assert_array_equal(o, kernel_offsets(count, 3))
    assert not np.array_equal(o, kernel_offsets(count, 4))


def test_the_offsets_length_is_a_uniform_times_the_scale_and_their_direction_the_box():
    n = 4096
    o = kernel_offsets(n, 0).astype(np.float64)
    length = np.linalg.norm(o, axis=1)
    u = length / (0.1 + 0.9 * (np.arange(n) / n) ** 2)
    # a uniform on [0, 1): mean 1/2, standard error sqrt(1/12 / 4096) = 0.0045
    assert abs(u.mean() - 0.5) < 4 * 0.0045 and u.max() < 1
    d = o / length[:, None]
    # the box's upper half, normalised: x and y symmetric about 0
    assert abs(d[:, 0].mean()) < 0.03 and abs(d[:, 1].mean()) < 0.03
    assert np.mean(d[:, 2] > 0.5) > 0.5


def test_the_noise_is_a_tile_of_16_vectors_in_the_view_plane():
    v = noise_vectors(0)
    assert v.shape == (16, 3) and v.dtype == np.float32
    assert np.all(v[:, 2] == 0) and np.all(np.abs(v[:, :2]) <= 1)
    np.testing.assert_array_equal(v, noise_vectors(0))
    assert not np.array_equal(v, noise_vectors(1))
    # its stream is its own: more offsets leave the noise as it was
    few, many = (SPEC.pattern(changed(KERNEL, samples=k)) for k in (8, 64))
    np.testing.assert_array_equal(few["noise"], many["noise"])
    assert len(few["offsets"]) == 8 and len(many["offsets"]) == 64


def test_a_captured_pattern_replaces_the_offsets_or_the_noise_and_is_checked():
    offsets = np.full((5, 3), 0.1, dtype=np.float32)
    pattern = SPEC.pattern(KERNEL, {"offsets": offsets})
    np.testing.assert_array_equal(pattern["offsets"], offsets)
    np.testing.assert_array_equal(pattern["noise"], noise_vectors(0))
    noise = np.zeros((16, 3), dtype=np.float32)
    np.testing.assert_array_equal(SPEC.pattern(KERNEL, {"noise": noise})["noise"], noise)
    for bad in ({"offsets": np.zeros((129, 3))}, {"offsets": np.zeros((4, 2))},
                {"offsets": np.full((4, 3), np.nan)}, {"noise": np.zeros((15, 3))}):
        with pytest.raises(ValueError, match=f"{next(iter(bad))} must be finite, of shape"):
            SPEC.pattern(KERNEL, bad)


# --- closed forms --------------------------------------------------------------------------

@pytest.mark.parametrize("noise_on", [False, True])
@pytest.mark.parametrize("interpolate", [False, True])
def test_an_open_plane_facing_the_camera_is_exactly_one(noise_on, interpolate):
    """Every sample lies in front of the plane (offset z > 0), whose stored z is the same
    at every texel: nothing is occluded, at the default bias."""
    capture = wall_capture(96, 64, bumps=False)
    pattern = SPEC.pattern(KERNEL)
    vis = kernel_visibility(capture.position, capture.normal, capture.projection,
                            pattern["offsets"], pattern["noise"], 0.5,
                            SPEC.parameters["bias"].default, interpolate, noise_on)
    assert np.all(vis == 1)


def planes_capture(w=96, h=64, far=-3.0, near=-2.0):
    """A plane facing the camera at eye z ``far``, and a nearer one at ``near`` over the
    left half of the view, both with normal +z."""
    proj = perspective(60.0, w / h, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    ndc_x = (cols + 0.5) / w * 2 - 1
    ndc_y = (h - rows - 0.5) / h * 2 - 1
    depth = np.where(cols < w // 2, near, far)
    position = np.stack([ndc_x * -depth / proj[0, 0], ndc_y * -depth / proj[1, 1], depth], -1)
    normal = np.broadcast_to(np.float32([0, 0, 1]), (h, w, 3)).copy()
    return Capture(position.astype(np.float32), normal, proj)


def check_planes(vis, capture, count):
    """On the far plane, each occluded sample's stored surface is the near plane, 4 radii in
    front: its range weight is smoothstep(0, 1, 1/4) exactly, so the visibility is
    1 - 0.15625 k / N for the k samples that land on the near plane (all exact in float32).
    Returns k per pixel (0 on the near plane)."""
    far = capture.position[..., 2] == -3
    k = (1 - vis.astype(np.float64)) * count / SMOOTHSTEP_QUARTER
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    k = np.round(k).astype(np.int64)
    np.testing.assert_array_equal(
        vis, (np.float32(1) - np.float32(SMOOTHSTEP_QUARTER) * k.astype(np.float32)
              / np.float32(count)).astype(np.float32))
    assert np.all(k[~far] == 0)  # nothing in front of the near plane
    return k


@pytest.mark.parametrize("noise_on", [False, True])
def test_a_plane_four_radii_in_front_takes_off_a_quarters_smoothstep(noise_on):
    capture = planes_capture()
    pattern = SPEC.pattern(KERNEL)
    radius = 0.25
    vis = kernel_visibility(capture.position, capture.normal, capture.projection,
                            pattern["offsets"], pattern["noise"], radius, 0.025, False,
                            noise_on)
    k = check_planes(vis, capture, 64)
    # next to the near plane's edge samples land on it (the kernel's offsets crowd near
    # the pixel: measured, 14 of 64 at most, in the first three columns)
    assert k.max() > 10 and np.all(k[:, 48] > 0)
    # the pixels the radius does not reach from the edge are open: the radius is 0.25 at
    # eye z -3, about 0.25 * P11 / 3 * 32 = 4.6 pixels
    assert np.all(vis[:, 48 + 5:] == 1)
    for row, col in ((10, 48), (40, 50), (32, 49)):
        i = inspect_pixel(capture.position, capture.normal, capture.projection,
                          pattern["offsets"], pattern["noise"], radius, 0.025, (col, row),
                          noise_on=noise_on)
        assert np.all(i.range_weight[i.occluded] == np.float32(SMOOTHSTEP_QUARTER))
        assert np.all(i.texel[i.occluded, 0] < 48)  # read on the near plane
        assert np.count_nonzero(i.occluded) == k[row, col]
        assert i.visibility == float(vis[row, col])


@pytest.mark.gl
def test_the_planes_on_the_gpu(make_pipeline, default_scene):
    capture = planes_capture()
    pipeline = make_pipeline(default_scene, changed(KERNEL, radius=0.25))
    pipeline.replay(capture)
    pipeline.render(("visibility",))
    gpu = pipeline.read("visibility")
    assert check_planes(gpu, capture, 64).max() > 10


def test_a_bias_above_the_radius_hides_occluders_within_it():
    """The bumps stand 0.15 in front of the wall, and every sample lies in front of its
    pixel's surface (offset z > 0, normal +z): a stored surface is less than 0.15 in front
    of any sample, less than the radius 0.3. A bias above the radius leaves nothing
    occluded, while the default bias lets the bumps occlude. (The bias hides only
    occluders within it: the plane four radii in front above occludes through any bias
    up to 0.75.)"""
    capture = wall_capture(96, 64)
    pattern = SPEC.pattern(KERNEL)
    args = (capture.position, capture.normal, capture.projection, pattern["offsets"],
            pattern["noise"], 0.3)
    assert kernel_visibility(*args, 0.025).min() < 0.9
    for noise_on in (False, True):
        assert np.all(kernel_visibility(*args, 0.31, noise_on=noise_on) == 1)


def test_a_noise_vector_parallel_to_the_normal_falls_back_to_duffs_frame():
    """Noise vectors of zero length (or parallel to n) have no Gram-Schmidt tangent
    (LearnOpenGL's is NaN): the frame is then Duff's, so the noise changes nothing."""
    capture = wall_capture(96, 64)
    pattern = SPEC.pattern(KERNEL)
    args = (capture.position, capture.normal, capture.projection, pattern["offsets"])
    plain = kernel_visibility(*args, pattern["noise"], 0.3, 0.025, noise_on=False)
    zero = kernel_visibility(*args, np.zeros((16, 3), np.float32), 0.3, 0.025, noise_on=True)
    np.testing.assert_array_equal(zero, plain)
    side = replace(capture, normal=np.broadcast_to(np.float32([1, 0, 0]), (64, 96, 3)).copy())
    parallel = np.tile(np.float32([[0.5, 0, 0]]), (16, 1))
    a = kernel_visibility(side.position, side.normal, side.projection, pattern["offsets"],
                          parallel, 0.3, 0.025, noise_on=True)
    b = kernel_visibility(side.position, side.normal, side.projection, pattern["offsets"],
                          parallel, 0.3, 0.025, noise_on=False)
    assert np.all(np.isfinite(a)) and np.array_equal(a, b)


@pytest.mark.gl
def test_the_fallback_on_the_gpu(make_pipeline, default_scene):
    capture = replace(wall_capture(96, 64), pattern={"noise": np.zeros((16, 3), np.float32)})
    pipeline = make_pipeline(default_scene, changed(KERNEL, radius=0.3, interleave=True))
    pipeline.replay(capture)
    pipeline.render(("visibility",))
    noisy = pipeline.read("visibility")
    pipeline.settings = changed(pipeline.settings, interleave=False)
    pipeline.render(("visibility",))
    np.testing.assert_array_equal(noisy, pipeline.read("visibility"))
    assert noisy.min() < 0.9


@pytest.mark.gl
def test_inside_the_crate_the_bias_hides_the_walls(make_pipeline, default_scene):
    """The camera inside a box sees back faces: every sample lies behind a wall. With no
    bias nearly all count (tests/test_hard_cases.py); the default bias, 0.025 at radius
    0.1, counts only samples at least that far behind the wall (measured: mean 0.87)."""
    crate = next(o for o in default_scene.objects if o.name == "crate")
    centre = crate.positions.mean(axis=0)
    inside = replace(default_scene, camera=replace(
        default_scene.camera, eye=tuple(centre), target=tuple(centre + [1.0, 0.1, 0.3]),
        near=0.01))
    means = []
    for bias in (0.0, 0.025):
        pipeline = make_pipeline(inside, changed(KERNEL, bias=bias), (160, 120))
        pipeline.render(("visibility",))
        means.append(float(pipeline.read("visibility").mean()))
    assert means[0] < 0.3 and means[1] > 0.7


# --- one pixel -----------------------------------------------------------------------------

@pytest.mark.gl
@pytest.mark.parametrize("interleave", [False, True])
def test_the_inspection_accounts_for_the_visibility(make_pipeline, default_scene, interleave):
    pipeline = make_pipeline(default_scene, changed(KERNEL, interleave=interleave), (160, 120))
    pipeline.render(("visibility",))
    gpu = pipeline.read("visibility")
    p, n, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    occluded = np.argwhere((gpu < 0.85) & (p[..., 2] != 0))
    assert len(occluded) > 20
    radius, bias = np.float32(KERNEL.radius), np.float32(SPEC.parameters["bias"].default)
    for row, col in occluded[:: len(occluded) // 10]:
        i = SPEC.inspect(p, n, frame.projection, pipeline.settings, frame.pattern, (col, row))
        assert i.visibility == pytest.approx(float(gpu[row, col]), abs=1e-6)
        assert i.occluded.any()
        # an occluded sample really lies behind the surface stored at its texel, by the bias
        for k in np.nonzero(i.occluded)[0]:
            c, r = i.texel[k]
            stored = p[r, c, 2]
            assert stored < 0 and i.stored_z[k] == stored
            assert stored >= i.sample_z[k] + bias
            x = min(1.0, float(radius / abs(p[row, col, 2] - stored)))
            assert i.range_weight[k] == pytest.approx(x * x * (3 - 2 * x), rel=1e-6)
        # and the others do not
        others = i.on_screen & ~i.occluded & (i.stored_z < 0)
        assert np.all(i.stored_z[others] < i.threshold[others])
        assert float(i.contribution.sum()) == pytest.approx(1 - i.visibility, abs=1e-6)
        # the frame is orthonormal, right-handed, about the unit normal
        basis = np.stack([i.tangent, i.bitangent, i.normal]).astype(np.float64)
        np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-6)
        np.testing.assert_allclose(np.cross(basis[0], basis[1]), basis[2], atol=1e-6)
        if interleave:  # the tangent is the noise vector made orthogonal to n
            r = frame.pattern["noise"][((119 - row) % 4) * 4 + col % 4].astype(np.float64)
            g = r - basis[2] * np.dot(r, basis[2])
            np.testing.assert_allclose(basis[0], g / np.linalg.norm(g), atol=1e-6)
        kinds = SPEC.sample_kinds(i)
        assert np.all(kinds[i.occluded & (i.range_weight == 1)] == "occluded")
        assert np.all(kinds[i.occluded & (i.range_weight < 1)] == "faded")
        assert np.all(kinds[others] == "open")
        summary = SPEC.pixel_summary(i, pipeline.settings)
        assert summary.startswith(f"{np.count_nonzero(i.occluded)} of 64 occluded")


def test_the_views_of_a_pixel_and_of_the_pattern():
    capture = planes_capture()
    ao = changed(KERNEL, radius=0.25)
    pattern = SPEC.pattern(ao)
    i = SPEC.inspect(capture.position, capture.normal, capture.projection, ao, pattern,
                     (48, 30))
    kinds = SPEC.sample_kinds(i)
    overlay = SPEC.overlay(i, kinds)
    assert len(overlay.markers) == int(np.count_nonzero(i.on_screen))
    for (x, y, kind), (c, r) in zip(overlay.markers, i.texel[i.on_screen], strict=True):
        assert (x, y) == (c + 0.5, r + 0.5) and kind in {k.name for k in SPEC.kinds}
    assert set(kinds) == {"faded", "open"}  # the near plane is 4 radii in front
    assert SPEC.pixel_summary(i, ao) == f"{np.count_nonzero(kinds == 'faded')} of 64 " \
        f"occluded, {np.count_nonzero(kinds == 'faded')} faded"
    figure = SPEC.pattern_figure(ao, pattern)
    np.testing.assert_allclose(figure.points, pattern["offsets"].astype(np.float64))
    assert np.all(np.linalg.norm(figure.points, axis=1) <= 1)
    assert "64 kernel offsets" in figure.caption and "lerp(0.1, 1, (i/64)²)" in figure.caption
    mean = np.linalg.norm(pattern["offsets"].astype(np.float64), axis=1).mean()
    assert f"mean length {mean:.3f}" in figure.caption


# --- the pass ------------------------------------------------------------------------------

@pytest.mark.gl
def test_the_uniform_loop_program_gives_the_unrolled_programs_visibility(make_pipeline,
                                                                        default_scene):
    pipeline = make_pipeline(default_scene, changed(KERNEL, samples=12, interleave=True),
                             (120, 90))
    pipeline.render(("visibility",))
    unrolled = pipeline.read("visibility")
    ao = pipeline.ambient_pass
    dynamic = ao.dynamic(pipeline.last_frame)
    assert "DYNAMIC_SAMPLES" in dynamic and "SAMPLE_COUNT" not in dynamic
    ao.variant(dynamic)  # as if built and drawn while idle
    ao.programs.mark_drawn(ao.shader, dynamic)
    pipeline.settings = changed(pipeline.settings, samples=13)  # not built: the loop draws it
    report = pipeline.render(("visibility",))
    assert "uniform loop while the 13-sample program is built" in report.notes.get("kernel", "")
    looped = pipeline.read("visibility")
    frame = pipeline.last_frame
    cpu = SPEC.visibility(pipeline.read("position"), pipeline.read("normal"),
                          frame.projection, pipeline.settings, frame.pattern)
    assert agreement(looped, cpu) >= 0.999
    pipeline.settings = changed(pipeline.settings, samples=12)
    pipeline.render(("visibility",))
    np.testing.assert_array_equal(pipeline.read("visibility"), unrolled)


@pytest.mark.gl
def test_the_pass_and_its_fetch_baseline_run_side_by_side(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, KERNEL, (96, 72))
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["gbuffer", "kernel", "final"]
    times = time_against_floor(pipeline, 1)
    assert pipeline.instrument(SPEC.floor_type).name == "kernel_floor"
    assert len(times["pass"]) == len(times["floor"]) == 1
    pipeline.settings = changed(KERNEL, interleave=True)
    report = pipeline.render(("final",))
    assert "blur" in [t.name for t in report.ran] and pipeline.last_frame.blur == "box"


# --- the converged reference ---------------------------------------------------------------

def test_the_converged_reference_is_nearer_the_limit_than_the_default_kernel():
    """Against 16384 plain (random) offsets, the limit's estimate with the least noise:
    4096 Sobol offsets are far closer than the default 64 offsets are."""
    capture = wall_capture(64, 48)
    args = (capture.position, capture.normal, capture.projection)
    noise = noise_vectors(0)
    limit = kernel_visibility(*args, kernel_offsets(16384, 7), noise, 0.3, 0.025)
    converged = converged_visibility(*args, 0.3, 0.025)
    plain = kernel_visibility(*args, kernel_offsets(64, 0), noise, 0.3, 0.025)

    def rmse(a):
        return float(np.sqrt(np.mean((a.astype(np.float64) - limit) ** 2)))

    assert rmse(plain) > 0.005  # the default kernel's own noise is there to beat
    assert rmse(converged) < 0.25 * rmse(plain)


# --- the command line ----------------------------------------------------------------------

@pytest.mark.gl
def test_render_writes_the_kernels_files(tmp_path, capsys):
    assert main(["render", "--technique", "kernel", "--kernel-samples", "8", "--bias", "0.05",
                 "--kernel-seed", "3", "--size", "64x48", "--out", str(tmp_path),
                 "--npz"]) == 0
    with np.load(tmp_path / "buffers_radius0_1_kernel8.npz") as data:
        assert str(data["technique"]) == "kernel" and int(data["samples"]) == 8
        assert float(data["bias"]) == 0.05 and int(data["seed"]) == 3
        np.testing.assert_array_equal(data["offsets"], kernel_offsets(8, 3))
        np.testing.assert_array_equal(data["noise"], noise_vectors(3))
    assert (tmp_path / "visibility_radius0_1_kernel8.png").is_file()
    assert "kernel 8, bias 0.05, seed 3, radius 0.1" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["bench", "--kernel-samples", "0,8"], "--kernel-samples: samples must be an integer "
                                           "from 1 to 128, got '0'"),
    (["bench", "--kernel-converged", "8"], "--kernel-converged must be"),
    (["render", "--technique", "gtao", "--kernel-seed", "2"], "is kernel's, not gtao's"),
])
def test_bad_kernel_arguments_are_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err, err


@pytest.mark.gl
def test_bench_measures_the_kernel(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "48x36", "--techniques", "kernel", "--kernel-samples",
                 "4,16", "--interleave", "off", "--repeat", "1", "--truth-rays", "32",
                 "--kernel-converged", "64", "--json", str(out)]) == 0
    records = json.loads(out.read_text())["records"]
    assert [(r["technique"], r["rays"], r["tag"]) for r in records] == [
        ("kernel", 4, "4"), ("kernel", 16, "16")]
    assert all(r["rmse_converged"] is not None for r in records)
    assert "64 Sobol kernel offsets" in capsys.readouterr().out
