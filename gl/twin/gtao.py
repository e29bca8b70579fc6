"""The GTAO pass's CPU twin: shaders/gtao.glsl in numpy, with its conventions.

Inputs are the g-buffers as ``Pipeline.read`` gives them (position, normal: (H, W, 3)
float32, eye space, top row first) and the projection (clip = P @ (x, y, z, 1)); window
coordinates are OpenGL's (origin bottom-left), as in gl/twin/hemisphere.py. Every
expression is the shader's, in float32 and in the same order; acos is one polynomial
written out in both (gl/slices.py) and no other function is transcendental, so the two
agree to float32 rounding (where the GPU fuses a multiply and an add).

The technique (Jimenez et al. 2016, "Practical Real-Time Strategies for Accurate Indirect
Occlusion"; Intel's XeGTAO for the choices the paper leaves open, gl/slices.py):

- Per pixel, ``slices`` screen directions d. A slice is the plane through the eye that holds
  the view vector v = -p/|p| and d; in it an angle theta is measured from v, positive
  towards +d.
- Per side (+d, -d), ``steps`` depth samples out to the projected radius. A sample is the
  eye-space point its texel's stored z gives (reconstructed at the texel centre with nearest
  filtering, at the exact sample position with linear filtering); it counts when its
  distance from p is at most ``radius`` (the hard cutoff; with a falloff its horizon is
  blended towards the side's lowest horizon over the last ``falloff`` of the radius),
  and when the texel holds a surface and the step is on screen (its exact position within
  the outermost texel centres): background and off-screen samples occlude nothing. Steps
  are at least 1.3 pixels out, so none reads the pixel's own texel. Each side keeps the
  largest cosine of a sample's angle to v: the horizon.
- The normal n, projected into the slice plane, has length L and angle gamma to v. Of the
  slice's directions, those in n's hemisphere form the arc [gamma - pi/2, gamma + pi/2]
  (clipped to [-pi, pi]); the visible ones are those between the two horizons.
- Cosine-weighted, the slice's visible integral is L * int cos(theta - gamma) |sin theta|
  over the visible arc, in closed form (the paper's eq. 10, written for an arc on either
  side of v); unweighted, int |sin theta| over it. The visibility is the sum over slices of
  the visible integrals divided by the sum of the integrals over the whole arcs.

Where this departs from XeGTAO, and why:
- XeGTAO averages the slices' integrals (1/S each), which is 1 for an open plane only on
  average over random slice directions; dividing by the open slices' own sum makes an open
  plane exactly 1 for every slice count, as the hemisphere pass's sum of weights does.
- XeGTAO clamps the normal's angle to [-pi/2, pi/2]; here it is not clamped, so a surface
  that faces away from the camera has its hemisphere behind itself and comes out occluded
  (0 on a plane), as in the hemisphere pass.
- No thickness heuristic, no final power, no minimum visibility: the estimate is of the
  same quantity as the ray-traced truth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ..estimate import check_radius, checked_pixel, covered_pixels, valid_normal
from ..params.gtao import PARAMETERS
from ..progress import Cancel, Progress, check_cancel
from ..settings import SSAOSettings
from ..slices import (
    HORIZON_EPSILON,
    MIN_STEP_PIXELS,
    falloff_terms,
    pixel_radius_scale,
    polynomial_acos,
    slice_directions,
    slice_rotations,
    step_fractions,
    unproject_terms,
)
from .depth import pad_edges, stored_z_linear, window_z
from .hemisphere import SampleField  # a column of the pixel inspector's table

_F = np.float32
_PI = _F(np.pi)
_HALF_PI = _F(np.pi / 2)
_CHUNK_SAMPLES = 1 << 18
# The converged reference: GTAO's continuous limit (``continuous_visibility``), a step at
# every pixel of length along each of this many slices out to the projected radius: the
# horizons the steps converge to, the azimuth integral by the midpoint rule (default scene,
# 640x480: 32 slices are 0.0029 RMSE from 64, 16 slices 0.0054; 64 take 14 s).
CONVERGED_SLICES = 64


@dataclass(frozen=True)
class GtaoParameters:
    """What the march reads besides the buffers, from the settings and the frame."""

    directions: np.ndarray  # (S, 2) float32
    # (K,) float32: step j at fractions[j] of the projected radius (plus MIN_STEP_PIXELS);
    # or, with ``spacing``, at MIN_STEP_PIXELS + j spacing pixels, those within the
    # projected radius (``continuous_visibility``: K per chunk of pixels)
    fractions: np.ndarray
    unproject: np.ndarray  # (4,) float32: gl/slices.py
    radius_scale: float  # float32 value: radius in pixels is this over -z
    radius: float
    falloff: float
    cosine: bool
    interpolate: bool
    interleave: bool
    spacing: float | None = None
    azimuth: bool = False  # weight each slice by its azimuth span (gl/params/gtao.py)

    @classmethod
    def of(cls, settings: SSAOSettings, projection: np.ndarray, size: tuple[int, int],
           slices: int | None = None, steps: int | None = None) -> GtaoParameters:
        s, v = settings, settings.of(PARAMETERS)
        radius = check_radius(s.radius)
        return cls(slice_directions(slices or v.slices), step_fractions(steps or v.steps),
                   unproject_terms(projection, size), pixel_radius_scale(projection, size,
                                                                         radius),
                   radius, float(v.falloff), s.cosine, s.interpolate, s.interleave,
                   azimuth=v.azimuth_weights)


def _arc_integral(theta, c, sn, cos_g, sin_g, cosine):
    """sign(theta) times the integral of the slice's weight from 0 to theta, for an angle
    given with its cosine ``c`` and sine ``sn``: cosine-weighted (cos g - cos(2 theta - g)
    + 2 theta sin g) / 4 (times L by the caller), cos(2 theta - g) written out as
    (2 c^2 - 1) cos g + 2 c sn sin g; unweighted 1 - c."""
    sign = np.where(theta >= 0, _F(1), _F(-1))
    if cosine:
        g = (cos_g - ((_F(2) * c * c - _F(1)) * cos_g + _F(2) * c * sn * sin_g)
             + _F(2) * theta * sin_g) * _F(0.25)
    else:
        g = _F(1) - c
    return sign * g


def _reach_limit(dx, dy, hi, lo):
    """How far a step along (dx, dy) stays on screen (shaders/gtao.glsl: reach_limit)."""
    big = _F(1e30)
    tx = np.where(dx > 0, hi[0] / dx, np.where(dx < 0, lo[0] / dx, big))
    ty = np.where(dy > 0, hi[1] / dy, np.where(dy < 0, lo[1] / dy, big))
    return np.minimum(tx, ty)


def _march(*args, **kwargs):
    # background steps, a zero projected normal and a pixel whose z is 0 (inspected on
    # request) make NaNs that the masks below then drop
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return _march_masked(*args, **kwargs)


def _march_masked(z, n, own, params: GtaoParameters, z_window, z_padded, details=False):
    """GTAO of M pixels. z: (M,) eye z; n: (M, 3); own: (M, 2) int window texels (x, y).
    Returns (visible, total) sums (M,), and with ``details`` the per-slice and per-step
    arrays the pixel inspector shows."""
    h, w = z_window.shape
    m = len(z)
    kx, cx, ky, cy = (_F(v) for v in params.unproject)
    centre_x = own[:, 0].astype(_F) + _F(0.5)
    centre_y = own[:, 1].astype(_F) + _F(0.5)
    px = -z * (centre_x * kx + cx)
    py = -z * (centre_y * ky + cy)
    pz = z
    inv_len = _F(1) / np.sqrt((px * px + py * py) + pz * pz)
    vx, vy, vz = -px * inv_len, -py * inv_len, -pz * inv_len
    # (a background pixel, inspected on request, has no radius: its steps stay at home)
    pixel_radius = _F(params.radius_scale) / np.where(z < 0, -z, _F(np.inf))
    edge_hi = (_F(w) - _F(0.5) - centre_x, _F(h) - _F(0.5) - centre_y)  # outermost centres
    edge_lo = (_F(0.5) - centre_x, _F(0.5) - centre_y)
    radius2 = _F(params.radius) * _F(params.radius)
    falloff = params.falloff > 0
    fall_mul, fall_add = falloff_terms(params.radius, params.falloff)
    fractions = params.fractions[None, :]
    directions = params.directions
    if params.interleave:
        rot = slice_rotations(len(directions))[(own[:, 1] & 3) * 4 + (own[:, 0] & 3)]
        rc, rs = rot[:, 0], rot[:, 1]
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    visible = np.zeros(m, dtype=_F)
    total = np.zeros(m, dtype=_F)
    info = {"slices": []} if details else None
    for k in range(len(directions)):
        dx0, dy0 = _F(directions[k, 0]), _F(directions[k, 1])
        if params.interleave:
            dx, dy = rc * dx0 - rs * dy0, rs * dx0 + rc * dy0
        else:
            dx, dy = np.full(m, dx0), np.full(m, dy0)
        # the slice plane: v and the part of (d, 0) orthogonal to v
        dv = dx * vx + dy * vy
        ox, oy, oz = dx - dv * vx, dy - dv * vy, -dv * vz
        inv_o = _F(1) / np.sqrt((ox * ox + oy * oy) + oz * oz)
        ox, oy, oz = ox * inv_o, oy * inv_o, oz * inv_o
        n_v = (nx * vx + ny * vy) + nz * vz
        n_o = (nx * ox + ny * oy) + nz * oz
        length = np.sqrt(n_v * n_v + n_o * n_o)
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_g = n_v / length
            sin_g = n_o / length
        gamma = np.where(n_o >= 0, _F(1), _F(-1)) * polynomial_acos(np.clip(cos_g, -1, 1))
        clip1, clip2 = (n_v < 0) & (n_o < 0), (n_v < 0) & (n_o > 0)  # seen from behind
        low = (np.where(clip1, _F(-1), sin_g),  # side -d
               np.where(clip2, _F(-1), -sin_g))  # side +d
        side_info = []
        horizon = []
        for side, sign in ((0, _F(-1)), (1, _F(1))):
            if params.spacing is None:
                reach = fractions * pixel_radius[:, None] + _F(MIN_STEP_PIXELS)  # (M, K)
            else:  # every pixel of length: those within the projected radius count
                reach = np.broadcast_to(fractions, (m, fractions.shape[1]))
            limit = _reach_limit(sign * dx, sign * dy, edge_hi, edge_lo)
            off_x = reach * (sign * dx)[:, None]
            off_y = reach * (sign * dy)[:, None]
            if not params.interpolate:
                off_x, off_y = np.floor(off_x + _F(0.5)), np.floor(off_y + _F(0.5))
            sx = centre_x[:, None] + off_x
            sy = centre_y[:, None] + off_y
            # on screen: the step's exact position within the outermost texel centres
            on_screen = reach <= limit[:, None]
            safe_x = np.where(on_screen, sx, _F(0.5))
            safe_y = np.where(on_screen, sy, _F(0.5))
            if params.interpolate:
                zs = stored_z_linear(z_padded, safe_x, safe_y)
            else:
                zs = z_window.ravel()[np.floor(safe_y).astype(np.int32) * w
                                      + np.floor(safe_x).astype(np.int32)]
            qx = -zs * (safe_x * kx + cx)
            qy = -zs * (safe_y * ky + cy)
            ex, ey, ez = qx - px[:, None], qy - py[:, None], zs - pz[:, None]
            dist2 = (ex * ex + ey * ey) + ez * ez
            with np.errstate(divide="ignore", invalid="ignore"):
                cos_h = ((ex * vx[:, None] + ey * vy[:, None]) + ez * vz[:, None]) \
                    / np.sqrt(dist2)
            lo = low[side][:, None]
            if falloff:
                weight = np.clip(np.sqrt(dist2) * fall_mul + fall_add, _F(0), _F(1))
                cos_h = lo + (cos_h - lo) * weight
                counts = on_screen & (zs < 0) & (dist2 > 0)
            else:
                counts = on_screen & (zs < 0) & (dist2 > 0) & (dist2 <= radius2)
            if params.spacing is not None:
                counts = counts & (reach <= pixel_radius[:, None] + _F(MIN_STEP_PIXELS))
            horizon.append(np.max(np.where(counts, cos_h, lo), axis=1))
            if details:
                side_info.append({
                    "window": np.stack([sx, sy], -1), "on_screen": on_screen,
                    "stored_z": np.where(on_screen, zs, np.nan),
                    "point": np.stack([qx, qy, zs], -1), "distance": np.sqrt(dist2),
                    "horizon_cos": np.where(on_screen & (zs < 0), cos_h, np.nan), "counts": counts})
        c1, c2 = horizon
        # the ends of n's hemisphere, [a0, b0], with their sines (their cosines are the
        # sides' lowest horizons): gamma -+ pi/2, or -+pi where it passes that side's end
        a0 = np.where(clip1, -_PI, gamma - _HALF_PI)
        a0_sin = np.where(clip1, _F(0), -cos_g)
        b0 = np.where(clip2, _PI, gamma + _HALF_PI)
        b0_sin = np.where(clip2, _F(0), cos_g)
        raised1 = (c1 > low[0] + _F(HORIZON_EPSILON)) & ~clip2
        raised2 = (c2 > low[1] + _F(HORIZON_EPSILON)) & ~clip1
        hc1 = np.where(raised1, np.clip(c1, -1, 1), low[0])
        hc2 = np.where(raised2, np.clip(c2, -1, 1), low[1])
        h1 = np.where(raised1, -polynomial_acos(hc1), a0)
        h2 = np.where(raised2, polynomial_acos(hc2), b0)
        hs1 = np.where(raised1, -np.sqrt(_F(1) - hc1 * hc1), a0_sin)
        hs2 = np.where(raised2, np.sqrt(_F(1) - hc2 * hc2), b0_sin)
        arc = (cos_g, sin_g, params.cosine)
        part = np.where(h2 > h1, _arc_integral(h2, hc2, hs2, *arc)
                        - _arc_integral(h1, hc1, hs1, *arc), _F(0))
        whole = _arc_integral(b0, low[1], b0_sin, *arc) - _arc_integral(a0, low[0], a0_sin, *arc)
        if params.cosine:
            part, whole = length * part, length * whole
        if params.azimuth:  # the azimuth span this slice stands for: cos(beta) / |o|^2
            span = vz * (inv_o * inv_o)
            part, whole = part * span, whole * span
        usable = length > 0
        visible += np.where(usable, part, _F(0))
        total += np.where(usable, whole, _F(0))
        if details:
            info["slices"].append({
                "direction": np.stack([dx, dy], -1), "gamma": gamma, "length": length,
                "low": np.stack(low, -1), "horizon_cos": np.stack([c1, c2], -1),
                "horizon": np.stack([h1, h2], -1), "arc": np.stack([a0, b0], -1),
                "visible": np.where(usable, part, _F(0)), "total": np.where(usable, whole, _F(0)),
                "sides": side_info})
    if details:
        info.update(point=np.stack([px, py, pz], -1), view=np.stack([vx, vy, vz], -1),
                    pixel_radius=pixel_radius)
    return visible, total, info


def _ratio(visible, total):
    with np.errstate(divide="ignore", invalid="ignore"):
        vis = np.clip(visible / total, 0, 1)
    return np.where(total > 0, vis, _F(1)).astype(_F)


def gtao_visibility(position: np.ndarray, normal: np.ndarray, projection: np.ndarray,
                    settings: SSAOSettings, *, slices: int | None = None,
                    steps: int | None = None, progress: Progress | None = None,
                    cancel: Cancel | None = None) -> np.ndarray:
    """Visibility (H, W), float32, top row first: the GTAO pass computed on the CPU (with
    ``interleave``, before the blur). ``slices``/``steps`` override the settings' (the
    converged reference takes more than the shader allows)."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    params = GtaoParameters.of(settings, projection, (w, h), slices, steps)
    visibility = np.ones((h, w), dtype=_F)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if params.interpolate else None
    step = max(256, _CHUNK_SAMPLES // len(params.fractions))
    for start in range(0, len(rows), step):
        check_cancel(cancel)
        r, c = rows[start:start + step], cols[start:start + step]
        own = np.stack([c, h - 1 - r], axis=1).astype(np.int64)
        visible, total, _ = _march(position[r, c, 2], normal[r, c], own, params, z_window,
                                   z_padded)
        visibility[r, c] = _ratio(visible, total)
        if progress is not None:
            progress(start + len(r), len(rows))
    return visibility


def continuous_visibility(position: np.ndarray, normal: np.ndarray, projection: np.ndarray,
                          settings: SSAOSettings, slices: int, *, spacing: float = 1.0,
                          progress: Progress | None = None,
                          cancel: Cancel | None = None) -> np.ndarray:
    """GTAO's continuous limit (H, W), float32, top row first: ``slices`` slices (as the
    pass lays them out, not interleaved), each side marched with a step every ``spacing``
    pixels from MIN_STEP_PIXELS out to the projected radius (where the pass's steps lie as
    their count grows: at every texel they can round to), so each side's horizon is the
    highest the depth buffer offers within the radius. As the slices grow too, this is what
    the pass converges to; its distance from the truth is the method's bias alone."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    base = GtaoParameters.of(replace(settings, interleave=False), projection, (w, h), slices,
                             1)
    visibility = np.ones((h, w), dtype=_F)
    covered = covered_pixels(position, normal)
    rows, cols = np.nonzero(covered)
    z = position[rows, cols, 2]
    pixel_radius = _F(base.radius_scale) / -z
    # beyond the image's diagonal every step is off screen: no more than that many steps
    longest = _F(np.hypot(w, h))
    order = np.argsort(pixel_radius)  # chunks of pixels with like radii: like step counts
    rows, cols, pixel_radius = rows[order], cols[order], pixel_radius[order]
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if base.interpolate else None
    start, total = 0, len(rows)
    while start < total:
        check_cancel(cancel)
        reach = min(float(pixel_radius[min(start + 255, total - 1)]), float(longest))
        k = max(1, int(np.ceil(reach / spacing)) + 1)
        count = max(256, _CHUNK_SAMPLES // k)
        stop = min(total, start + count)
        k = max(1, int(np.ceil(min(float(pixel_radius[stop - 1]), float(longest))
                               / spacing)) + 1)
        steps = (_F(MIN_STEP_PIXELS) + _F(spacing) * np.arange(k, dtype=_F)).astype(_F)
        params = replace(base, fractions=steps, spacing=float(spacing))
        r, c = rows[start:stop], cols[start:stop]
        own = np.stack([c, h - 1 - r], axis=1).astype(np.int64)
        visible, total_sum, _ = _march(position[r, c, 2], normal[r, c], own, params, z_window,
                                       z_padded)
        visibility[r, c] = _ratio(visible, total_sum)
        start = stop
        if progress is not None:
            progress(start, total)
    return visibility


def converged_visibility(position, normal, projection, settings: SSAOSettings,
                         quality: int | None = None, *, progress: Progress | None = None,
                         cancel: Cancel | None = None) -> np.ndarray:
    """GTAO's converged result: its continuous limit with ``quality`` slices (default
    CONVERGED_SLICES; ``continuous_visibility``), not interleaved."""
    return continuous_visibility(position, normal, projection, settings,
                                 quality or CONVERGED_SLICES, progress=progress,
                                 cancel=cancel)


# --- one pixel, for the pixel inspector -----------------------------------------------

def _opt(v) -> float | None:
    v = float(v)
    return None if not np.isfinite(v) else v


@dataclass
class GtaoInspection:
    """Every depth sample of one pixel, one row per (slice, side, step), and per slice its
    direction, projected normal, horizons and visibility.

    ``pixel`` is (column, row) from the top-left corner; ``image_xy`` a sample's position
    in pixels from the top-left corner; ``texel`` (column, row) the texel read ((-1, -1) off
    screen). Angles are in radians from the view vector, positive towards +d."""

    pixel: tuple[int, int]
    status: str  # "ok", "background" or "invalid normal"
    position: np.ndarray  # the eye-space point, reconstructed from its z as the samples are
    normal: np.ndarray
    view: np.ndarray
    pixel_radius: float
    slices: int
    steps: int
    direction: np.ndarray  # (S, 2): screen direction (x right, y up)
    gamma: np.ndarray  # (S,): the projected normal's angle
    normal_length: np.ndarray  # (S,): its length L
    horizon: np.ndarray  # (S, 2): the horizon angles (side -d, side +d), clipped to the arc
    horizon_cos: np.ndarray  # (S, 2): the largest cosines found (or the arc's ends)
    arc: np.ndarray  # (S, 2): the ends of n's hemisphere in the slice
    slice_visible: np.ndarray  # (S,): visible integral
    slice_total: np.ndarray  # (S,): integral over the whole arc
    # per sample (S * 2 * K rows, slice-major, then side -d / +d, then step)
    sample_slice: np.ndarray
    sample_side: np.ndarray  # -1 or +1
    sample_step: np.ndarray
    window: np.ndarray  # (N, 2) GL window position
    texel: np.ndarray  # (N, 2) (column, row) from the top-left corner
    on_screen: np.ndarray
    stored_z: np.ndarray
    point: np.ndarray  # (N, 3) the eye-space point the stored z gives
    distance: np.ndarray
    sample_cos: np.ndarray  # cosine of its angle to v (blended by the falloff), NaN if none
    counts: np.ndarray  # within the radius, on screen, on a surface
    sets_horizon: np.ndarray  # the sample whose cosine is its side's horizon
    visibility: float
    interpolate: bool
    cosine: bool
    image_size: tuple[int, int] = (0, 0)

    fields: ClassVar[tuple[SampleField, ...]] = (
        SampleField("slice", lambda s, i: int(s.sample_slice[i]), "index",
                  "the slice (screen direction) this step belongs to"),
        SampleField("side", lambda s, i: "+d" if s.sample_side[i] > 0 else "-d", "text",
                  "the side of the slice: along its direction d or against it"),
        SampleField("step", lambda s, i: int(s.sample_step[i]), "index",
                  "the step along that side, nearest first"),
        SampleField("horizon", lambda s, i: bool(s.sets_horizon[i]), "mark",
                  "this sample's cosine is its side's horizon"),
        SampleField("counts", lambda s, i: bool(s.counts[i]), "yes/no",
                  "on screen, on a surface, and within the radius of the pixel's point"),
        SampleField("horizon cos", lambda s, i: _opt(s.sample_cos[i]), "number",
                  "cosine of the angle between the view vector and the way to the sample"),
        SampleField("stored z", lambda s, i: _opt(s.stored_z[i]), "number",
                  "eye-space z stored at the texel (nearest or linear)"),
        SampleField("distance", lambda s, i: _opt(s.distance[i]), "number",
                  "eye-space distance from the pixel's point; counts up to the radius"),
        SampleField("texel (x, y)", lambda s, i: tuple(int(v) for v in s.texel[i]), "texel",
                  "the (column, row) read, from the top-left corner"),
        SampleField("projected (x, y)", lambda s, i: tuple(s.image_xy[i].tolist()), "window",
                  "where the step lands, in pixels from the top-left corner"),
        SampleField("sample point", lambda s, i: tuple(s.point[i].tolist()), "vector",
                  "the eye-space point the stored z gives there"),
    )

    @property
    def sample_count(self) -> int:
        return len(self.sample_slice)

    @property
    def image_xy(self) -> np.ndarray:
        return np.stack([self.window[:, 0], np.float32(self.image_size[1]) - self.window[:, 1]],
                        axis=1)

    @property
    def blocked(self) -> np.ndarray:
        """The samples that set a horizon: what occludes, as far as GTAO can tell."""
        return self.sets_horizon

    @property
    def slice_visibility(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.slice_total > 0, self.slice_visible / self.slice_total, 1.0)

    def records(self) -> list[dict]:
        out = []
        for i in range(self.sample_count):
            k = int(self.sample_slice[i])
            out.append({
                "index": i, "slice": k, "side": int(self.sample_side[i]),
                "step": int(self.sample_step[i]),
                "direction": self.direction[k].tolist(),
                "gamma": float(self.gamma[k]), "normal_length": float(self.normal_length[k]),
                "horizon_minus": float(self.horizon[k, 0]),
                "horizon_plus": float(self.horizon[k, 1]),
                "slice_visibility": float(self.slice_visibility[k]),
                "image_xy": self.image_xy[i].tolist(), "texel": self.texel[i].tolist(),
                "on_screen": bool(self.on_screen[i]), "stored_z": _opt(self.stored_z[i]),
                "sample": self.point[i].tolist(), "distance": _opt(self.distance[i]),
                "horizon_cos": _opt(self.sample_cos[i]), "counts": bool(self.counts[i]),
                "sets_horizon": bool(self.sets_horizon[i]),
            })
        return out


def inspect_pixel(position, normal, projection, settings: SSAOSettings,
                  pixel: tuple[int, int]) -> GtaoInspection:
    """Every step of every slice of the pixel at (column, row), top row first."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    col, row = checked_pixel(position, pixel)
    params = GtaoParameters.of(settings, projection, (w, h))
    z_window = window_z(position)
    own = np.array([[col, h - 1 - row]], dtype=np.int64)
    z = position[row, col, 2][None]
    n = normal[row, col][None]
    status = "ok"
    if z[0] == 0:
        status = "background"
    elif not valid_normal(n)[0]:
        status = "invalid normal"
    visible, total, info = _march(z, n, own, params, z_window, pad_edges(z_window), True)
    sl = info["slices"]
    k_count, s_count = len(params.fractions), len(sl)

    def per_sample(key):
        return np.concatenate([side[key][0] for s in sl for side in s["sides"]])

    window = per_sample("window")
    on = per_sample("on_screen")
    counts = per_sample("counts") & (status == "ok")
    cos_h = per_sample("horizon_cos")
    sets = np.zeros(len(on), dtype=bool)
    for k, s in enumerate(sl):
        for side in range(2):
            base = (k * 2 + side) * k_count
            c = np.where(counts[base:base + k_count], cos_h[base:base + k_count], -np.inf)
            if np.isfinite(c).any() and c.max() > s["low"][0, side] + _F(HORIZON_EPSILON):
                sets[base + int(np.argmax(c))] = True
    texel = np.full((len(on), 2), -1, dtype=np.int64)
    texel[on, 0] = np.floor(window[on, 0]).astype(np.int64)
    texel[on, 1] = h - 1 - np.floor(window[on, 1]).astype(np.int64)
    ok = status == "ok"
    visibility = float(_ratio(visible, total)[0]) if ok else 1.0

    def per_slice(key):
        return np.stack([s[key][0] for s in sl])

    return GtaoInspection(
        pixel=(col, row), status=status, position=info["point"][0], normal=n[0],
        view=info["view"][0], pixel_radius=float(info["pixel_radius"][0]), slices=s_count,
        steps=k_count, direction=per_slice("direction"), gamma=per_slice("gamma"),
        normal_length=per_slice("length"), horizon=per_slice("horizon"),
        horizon_cos=per_slice("horizon_cos"), arc=per_slice("arc"),
        slice_visible=per_slice("visible"), slice_total=per_slice("total"),
        sample_slice=np.repeat(np.arange(s_count), 2 * k_count),
        sample_side=np.tile(np.repeat([-1, 1], k_count), s_count),
        sample_step=np.tile(np.arange(k_count), 2 * s_count),
        window=window, texel=texel, on_screen=on, stored_z=per_sample("stored_z"),
        point=per_sample("point"), distance=per_sample("distance"), sample_cos=cos_h,
        counts=counts, sets_horizon=sets & ok, visibility=visibility,
        interpolate=params.interpolate, cosine=params.cosine, image_size=(w, h))
