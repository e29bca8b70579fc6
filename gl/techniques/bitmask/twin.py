"""The visibility bitmask's CPU twin: shaders/bitmask/bitmask.glsl in numpy (Therrien, Levesque,
Gilet 2023, "Screen Space Indirect Lighting with Visibility Bitmask", its AO part).

GTAO's slices and steps (gl/techniques/slices/twin.py, the conventions of
gl/techniques/gtao/twin.py), but each slice keeps a bitmask of SECTORS sectors of the normal's
half circle instead of two horizons. Sector k covers the angles gamma - pi/2 + [k, k + 1] pi /
SECTORS from the view vector (gamma: the projected normal's angle), clipped to [-pi, pi] as GTAO
clips a normal seen from behind. A step that counts (on screen, on a surface, within the radius
of p, as GTAO's) marks occluded the sectors between two angles: of the way to its point q, and
of the way to the point ``thickness`` behind it, q - v thickness (v the pixel's view vector, as
the paper's code moves the sample's back face); in the sector coordinate u = (theta - gamma +
pi/2) / pi, clamped to [0, 1], the sectors its interval [u_lo, u_hi] overlaps by more than
SECTOR_EPSILON of a sector: floor(32 u_lo + eps) up to ceil(32 u_hi - eps) (a sector the
interval touches is occluded, as the authors' article says; their listing's
start = floor(32 u_lo), count = ceil(32 (u_hi - u_lo)) can leave out the last one touched:
gl/techniques/bitmask/params.py).

The visibility is cosine-weighted as the truth is, which the paper's 1 - popcount / 32 is
not: a sector weighs its share of the slice's integral, L times the integral of
cos(theta - gamma) |sin theta| over its angles (the closed form GTAO uses, at its two
boundary angles: their cosines and sines are the normal's turned by fixed angles, no trig
per pixel); unweighted, the integral of |sin theta|. The slice's open integral is the
whole half circle's minus its occluded sectors' (so a mask with no bit set gives exactly
GTAO's open arc), and the visibility is the sum over slices of the open integrals over
the sum of the whole ones, as GTAO's. With the thickness unbounded a step occludes from
its angle down to the hemisphere's end: GTAO's horizon, to one sector.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ...progress import Cancel, Progress
from ...settings import SSAOSettings
from ..inspection import SampleField
from ..slices.constants import short_acos
from ..slices.twin import (
    HALF_PI,
    PI,
    SliceInspection,
    SliceParameters,
    arc_integral,
    march_continuous,
    march_pixel,
    march_pixels,
    optional,
    pixel_frame,
    side_steps,
    slice_frame,
)
from .params import (
    NIBBLES,
    PARAMETERS,
    SECTOR_EPSILON,
    SECTORS,
    sector_nibbles,
    sector_offsets,
    sector_turns,
    sector_weights,
)

_F = np.float32
INV_PI = _F(1.0 / np.pi)
SECTOR_SCALE = _F(SECTORS / np.pi)  # sectors per radian
# The converged reference: the continuous limit (a step at every pixel of each slice out
# to the projected radius, gl/techniques/slices/twin.py), with this many slices.
CONVERGED_SLICES = 32
_ALL = np.uint64(0xFFFFFFFF)


@dataclass(frozen=True)
class BitmaskParameters(SliceParameters):
    """What the bitmask's march reads besides the buffers, and its thickness."""

    thickness: float = 1.0

    @classmethod
    def of(cls, settings: SSAOSettings, projection: np.ndarray, size: tuple[int, int],
           slices: int | None = None, steps: int | None = None) -> BitmaskParameters:
        v = settings.of(PARAMETERS)
        return cls(**SliceParameters.shared(settings, projection, size, slices or v.slices,
                                            steps or v.steps), thickness=float(v.thickness))


def low_bits(n):
    """The mask of the lowest ``n`` bits (n from 0 to SECTORS), as uint64 holding 32."""
    n = np.asarray(n, dtype=np.int64)
    return np.where(n >= SECTORS, _ALL,
                    (np.uint64(1) << np.clip(n, 0, SECTORS - 1).astype(np.uint64))
                    - np.uint64(1))


def sector_range(u_front, u_back):
    """(start, end): the sectors [start, end) an interval of the sector coordinate marks
    (both ends clamped to [0, 1] first)."""
    lo, hi = np.minimum(u_front, u_back), np.maximum(u_front, u_back)
    start = np.floor(lo * _F(SECTORS) + _F(SECTOR_EPSILON)).astype(np.int64)
    end = np.ceil(hi * _F(SECTORS) - _F(SECTOR_EPSILON)).astype(np.int64)
    return start, end


def boundary(sl, offsets, turns, k):
    """Sector boundary k of a slice: its angle and that angle's cosine and sine, clamped to
    the slice's far ends -+pi where a normal seen from behind passes them."""
    theta = sl.gamma + offsets[k]
    c = sl.cos_g * turns[k, 0] - sl.sin_g * turns[k, 1]
    s = sl.sin_g * turns[k, 0] + sl.cos_g * turns[k, 1]
    beyond = (theta > PI) | (theta < -PI)
    theta = np.where(theta > PI, PI, np.where(theta < -PI, -PI, theta))
    return theta, np.where(beyond, _F(-1), c), np.where(beyond, _F(0), s)


def signed_sector_sum(table, mask, k0):
    """(M, 2): the sector weights over the set bits of ``mask``, those below sector ``k0``
    with the sign -1, by NIBBLES table look-ups (gl/techniques/bitmask/params.py sector_nibbles): a
    nibble below k0's own -1, from it on +1, then k0's own nibble's bits below k0 taken off
    twice; added in the shader's order."""
    g0 = k0 // 4
    total = np.zeros((len(mask), 2), dtype=_F)
    for g in range(NIBBLES):
        nibble = ((mask >> np.uint64(4 * g)) & np.uint64(15)).astype(np.int64)
        t = table[g * 16 + nibble]
        total = total + np.where((g < g0)[:, None], -t, t)
    gc = np.minimum(g0, NIBBLES - 1)
    shift = (k0 - 4 * g0).astype(np.uint64)  # 0 to 3 (0 where k0 = SECTORS)
    below = np.where(g0 < NIBBLES, (mask >> (np.uint64(4) * gc.astype(np.uint64)))
                     & ((np.uint64(1) << shift) - np.uint64(1)), np.uint64(0))
    return total - _F(2) * table[gc * 16 + below.astype(np.int64)]


def occluded_integral(sl, mask, cosine):
    """The integral of a slice's occluded sectors (the mask's set bits), before the factor L. A
    sector on one side of the view vector weighs sigma (cos gamma X + sin gamma Y)
    (gl/techniques/bitmask/params.py sector_weights), sigma -1 for the sectors below k0 (theta <
    0 at their middles) and +1 from it: the mask's signed sums by nibble table
    (``signed_sector_sum``). The sector holding theta = 0 is integrated exactly from its
    boundaries. Where a normal seen from behind takes the half circle past an end: boundary by
    boundary (the clipped angles)."""
    offsets, turns = sector_offsets(), sector_turns()
    weights, table = sector_weights(cosine), sector_nibbles(cosine)
    arc = (sl.cos_g, sl.sin_g, cosine)
    x = np.nan_to_num((HALF_PI - sl.gamma) * SECTOR_SCALE)  # in sectors from the -d end
    k0 = np.clip(np.ceil(x - _F(0.5)), 0, SECTORS).astype(np.int64)
    sums = signed_sector_sum(table, mask, k0)
    occluded = sl.cos_g * sums[:, 0] + sl.sin_g * sums[:, 1]
    ks = np.clip(np.floor(x), 0, SECTORS - 1).astype(np.int64)
    exact = arc_integral(*boundary(sl, offsets, turns, ks + 1), *arc) - \
        arc_integral(*boundary(sl, offsets, turns, ks), *arc)
    sign = np.where(ks >= k0, _F(1), _F(-1))
    in_table = sign * (sl.cos_g * weights[ks, 0] + sl.sin_g * weights[ks, 1])
    bit = ((mask >> ks.astype(np.uint64)) & np.uint64(1)).astype(_F)
    occluded = occluded + bit * (exact - in_table)
    clipped = sl.clip_minus | sl.clip_plus
    if not clipped.any():
        return occluded
    by_boundary = np.zeros_like(sl.gamma)
    f_prev = arc_integral(*boundary(sl, offsets, turns, 0), *arc)
    for k in range(SECTORS):
        f_next = arc_integral(*boundary(sl, offsets, turns, k + 1), *arc)
        bit = ((mask >> np.uint64(k)) & np.uint64(1)).astype(_F)
        by_boundary = by_boundary + bit * (f_next - f_prev)
        f_prev = f_next
    return np.where(clipped, by_boundary, occluded)


def _march(*args, **kwargs):
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return _march_masked(*args, **kwargs)


def _march_masked(z, n, own, params: BitmaskParameters, z_window, z_padded, details=False):
    """The bitmask of M pixels: (visible, total) sums (M,), and with ``details`` the
    per-slice and per-step arrays the pixel inspector shows."""
    m = len(z)
    frame = pixel_frame(z, own, params, z_window.shape)
    radius2 = _F(params.radius) * _F(params.radius)
    thickness = _F(params.thickness)
    visible = np.zeros(m, dtype=_F)
    total = np.zeros(m, dtype=_F)
    info = {"slices": []} if details else None
    vx, vy, vz = (a[:, None] for a in (frame.vx, frame.vy, frame.vz))
    for direction in params.directions:
        sl = slice_frame(frame, n, direction)
        mask = np.zeros(m, dtype=np.uint64)
        side_info = []
        for sign in (-1, 1):
            st = side_steps(frame, sl, sign, params, z_window, z_padded)
            counts = st.taken & (st.dist2 <= radius2)
            # the point thickness behind q along the view vector: e - v t, whose dot with v
            # is e.v - t and whose squared length is |e|^2 - 2 t e.v + t^2
            ev = (st.ex * vx + st.ey * vy) + st.ez * vz
            cos_back = (ev - thickness) / np.sqrt((st.dist2 - _F(2) * thickness * ev)
                                                  + thickness * thickness)
            theta_front = _F(sign) * short_acos(np.clip(st.cos, -1, 1))
            theta_back = _F(sign) * short_acos(np.clip(cos_back, -1, 1))
            gamma = sl.gamma[:, None]
            u_front = np.clip(((theta_front - gamma) + HALF_PI) * INV_PI, _F(0), _F(1))
            u_back = np.clip(((theta_back - gamma) + HALF_PI) * INV_PI, _F(0), _F(1))
            start, end = sector_range(u_front, u_back)
            bits = np.where(counts & (end > start), low_bits(end) & ~low_bits(start),
                            np.uint64(0))
            mask |= np.bitwise_or.reduce(bits, axis=1)
            if details:
                side_info.append({
                    "window": np.stack([st.sx, st.sy], -1), "on_screen": st.on_screen,
                    "stored_z": np.where(st.on_screen, st.zs, np.nan),
                    "point": np.stack([st.qx, st.qy, st.zs], -1),
                    "distance": np.sqrt(st.dist2), "counts": counts,
                    "front": np.where(st.on_screen & (st.zs < 0), theta_front, np.nan),
                    "back": np.where(st.on_screen & (st.zs < 0), theta_back, np.nan),
                    "start": start, "end": end, "bits": bits})
        a0, a0_sin, b0, b0_sin = sl.ends()
        arc = (sl.cos_g, sl.sin_g, params.cosine)
        whole = arc_integral(b0, sl.low[1], b0_sin, *arc) - \
            arc_integral(a0, sl.low[0], a0_sin, *arc)
        part = whole - occluded_integral(sl, mask, params.cosine)
        if params.cosine:
            part, whole = sl.length * part, sl.length * whole
        usable = sl.length > 0
        visible += np.where(usable, part, _F(0))
        total += np.where(usable, whole, _F(0))
        if details:
            info["slices"].append({
                "direction": np.stack([sl.dx, sl.dy], -1), "gamma": sl.gamma,
                "length": sl.length, "arc": np.stack([a0, b0], -1), "mask": mask,
                "visible": np.where(usable, part, _F(0)),
                "total": np.where(usable, whole, _F(0)), "sides": side_info})
    if details:
        info.update(point=np.stack([frame.px, frame.py, frame.pz], -1),
                    view=np.stack([frame.vx, frame.vy, frame.vz], -1),
                    pixel_radius=frame.pixel_radius)
    return visible, total, info


def bitmask_visibility(position, normal, projection, settings: SSAOSettings, *,
                       slices: int | None = None, steps: int | None = None,
                       progress: Progress | None = None,
                       cancel: Cancel | None = None) -> np.ndarray:
    """Visibility (H, W), float32, top row first: the bitmask pass on the CPU (with
    ``interleave``, before the blur)."""
    h, w = np.shape(position)[:2]
    params = BitmaskParameters.of(settings, projection, (w, h), slices, steps)
    return march_pixels(_march, position, normal, params, progress=progress, cancel=cancel)


def converged_visibility(position, normal, projection, settings: SSAOSettings,
                         quality: int | None = None, *, progress: Progress | None = None,
                         cancel: Cancel | None = None) -> np.ndarray:
    """The bitmask's continuous limit with ``quality`` slices (default CONVERGED_SLICES):
    a step at every pixel of each slice out to the projected radius, its thickness kept,
    not interleaved."""
    h, w = np.shape(position)[:2]
    params = BitmaskParameters.of(replace(settings, interleave=False), projection, (w, h),
                                  quality or CONVERGED_SLICES, 1)
    return march_continuous(_march, position, normal, params, progress=progress,
                            cancel=cancel)


# --- one pixel, for the pixel inspector -----------------------------------------------

def mask_text(mask: int) -> str:
    """A slice's mask as the inspector writes it: one character per sector from the -d
    end of the normal's half circle, occluded "█", open "·"."""
    return "".join("█" if (int(mask) >> k) & 1 else "·" for k in range(SECTORS))


def sectors_text(start: int, end: int) -> str:
    return "—" if end <= start else (f"{start}" if end == start + 1 else f"{start}–{end - 1}")


@dataclass(kw_only=True)
class BitmaskInspection(SliceInspection):
    """Every depth sample of one pixel (slice_march.SliceInspection), with each slice's
    mask and each step's two angles and its sectors [start, end) (none when end <=
    start)."""

    thickness: float
    mask: np.ndarray  # (S,) uint64 holding SECTORS bits
    front: np.ndarray  # the angle of the way to the step's point
    back: np.ndarray  # the angle of the way to the point thickness behind it
    start: np.ndarray
    end: np.ndarray
    new_bits: np.ndarray  # the sectors it is the first (in march order) to occlude

    fields: ClassVar[tuple[SampleField, ...]] = (
        *SliceInspection.STEP_FIELDS,
        SampleField("counts", lambda s, i: bool(s.counts[i]), "yes/no",
                    "on screen, on a surface, and within the radius of the pixel's point"),
        SampleField("sectors", lambda s, i: sectors_text(int(s.start[i]), int(s.end[i]))
                    if s.counts[i] else "—", "text",
                    "the sectors it marks occluded, 0 at the -d end of the normal's half "
                    "circle"),
        SampleField("front °", lambda s, i: optional(np.degrees(s.front[i])), "number",
                    "angle from the view vector of the way to its point"),
        SampleField("back °", lambda s, i: optional(np.degrees(s.back[i])), "number",
                    "angle of the way to the point the thickness behind it"),
        *SliceInspection.WHERE_FIELDS,
    )

    def slice_record(self, k: int) -> dict:
        return {"mask": mask_text(int(self.mask[k]))}

    def step_record(self, i: int) -> dict:
        return {"front": optional(self.front[i]), "back": optional(self.back[i]),
                "sectors": [int(self.start[i]), int(self.end[i])] if self.counts[i] else [],
                "counts": bool(self.counts[i]), "new_sectors": int(self.new_bits[i])}


def inspect_pixel(position, normal, projection, settings: SSAOSettings,
                  pixel: tuple[int, int]) -> BitmaskInspection:
    """Every step of every slice of the pixel at (column, row), top row first."""
    h, w = np.shape(position)[:2]
    params = BitmaskParameters.of(settings, projection, (w, h))
    m = march_pixel(_march, position, normal, params, pixel)
    fields = m.fields()
    k_count, counts = m.steps, fields["counts"]
    bits = m.per_sample("bits")
    new_bits = np.zeros(len(counts), dtype=np.int64)  # the sectors each step adds
    for k in range(m.slices):  # in march order: side -d's steps, then side +d's
        seen = np.uint64(0)
        for i in range(k * 2 * k_count, (k + 1) * 2 * k_count):
            fresh = int(bits[i]) & ~int(seen) if counts[i] else 0
            new_bits[i] = bin(fresh).count("1")
            seen = np.uint64(int(seen) | (int(bits[i]) if counts[i] else 0))
    return BitmaskInspection(
        **fields, thickness=float(params.thickness),
        mask=m.per_slice("mask") if m.ok else np.zeros(m.slices, dtype=np.uint64),
        front=m.per_sample("front"), back=m.per_sample("back"), start=m.per_sample("start"),
        end=m.per_sample("end"), new_bits=new_bits if m.ok else 0 * new_bits)
