"""The kernel SSAO pass's CPU twin: shaders/kernel/kernel.glsl in numpy (its pattern:
gl/techniques/kernel/pattern.py).

The technique is the normal-oriented kernel SSAO most engines ship (Crytek 2007, as John
Chapman's 2013 tutorial, LearnOpenGL's SSAO chapter and three.js's SSAOPass write it). Per
covered pixel (eye z != 0 and a usable normal, gl/estimate.py; every other pixel is 1):

- p is the position buffer's point, n its normal normalised. The tangent frame (t, b, n):
  without noise, Duff et al.'s basis of n (gl/basis.py: stable at every normal); with noise
  (the shared ``interleave`` toggle), Gram-Schmidt of the pixel's noise vector r (eye
  space, as LearnOpenGL uses it): t = normalize(r - n dot(r, n)), b = cross(n, t).
- For each kernel offset o (``kernel_offsets``), the sample s = p + (t o.x + b o.y + n o.z)
  radius is projected; the stored eye z at its texel is read (nearest, or bilinear with
  ``interpolate``: shaders/stored_z.glsl, gl/twin/depth.py).
- The sample is occluded when stored >= s.z + bias; it then takes off the range check
  smoothstep(0, 1, radius / |p.z - stored|) (1 where the two are equal: radius / 0 is +inf).
- visibility = clamp(1 - (sum of the occluded samples' range weights) / N, 0, 1).

Where this departs from LearnOpenGL, and why:
- A sample behind the camera or off screen occludes nothing (the project's convention for
  every technique); LearnOpenGL reads the clamped or wrapped texture there.
- A background texel (stored z 0) occludes nothing (the project's "background treated as
  visible"); LearnOpenGL's zero-cleared position buffer reads 0 there, which is in front of
  every sample, so the sky occludes.
- Where the noise vector is parallel to n (or zero), LearnOpenGL's Gram-Schmidt gives a
  NaN tangent; here the frame falls back to Duff's basis (|t|^2 < 1e-12).
- The normal is normalised with a division by the square root (not inversesqrt, which a
  driver may approximate), so the GPU and this twin compute the same frame.

Inputs are the g-buffers as ``Pipeline.read`` (and ``render --npz``) give them: position
and normal (H, W, 3) float32, eye space, top row first; the projection with clip =
projection @ (x, y, z, 1). Window coordinates are OpenGL's (origin bottom-left), as in
gl/techniques/hemisphere/twin.py. Every expression is the shader's, in float32 and in the same order
(the occlusion is summed sample after sample, as the shader's loop adds), so the two agree
to float32 rounding: where the GPU fuses a multiply and an add, a sample whose depth test
is decided inside that rounding can flip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...basis import duff_basis
from ...camera import perspective_terms
from ...estimate import check_radius, checked_pixel, covered_pixels, valid_normal
from ...progress import Cancel, Progress, check_cancel
from ...twin.depth import pad_edges, stored_z_linear, window_z
from ..inspection import SampleField, as_tuple, window_texels
from ..points.twin import PointInspection
from .pattern import CONVERGED_SAMPLES, NOISE_TILE, check_noise, noise_vectors, sobol_offsets

_F = np.float32
_CHUNK_SAMPLES = 1 << 18  # per chunk: arrays stay in cache-sized blocks
# Gram-Schmidt of a noise vector this close to parallel to n: Duff's tangent instead
PARALLEL_EPSILON = 1e-12


def _dot(a, b):
    """The shader's dot(a, b) on (M, 3) arrays: (a.x b.x + a.y b.y) + a.z b.z."""
    return (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]) + a[:, 2] * b[:, 2]


def tangent_frame(n: np.ndarray, own: np.ndarray, noise: np.ndarray, noise_on: bool
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent (M, 3) float32 for unit normals ``n`` (M, 3) at window texels
    ``own`` (M, 2) (x, y): Duff's basis, or with ``noise_on`` Gram-Schmidt of the texel's
    noise vector (Duff's where that is parallel to n), as shaders/kernel/kernel.glsl."""
    t, bt = duff_basis(n)
    if not noise_on:
        return t, bt
    ox, oy = own[:, 0].astype(np.int64), own[:, 1].astype(np.int64)
    r = noise.astype(_F)[(oy & 3) * NOISE_TILE + (ox & 3)]
    rn = _dot(r, n)
    g = r - n * rn[:, None]
    g2 = _dot(g, g)
    usable = g2 >= _F(PARALLEL_EPSILON)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = g / np.sqrt(g2)[:, None]
    cross = np.stack([n[:, 1] * g[:, 2] - n[:, 2] * g[:, 1],
                      n[:, 2] * g[:, 0] - n[:, 0] * g[:, 2],
                      n[:, 0] * g[:, 1] - n[:, 1] * g[:, 0]], axis=1)
    return (np.where(usable[:, None], g, t).astype(_F),
            np.where(usable[:, None], cross, bt).astype(_F))


def unit_normals(normal: np.ndarray) -> np.ndarray:
    """Normals (M, 3) divided by their length as the shader does (n / sqrt(dot(n, n)));
    only for usable normals (gl/estimate.py: valid_normal)."""
    n = np.asarray(normal, dtype=_F)
    return (n / np.sqrt(_dot(n, n))[:, None]).astype(_F)


def _trace(p, n, own, offsets, noise, radius, bias, projection, z_window, interpolate,
           noise_on, z_padded=None, details=False):
    """Samples of M pixels x N offsets. p: (M, 3) float32 points; n: (M, 3) unit normals
    (``unit_normals``); own: (M, 2) the pixels' window texels (x, y). Returns per-sample
    (M, N) arrays (and with ``details`` what the inspection shows), written per component
    as gl/techniques/hemisphere/twin.py does: the sample's eye z and window position are computed
    exactly as the shader computes them."""
    h, w = z_window.shape
    p00, p02, p11, p12 = (_F(v) for v in perspective_terms(projection))
    radius, bias = _F(radius), _F(bias)
    t, bt = tangent_frame(n, own, noise, noise_on)
    ox, oy, oz = (offsets[:, i].astype(_F)[None, :] for i in range(3))

    def col(a, i):
        return a[:, i, None]

    # The shader's per-pixel projected basis: the sample's clip x, y and eye z are linear
    # in the offset, three multiply-adds each per sample.
    cp = (p00 * col(p, 0) + p02 * col(p, 2), p11 * col(p, 1) + p12 * col(p, 2))
    ct = [radius * (p00 * col(v, 0) + p02 * col(v, 2)) for v in (t, bt, n)]
    cu = [radius * (p11 * col(v, 1) + p12 * col(v, 2)) for v in (t, bt, n)]
    zs = [radius * col(v, 2) for v in (t, bt, n)]
    sz = col(p, 2) + ((zs[0] * ox + zs[1] * oy) + zs[2] * oz)
    clip_x = cp[0] + ((ct[0] * ox + ct[1] * oy) + ct[2] * oz)
    clip_y = cp[1] + ((cu[0] * ox + cu[1] * oy) + cu[2] * oz)
    cw = -sz
    half_w, half_h = _F(w * 0.5), _F(h * 0.5)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        px = clip_x * (half_w / cw) + half_w
        py = clip_y * (half_h / cw) + half_h
        in_front = cw > 0
        on_screen = in_front & (px >= 0) & (py >= 0) & (px < _F(w)) & (py < _F(h))
    safe_x = np.where(on_screen, px, _F(0.5))
    safe_y = np.where(on_screen, py, _F(0.5))
    tx, ty = np.floor(safe_x), np.floor(safe_y)
    if interpolate or details:
        if z_padded is None:
            z_padded = pad_edges(z_window)
        z_lin = np.where(on_screen, stored_z_linear(z_padded, safe_x, safe_y), np.nan)
    if not interpolate or details:
        index = ty.astype(np.int32) * w + tx.astype(np.int32)
        z_near = np.where(on_screen, z_window.ravel()[index], np.nan)
    z = z_lin if interpolate else z_near
    threshold = sz + bias
    with np.errstate(invalid="ignore", divide="ignore"):
        occluded = on_screen & (z < 0) & (z >= threshold)
        # smoothstep(0, 1, x) written out, x = radius / |p.z - z| (+inf where equal: 1)
        x = np.minimum(radius / np.abs(col(p, 2) - z), _F(1))
        range_weight = np.where(occluded, x * x * (_F(3) - _F(2) * x), _F(0)).astype(_F)
    out = {"occluded": occluded, "range": range_weight}
    if details:
        # the sample as LearnOpenGL writes it, for display: d = T o.x + B o.y + N o.z,
        # s = p + d radius (its z equals the decision's ``sample_z`` up to rounding)
        d = [(col(t, i) * ox + col(bt, i) * oy) + col(n, i) * oz for i in range(3)]
        sp = [col(p, i) + d[i] * radius for i in range(3)]
        pz = projection.astype(_F)[2]
        clip_z = ((pz[0] * sp[0] + pz[1] * sp[1]) + pz[2] * sp[2]) + pz[3]
        out.update(
            direction=np.stack(d, axis=-1), sample=np.stack(sp, axis=-1), sample_z=sz,
            threshold=threshold, clip=np.stack([clip_x, clip_y, clip_z, cw], axis=-1),
            window=np.stack([px, py], axis=-1), stored_z_nearest=z_near,
            stored_z_linear=z_lin, on_screen=on_screen, tangent=t, bitangent=bt)
    return out


def _visibility(range_weight: np.ndarray) -> np.ndarray:
    """1 - (sum of the range weights) / N over the last axis, clamped to [0, 1]: summed
    sample after sample in float32 (cumsum, not numpy's pairwise sum), as the shader's loop
    adds."""
    count = range_weight.shape[-1]
    total = np.cumsum(range_weight, axis=-1, dtype=_F)[..., -1]
    return np.clip(_F(1) - total / _F(count), _F(0), _F(1)).astype(_F)


def kernel_visibility(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    offsets: np.ndarray,
    noise: np.ndarray,
    radius: float,
    bias: float,
    interpolate: bool = False,
    noise_on: bool = False,
    *,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> np.ndarray:
    """Visibility (H, W), float32, top row first: the kernel pass computed on the CPU
    (with ``noise_on``, before the 4x4 box blur: gl/twin/blur.py box_blur).

    Any number of offsets (the converged reference uses thousands); pixels go in chunks of
    about a quarter of a million samples. ``progress(done, total)`` is called with covered
    pixels after each chunk; ``cancel`` (gl/progress.py) raises CancelledError between
    chunks."""
    radius = check_radius(radius)
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    offsets = np.asarray(offsets, dtype=_F)
    noise = check_noise(noise)
    h, w, _ = position.shape
    visibility = np.ones((h, w), dtype=_F)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    z_window = window_z(position)
    z_padded = pad_edges(z_window) if interpolate else None
    step = max(1, _CHUNK_SAMPLES // max(1, len(offsets)))
    for start in range(0, len(rows), step):
        check_cancel(cancel)
        r, c = rows[start:start + step], cols[start:start + step]
        own = np.stack([c, h - 1 - r], axis=1)
        s = _trace(position[r, c], unit_normals(normal[r, c]), own, offsets, noise, radius,
                   bias, projection, z_window, interpolate, noise_on, z_padded=z_padded)
        visibility[r, c] = _visibility(s["range"])
        if progress is not None:
            progress(start + len(r), len(rows))
    return visibility


def converged_visibility(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    radius: float,
    bias: float,
    interpolate: bool = False,
    samples: int = CONVERGED_SAMPLES,
    *,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> np.ndarray:
    """The plain kernel algorithm's limit (H, W), float32: ``samples`` Sobol offsets of the
    kernel's distribution (``sobol_offsets``), no noise, the same radius, bias and depth
    lookup. It costs ``samples`` samples per covered pixel."""
    return kernel_visibility(position, normal, projection, sobol_offsets(samples),
                             noise_vectors(0), radius, bias, interpolate, False,
                             progress=progress, cancel=cancel)


# --- one pixel, for the pixel inspector -----------------------------------------------

@dataclass(kw_only=True)
class KernelInspection(PointInspection):
    """Every sample of one pixel (gl/techniques/hemisphere/twin.py PointInspection), one row per
    offset. ``range_weight`` is the range check of an occluded sample (0 otherwise),
    ``contribution`` what the sample takes off the visibility (range weight / N)."""

    offsets: np.ndarray  # (N, 3) local frame: +z the normal
    threshold: np.ndarray  # sample z + bias, as the shader adds them
    occluded: np.ndarray
    range_weight: np.ndarray
    noise_on: bool
    radius: float
    bias: float

    fields: ClassVar[tuple[SampleField, ...]] = (
        SampleField("#", lambda s, i: i, "index", "sample (offset) index"),
        SampleField("occluded", lambda s, i: bool(s.occluded[i]), "yes/no",
                    "a surface is stored at the texel and stored z >= sample z + bias"),
        SampleField("range", lambda s, i: float(s.range_weight[i]), "number",
                    "an occluded sample's range check smoothstep(0, 1, radius / |p.z - "
                    "stored z|), else 0"),
        SampleField("contribution", lambda s, i: float(s.contribution[i]), "number",
                    "what this sample takes off the visibility: range / N"),
        SampleField("stored z", lambda s, i: float(s.stored_z[i]), "number",
                    "eye-space z stored at the texel, as the depth test read it (nearest "
                    "or linear; NaN off screen)"),
        SampleField("sample z + bias", lambda s, i: float(s.threshold[i]), "number",
                    "the sample's eye z plus the bias: occluded where the stored z is at "
                    "least this"),
        SampleField("texel (x, y)", lambda s, i: tuple(int(v) for v in s.texel[i]), "texel",
                    "the (column, row) read, from the top-left corner"),
        SampleField("projected (x, y)", lambda s, i: as_tuple(s.image_xy[i]), "window",
                    "where the sample projects, in pixels from the top-left corner"),
        SampleField("offset (local)", lambda s, i: as_tuple(s.offsets[i]), "vector",
                    "the kernel offset in the tangent frame: +z is the normal"),
        SampleField("sample point", lambda s, i: as_tuple(s.sample[i]), "vector",
                    "p + (T o.x + B o.y + N o.z) radius, eye space"),
    )

    @property
    def points(self) -> np.ndarray:
        return self.offsets

    @property
    def blocked(self) -> np.ndarray:
        """The samples that take something off the visibility."""
        return self.occluded

    def point_record(self, i: int) -> dict:
        return {"offset": self.offsets[i].tolist()}

    def depth_record(self, i: int) -> dict:
        return {"sample_z_plus_bias": float(self.threshold[i])}

    def verdict_record(self, i: int) -> dict:
        return {"occluded": bool(self.occluded[i]), "range": float(self.range_weight[i])}


def inspect_pixel(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    offsets: np.ndarray,
    noise: np.ndarray,
    radius: float,
    bias: float,
    pixel: tuple[int, int],
    interpolate: bool = False,
    noise_on: bool = False,
) -> KernelInspection:
    """Every sample of the pixel at (column, row), top row first, and its visibility."""
    radius = check_radius(radius)
    position = np.asarray(position, dtype=_F)
    normal = np.asarray(normal, dtype=_F)
    offsets = np.asarray(offsets, dtype=_F)
    noise = check_noise(noise)
    h, w, _ = position.shape
    col, row = checked_pixel(position, pixel)
    p, raw = position[row, col][None], normal[row, col][None]
    usable = bool(valid_normal(raw)[0])
    status = "background" if p[0, 2] == 0 else "ok" if usable else "invalid normal"
    # an unusable normal has no frame: the samples are shown about +z, counting nothing
    n = unit_normals(raw) if usable else np.array([[0, 0, 1]], dtype=_F)
    own = np.array([[col, h - 1 - row]], dtype=np.int64)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        s = _trace(p, n, own, offsets, noise, radius, bias, projection, window_z(position),
                   interpolate, noise_on, details=True)
    s = {k: v[0] for k, v in s.items()}
    count = len(offsets)
    ok = status == "ok"
    occluded = s["occluded"] & ok
    range_weight = np.where(occluded, s["range"], _F(0)).astype(_F)
    contribution = (range_weight / _F(count)).astype(_F)
    visibility = float(_visibility(range_weight[None])[0]) if ok else 1.0
    window, on = s["window"], s["on_screen"]
    texel = window_texels(window, on, h)
    return KernelInspection(
        pixel=(col, row), status=status, position=p[0], normal=n[0], tangent=s["tangent"],
        bitangent=s["bitangent"], offsets=offsets, direction=s["direction"],
        sample=s["sample"], sample_z=s["sample_z"], threshold=s["threshold"], clip=s["clip"],
        window=window, texel=texel, stored_z_nearest=s["stored_z_nearest"],
        stored_z_linear=s["stored_z_linear"], on_screen=on, occluded=occluded,
        range_weight=range_weight, contribution=contribution, visibility=visibility,
        interpolate=bool(interpolate), noise_on=bool(noise_on), radius=radius,
        bias=float(bias), image_size=(w, h))
