"""What the horizon techniques' twins share (GTAO, gl/techniques/gtao/twin.py, and the visibility
bitmask, gl/techniques/bitmask/twin.py): a pixel's view frame, a slice's plane and projected normal,
the steps of one side of a slice and the eye-space points they read, the slice's arc
integral, and the driver that runs a march over the covered pixels in chunks. Their
shaders share the same in shaders/slices/slice_march.glsl; every expression is written in float32
and in the shader's order (see gl/techniques/gtao/twin.py's docstring for the conventions).

Window coordinates are OpenGL's (origin bottom-left); ``own`` is each pixel's window
texel (x, y). An angle in a slice is measured from the view vector v = -p/|p|, positive
towards the slice's screen direction +d.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ...estimate import check_radius, checked_pixel, covered_pixels, valid_normal
from ...progress import Cancel, Progress, check_cancel
from ...settings import SSAOSettings
from ...twin.depth import pad_edges, stored_z_linear, window_z
from ..inspection import SampleField, window_texels
from .constants import (
    MIN_STEP_PIXELS,
    pixel_radius_scale,
    polynomial_acos,
    slice_directions,
    slice_rotations,
    step_fractions,
    unproject_terms,
)

_F = np.float32
PI = _F(np.pi)
HALF_PI = _F(np.pi / 2)
CHUNK_SAMPLES = 1 << 18


@dataclass(frozen=True)
class SliceParameters:
    """What a slice march reads besides the buffers, from the settings and the frame.
    ``fractions`` (K,): step j at fractions[j] of the projected radius plus
    MIN_STEP_PIXELS; or, with ``spacing``, at MIN_STEP_PIXELS + j spacing pixels, the
    steps within the projected radius counting (a technique's continuous limit)."""

    directions: np.ndarray  # (S, 2) float32
    fractions: np.ndarray  # (K,) float32
    unproject: np.ndarray  # (4,) float32: gl/techniques/slices/constants.py
    radius_scale: float  # float32 value: radius in pixels is this over -z
    radius: float
    cosine: bool
    interpolate: bool
    interleave: bool
    spacing: float | None = None
    azimuth: bool = False  # weight each slice by its azimuth span

    @staticmethod
    def shared(settings: SSAOSettings, projection: np.ndarray, size: tuple[int, int],
               slices: int, steps: int) -> dict:
        """The fields every horizon technique fills the same way."""
        radius = check_radius(settings.radius)
        return {"directions": slice_directions(slices), "fractions": step_fractions(steps),
                "unproject": unproject_terms(projection, size),
                "radius_scale": pixel_radius_scale(projection, size, radius),
                "radius": radius, "cosine": settings.cosine,
                "interpolate": settings.interpolate, "interleave": settings.interleave}


def arc_integral(theta, c, sn, cos_g, sin_g, cosine):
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


def reach_limit(dx, dy, hi, lo):
    """How far a step along (dx, dy) stays on screen (shaders/slices/slice_march.glsl)."""
    big = _F(1e30)
    tx = np.where(dx > 0, hi[0] / dx, np.where(dx < 0, lo[0] / dx, big))
    ty = np.where(dy > 0, hi[1] / dy, np.where(dy < 0, lo[1] / dy, big))
    return np.minimum(tx, ty)


@dataclass
class PixelFrame:
    """M pixels' points rebuilt from their z at their texel centres, their view vectors,
    projected radii (pixels) and the distances to the outermost texel centres."""

    px: np.ndarray
    py: np.ndarray
    pz: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    vz: np.ndarray
    pixel_radius: np.ndarray
    centre_x: np.ndarray
    centre_y: np.ndarray
    edge_hi: tuple
    edge_lo: tuple
    unproject: tuple
    rotation: tuple | None  # (cos, sin) per pixel when interleaved


def pixel_frame(z, own, params: SliceParameters, shape: tuple[int, int]) -> PixelFrame:
    h, w = shape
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
    rotation = None
    if params.interleave:
        rot = slice_rotations(len(params.directions))[(own[:, 1] & 3) * 4 + (own[:, 0] & 3)]
        rotation = (rot[:, 0], rot[:, 1])
    return PixelFrame(px, py, pz, vx, vy, vz, pixel_radius, centre_x, centre_y, edge_hi,
                      edge_lo, (kx, cx, ky, cy), rotation)


@dataclass
class SliceFrame:
    """One slice of M pixels: its screen direction, the plane's unit o (orthogonal to v,
    towards +d) and 1/|o| before normalising, the normal projected into the plane (its
    components n_v, n_o, length L, angle gamma), whether the normal is seen from behind so
    that its hemisphere passes a side's end (clip_minus: side -d, clip_plus: side +d), and
    each side's lowest horizon cosine (the hemisphere's end, or -1 where clipped)."""

    dx: np.ndarray
    dy: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    oz: np.ndarray
    inv_o: np.ndarray
    length: np.ndarray
    cos_g: np.ndarray
    sin_g: np.ndarray
    gamma: np.ndarray
    clip_minus: np.ndarray
    clip_plus: np.ndarray
    low: tuple  # (side -d, side +d)

    def ends(self):
        """The ends of n's hemisphere in the slice, (a0, a0_sin, b0, b0_sin): gamma -+
        pi/2, or -+pi where it passes that side's end; their cosines are the sides' lowest
        horizons."""
        a0 = np.where(self.clip_minus, -PI, self.gamma - HALF_PI)
        a0_sin = np.where(self.clip_minus, _F(0), -self.cos_g)
        b0 = np.where(self.clip_plus, PI, self.gamma + HALF_PI)
        b0_sin = np.where(self.clip_plus, _F(0), self.cos_g)
        return a0, a0_sin, b0, b0_sin


def slice_frame(frame: PixelFrame, n, direction) -> SliceFrame:
    m = len(frame.px)
    dx0, dy0 = _F(direction[0]), _F(direction[1])
    if frame.rotation is not None:
        rc, rs = frame.rotation
        dx, dy = rc * dx0 - rs * dy0, rs * dx0 + rc * dy0
    else:
        dx, dy = np.full(m, dx0), np.full(m, dy0)
    vx, vy, vz = frame.vx, frame.vy, frame.vz
    # the slice plane: v and the part of (d, 0) orthogonal to v
    dv = dx * vx + dy * vy
    ox, oy, oz = dx - dv * vx, dy - dv * vy, -dv * vz
    inv_o = _F(1) / np.sqrt((ox * ox + oy * oy) + oz * oz)
    ox, oy, oz = ox * inv_o, oy * inv_o, oz * inv_o
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    n_v = (nx * vx + ny * vy) + nz * vz
    n_o = (nx * ox + ny * oy) + nz * oz
    length = np.sqrt(n_v * n_v + n_o * n_o)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos_g = n_v / length
        sin_g = n_o / length
    gamma = np.where(n_o >= 0, _F(1), _F(-1)) * polynomial_acos(np.clip(cos_g, -1, 1))
    clip_minus, clip_plus = (n_v < 0) & (n_o < 0), (n_v < 0) & (n_o > 0)  # from behind
    low = (np.where(clip_minus, _F(-1), sin_g), np.where(clip_plus, _F(-1), -sin_g))
    return SliceFrame(dx, dy, ox, oy, oz, inv_o, length, cos_g, sin_g, gamma, clip_minus,
                      clip_plus, low)


@dataclass
class SideSteps:
    """The K steps of one side of a slice of M pixels, (M, K) each: their window
    positions, whether on screen (their exact position within the outermost texel
    centres), the stored z read, the eye-space points it gives, the way e from p to them,
    its squared length, the cosine of its angle to v, and whether the step is one the
    march takes (on screen, on a surface, not p itself, and with ``spacing`` within the
    projected radius)."""

    reach: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    on_screen: np.ndarray
    zs: np.ndarray
    qx: np.ndarray
    qy: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    ez: np.ndarray
    dist2: np.ndarray
    cos: np.ndarray
    taken: np.ndarray


def side_steps(frame: PixelFrame, sl: SliceFrame, sign, params: SliceParameters, z_window,
               z_padded) -> SideSteps:
    w = z_window.shape[1]
    m = len(frame.px)
    kx, cx, ky, cy = frame.unproject
    fractions = params.fractions[None, :]
    if params.spacing is None:
        reach = fractions * frame.pixel_radius[:, None] + _F(MIN_STEP_PIXELS)  # (M, K)
    else:  # every pixel of length: those within the projected radius count
        reach = np.broadcast_to(fractions, (m, fractions.shape[1]))
    sign = _F(sign)
    limit = reach_limit(sign * sl.dx, sign * sl.dy, frame.edge_hi, frame.edge_lo)
    off_x = reach * (sign * sl.dx)[:, None]
    off_y = reach * (sign * sl.dy)[:, None]
    if not params.interpolate:
        off_x, off_y = np.floor(off_x + _F(0.5)), np.floor(off_y + _F(0.5))
    sx = frame.centre_x[:, None] + off_x
    sy = frame.centre_y[:, None] + off_y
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
    ex, ey, ez = qx - frame.px[:, None], qy - frame.py[:, None], zs - frame.pz[:, None]
    dist2 = (ex * ex + ey * ey) + ez * ez
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = ((ex * frame.vx[:, None] + ey * frame.vy[:, None]) + ez * frame.vz[:, None]) \
            / np.sqrt(dist2)
    taken = on_screen & (zs < 0) & (dist2 > 0)
    if params.spacing is not None:
        taken = taken & (reach <= frame.pixel_radius[:, None] + _F(MIN_STEP_PIXELS))
    return SideSteps(reach, sx, sy, on_screen, zs, qx, qy, ex, ey, ez, dist2, cos, taken)


def azimuth_span(frame: PixelFrame, sl: SliceFrame):
    """The azimuth span about v a slice stands for, cos(beta) / |o|^2
    (gl/techniques/gtao/params.py)."""
    return frame.vz * (sl.inv_o * sl.inv_o)


def ratio(visible, total):
    """visible / total in [0, 1]; 1 where total is 0 (no open arc anywhere)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        vis = np.clip(visible / total, 0, 1)
    return np.where(total > 0, vis, _F(1)).astype(_F)


# a march: (z (M,), n (M, 3), own (M, 2), params, z_window, z_padded) -> (visible, total, _)
March = Callable[..., tuple]


def march_pixels(march: March, position, normal, params: SliceParameters, *,
                 progress: Progress | None = None, cancel: Cancel | None = None
                 ) -> np.ndarray:
    """Visibility (H, W), float32, top row first: ``march`` over the covered pixels in
    chunks of about CHUNK_SAMPLES steps (1 elsewhere)."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h = position.shape[0]
    visibility = np.ones(position.shape[:2], dtype=_F)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if params.interpolate else None
    step = max(256, CHUNK_SAMPLES // len(params.fractions))
    for start in range(0, len(rows), step):
        check_cancel(cancel)
        r, c = rows[start:start + step], cols[start:start + step]
        own = np.stack([c, h - 1 - r], axis=1).astype(np.int64)
        visible, total, _ = march(position[r, c, 2], normal[r, c], own, params, z_window,
                                  z_padded)
        visibility[r, c] = ratio(visible, total)
        if progress is not None:
            progress(start + len(r), len(rows))
    return visibility


def march_continuous(march: March, position, normal, params: SliceParameters,
                     spacing: float = 1.0, *, progress: Progress | None = None,
                     cancel: Cancel | None = None) -> np.ndarray:
    """A technique's continuous limit (H, W): ``march`` with a step every ``spacing``
    pixels of each slice from MIN_STEP_PIXELS out to the projected radius (where its steps
    lie as their count grows: at every texel they can round to), not interleaved. Pixels
    go in chunks of like projected radii (like step counts)."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    visibility = np.ones((h, w), dtype=_F)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    pixel_radius = _F(params.radius_scale) / -position[rows, cols, 2]
    # beyond the image's diagonal every step is off screen: no more than that many steps
    longest = float(np.hypot(w, h))
    order = np.argsort(pixel_radius)
    rows, cols, pixel_radius = rows[order], cols[order], pixel_radius[order]
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if params.interpolate else None
    start, total = 0, len(rows)
    while start < total:
        check_cancel(cancel)
        first = min(float(pixel_radius[min(start + 255, total - 1)]), longest)
        count = max(256, CHUNK_SAMPLES // (int(np.ceil(first / spacing)) + 1))
        stop = min(total, start + count)
        k = int(np.ceil(min(float(pixel_radius[stop - 1]), longest) / spacing)) + 1
        steps = (_F(MIN_STEP_PIXELS) + _F(spacing) * np.arange(k, dtype=_F)).astype(_F)
        chunk = replace(params, fractions=steps, spacing=float(spacing), interleave=False)
        r, c = rows[start:stop], cols[start:stop]
        own = np.stack([c, h - 1 - r], axis=1).astype(np.int64)
        visible, total_sum, _ = march(position[r, c, 2], normal[r, c], own, chunk, z_window,
                                      z_padded)
        visibility[r, c] = ratio(visible, total_sum)
        start = stop
        if progress is not None:
            progress(start, total)
    return visibility


def optional(v) -> float | None:
    """A float for a table or a JSON record; None where it is not finite (no value)."""
    v = float(v)
    return None if not np.isfinite(v) else v


@dataclass(kw_only=True)
class SliceInspection:
    """What every inspection of a slice march holds (gl/techniques/gtao/twin.py GtaoInspection and
    gl/techniques/bitmask/twin.py BitmaskInspection add their own): one row per (slice, side, step),
    and per slice its direction, projected normal and visibility.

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
    counts: np.ndarray  # within the radius, on screen, on a surface
    visibility: float
    interpolate: bool
    cosine: bool
    image_size: tuple[int, int] = (0, 0)

    # the pixel inspector's first columns (which step) and last ones (where it reads);
    # a technique's ``fields`` put what decides the step between them
    STEP_FIELDS: ClassVar[tuple[SampleField, ...]] = (
        SampleField("slice", lambda s, i: int(s.sample_slice[i]), "index",
                    "the slice (screen direction) this step belongs to"),
        SampleField("side", lambda s, i: "+d" if s.sample_side[i] > 0 else "-d", "text",
                    "the side of the slice: along its direction d or against it"),
        SampleField("step", lambda s, i: int(s.sample_step[i]), "index",
                    "the step along that side, nearest first"),
    )
    WHERE_FIELDS: ClassVar[tuple[SampleField, ...]] = (
        SampleField("stored z", lambda s, i: optional(s.stored_z[i]), "number",
                    "eye-space z stored at the texel (nearest or linear)"),
        SampleField("distance", lambda s, i: optional(s.distance[i]), "number",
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
    def slice_visibility(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.slice_total > 0, self.slice_visible / self.slice_total, 1.0)

    def slice_record(self, k: int) -> dict:
        """A technique's own values of slice k in a sample's record."""
        return {}

    def step_record(self, i: int) -> dict:
        """A technique's own values of sample i in its record."""
        return {}

    def records(self) -> list[dict]:
        """One plain dict per sample (for tables, CSV and JSON)."""
        out = []
        for i in range(self.sample_count):
            k = int(self.sample_slice[i])
            out.append({
                "index": i, "slice": k, "side": int(self.sample_side[i]),
                "step": int(self.sample_step[i]), "direction": self.direction[k].tolist(),
                "gamma": float(self.gamma[k]), "normal_length": float(self.normal_length[k]),
                **self.slice_record(k), "slice_visibility": float(self.slice_visibility[k]),
                "image_xy": self.image_xy[i].tolist(), "texel": self.texel[i].tolist(),
                "on_screen": bool(self.on_screen[i]), "stored_z": optional(self.stored_z[i]),
                "sample": self.point[i].tolist(), "distance": optional(self.distance[i]),
                **self.step_record(i),
            })
        return out

@dataclass
class PixelMarch:
    """One pixel's march with its inspection info (``march(..., inspect=True)``), what a
    SliceInspection is made from: per-sample arrays in march order (slice
    after slice; in each, side -d's steps, then side +d's)."""

    pixel: tuple[int, int]  # (column, row), top row first
    status: str  # "ok", "background" or "invalid normal"
    normal: np.ndarray
    info: dict
    visibility: float  # 1 unless ok
    params: SliceParameters
    image_size: tuple[int, int]

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def slices(self) -> int:
        return len(self.info["slices"])

    @property
    def steps(self) -> int:
        return len(self.params.fractions)

    def per_sample(self, key: str) -> np.ndarray:
        return np.concatenate([side[key][0] for s in self.info["slices"]
                               for side in s["sides"]])

    def per_slice(self, key: str) -> np.ndarray:
        return np.stack([s[key][0] for s in self.info["slices"]])

    def fields(self) -> dict:
        """SliceInspection's fields: the pixel and its frame, the slices, and each step's
        where and what."""
        s_count, k_count = self.slices, self.steps
        window = self.per_sample("window")
        on = self.per_sample("on_screen")
        texel = window_texels(window, on, self.image_size[1])
        info = self.info
        return {
            "pixel": self.pixel, "status": self.status, "position": info["point"][0],
            "normal": self.normal, "view": info["view"][0],
            "pixel_radius": float(info["pixel_radius"][0]), "slices": s_count, "steps": k_count,
            "direction": self.per_slice("direction"), "gamma": self.per_slice("gamma"),
            "normal_length": self.per_slice("length"), "arc": self.per_slice("arc"),
            "slice_visible": self.per_slice("visible"), "slice_total": self.per_slice("total"),
            "sample_slice": np.repeat(np.arange(s_count), 2 * k_count),
            "sample_side": np.tile(np.repeat([-1, 1], k_count), s_count),
            "sample_step": np.tile(np.arange(k_count), 2 * s_count),
            "window": window, "texel": texel, "on_screen": on,
            "stored_z": self.per_sample("stored_z"), "point": self.per_sample("point"),
            "distance": self.per_sample("distance"),
            "counts": self.per_sample("counts") & self.ok, "visibility": self.visibility,
            "interpolate": self.params.interpolate, "cosine": self.params.cosine,
            "image_size": self.image_size}


def march_pixel(march: March, position, normal, params: SliceParameters,
                pixel: tuple[int, int]) -> PixelMarch:
    """``march`` at the one pixel at (column, row), top row first, keeping what each slice
    and step found (``params`` made for this image's size)."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    col, row = checked_pixel(position, pixel)
    z_window = window_z(position)
    own = np.array([[col, h - 1 - row]], dtype=np.int64)
    z = position[row, col, 2][None]
    n = normal[row, col][None]
    status = "ok"
    if z[0] == 0:
        status = "background"
    elif not valid_normal(n)[0]:
        status = "invalid normal"
    visible, total, info = march(z, n, own, params, z_window, pad_edges(z_window), True)
    visibility = float(ratio(visible, total)[0]) if status == "ok" else 1.0
    return PixelMarch((col, row), status, n[0], info, visibility, params, (w, h))
