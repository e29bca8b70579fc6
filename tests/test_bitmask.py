"""The visibility bitmask (shaders/bitmask/bitmask.glsl, gl/techniques/bitmask/twin.py): what
the contract tests (tests/test_technique_contract.py) do not cover: its sectors against the
geometry alone, its limit (an unbounded thickness is GTAO to a sector), light passing behind
thin things, the inspection's masks, and its command line."""

import itertools
import math

import numpy as np
import pytest

from gl.camera import perspective
from gl.capture import Capture
from gl.techniques import changed, make_settings, technique
from gl.techniques.bitmask.params import SECTOR_EPSILON, SECTORS
from gl.techniques.bitmask.twin import bitmask_visibility, inspect_pixel, mask_text, sector_range
from gl.techniques.gtao.twin import gtao_visibility
from inspector.main import main

from .test_gtao import crease_capture
from .test_hard_cases import wall_capture

BITMASK = make_settings("bitmask")
SPEC = technique("bitmask")


def sector_weights(gamma: float = 0.0) -> np.ndarray:
    """(SECTORS,) the cosine-weighted integrals of cos(t - gamma) |sin t| over each sector
    of the half circle around gamma (float64, by the antiderivative, no project code)."""
    def antiderivative(t):  # of cos(t - g) |sin t| from 0, signed as the integral runs
        g = gamma
        value = (math.cos(g) - math.cos(2 * t - g) + 2 * t * math.sin(g)) / 4
        return value if t >= 0 else -value

    edges = [gamma - math.pi / 2 + k * math.pi / SECTORS for k in range(SECTORS + 1)]
    return np.array([antiderivative(b) - antiderivative(a) for a, b in itertools.pairwise(edges)])


@pytest.mark.parametrize("alpha_deg", [30.0, 60.0, 80.0])
def test_an_unbounded_thickness_occludes_from_the_horizon_down(alpha_deg):
    """The crease's centre pixel (n = v, gamma = 0, one vertical slice): every wall step
    lies on the wall's line through p, at the angle h = alpha from v, and with an unbounded
    thickness its back point lies behind the hemisphere's end: it occludes the sectors from
    h's (rounded down: touching occludes) to the +d end. The floor's steps lie on the
    tangent: nothing. So the visibility is the integral up to that sector's lower edge."""
    alpha = math.radians(alpha_deg)
    capture = crease_capture(alpha)
    ao = changed(BITMASK, slices=1, steps=8, radius=0.6, thickness=1e4)
    vis = bitmask_visibility(capture.position, capture.normal, capture.projection, ao)
    u = (alpha + math.pi / 2) / math.pi
    first = math.floor(u * SECTORS + SECTOR_EPSILON)
    weights = sector_weights()
    expected = weights[:first].sum() / weights.sum()
    assert vis[32, 32] == pytest.approx(expected, abs=2e-5)
    i = inspect_pixel(capture.position, capture.normal, capture.projection, ao, (32, 32))
    assert int(i.mask[0]) == ((1 << SECTORS) - 1) & ~((1 << first) - 1)
    assert mask_text(int(i.mask[0])) == "·" * first + "█" * (SECTORS - first)
    # GTAO's horizon is h itself: the two differ by less than the one sector around it
    gtao = gtao_visibility(capture.position, capture.normal, capture.projection,
                           changed(make_settings("gtao"), slices=1, steps=8, radius=0.6))
    assert 0 <= gtao[32, 32] - vis[32, 32] <= weights[first] / weights.sum() + 1e-6


def plate_capture(size=97, depth=2.0, height=0.1, x_edge=0.0) -> Capture:
    """A floor facing the camera (eye z = -depth, normal +z) and, over its half x > x_edge,
    a thin plate parallel to it ``height`` nearer the camera: the floor beside the plate
    is lit from under it, which a horizon cannot know."""
    proj = perspective(40.0, 1.0, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(size), np.arange(size))
    ndc_x = (cols + 0.5) / size * 2 - 1
    ndc_y = (size - rows - 0.5) / size * 2 - 1
    ray = np.stack([ndc_x / proj[0, 0], ndc_y / proj[1, 1], -np.ones_like(ndc_x)], -1)
    plate = (depth - height) * ray
    on_plate = plate[..., 0] > x_edge
    position = np.where(on_plate[..., None], plate, depth * ray).astype(np.float32)
    normal = np.broadcast_to(np.array([0.0, 0.0, 1.0], np.float32), position.shape).copy()
    return Capture(position, normal, proj)


def test_its_sectors_are_the_geometrys():
    """The crease with a small thickness: each wall step occludes only the sectors between
    its point and the point the thickness behind it. Those sectors, from the geometry in
    float64 (the step's point read at its texel, as the pass reads it), equal the twin's,
    and the visibility follows from the mask by the closed-form sector integrals."""
    alpha = math.radians(60.0)
    capture = crease_capture(alpha)
    steps, radius, thickness = 8, 0.6, 0.03
    ao = changed(BITMASK, slices=1, steps=steps, radius=radius, thickness=thickness)
    i = inspect_pixel(capture.position, capture.normal, capture.projection, ao, (32, 32))
    p = capture.position[32, 32].astype(np.float64)
    v = -p / np.linalg.norm(p)
    mask = 0
    for k in np.nonzero(i.counts)[0]:
        c, r = i.texel[k]
        q = capture.position[r, c].astype(np.float64)
        side = i.sample_side[k]
        angles = []
        for point in (q, q - v * thickness):
            e = point - p
            angles.append(side * math.acos(float(np.clip(e @ v / np.linalg.norm(e), -1, 1))))
        us = [min(1.0, max(0.0, (a + math.pi / 2) / math.pi)) for a in angles]
        start, end = (int(x) for x in sector_range(np.float32(us[0]), np.float32(us[1])))
        assert (start, end) == (int(i.start[k]), int(i.end[k]))
        if end > start:
            mask |= ((1 << end) - 1) & ~((1 << start) - 1)
    assert int(i.mask[0]) == mask != 0
    weights = sector_weights()
    open_weight = sum(w for s, w in enumerate(weights) if not (mask >> s) & 1)
    assert i.visibility == pytest.approx(open_weight / weights.sum(), abs=2e-5)


def test_a_thin_plate_lets_light_pass_under_it():
    """The floor beside a thin plate: GTAO's horizon, the plate's edge, occludes every
    direction below it; the bitmask with a thin thickness leaves open the directions that
    pass under the plate, as the truth does, and with an unbounded one it is GTAO's to the
    sector rounding."""
    capture = plate_capture()
    radius = 0.3
    floor = capture.position[..., 2] < -1.95
    near = floor & (capture.position[..., 0] > -0.1)  # within reach of the plate
    thin = bitmask_visibility(capture.position, capture.normal, capture.projection,
                              changed(BITMASK, radius=radius, thickness=0.01))
    thick = bitmask_visibility(capture.position, capture.normal, capture.projection,
                               changed(BITMASK, radius=radius, thickness=1e4))
    gtao = gtao_visibility(capture.position, capture.normal, capture.projection,
                           changed(make_settings("gtao"), radius=radius))
    assert near.sum() > 100
    assert np.all(thin[near] >= thick[near] - 1e-6)
    assert thin[near].mean() > thick[near].mean() + 0.05
    # an unbounded thickness occludes from GTAO's horizon down, widened to whole sectors
    # (touching one occludes it): darker than GTAO by at most the widest sector, 0.049 of
    # a slice's half circle (cos(t) |sin t| over [pi/4 - pi/64, pi/4 + pi/64])
    difference = gtao[floor] - thick[floor]
    assert difference.min() >= -1e-6 and difference.max() <= 0.05


@pytest.mark.gl
def test_thinner_is_never_darker(default_scene, make_pipeline):
    """A step's interval grows with the thickness (its back point moves away), so the masks
    of thinner settings are subsets: per pixel, never darker."""
    pipeline = make_pipeline(default_scene, BITMASK, (120, 90))
    pipeline.render(("visibility",))
    p, n, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    previous = None
    for thickness in (0.005, 0.02, 0.05, 0.2, 1e4):
        v = SPEC.visibility(p, n, frame.projection, changed(BITMASK, thickness=thickness),
                            frame.pattern)
        if previous is not None:
            assert np.all(v <= previous + 1e-6)
        previous = v
    covered = p[..., 2] != 0
    thin = SPEC.visibility(p, n, frame.projection, changed(BITMASK, thickness=0.005),
                           frame.pattern)
    assert thin[covered].mean() > previous[covered].mean() + 0.01


@pytest.mark.parametrize("interpolate", [False, True])
def test_an_open_plane_and_a_face_seen_from_behind(interpolate):
    """An open plane facing the camera: no step touches a sector (within SECTOR_EPSILON),
    exactly 1 (nearest reads: on the optical axis, where every slice runs along the plane's
    tangent). A plane seen from behind has its hemisphere behind itself: with an unbounded
    thickness it is closed, 0, as GTAO's; with a finite one light passes behind the plane's
    thickness, and the visibility is in between."""
    plane = wall_capture(65, 65, bumps=False)
    ao = changed(BITMASK, radius=0.5, interpolate=interpolate)
    vis = bitmask_visibility(plane.position, plane.normal, plane.projection, ao)
    if interpolate:
        assert np.all(vis == 1)
    else:
        assert vis[32, 32] == 1
    behind = wall_capture(96, 64, normal=(0.0, 0.0, -1.0), bumps=False)
    closed = bitmask_visibility(behind.position, behind.normal, behind.projection,
                                changed(ao, interpolate=True, thickness=1e4))
    assert np.all(closed[4:-4, 4:-4] < 1e-6)
    thin = bitmask_visibility(behind.position, behind.normal, behind.projection,
                              changed(ao, interpolate=True))
    assert np.all((thin[4:-4, 4:-4] > 0.1) & (thin[4:-4, 4:-4] < 0.9))


def test_the_inspection_accounts_for_its_masks():
    capture = wall_capture(96, 64)
    ao = changed(BITMASK, slices=3, steps=6, radius=0.3, thickness=0.1)
    vis = bitmask_visibility(capture.position, capture.normal, capture.projection, ao)
    rows, cols = np.nonzero(vis < 0.95)
    assert len(rows) > 20
    for r, c in list(zip(rows, cols, strict=True))[:: len(rows) // 6]:
        i = inspect_pixel(capture.position, capture.normal, capture.projection, ao, (c, r))
        assert i.visibility == pytest.approx(float(vis[r, c]), abs=1e-6)
        assert i.visibility == pytest.approx(i.slice_visible.sum() / i.slice_total.sum(),
                                             abs=1e-6)
        for k in range(i.slices):
            rows_k = np.nonzero((i.sample_slice == k) & i.counts)[0]
            union = 0
            for j in rows_k:
                if i.end[j] > i.start[j]:
                    union |= ((1 << int(i.end[j])) - 1) & ~((1 << int(i.start[j])) - 1)
            assert union == int(i.mask[k])
        kinds = SPEC.sample_kinds(i)
        assert np.count_nonzero(kinds == "occludes") == np.count_nonzero(i.new_bits > 0)
        assert sum(int(x) for x in i.new_bits) == sum(bin(int(m)).count("1") for m in i.mask)
        assert len(SPEC.pixel_lines(i)) == 3 and all(mask_text(int(m)) in line for m, line
                                                     in zip(i.mask, SPEC.pixel_lines(i),
                                                            strict=True))


@pytest.mark.gl
def test_render_writes_its_files_and_refuses_a_thickness_of_zero(tmp_path, capsys):
    assert main(["render", "--technique", "bitmask", "--slices", "2", "--steps", "3",
                 "--thickness", "0.2", "--size", "64x48", "--out", str(tmp_path),
                 "--npz"]) == 0
    data = np.load(tmp_path / "buffers_radius0_1_bitmask2x3.npz")
    assert str(data["technique"]) == "bitmask" and float(data["thickness"]) == 0.2
    assert "bitmask 2x3, thickness 0.2" in capsys.readouterr().out
    assert main(["render", "--technique", "bitmask", "--thickness", "0"]) == 2
    assert capsys.readouterr().err.strip() == \
        "error: --thickness must be a number above 0 and at most 10000, got '0'"


@pytest.mark.gl
def test_on_thin_boards_it_is_closer_to_the_truth_than_gtao(make_pipeline):
    """scenes/thin.toml: boards 1.5 cm thick (a shelf over the floor, slats before a wall).
    Against the ray-traced truth the bitmask at the boards' thickness beats GTAO at the
    same slices and steps, and GTAO at four times the samples (measured at 320x240: 0.047
    against 0.068 and 0.061); set thicker than the radius it is GTAO again (0.073)."""
    from gl.references import raytraced_visibility
    from gl.scene.loading import load_scene

    from .conftest import ROOT

    scene = load_scene(ROOT / "scenes" / "thin.toml")
    pipeline = make_pipeline(scene, None, (320, 240))
    results = {}
    for key, settings in {"gtao 4x8": make_settings("gtao", enabled=True),
                          "gtao 8x16": make_settings("gtao", enabled=True, slices=8, steps=16),
                          "thin": changed(BITMASK, enabled=True, thickness=0.015),
                          "thick": changed(BITMASK, enabled=True, thickness=0.1)}.items():
        pipeline.settings = settings
        pipeline.render(("visibility",))
        results[key] = pipeline.read("visibility")
    p, n = pipeline.read("position"), pipeline.read("normal")
    truth = raytraced_visibility(scene, scene.camera, p, n, BITMASK.radius, 256)
    covered = p[..., 2] != 0
    rmse = {k: float(np.sqrt(np.mean((v - truth)[covered] ** 2))) for k, v in results.items()}
    assert rmse["thin"] < 0.8 * rmse["gtao 4x8"]
    assert rmse["thin"] < 0.85 * rmse["gtao 8x16"]
    assert rmse["thick"] > 0.95 * rmse["gtao 4x8"]


def test_a_sector_the_interval_touches_is_occluded_not_the_listings_rounding():
    """The authors' article: a sector the interval touches is occluded. Their listing's
    start = floor(32 min), count = ceil(32 (max - min)) leaves out the last one here; the
    twin (and so the shader, equal to it) marks both. An overlap under SECTOR_EPSILON
    (float32 rounding on the pixel's own plane) marks nothing."""
    lo, hi = np.float32(0.9 / 32), np.float32(1.2 / 32)
    start, end = (int(x) for x in sector_range(lo, hi))
    assert (start, end) == (0, 2)  # sectors 0 and 1
    listing_start = int(np.floor(lo * 32))
    listing_end = listing_start + int(np.ceil((hi - lo) * 32))
    assert (listing_start, listing_end) == (0, 1)  # the listing: sector 0 alone
    # a width over one sector that starts late: three touched, the listing's count two
    start, end = (int(x) for x in sector_range(np.float32(2.8 / 32), np.float32(4.1 / 32)))
    assert (start, end) == (2, 5)
    # touching a boundary by less than the margin marks no sector beyond it
    start, end = (int(x) for x in sector_range(np.float32(3.0 / 32), np.float32(4.01 / 32)))
    assert (start, end) == (3, 4)
