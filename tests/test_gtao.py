"""GTAO (shaders/gtao/gtao.glsl, gl/techniques/gtao/twin.py): the GPU against its CPU twin, the
cases the paper's integral gives in closed form, the inspection of one pixel, and the technique
in the pipeline, the bench and the command line."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from gl.camera import perspective
from gl.capture import Capture
from gl.estimate import covered_pixels
from gl.floor import time_against_floor
from gl.scene.loading import scene_for_mesh
from gl.techniques import changed, make_settings, technique
from gl.techniques.gtao.twin import converged_visibility, gtao_visibility, inspect_pixel
from inspector.main import main

from .conftest import MESHES, agreement
from .test_hard_cases import flat_ground, wall_capture

GTAO = make_settings("gtao")


def gpu_and_cpu(pipeline):
    pipeline.render(("visibility",))
    frame, s = pipeline.last_frame, pipeline.settings
    cpu = gtao_visibility(pipeline.read("position"), pipeline.read("normal"), frame.projection, s)
    return pipeline.read("visibility"), cpu


@pytest.mark.gl
@pytest.mark.parametrize("scene_name", ["default", "bunny"])
@pytest.mark.parametrize("interpolate", [False, True])
@pytest.mark.parametrize("cosine", [True, False])
def test_gpu_equals_cpu(make_pipeline, default_scene, scene_name, interpolate, cosine):
    scene = default_scene if scene_name == "default" else scene_for_mesh(MESHES / "bunny.ply")
    pipeline = make_pipeline(scene, replace(GTAO, interpolate=interpolate, cosine=cosine),
                             (240, 180))
    gpu, cpu = gpu_and_cpu(pipeline)
    # measured: every pixel within 2.4e-7 (float32 rounding, fused multiply-adds)
    assert agreement(gpu, cpu) >= 0.999
    assert np.abs(gpu - cpu).max() < 1e-3
    covered = covered_pixels(pipeline.read("position"), pipeline.read("normal"))
    assert gpu[covered].min() < 0.5 and gpu[covered].mean() < 0.995  # it does occlude


@pytest.mark.gl
@pytest.mark.parametrize("variant", [{"slices": 1, "steps": 1}, {"slices": 16, "steps": 32},
                                     {"interleave": True}, {"falloff": 0.615},
                                     {"slices": 3, "steps": 5, "interpolate": True}])
def test_gpu_equals_cpu_across_settings(make_pipeline, default_scene, variant):
    pipeline = make_pipeline(default_scene, changed(GTAO, **variant), (160, 120))
    gpu, cpu = gpu_and_cpu(pipeline)
    assert agreement(gpu, cpu) >= 0.999


@pytest.mark.gl
def test_the_uniform_loop_program_gives_the_unrolled_programs_visibility(make_pipeline,
                                                                        default_scene):
    pipeline = make_pipeline(default_scene, changed(GTAO, slices=3, steps=6), (120, 90))
    pipeline.render(("visibility",))
    unrolled = pipeline.read("visibility")
    ao = pipeline.ambient_pass
    dynamic = ao.dynamic(pipeline.last_frame)
    assert "DYNAMIC_COUNTS" in dynamic and "SLICES" not in dynamic
    ao.variant(dynamic)  # as if built and drawn while idle
    ao.programs.mark_drawn(ao.shader, dynamic)
    pipeline.settings = changed(pipeline.settings, steps=7)  # not built: the loop draws it
    report = pipeline.render(("visibility",))
    assert "uniform loop while the 3x7 program is built" in report.notes.get("gtao", "")
    looped = pipeline.read("visibility")
    pipeline.settings = changed(pipeline.settings, steps=6)
    pipeline.render(("visibility",))
    np.testing.assert_array_equal(pipeline.read("visibility"), unrolled)
    cpu = gtao_visibility(pipeline.read("position"), pipeline.read("normal"),
                          pipeline.last_frame.projection, changed(pipeline.settings, steps=7))
    assert agreement(looped, cpu) >= 0.999


# --- closed forms --------------------------------------------------------------------------

@pytest.mark.parametrize("interpolate", [False, True])
@pytest.mark.parametrize(("slices", "steps"), [(1, 1), (2, 4), (4, 8), (16, 32)])
def test_an_open_plane_facing_the_camera_is_exactly_one(interpolate, slices, steps):
    capture = wall_capture(96, 64, bumps=False)
    if not interpolate:
        # nearest reads rebuild each step at its texel centre (XeGTAO's choice), off the
        # slice's line: on a plane the pixel sees at an angle that leaves a false horizon.
        # Only the pixels whose slices run along the pixel grid keep exact horizons.
        capture = wall_capture(65, 65, bumps=False)
    ao = changed(GTAO, slices=slices, steps=steps, radius=0.5, interpolate=interpolate)
    vis = gtao_visibility(capture.position, capture.normal, capture.projection, ao)
    if interpolate:
        assert np.all(vis == 1)
    else:
        assert vis[32, 32] == 1  # on the optical axis: the plane is the tangent in every slice


@pytest.mark.gl
def test_an_open_floor_on_the_gpu(make_pipeline, tmp_path):
    """The ground seen at an angle, nothing on it: exactly 1 with linear reads; with
    nearest reads the texel-centre steps leave the slice (measured: mean 0.984)."""
    pipeline = make_pipeline(flat_ground(tmp_path), replace(GTAO, interpolate=True), (200, 150))
    gpu, cpu = gpu_and_cpu(pipeline)
    covered = pipeline.read("position")[..., 2] != 0
    assert covered.mean() > 0.5 and np.all(gpu[covered] == 1) and np.all(cpu == 1)
    pipeline.settings = replace(pipeline.settings, interpolate=False)
    gpu, _ = gpu_and_cpu(pipeline)
    assert 0.95 < gpu[covered].mean() < 0.999


def crease_capture(alpha: float, size: int = 65, depth: float = 2.0) -> Capture:
    """A floor facing the camera (eye z = -depth, normal +z) below the optical axis and a
    wall rising from the axis towards the camera at angle ``alpha`` from the view vector
    (its tangent (0, sin a, cos a)), above it: the centre pixel sits on the crease."""
    proj = perspective(60.0, 1.0, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(size), np.arange(size))
    ndc_x = (cols + 0.5) / size * 2 - 1
    ndc_y = (size - rows - 0.5) / size * 2 - 1
    ray = np.stack([ndc_x / proj[0, 0], ndc_y / proj[1, 1], -np.ones_like(ndc_x)], -1)
    floor = depth * ray
    m = np.array([0.0, -math.cos(alpha), math.sin(alpha)])  # the wall's normal
    lam = depth * math.sin(alpha) / (math.cos(alpha) * ray[..., 1] + math.sin(alpha))
    wall = lam[..., None] * ray
    on_wall = floor[..., 1] > 0
    position = np.where(on_wall[..., None], wall, floor).astype(np.float32)
    normal = np.where(on_wall[..., None], m, [0.0, 0.0, 1.0]).astype(np.float32)
    return Capture(position, normal, proj)


@pytest.mark.parametrize("alpha_deg", [30.0, 60.0, 80.0])
@pytest.mark.parametrize("cosine", [True, False])
def test_a_wall_at_a_known_horizon_angle(alpha_deg, cosine):
    """The centre pixel of ``crease_capture``: n = v = +z, so in every slice gamma = 0 and
    L = 1. On the floor's side (-d, downwards) every step lies on the tangent plane: the
    horizon stays at -pi/2. On the wall's side every step lies on the wall's plane through
    p, so the horizon is where that plane cuts the slice plane: for the slice direction
    d = (cos phi, sin phi, 0) the wall's points p + a (1, 0, 0) + b (0, sin A, cos A) in the
    plane spanned by v and d have a = e cos phi, b sin A = e sin phi, so the horizon's angle
    from v is h = atan2(sin A, sin phi cos A) (h = A for the vertical slice).

    Cosine-weighted (the paper's eq. 10 with gamma = 0):
        int_{-pi/2}^{h} cos t |sin t| dt = 1/2 + sin^2(h) / 2, over an open slice's 1,
    unweighted: int |sin t| dt = 1 + (1 - cos h), over 2. One slice (phi = pi/2) and two
    (phi = pi/4, 3 pi/4, which meet the same h) run along the pixel grid, so nearest reads
    land exactly on those lines.
    """
    alpha = math.radians(alpha_deg)
    capture = crease_capture(alpha)
    for slices, sin_phi in ((1, 1.0), (2, math.sqrt(0.5))):
        h = math.atan2(math.sin(alpha), sin_phi * math.cos(alpha))
        expected = 0.5 + math.sin(h) ** 2 / 2 if cosine else (2 - math.cos(h)) / 2
        ao = changed(GTAO, slices=slices, steps=8, radius=0.6, cosine=cosine)
        vis = gtao_visibility(capture.position, capture.normal, capture.projection, ao)
        assert vis[32, 32] == pytest.approx(expected, abs=2e-5)
        info = inspect_pixel(capture.position, capture.normal, capture.projection, ao, (32, 32))
        np.testing.assert_allclose(info.horizon[:, 1], h, atol=2e-5)
        np.testing.assert_allclose(info.horizon[:, 0], -math.pi / 2, atol=1e-6)
        assert info.visibility == pytest.approx(float(vis[32, 32]), abs=1e-7)


def crease_row_closed_form(capture: Capture, alpha: float, row: int) -> np.ndarray:
    """The visibility one vertical slice gives every pixel of the crease row of
    ``crease_capture``, from the geometry alone (float64, no GTAO code): the pixel p lies on
    the floor (n = +z) and on the wall; the slice plane holds v = -p/|p| and the screen's
    vertical o = (0, 1, 0) (p's y is 0, so v . o = 0), so gamma = 0; below, the floor's line
    leaves the horizon at -pi/2; above, every step lies on the wall's line through p in the
    slice plane, w = m x (v x o), at the angle h = acos(w . v) from v; the cosine-weighted
    visible arc over the open one is (1/2 + sin^2(h) / 2) / 1."""
    size = capture.size[0]
    proj = capture.projection
    m = np.array([0.0, -math.cos(alpha), math.sin(alpha)])
    o = np.array([0.0, 1.0, 0.0])
    out = np.empty(size)
    for col in range(size):
        ndc_x = (col + 0.5) / size * 2 - 1
        p = 2.0 * np.array([ndc_x / proj[0, 0], 0.0, -1.0])
        v = -p / np.linalg.norm(p)
        w = np.cross(m, np.cross(v, o))
        w = w / np.linalg.norm(w) * np.sign(w @ o)
        h = math.acos(float(w @ v))
        out[col] = 0.5 + math.sin(h) ** 2 / 2
    return out


@pytest.mark.parametrize("interpolate", [False, True])
def test_the_first_and_last_columns_against_a_closed_form(interpolate):
    """Odd slice counts have a vertical slice; in columns 0 and W - 1 one of its sides was
    lost (cos(pi/2) is 6.1e-17 in floating point and the reach limit divided 0 by it), and
    the twin shared the directions, so GPU = twin could not see it. Every pixel of the
    crease row, the border ones included, against the closed form: one slice; and the
    vertical slice of three, from the inspection."""
    alpha = math.radians(60.0)
    capture = crease_capture(alpha)
    expected = crease_row_closed_form(capture, alpha, 32)
    ao = changed(GTAO, slices=1, steps=8, radius=0.6, interpolate=interpolate)
    vis = gtao_visibility(capture.position, capture.normal, capture.projection, ao)
    np.testing.assert_allclose(vis[32], expected, atol=2e-5)
    three = changed(ao, slices=3)
    for col in (0, 1, 63, 64):
        i = inspect_pixel(capture.position, capture.normal, capture.projection, three, (col, 32))
        assert tuple(i.direction[1]) == (0.0, 1.0)  # exactly vertical
        assert i.slice_visibility[1] == pytest.approx(expected[col], abs=2e-5)
        assert i.on_screen[(1 * 2 + 1) * 8:(1 * 2 + 2) * 8].all()  # its +d steps stay on


@pytest.mark.gl
def test_the_first_and_last_columns_on_the_gpu(make_pipeline, default_scene):
    alpha = math.radians(60.0)
    capture = crease_capture(alpha)
    pipeline = make_pipeline(default_scene, changed(GTAO, slices=1, steps=8, radius=0.6))
    pipeline.replay(capture)
    gpu, _ = gpu_and_cpu(pipeline)
    np.testing.assert_allclose(gpu[32], crease_row_closed_form(capture, alpha, 32), atol=2e-5)


@pytest.mark.gl
def test_the_wall_on_the_gpu(make_pipeline, default_scene):
    capture = crease_capture(math.radians(60.0))
    pipeline = make_pipeline(default_scene, changed(GTAO, slices=1, steps=8, radius=0.6))
    pipeline.replay(capture)
    gpu, cpu = gpu_and_cpu(pipeline)
    assert gpu[32, 32] == pytest.approx(0.5 + math.sin(math.radians(60.0)) ** 2 / 2, abs=2e-5)
    assert agreement(gpu, cpu) == 1.0


def test_a_face_seen_from_behind_is_closed():
    """A plane whose normal faces away from the camera (the inside of a closed box): every
    step lies on its own plane, which is also where its hemisphere begins, so the visible
    arc is empty: 0 wherever the steps land on the plane (to float32 rounding of the
    horizon: measured at most 2e-8)."""
    capture = wall_capture(96, 64, normal=(0.0, 0.0, -1.0), bumps=False)
    vis = gtao_visibility(capture.position, capture.normal, capture.projection,
                          replace(GTAO, radius=0.5, interpolate=True))
    assert np.all(vis[4:-4, 4:-4] < 1e-6)


# --- one pixel -----------------------------------------------------------------------------

@pytest.mark.gl
def test_the_inspection_is_the_frames_value_and_accounts_for_it(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, changed(GTAO, slices=3, steps=5), (160, 120))
    gpu, _ = gpu_and_cpu(pipeline)
    p, n, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    occluded = np.argwhere((gpu < 0.8) & (p[..., 2] != 0))
    assert len(occluded) > 20
    for row, col in occluded[:: len(occluded) // 8]:
        info = technique("gtao").inspect(p, n, frame.projection, pipeline.settings, None,
                                         (col, row))
        assert info.status == "ok" and info.sample_count == 2 * 3 * 5
        assert info.visibility == pytest.approx(float(gpu[row, col]), abs=1e-5)
        assert info.visibility == pytest.approx(
            info.slice_visible.sum() / info.slice_total.sum(), abs=1e-6)
        assert info.sets_horizon.any() and len(info.records()) == 30
        for i in np.nonzero(info.sets_horizon)[0]:  # a horizon is set by a counted step ...
            assert info.counts[i] and info.distance[i] <= 0.1 + 1e-6
            c, r = info.texel[i]
            assert p[r, c, 2] < 0 and info.stored_z[i] == p[r, c, 2]  # ... read at its texel
            k, side = info.sample_slice[i], info.sample_side[i]
            angle = math.acos(info.sample_cos[i]) * side
            assert info.horizon[k, (side + 1) // 2] == pytest.approx(angle, abs=1e-5)


# --- the technique in the pipeline, the bench and the command line ---------------------------

@pytest.mark.gl
def test_the_pipeline_runs_only_the_chosen_techniques_pass(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, GTAO, (96, 72))
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["gbuffer", "gtao", "final"]
    assert "hemisphere" not in [t.name for t in report.ran] + list(report.skipped)
    pipeline.settings = changed(GTAO, technique="hemisphere")
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["hemisphere", "final"]  # the g-buffer reused
    times = time_against_floor(pipeline, 1)
    pipeline.settings = GTAO
    times = time_against_floor(pipeline, 1)
    assert pipeline.instrument(technique("gtao").floor_type).name == "gtao_floor"
    assert len(times["pass"]) == len(times["floor"]) == 1


def wall_capture_beside_floor(size=193, depth=2.0, x_wall=0.3, fov=40.0) -> tuple:
    """A floor facing the camera (eye z = -depth, normal +z) and a tall wall, the plane
    x = x_wall facing -x, seen from straight above: (capture, the floor pixels' distance d
    to the wall, the floor pixels)."""
    proj = perspective(fov, 1.0, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(size), np.arange(size))
    ndc_x = (cols + 0.5) / size * 2 - 1
    ndc_y = (size - rows - 0.5) / size * 2 - 1
    ray = np.stack([ndc_x / proj[0, 0], ndc_y / proj[1, 1], -np.ones_like(ndc_x)], -1)
    lam = x_wall / np.where(ray[..., 0] > 0, ray[..., 0], np.inf)
    on_wall = (ray[..., 0] > 0) & (lam < depth)
    position = np.where(on_wall[..., None], lam[..., None] * ray, depth * ray)
    normal = np.where(on_wall[..., None], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    capture = Capture(position.astype(np.float32), normal.astype(np.float32), proj)
    return capture, x_wall - position[..., 0], ~on_wall


def wall_closed_form(t):
    """Cosine-weighted visibility of a floor point at t = d / R from a tall wall, with
    rays of length R: the directions that reach the wall, projected onto the base disk,
    are the cap x >= t, of area acos t - t sqrt(1 - t^2); over pi."""
    t = np.clip(t, 0.0, 1.0)
    return 1.0 - (np.arccos(t) - t * np.sqrt(1.0 - t * t)) / np.pi


def test_the_converged_reference_is_the_continuous_limit_and_meets_the_closed_form():
    """Near the optical axis (the rows a wall's horizon is on screen for), GTAO's bias
    against the closed form falls like 1/steps (measured at 257 px: +0.054 at 4x8, +0.029
    at 8x16, +0.014 at 16x32 and still +0.014 at 32x32, the old converged reference); its
    continuous limit (a step at every pixel of the slice) is within the depth buffer's
    texel quantisation of it (measured +0.0033)."""
    from gl.techniques.gtao.twin import continuous_visibility

    radius = 0.5
    capture, d, floor = wall_capture_beside_floor()
    band = floor & (d > 0) & (d < radius)
    band[:80] = band[113:] = False  # the rows whose disk of radius R stays on screen
    expected = wall_closed_form(d / radius)
    ao = changed(GTAO, radius=radius)
    converged = converged_visibility(capture.position, capture.normal, capture.projection,
                                     ao, 16)
    bias = float(np.mean(converged[band] - expected[band]))
    assert abs(bias) < 0.005
    assert np.sqrt(np.mean((converged[band] - expected[band]) ** 2)) < 0.006
    np.testing.assert_array_equal(converged, continuous_visibility(
        capture.position, capture.normal, capture.projection, ao, 16))
    # the pass converges to it, and was biased well beyond it
    errors = []
    for slices, steps in ((2, 4), (4, 8), (8, 16)):
        v = gtao_visibility(capture.position, capture.normal, capture.projection, ao,
                            slices=slices, steps=steps)
        errors.append(float(np.sqrt(np.mean((v[band] - converged[band]) ** 2))))
        assert float(np.mean(v[band] - expected[band])) > bias + 0.02
    assert errors[0] > errors[1] > errors[2]


def test_azimuth_weights_are_the_azimuth_span_of_each_slice():
    """Off the optical axis, screen directions spread evenly are not spread evenly in
    azimuth about the view vector: the weight a slice gets, cos(beta) / (1 - (d . v)^2),
    is the span dpsi/dphi of its azimuth psi, here by numerical differentiation of the
    geometry, and the weights of S slices sum to S (they share out the half turn)."""
    for p in (np.array([1.1, 0.4, -2.0]), np.array([-0.3, 1.5, -1.0]), np.array([0, 0, -3.0])):
        v = -p / np.linalg.norm(p)
        e1 = np.cross(v, [0.0, 0.0, 1.0])
        e1 = e1 / np.linalg.norm(e1) if np.linalg.norm(e1) > 1e-9 else np.array([1.0, 0, 0])
        e2 = np.cross(v, e1)

        def psi(phi, v=v, e1=e1, e2=e2):
            o = np.array([np.cos(phi), np.sin(phi), 0.0])
            o = o - (o @ v) * v
            return np.arctan2(o @ e2, o @ e1)

        spans = []
        for phi in (np.arange(8) + 0.5) * np.pi / 8:
            d = np.array([np.cos(phi), np.sin(phi)])
            dv = d @ v[:2]
            weight = v[2] / (1.0 - dv * dv)
            a, b = np.unwrap([psi(phi - 1e-6), psi(phi + 1e-6)])
            numeric = (b - a) / 2e-6
            assert abs(numeric) == pytest.approx(weight, rel=1e-5)
            spans.append(weight)
        assert np.mean(spans) == pytest.approx(1.0, abs=0.02)  # the midpoint rule's


def test_azimuth_weights_bring_an_off_axis_wall_closer_to_the_closed_form():
    """A wall 25-31 degrees off the optical axis (fov 90): the continuous limit with
    azimuth weights is closer to the closed form (measured +0.017 against +0.028; what
    remains is the projected radius, which stops the steps short of the wall's points
    nearer the camera), and the weights change nothing on the axis."""
    radius = 0.5
    capture, d, floor = wall_capture_beside_floor(size=161, x_wall=1.2, fov=90.0)
    band = floor & (d > 0) & (d < radius)
    band[:72] = band[89:] = False
    expected = wall_closed_form(d / radius)
    plain = changed(GTAO, radius=radius)
    weighted = changed(plain, azimuth_weights=True)
    out = {}
    for name, ao in (("plain", plain), ("weighted", weighted)):
        v = converged_visibility(capture.position, capture.normal, capture.projection, ao, 16)
        out[name] = float(np.mean(v[band] - expected[band]))
    assert 0 < out["weighted"] < out["plain"] - 0.005
    centre = wall_capture(65, 65, bumps=False)  # a plane on the optical axis
    for ao in (plain, weighted):
        v = gtao_visibility(centre.position, centre.normal, centre.projection, ao)
        assert v[32, 32] == 1


@pytest.mark.gl
def test_render_writes_the_technique(tmp_path, capsys):
    assert main(["render", "--technique", "gtao", "--slices", "2", "--steps", "3",
                 "--size", "64x48", "--out", str(tmp_path), "--npz"]) == 0
    data = np.load(tmp_path / "buffers_radius0_1_gtao2x3.npz")
    assert str(data["technique"]) == "gtao" and int(data["slices"]) == 2 \
        and int(data["steps"]) == 3
    assert (tmp_path / "visibility_radius0_1_gtao2x3.png").is_file()
    assert "GTAO 2x3, radius 0.1" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["render", "--technique", "hbao"], "unknown AO technique 'hbao'"),
    (["render", "--technique", "gtao", "--slices", "17"],
     "--slices must be an integer from 1 to 16, got '17'"),
    (["bench", "--gtao-settings", "4by8"], "--gtao-settings items look like 1x2 (slices x "
                                           "steps), got '4by8'"),
    (["bench", "--gtao-settings", "4x33"], "steps must be an integer from 1 to 32, got '33'"),
    (["render", "--technique", "gtao", "--falloff", "2"],
     "--falloff must be a number from 0 to 1, got '2'"),
])
def test_bad_technique_arguments_are_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


@pytest.mark.gl
def test_bench_measures_both_techniques_on_one_plot(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "48x36", "--rays", "4,16", "--distributions", "fibonacci",
                 "--interleave", "off", "--techniques", "hemisphere,gtao", "--gtao-settings",
                 "1x2,2x4", "--repeat", "1", "--truth-rays", "32", "--converged-rays", "64",
                 "--json", str(out), "--plot", str(tmp_path / "b.png")]) == 0
    data = json.loads(out.read_text())
    records = data["records"]
    assert [(r["technique"], r["rays"], r["slices"], r["steps"]) for r in records] == [
        ("hemisphere", 4, None, None), ("hemisphere", 16, None, None),
        ("gtao", 4, 1, 2), ("gtao", 16, 2, 4)]
    assert set(data["references"]["converged_by_technique"]) == {"hemisphere", "gtao"}
    assert all(r["rmse_converged"] is not None and r["rmse_raytraced"] is not None
               for r in records)
    assert any(r["pareto_raytraced"] for r in records)
    table = capsys.readouterr().out
    assert "gtao" in table and "2x4" in table and "GTAO's limit, 64 slices" in table


def test_the_converged_front_is_each_techniques_own_and_the_truths_is_shared():
    from gl.references import ErrorStats
    from inspector.results.records import BenchRecord, mark_pareto

    def record(technique, ms, converged, raytraced):
        r = BenchRecord(rays=4, distribution="gtao" if technique == "gtao" else "fibonacci",
                        radius=0.1, technique=technique, ssao_ms=ms)
        r.errors = {"converged": ErrorStats(converged, 0, 0, 0, 1),
                    "raytraced": ErrorStats(raytraced, 0, 0, 0, 1)}
        return r

    hemi = [record("hemisphere", 5, 0.05, 0.12), record("hemisphere", 10, 0.02, 0.118)]
    gtao = [record("gtao", 8, 0.08, 0.09), record("gtao", 16, 0.045, 0.07)]
    mark_pareto(hemi + gtao)
    # against its own converged result every GTAO setting is on GTAO's front, although
    # the hemisphere's 10 ms beats both on that axis
    assert [r.pareto["converged"] for r in hemi + gtao] == [True, True, True, True]
    # against the shared truth the 10 ms hemisphere setting is beaten by GTAO at 8 ms
    assert [r.pareto["raytraced"] for r in hemi + gtao] == [True, False, True, True]


# --- what the views draw of a GTAO pixel ---------------------------------------------------

def test_the_views_of_a_pixel_show_its_slices_horizons_and_steps():
    """The pixel inspector's lines, the hemisphere dock's circles and the viewport's
    markers of one pixel of the crease (gl/techniques/gtao/technique.py), from its inspection."""
    from gl.techniques.gtao.technique import slice_lines, slice_planes

    spec = technique("gtao")
    capture = crease_capture(math.radians(60.0))
    ao = changed(GTAO, slices=3, steps=6, radius=0.6)
    i = spec.inspect(capture.position, capture.normal, capture.projection, ao, None, (32, 32))
    lines = slice_lines(i)
    assert len(lines) == 3
    for k, line in enumerate(lines):
        angle = np.degrees(np.arctan2(i.direction[k, 1], i.direction[k, 0]))
        assert line.startswith(f"slice {k}: direction {angle:.1f}°")
        assert f"{np.degrees(i.horizon[k, 0]):+.1f}°" in line
        assert f"{np.degrees(i.horizon[k, 1]):+.1f}°" in line
        assert f"visibility {i.slice_visibility[k]:.4f}" in line
    # one circle per slice, in the plane of v and d, its visible arc between the horizons,
    # the occluded parts of the normal's half-circle outside them
    v = i.view.astype(np.float64)
    planes = slice_planes(i)
    for k, plane in enumerate(planes):
        a0, h1, h2, b0 = plane["angles"]
        assert (h1, h2) == tuple(float(x) for x in i.horizon[k])
        assert (a0, b0) == tuple(float(x) for x in i.arc[k])
        o = plane["along"]
        assert abs(np.dot(o, v)) < 1e-9
        assert np.dot(o, np.array([*i.direction[k], 0.0])) > 0  # towards +d
        for arc in [plane["visible"], *plane["occluded"], *plane["behind"]]:
            if len(arc):
                np.testing.assert_allclose(np.linalg.norm(arc, axis=1), 1.0, atol=1e-9)
                np.testing.assert_allclose(arc @ np.cross(v, o), 0.0, atol=1e-9)
        if h2 > h1:
            np.testing.assert_allclose(plane["visible"][0], np.cos(h1) * v + np.sin(h1) * o,
                                       atol=1e-9)
            np.testing.assert_allclose(plane["visible"][-1], np.cos(h2) * v + np.sin(h2) * o,
                                       atol=1e-9)
        assert sum(len(a) > 0 for a in plane["occluded"]) == \
            (h1 > a0 + 1e-6) + (b0 > h2 + 1e-6)
        np.testing.assert_allclose(np.linalg.norm(plane["normal"]), i.normal_length[k],
                                   rtol=1e-5)
    # the wall occludes the +d side of the vertical slice: some arc is red
    assert any(len(a) for plane in planes for a in plane["occluded"])
    # markers: every on-screen step at its own position, a line per slice
    kinds = spec.sample_kinds(i)
    overlay = spec.overlay(i, kinds)
    assert len(overlay.markers) == int(np.count_nonzero(i.on_screen))
    assert len(overlay.lines) == 3
    assert np.count_nonzero(kinds == "horizon") == np.count_nonzero(i.sets_horizon) > 0
    # without a pixel: the slices across the hemisphere's base, the steps along them
    figure = spec.pattern_figure(ao, spec.pattern(ao))
    assert len(figure.points) == 2 * 3 * 6
    np.testing.assert_allclose(figure.rays.reshape(-1, 2, 3)[:, :, 2], 0.0)
    assert "GTAO 3 slices x 6 steps" in figure.caption
