"""The hemisphere pass's CPU twin: shaders/hemisphere/hemisphere.glsl in numpy, with its
conventions.

Inputs are the g-buffers as ``Pipeline.read`` (and the ``render --npz`` file) give them:
``position`` and ``normal`` of shape (H, W, 3), float32, eye space, top row first, and the
projection with clip = projection @ (x, y, z, 1). Window coordinates are OpenGL's: origin at
the bottom-left corner, the pixel in row r, column c has its centre at (c + 0.5, H - r - 0.5).

Every expression is the one in shaders/hemisphere/hemisphere.glsl, in float32, in the same
order, so the two agree to the last bit except where the GPU fuses a multiply and an add; a
sample whose depth test is decided inside that rounding can flip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...basis import duff_basis
from ...camera import perspective_terms
from ...estimate import (
    check_radius,
    checked_pixel,
    covered_pixels,
    valid_normal,
    visibility_from_samples,
)
from ...progress import Cancel, Progress, check_cancel
from ...rays import hemisphere_rays, interleave_rotations
from ...twin.depth import pad_edges, stored_z_linear, window_z
from ..inspection import SampleField, as_tuple, window_texels
from ..points.twin import PointInspection

_F = np.float32
_CHUNK_SAMPLES = 1 << 18  # per chunk: arrays stay in cache-sized blocks
# The technique's converged reference: its own algorithm with this many deterministic rays.
# Fibonacci: its error falls like N^-0.78 against N^-0.52 for random rays (the bench's curves,
# docs/pages/results/rays.md), so 4096 of them leave a residual far below any setting's error.
CONVERGED_RAYS = 4096
CONVERGED_DISTRIBUTION = "fibonacci"


def _trace(p, n, own, rays, radius, projection, z_window, interpolate, details=False,
           z_padded=None, interleave=False, own_texel_rule=True):
    """Samples of M pixels x N rays. p, n: (M, 3) float32; own: (M, 2) the pixels' own
    window texels (x, y); ``own_texel_rule``: the inspector's own-texel rule (OWN_TEXEL).
    Returns per-sample (M, N) arrays.

    Written per component on (M, N) arrays (not (M, N, 3) stacks): half the memory
    traffic, which is what bounds numpy here. ``sz`` and the window position are computed
    exactly as the shader computes them; they alone decide blocked or not.
    """
    h, w = z_window.shape
    p00, p02, p11, p12 = (_F(v) for v in perspective_terms(projection))
    radius = _F(radius)
    t, bt = duff_basis(n)
    if interleave:  # turn the tangent frame by each pixel's angle in its 4x4 tile
        ox, oy = own[:, 0].astype(np.int64), own[:, 1].astype(np.int64)
        cs = interleave_rotations()[(oy & 3) * 4 + (ox & 3)]
        c, sn = cs[:, 0, None], cs[:, 1, None]
        t, bt = c * t + sn * bt, c * bt - sn * t
    rx, ry, rz = (rays[:, i].astype(_F)[None, :] for i in range(3))

    def col(a, i):
        return a[:, i, None]

    # The shader's per-pixel projected basis (shaders/hemisphere/hemisphere.glsl): the sample's
    # clip x, y and eye z are linear in the ray, so each is three multiply-adds per sample.
    cp = (p00 * col(p, 0) + p02 * col(p, 2), p11 * col(p, 1) + p12 * col(p, 2))
    ct = [radius * (p00 * col(v, 0) + p02 * col(v, 2)) for v in (t, bt, n)]
    cu = [radius * (p11 * col(v, 1) + p12 * col(v, 2)) for v in (t, bt, n)]
    zs = [radius * col(v, 2) for v in (t, bt, n)]
    nw = [(col(n, 0) * col(v, 0) + col(n, 1) * col(v, 1)) + col(n, 2) * col(v, 2)
          for v in (t, bt, n)]
    weight = (nw[0] * rx + nw[1] * ry) + nw[2] * rz  # dot(N, d)
    sz = col(p, 2) + ((zs[0] * rx + zs[1] * ry) + zs[2] * rz)
    clip_x = cp[0] + ((ct[0] * rx + ct[1] * ry) + ct[2] * rz)
    clip_y = cp[1] + ((cu[0] * rx + cu[1] * ry) + cu[2] * rz)
    cw = -sz
    half_w, half_h = _F(w * 0.5), _F(h * 0.5)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        px = clip_x * (half_w / cw) + half_w
        py = clip_y * (half_h / cw) + half_h
        in_front = cw > 0
        on_screen = in_front & (px >= 0) & (py >= 0) & (px < _F(w)) & (py < _F(h))
    # read only where the sample is on screen; elsewhere the stored z is irrelevant
    safe_x = np.where(on_screen, px, _F(0.5))
    safe_y = np.where(on_screen, py, _F(0.5))
    tx, ty = np.floor(safe_x), np.floor(safe_y)
    out = {"weight": weight, "on_screen": on_screen}
    if interpolate or details:
        if z_padded is None:
            z_padded = pad_edges(z_window)
        z_lin = np.where(on_screen, stored_z_linear(z_padded, safe_x, safe_y), np.nan)
    if not interpolate or details:
        index = ty.astype(np.int32) * w + tx.astype(np.int32)
        z_near = np.where(on_screen, z_window.ravel()[index], np.nan)
    z = z_lin if interpolate else z_near
    # on a camera-facing surface a sample in the pixel's own texel is never blocked (the
    # surface stored there is p itself; see shaders/hemisphere/hemisphere.glsl)
    front = ((n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1]) + n[:, 2] * p[:, 2]) < 0
    own_texel = (tx == own[:, None, 0]) & (ty == own[:, None, 1]) & front[:, None] & on_screen
    if not own_texel_rule:  # the assignment's rule alone: a sample there is like any other
        own_texel = np.zeros_like(own_texel)
    with np.errstate(invalid="ignore"):
        out["blocked"] = on_screen & ~own_texel & (z < 0) & (sz < z)
    if details:
        # the sample as the assignment writes it, for display: d = T r.x + B r.y + N r.z,
        # s = p + radius d (its z equals the decision's ``sample_z`` up to rounding)
        d = [(col(t, i) * rx + col(bt, i) * ry) + col(n, i) * rz for i in range(3)]
        sp = [col(p, i) + radius * d[i] for i in range(3)]
        pz = projection.astype(_F)[2]
        clip_z = ((pz[0] * sp[0] + pz[1] * sp[1]) + pz[2] * sp[2]) + pz[3]
        out.update(
            direction=np.stack(d, axis=-1), sample=np.stack(sp, axis=-1), sample_z=sz,
            clip=np.stack([clip_x, clip_y, clip_z, cw], axis=-1), in_front=in_front,
            window=np.stack([px, py], axis=-1), own_texel=own_texel,
            stored_z_nearest=z_near, stored_z_linear=z_lin,
            tangent=t, bitangent=bt,
        )
    return out


def hemisphere_visibility(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    rays: np.ndarray,
    radius: float,
    cosine: bool = True,
    interpolate: bool = False,
    *,
    interleave: bool = False,
    own_texel: bool = True,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> np.ndarray:
    """Visibility (H, W), float32, top row first: the SSAO pass computed on the CPU
    (with ``interleave``, before the blur: see ``depth_aware_blur``; ``own_texel``: the
    inspector's own-texel rule, shaders/hemisphere/hemisphere.glsl's OWN_TEXEL).

    Any number of rays (the converged reference uses thousands); pixels go in chunks of
    about two million samples. ``progress(done, total)`` is called with covered pixels
    after each chunk; ``cancel`` (see gl.progress) raises CancelledError between chunks.
    """
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    visibility = np.ones((h, w), dtype=_F)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if interpolate else None
    step = max(1, _CHUNK_SAMPLES // max(1, len(rays)))
    for start in range(0, len(rows), step):
        check_cancel(cancel)
        r, c = rows[start:start + step], cols[start:start + step]
        own = np.stack([c, h - 1 - r], axis=1).astype(_F)
        s = _trace(position[r, c], normal[r, c], own, rays, radius, projection, z_window,
                   interpolate, z_padded=z_padded, interleave=interleave,
                   own_texel_rule=own_texel)
        visibility[r, c] = visibility_from_samples(s["blocked"], s["weight"], cosine)
        if progress is not None:
            progress(start + len(r), len(rows))
    return visibility


@dataclass(kw_only=True)
class HemisphereInspection(PointInspection):
    """Every ray of one pixel (PointInspection), blocked or not and its weight."""

    rays: np.ndarray
    own_texel: np.ndarray  # in the pixel's own texel on a camera-facing surface: unblocked
    blocked: np.ndarray
    weight: np.ndarray
    cosine: bool

    # The table's columns, what decides a sample first.
    fields: ClassVar[tuple[SampleField, ...]] = (
        SampleField("#", lambda s, i: i, "index", "sample (ray) index"),
        SampleField("blocked", lambda s, i: bool(s.blocked[i]), "yes/no",
                    "stored z < 0 and sample z < stored z"),
        SampleField("weight", lambda s, i: float(s.weight[i]), "number",
                    "dot(N, d) with cosine weighting, else 1"),
        SampleField("contribution", lambda s, i: float(s.contribution[i]), "number",
                    "what this sample takes off the visibility"),
        SampleField("stored z", lambda s, i: float(s.stored_z[i]), "number",
                    "eye-space z stored at the texel, as the depth test read it (nearest "
                    "or linear)"),
        SampleField("sample z", lambda s, i: float(s.sample[i, 2]), "number",
                    "the sample point's z"),
        SampleField("texel (x, y)", lambda s, i: tuple(int(v) for v in s.texel[i]), "texel",
                    "the (column, row) read, from the top-left corner"),
        SampleField("projected (x, y)", lambda s, i: as_tuple(s.image_xy[i]), "window",
                    "where the sample projects, in pixels from the top-left corner"),
        SampleField("stored z nearest", lambda s, i: float(s.stored_z_nearest[i]), "number",
                    "eye-space z stored at the texel (nearest)"),
        SampleField("stored z linear", lambda s, i: float(s.stored_z_linear[i]), "number",
                    "eye-space z bilinearly interpolated there"),
        SampleField("own texel", lambda s, i: bool(s.own_texel[i]), "mark",
                    "in the pixel's own texel on a camera-facing surface: never blocked"),
        SampleField("ray (local)", lambda s, i: as_tuple(s.rays[i]), "vector",
                    "the ray in the normal's frame: +z is the normal"),
        SampleField("direction (eye)", lambda s, i: as_tuple(s.direction[i]), "vector",
                    "d = T r.x + B r.y + N r.z, eye space"),
        SampleField("sample point", lambda s, i: as_tuple(s.sample[i]), "vector",
                    "p + radius d, eye space"),
    )

    @property
    def points(self) -> np.ndarray:
        return self.rays

    def point_record(self, i: int) -> dict:
        return {"ray": self.rays[i].tolist()}

    def verdict_record(self, i: int) -> dict:
        return {"own_texel": bool(self.own_texel[i]), "blocked": bool(self.blocked[i]),
                "weight": float(self.weight[i])}


def inspect_pixel(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    rays: np.ndarray,
    radius: float,
    pixel: tuple[int, int],
    cosine: bool = True,
    interpolate: bool = False,
    interleave: bool = False,
    own_texel: bool = True,
) -> HemisphereInspection:
    """Every sample of the pixel at (column, row), top row first, and its visibility."""
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    h, w, _ = position.shape
    col, row = checked_pixel(position, pixel)
    p, n = position[row, col][None], normal[row, col][None]
    own = np.array([[col, h - 1 - row]], dtype=_F)
    s = _trace(p, n, own, rays, radius, projection, window_z(position), interpolate,
               details=True, interleave=interleave, own_texel_rule=own_texel)
    s = {k: v[0] for k, v in s.items()}
    status = "ok"
    if p[0, 2] == 0:
        status = "background"
    elif not valid_normal(n)[0]:
        status = "invalid normal"
    blocked = s["blocked"] if status == "ok" else np.zeros(len(rays), dtype=bool)
    weight = s["weight"] if cosine else np.ones(len(rays), dtype=_F)
    total = weight.sum(dtype=_F)
    with np.errstate(divide="ignore", invalid="ignore"):
        contribution = np.where(blocked & (total > 0), weight / total, _F(0)).astype(_F)
    visibility = float(visibility_from_samples(blocked[None], s["weight"][None], cosine)[0])
    window, on = s["window"], s["on_screen"]
    texel = window_texels(window, on, h)
    return HemisphereInspection(
        pixel=(col, row), status=status, position=p[0], normal=n[0], tangent=s["tangent"],
        bitangent=s["bitangent"], rays=np.asarray(rays, dtype=_F), direction=s["direction"],
        sample=s["sample"], sample_z=s["sample_z"], clip=s["clip"], window=window, texel=texel,
        stored_z_nearest=s["stored_z_nearest"], stored_z_linear=s["stored_z_linear"],
        on_screen=on, own_texel=s["own_texel"], blocked=blocked, weight=weight,
        contribution=contribution,
        visibility=visibility, interpolate=interpolate, cosine=cosine, image_size=(w, h),
    )


def converged_visibility(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    radius: float,
    cosine: bool = True,
    interpolate: bool = False,
    ray_count: int = CONVERGED_RAYS,
    distribution: str = CONVERGED_DISTRIBUTION,
    *,
    own_texel: bool = True,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> np.ndarray:
    """The SSAO pass's visibility with ``ray_count`` deterministic rays (H, W), float32.

    The same screen-space algorithm as the shader, with the same projection, radius,
    weighting and depth filtering: what the pass converges to as its ray count grows. It
    costs ``ray_count`` samples per covered pixel (docs/pages/results/rays.md gives its time).
    """
    radius = check_radius(radius)
    rays = hemisphere_rays(ray_count, distribution)
    return hemisphere_visibility(position, normal, projection, rays, radius, cosine,
                                 interpolate, own_texel=own_texel, progress=progress,
                                 cancel=cancel)
