"""Probes of a user's SSAO shader: small g-buffers made in code, each with an answer known
in closed form, run through the shader (gl/user/shader.py) and judged PASS or FAIL.

A student's shader turns the rays into a frame about the normal of its own choosing, which
changes where each ray lands. So each probe's answer either holds for every turn of that
frame (rotationally symmetric occluders: a round pit with a rim, an open plane) or is
computed for every turn (and mirror), and the shader passes where it agrees with one.

The reference of a probe is the assignment's algorithm in numpy (gl/user/reference.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..camera import perspective
from ..capture import Capture
from .reference import TURNS, every_turn, frame_about, reference_samples, reference_value
from .shader import UserRun, UserShader, UserShaderError

SIZE = (160, 120)  # the probes' frames: small, so that every probe runs in milliseconds
FOV = 60.0
FLOOR_Z = -2.0  # the pit's floor, eye space
TOLERANCE = 0.03  # a probe's value may differ by this much from its answer

PROBE_IDS = ("compiles", "finite_output", "in_range", "background_pixel", "back_face",
             "background_sample", "depth_compare", "normal_frame", "cosine_weighting",
             "radius", "nearest_reads")

# What each probe builds and why (the documentation's table, and the JSON's "about")
ABOUT = {
    "compiles": "the file compiles and links with the project's vertex stage; errors are "
                "quoted with the file's name and line numbers",
    "finite_output": "a frame of a bumpy wall, tilted planes and background: no NaN or "
                     "infinite value anywhere",
    "in_range": "the same frame, and every other probe's frame: every value within [0, 1]",
    "background_pixel": "the same frame: a background pixel (position 0) is 1",
    "back_face": "a plane above the eye seen from below (its normal faces away from the "
                 "camera): every sample lies behind it, so the visibility is 0",
    "background_sample": "a pixel in a round pit whose rim is ringed by background: the "
                         "samples on the background count as open, those on the rim as "
                         "blocked",
    "depth_compare": "a pixel in a round pit: a sample below the rim's stored surface is "
                     "blocked, one above the pit's floor is not",
    "normal_frame": "open planes tilted 0 to 70 degrees (nothing above them: 1 for any "
                    "frame about the normal), and the pit seen squarely (the normal along "
                    "+z exactly, where a frame built with cross(n, z) collapses)",
    "cosine_weighting": "the pit, with open rays near the normal and blocked ones near the "
                        "horizon: the cosine-weighted value differs from the unweighted one",
    "radius": "the pit, rays 60 degrees from the normal: at a radius that stays inside the "
              "pit the pixel is open, at one that reaches the rim it is blocked",
    "nearest_reads": "a step in depth: samples that land a fraction of a texel either side "
                     "of the edge read the texel they land in (no filtering)",
}


@dataclass
class ProbeResult:
    id: str
    passed: bool
    message: str
    pixel: tuple[int, int] | None = None  # (column, row) from the top-left
    expected: float | None = None
    obtained: float | None = None
    extra: dict = field(default_factory=dict)

    def as_json(self) -> dict:
        out = {"id": self.id, "passed": bool(self.passed), "message": self.message,
               "about": ABOUT[self.id]}
        if self.pixel is not None:
            out["pixel"] = [int(v) for v in self.pixel]
        for key in ("expected", "obtained"):
            value = getattr(self, key)
            if value is not None:
                out[key] = None if not math.isfinite(value) else round(float(value), 6)
        out.update(self.extra)
        return out

    def line(self) -> str:
        return f"{'PASS' if self.passed else 'FAIL'} {self.id}: {self.message}"


# --- frames made in code -------------------------------------------------------------------
def _view_rays(size=SIZE, fov=FOV):
    """The projection and each pixel's view direction (z = -1), top row first."""
    w, h = size
    proj = perspective(fov, w / h, 0.1, 100.0)
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    ndc_x = (cols + 0.5) / w * 2 - 1
    ndc_y = (h - rows - 0.5) / h * 2 - 1
    rays = np.stack([ndc_x / proj[0, 0], ndc_y / proj[1, 1], -np.ones_like(ndc_x)], -1)
    return proj, rays


def centre_pixel(size=SIZE) -> tuple[int, int]:
    return size[0] // 2, size[1] // 2


def pit_frame(pit_radius: float, rim_height: float, rim_outer: float | None = None,
              normal=(0.0, 0.0, 1.0), size=SIZE) -> Capture:
    """A floor facing the camera at FLOOR_Z: within ``pit_radius`` of the centre pixel's
    floor point the floor, beyond it a rim ``rim_height`` nearer the camera, and beyond
    ``rim_outer`` (when given) the background. The stored normal is ``normal`` everywhere
    (the shader reads it, not the geometry)."""
    proj, rays = _view_rays(size)
    floor = rays * (FLOOR_Z / rays[..., 2:3])
    c, r = centre_pixel(size)
    distance = np.linalg.norm(floor[..., :2] - floor[r, c, :2], axis=-1)
    z = np.where(distance < pit_radius, FLOOR_Z, FLOOR_Z + rim_height)
    position = rays * (z[..., None] / rays[..., 2:3])
    if rim_outer is not None:
        position[distance >= rim_outer] = 0.0
    n = np.asarray(normal, dtype=np.float64)
    normals = np.broadcast_to(n / np.linalg.norm(n), position.shape).copy()
    normals[position[..., 2] == 0] = 0.0
    return Capture(position.astype(np.float32), normals.astype(np.float32), proj)


def plane_frame(normal, point=(0.0, 0.0, FLOOR_Z), size=SIZE) -> Capture:
    """The plane through ``point`` with ``normal``, where the view rays meet it in front
    of the eye (elsewhere the background)."""
    proj, rays = _view_rays(size)
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    denominator = rays @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (np.asarray(point) @ n) / denominator
    hit = np.isfinite(t) & (t > 0) & (t * -rays[..., 2] < 50.0)
    position = np.where(hit[..., None], rays * np.where(hit, t, 0.0)[..., None], 0.0)
    normals = np.where(hit[..., None], n, 0.0)
    return Capture(position.astype(np.float32), normals.astype(np.float32), proj)


def scene_frame(size=SIZE) -> Capture:
    """A bumpy wall facing the camera over the left two thirds, planes tilted up to 70
    degrees below it, background on the right: the frame the whole-image probes read."""
    proj, rays = _view_rays(size)
    w, h = size
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    z = np.full((h, w), FLOOR_Z)
    z[((rows // 12 + cols // 12) % 2 == 0)] += 0.2
    position = rays * (z[..., None] / rays[..., 2:3])
    normal = np.zeros_like(position)
    normal[..., 2] = 1.0
    for i, tilt in enumerate((20.0, 45.0, 70.0)):  # bands of tilted normals
        band = (rows >= h * (0.55 + 0.15 * i)) & (rows < h * (0.7 + 0.15 * i))
        t = math.radians(tilt)
        normal[band] = (0.0, math.sin(t), math.cos(t))
    position[:, int(w * 2 / 3):] = 0.0
    normal[position[..., 2] == 0] = 0.0
    return Capture(position.astype(np.float32), normal.astype(np.float32), proj)


def back_face_frame(size=SIZE) -> Capture:
    """A horizontal plane above the eye (y = 0.4), seen from below, its normal +y: away
    from the camera. The lower half of the picture is background."""
    return plane_frame((0.0, 1.0, 0.0), point=(0.0, 0.4, 0.0), size=size)


def rays_at(polar_degrees, azimuths=8) -> np.ndarray:
    """Unit rays at the given angles from the normal, each at ``azimuths`` turns."""
    out = []
    for k, polar in enumerate(polar_degrees):
        a = math.radians(polar)
        for j in range(azimuths):
            phi = 2 * math.pi * (j + 0.37 * k) / azimuths
            out.append((math.sin(a) * math.cos(phi), math.sin(a) * math.sin(phi), math.cos(a)))
    return np.array(out, dtype=np.float64)


# --- the probes ------------------------------------------------------------------------------
Runner = Callable[[Capture, np.ndarray, float], np.ndarray]


def _value_probe(pid, run: Runner, capture, pixel, rays, radius, what: str,
                 expected_values: np.ndarray | None = None,
                 either_weighting: bool = False) -> ProbeResult:
    """Pass where the shader's value at ``pixel`` is within TOLERANCE of the reference for
    some turn of the frame (``either_weighting``: weighted by dot(d, n) or not, where the
    weighting is another probe's business)."""
    if expected_values is None:
        expected_values = every_turn(capture, pixel, rays, radius)
        if either_weighting:
            expected_values = np.concatenate(
                [expected_values, every_turn(capture, pixel, rays, radius, cosine=False)])
    got = float(run(capture, rays, radius)[pixel[1], pixel[0]])
    nearest = float(expected_values[np.argmin(np.abs(expected_values - got))]) \
        if math.isfinite(got) else float(expected_values[0])
    passed = math.isfinite(got) and abs(got - nearest) <= TOLERANCE
    spread = (float(expected_values.min()), float(expected_values.max()))
    answer = f"{nearest:.3f}" if spread[1] - spread[0] < 1e-6 else \
        f"{spread[0]:.3f} to {spread[1]:.3f} by the frame's turn" + \
        (" and the weighting" if either_weighting else "")
    message = f"{what}: pixel {pixel}, expected {answer}, obtained {got:.4f}"
    return ProbeResult(pid, passed, message, pixel, nearest, got)


def probe_whole_frame(run: Runner, rays, radius) -> list[ProbeResult]:
    """finite_output, in_range and background_pixel on the scene frame."""
    capture = scene_frame()
    out = run(capture, rays, radius)
    covered = capture.position[..., 2] != 0
    results = []
    bad = ~np.isfinite(out)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        results.append(ProbeResult("finite_output", False,
                                   f"{int(bad.sum())} pixels are NaN or infinite, the first "
                                   f"at pixel ({c}, {r})", (int(c), int(r)), None,
                                   float(out[r, c])))
    else:
        results.append(ProbeResult("finite_output", True, "every pixel is finite"))
    outside = np.isfinite(out) & ((out < -1e-6) | (out > 1 + 1e-6))
    if outside.any():
        r, c = np.argwhere(outside)[np.argmax(np.abs(out[outside] - 0.5))]
        results.append(ProbeResult("in_range", False,
                                   f"{int(outside.sum())} pixels outside [0, 1], the "
                                   f"farthest {out[r, c]:.4g} at pixel ({c}, {r})",
                                   (int(c), int(r)), None, float(out[r, c])))
    else:
        results.append(ProbeResult("in_range", True, "every finite pixel within [0, 1]"))
    background = ~covered
    wrong = background & ~(np.abs(out - 1.0) <= 1e-3)
    if wrong.any():
        r, c = np.argwhere(wrong)[0]
        results.append(ProbeResult("background_pixel", False,
                                   f"{int(wrong.sum())} of {int(background.sum())} "
                                   f"background pixels are not 1, e.g. pixel ({c}, {r}) = "
                                   f"{out[r, c]:.4f}", (int(c), int(r)), 1.0,
                                   float(out[r, c])))
    else:
        results.append(ProbeResult("background_pixel", True,
                                   f"all {int(background.sum())} background pixels are 1"))
    return results


def probe_back_face(run: Runner, rays, radius) -> ProbeResult:
    capture = back_face_frame()
    w, h = capture.size
    # the pixels where the reference is 0 whatever the frame's turn (weighted; unweighted,
    # a grazing ray that lands in its own surface's texel may count a little): every
    # sample lands on the plane, in front of it, not off the picture's edge
    candidates = [(c, r) for r in range(4, h // 2 - 4, 5) for c in range(6, w - 6, 12)]
    weighted = {px: every_turn(capture, px, rays, radius).max() for px in candidates}
    highest = {px: max(weighted[px], every_turn(capture, px, rays, radius, False).max())
               for px in candidates}
    pixels = [px for px in candidates if weighted[px] <= 0.01 and highest[px] <= 0.1]
    if not pixels:
        return ProbeResult("back_face", False, "no pixel of the probe's frame has every "
                           "sample on the plane at this radius: give a smaller --radius")
    out = run(capture, rays, radius)
    worst = max(pixels, key=lambda px: out[px[1], px[0]] - highest[px] if math.isfinite(
        out[px[1], px[0]]) else math.inf)
    got = float(out[worst[1], worst[0]])
    passed = math.isfinite(got) and got - highest[worst] <= TOLERANCE
    return ProbeResult("back_face", passed,
                       f"a surface seen from behind: expected 0 at {len(pixels)} pixels, "
                       f"the worst pixel {worst} = {got:.4f}", worst, 0.0, got)


PIT_RADIUS = 0.3
PROBE_RADIUS = 0.6
INSIDE = (5.0, 10.0, 15.0)  # polar angles whose samples land on the pit's floor (r = 0.6)
ON_RIM = (40.0,)  # on the rim
BEYOND = (62.0, 80.0)  # beyond the rim's outer edge (background_sample) or on a wide rim
SLIGHT_TILT = (0.0, math.sin(math.radians(3.0)), math.cos(math.radians(3.0)))


def probe_background_sample(run: Runner) -> ProbeResult:
    capture = pit_frame(PIT_RADIUS, 1.0, rim_outer=0.56, normal=SLIGHT_TILT)
    rays = rays_at(INSIDE + ON_RIM + BEYOND)
    result = _value_probe("background_sample", run, capture, centre_pixel(), rays,
                          PROBE_RADIUS, "samples on the background open, on the rim blocked",
                          either_weighting=True)
    if not result.passed and result.obtained is not None:
        counted = reference_alternative(capture, rays, background_open=False)
        if abs(result.obtained - counted) <= TOLERANCE:
            result.message += f" (= {counted:.3f}, the value with background samples blocked)"
    return result


def reference_alternative(capture, rays, background_open=True) -> float:
    """The pit's centre pixel with background samples counted as blocked."""
    open_, weight, texel = reference_samples(capture, centre_pixel(), rays, PROBE_RADIUS)
    if not background_open:
        on_background = capture.position[texel[:, 1], texel[:, 0], 2] == 0
        open_ = open_ & ~on_background
    return float((weight * open_).sum() / weight.sum())


def probe_depth_compare(run: Runner) -> ProbeResult:
    capture = pit_frame(PIT_RADIUS, 1.0, normal=SLIGHT_TILT)
    rays = rays_at(INSIDE + ON_RIM + BEYOND)
    return _value_probe("depth_compare", run, capture, centre_pixel(), rays, PROBE_RADIUS,
                        "samples below the rim blocked, above the floor open",
                        either_weighting=True)


STORED_TILTS = (0.0, 3.0, 10.0, 25.0)  # the pit's stored normal, degrees from +z


def probe_normal_frame(run: Runner, rays) -> ProbeResult:
    """Open planes at several tilts (1 whatever the frame), and the pit with its stored
    normal at several tilts (the answer for every turn of the frame)."""
    failures, checked = [], []
    for axis in ("x", "y"):
        for tilt in (0.0, 20.0, 45.0, 70.0):
            t = math.radians(tilt)
            n = (0.0, math.sin(t), math.cos(t)) if axis == "x" else \
                (math.sin(t), 0.0, math.cos(t))
            checked.append(_value_probe("normal_frame", run, plane_frame(n), centre_pixel(),
                                        rays, 0.3,
                                        f"an open plane tilted {tilt:g} degrees about {axis}"))
    pit_rays = rays_at(INSIDE + ON_RIM + BEYOND)
    for tilt in STORED_TILTS:
        t = math.radians(tilt)
        capture = pit_frame(PIT_RADIUS, 1.0, normal=(math.sin(t), 0.0, math.cos(t)))
        what = "the pit, its normal along +z exactly" if tilt == 0 else \
            f"the pit, its normal {tilt:g} degrees from +z"
        checked.append(_value_probe("normal_frame", run, capture, centre_pixel(), pit_rays,
                                    PROBE_RADIUS, what, either_weighting=True))
    failures = [r for r in checked if not r.passed]
    if failures:
        first = failures[0]
        first.message = (f"{len(failures)} of {len(checked)} frames wrong; {first.message}"
                         " (are the rays turned into an orthonormal frame about the normal?)")
        return first
    return ProbeResult("normal_frame", True,
                       f"{len(checked)} frames: open planes tilted 0 to 70 degrees, the pit "
                       f"with its normal {', '.join(f'{t:g}' for t in STORED_TILTS)} degrees "
                       "from +z")


def probe_cosine_weighting(run: Runner) -> ProbeResult:
    capture = pit_frame(PIT_RADIUS, 1.0, normal=SLIGHT_TILT)
    rays = rays_at(INSIDE + (62.0, 70.0, 80.0))
    weighted = every_turn(capture, centre_pixel(), rays, PROBE_RADIUS)
    plain = every_turn(capture, centre_pixel(), rays, PROBE_RADIUS, cosine=False)
    result = _value_probe("cosine_weighting", run, capture, centre_pixel(), rays,
                          PROBE_RADIUS, "weighted by dot(d, n)", weighted)
    if not result.passed and result.obtained is not None and \
            np.min(np.abs(plain - result.obtained)) <= TOLERANCE:
        result.message += f" (= {plain[0]:.3f}, the unweighted value: no cosine weighting)"
    return result


def probe_radius(run: Runner) -> ProbeResult:
    capture = pit_frame(PIT_RADIUS, 1.0, normal=SLIGHT_TILT)
    rays = rays_at((60.0,))
    inside = _value_probe("radius", run, capture, centre_pixel(), rays, 0.2,
                          "radius 0.2, inside the pit")
    reaching = _value_probe("radius", run, capture, centre_pixel(), rays, 0.5,
                            "radius 0.5, reaching the rim")
    if inside.passed and reaching.passed:
        return ProbeResult("radius", True, f"{inside.message}; {reaching.message}",
                           inside.pixel)
    bad = inside if not inside.passed else reaching
    bad.message += " (is SampleRadius in eye-space units?)"
    return bad


def probe_nearest_reads(run: Runner) -> ProbeResult:
    """A depth step between two columns (the floor, then a side 0.5 nearer); the pixel's
    one ray along its normal (the same for any frame about it), the normal chosen so that
    the sample lands a quarter texel before or after the edge, at a depth between what the
    nearest texel holds and what a bilinear read there would: only a read of the texel it
    lands in gives the answer."""
    w, h = SIZE
    proj, view = _view_rays()
    edge = w // 2 + 8  # the first column of the nearer side
    raised = FLOOR_Z + 0.5
    z = np.broadcast_to(np.where(np.arange(w)[None, :] >= edge, raised, FLOOR_Z), (h, w))
    position = (view * (z[..., None] / view[..., 2:3])).astype(np.float64)
    pixel = (edge - 6, h // 2)
    p = position[pixel[1], pixel[0]]
    results = []
    # (side, texels from the edge, the sample's z, the nearest read's verdict)
    for side, offset, sample_z, expected in (("before", -0.25, FLOOR_Z + 0.1, 1.0),
                                             ("after", 0.25, raised - 0.1, 0.0)):
        ndc_x = (edge + offset) / w * 2 - 1
        s = np.array([ndc_x / proj[0, 0] * -sample_z, p[1] * sample_z / p[2], sample_z])
        d = s - p
        reach = float(np.linalg.norm(d))
        normal = np.zeros_like(position)
        normal[..., 2] = 1.0
        normal[pixel[1], pixel[0]] = d / reach
        capture = Capture(position.astype(np.float32), normal.astype(np.float32), proj)
        results.append(_value_probe(
            "nearest_reads", run, capture, pixel, np.array([[0.0, 0.0, 1.0]]), reach,
            f"a sample {abs(offset)} texel {side} a depth edge",
            expected_values=np.array([expected])))
    bad = [r for r in results if not r.passed]
    if bad:
        bad[0].message += " (is the texel read at the sample's own window coordinate?)"
        return bad[0]
    return ProbeResult("nearest_reads", True, "; ".join(r.message for r in results), pixel)


# the probes whose rays are turned into the frame about a tilted normal
FRAME_DEPENDENT = ("background_sample", "depth_compare", "cosine_weighting", "radius",
                   "nearest_reads")


class _RangeWatch:
    """``run`` that also keeps the value farthest outside [0, 1] of every frame it drew
    (a value above 1 on a tilted plane is out of range as much as on the scene frame)."""

    def __init__(self, run: Runner):
        self.inner = run
        self.worst: tuple[float, float, tuple[int, int], tuple[int, int]] | None = None

    def __call__(self, capture, rays, radius):
        out = self.inner(capture, rays, radius)
        finite = np.isfinite(out)
        excess = np.where(finite, np.maximum(out - 1.0, -out), -np.inf)
        r, c = np.unravel_index(int(np.argmax(excess)), excess.shape)
        if excess[r, c] > 1e-6 and (self.worst is None or excess[r, c] > self.worst[0]):
            self.worst = (float(excess[r, c]), float(out[r, c]), (int(c), int(r)),
                          capture.size)
        return out


def run_probes(run: Runner, rays: np.ndarray, radius: float) -> list[ProbeResult]:
    """Every probe after ``compiles``, on ``run`` (the user's shader on a capture)."""
    run = _RangeWatch(run)
    results = probe_whole_frame(run, rays, radius)
    results.append(probe_back_face(run, rays, min(radius, 0.1)))
    results.append(probe_background_sample(run))
    results.append(probe_depth_compare(run))
    results.append(probe_normal_frame(run, rays))
    results.append(probe_cosine_weighting(run))
    results.append(probe_radius(run))
    results.append(probe_nearest_reads(run))
    in_range = next(r for r in results if r.id == "in_range")
    if in_range.passed and run.worst is not None:  # out of range on another probe's frame
        _, value, pixel, _ = run.worst
        in_range.passed = False
        in_range.pixel, in_range.obtained = pixel, value
        in_range.message = (f"a value of {value:.4g} outside [0, 1] at pixel {pixel} of "
                            "another probe's frame (the scene frame's pixels are all within)")
    frame = next(r for r in results if r.id == "normal_frame")
    if not frame.passed:  # the pit's probes turn the rays too: say what may be the cause
        for r in results:
            if not r.passed and r.id in FRAME_DEPENDENT:
                r.message += " (normal_frame fails too: the frame may be the cause)"
    order = {pid: i for i, pid in enumerate(PROBE_IDS)}
    return sorted(results, key=lambda r: order[r.id])


def check_shader(ctx, shader: UserShader, rays: np.ndarray, radius: float
                 ) -> list[ProbeResult]:
    """Every probe of ``shader`` in ``ctx``: ``compiles`` first; where it does not, the
    others are failed as not run."""
    try:
        runner = UserRun(ctx, shader)
    except UserShaderError as exc:
        lines = str(exc).splitlines()
        first = [ProbeResult("compiles", False, "; ".join(lines[:3]) +
                             (f" (and {len(lines) - 3} more)" if len(lines) > 3 else ""),
                             extra={"errors": lines})]
        return first + [ProbeResult(pid, False, "not run: the shader does not compile")
                        for pid in PROBE_IDS[1:]]
    try:
        results = [ProbeResult("compiles", True, "compiles and links")]
        results += run_probes(runner.run, rays, radius)
        return results
    finally:
        runner.release()


__all__ = ["ABOUT", "PROBE_IDS", "TURNS", "ProbeResult", "check_shader", "every_turn",
           "frame_about", "reference_samples", "reference_value", "run_probes"]
