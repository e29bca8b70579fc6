"""The GTAO pass's CPU twin: shaders/gtao/gtao.glsl in numpy, with its conventions.

Inputs are the g-buffers as ``Pipeline.read`` gives them (position, normal: (H, W, 3) float32,
eye space, top row first) and the projection (clip = P @ (x, y, z, 1)); window coordinates are
OpenGL's (origin bottom-left), as in gl/techniques/hemisphere/twin.py. Every expression is the
shader's, in float32 and in the same order; acos is one polynomial written out in both
(gl/techniques/slices/constants.py) and no other function is transcendental, so the two agree to
float32 rounding (where the GPU fuses a multiply and an add).

The technique (Jimenez et al. 2016, "Practical Real-Time Strategies for Accurate Indirect
Occlusion"; Intel's XeGTAO for the choices the paper leaves open,
gl/techniques/slices/constants.py):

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

from ...progress import Cancel, Progress
from ...settings import SSAOSettings
from ..inspection import SampleField  # a column of the pixel inspector's table
from ..slices.constants import HORIZON_EPSILON, falloff_terms, polynomial_acos
from ..slices.twin import (
    SliceInspection,
    SliceParameters,
    arc_integral,
    azimuth_span,
    march_continuous,
    march_pixel,
    march_pixels,
    optional,
    pixel_frame,
    side_steps,
    slice_frame,
)
from .params import PARAMETERS

_F = np.float32
# The converged reference: GTAO's continuous limit (``continuous_visibility``), a step at
# every pixel of length along each of this many slices out to the projected radius: the
# horizons the steps converge to, the azimuth integral by the midpoint rule (default scene,
# 640x480: 32 slices are 0.0029 RMSE from 64, 16 slices 0.0054; 64 take 14 s).
CONVERGED_SLICES = 64


@dataclass(frozen=True)
class GtaoParameters(SliceParameters):
    """What GTAO's march reads besides the buffers (gl/techniques/slices/twin.py), and its
    falloff."""

    falloff: float = 0.0

    @classmethod
    def of(cls, settings: SSAOSettings, projection: np.ndarray, size: tuple[int, int],
           slices: int | None = None, steps: int | None = None) -> GtaoParameters:
        v = settings.of(PARAMETERS)
        return cls(**SliceParameters.shared(settings, projection, size, slices or v.slices,
                                            steps or v.steps),
                   azimuth=v.azimuth_weights, falloff=float(v.falloff))


def _march(*args, **kwargs):
    # background steps, a zero projected normal and a pixel whose z is 0 (inspected on
    # request) make NaNs that the masks below then drop
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return _march_masked(*args, **kwargs)


def _march_masked(z, n, own, params: GtaoParameters, z_window, z_padded, details=False):
    """GTAO of M pixels. z: (M,) eye z; n: (M, 3); own: (M, 2) int window texels (x, y).
    Returns (visible, total) sums (M,), and with ``details`` the per-slice and per-step
    arrays the pixel inspector shows."""
    m = len(z)
    frame = pixel_frame(z, own, params, z_window.shape)
    radius2 = _F(params.radius) * _F(params.radius)
    falloff = params.falloff > 0
    fall_mul, fall_add = falloff_terms(params.radius, params.falloff)
    visible = np.zeros(m, dtype=_F)
    total = np.zeros(m, dtype=_F)
    info = {"slices": []} if details else None
    for direction in params.directions:
        sl = slice_frame(frame, n, direction)
        low = sl.low
        side_info = []
        horizon = []
        for side, sign in ((0, -1), (1, 1)):
            st = side_steps(frame, sl, sign, params, z_window, z_padded)
            lo = low[side][:, None]
            cos_h = st.cos
            if falloff:
                weight = np.clip(np.sqrt(st.dist2) * fall_mul + fall_add, _F(0), _F(1))
                cos_h = lo + (cos_h - lo) * weight
                counts = st.taken
            else:
                counts = st.taken & (st.dist2 <= radius2)
            horizon.append(np.max(np.where(counts, cos_h, lo), axis=1))
            if details:
                side_info.append({
                    "window": np.stack([st.sx, st.sy], -1), "on_screen": st.on_screen,
                    "stored_z": np.where(st.on_screen, st.zs, np.nan),
                    "point": np.stack([st.qx, st.qy, st.zs], -1),
                    "distance": np.sqrt(st.dist2),
                    "horizon_cos": np.where(st.on_screen & (st.zs < 0), cos_h, np.nan),
                    "counts": counts})
        c1, c2 = horizon
        cos_g, sin_g = sl.cos_g, sl.sin_g
        a0, a0_sin, b0, b0_sin = sl.ends()
        raised1 = (c1 > low[0] + _F(HORIZON_EPSILON)) & ~sl.clip_plus
        raised2 = (c2 > low[1] + _F(HORIZON_EPSILON)) & ~sl.clip_minus
        hc1 = np.where(raised1, np.clip(c1, -1, 1), low[0])
        hc2 = np.where(raised2, np.clip(c2, -1, 1), low[1])
        h1 = np.where(raised1, -polynomial_acos(hc1), a0)
        h2 = np.where(raised2, polynomial_acos(hc2), b0)
        hs1 = np.where(raised1, -np.sqrt(_F(1) - hc1 * hc1), a0_sin)
        hs2 = np.where(raised2, np.sqrt(_F(1) - hc2 * hc2), b0_sin)
        arc = (cos_g, sin_g, params.cosine)
        part = np.where(h2 > h1, arc_integral(h2, hc2, hs2, *arc)
                        - arc_integral(h1, hc1, hs1, *arc), _F(0))
        whole = arc_integral(b0, low[1], b0_sin, *arc) - arc_integral(a0, low[0], a0_sin, *arc)
        if params.cosine:
            part, whole = sl.length * part, sl.length * whole
        if params.azimuth:  # the azimuth span this slice stands for: cos(beta) / |o|^2
            span = azimuth_span(frame, sl)
            part, whole = part * span, whole * span
        usable = sl.length > 0
        visible += np.where(usable, part, _F(0))
        total += np.where(usable, whole, _F(0))
        if details:
            info["slices"].append({
                "direction": np.stack([sl.dx, sl.dy], -1), "gamma": sl.gamma,
                "length": sl.length, "low": np.stack(low, -1),
                "horizon_cos": np.stack([c1, c2], -1),
                "horizon": np.stack([h1, h2], -1), "arc": np.stack([a0, b0], -1),
                "visible": np.where(usable, part, _F(0)),
                "total": np.where(usable, whole, _F(0)), "sides": side_info})
    if details:
        info.update(point=np.stack([frame.px, frame.py, frame.pz], -1),
                    view=np.stack([frame.vx, frame.vy, frame.vz], -1),
                    pixel_radius=frame.pixel_radius)
    return visible, total, info


def gtao_visibility(position: np.ndarray, normal: np.ndarray, projection: np.ndarray,
                    settings: SSAOSettings, *, slices: int | None = None,
                    steps: int | None = None, progress: Progress | None = None,
                    cancel: Cancel | None = None) -> np.ndarray:
    """Visibility (H, W), float32, top row first: the GTAO pass computed on the CPU (with
    ``interleave``, before the blur). ``slices``/``steps`` override the settings' (an
    experiment may take more than the shader allows)."""
    h, w = np.shape(position)[:2]
    params = GtaoParameters.of(settings, projection, (w, h), slices, steps)
    return march_pixels(_march, position, normal, params, progress=progress, cancel=cancel)


def continuous_visibility(position: np.ndarray, normal: np.ndarray, projection: np.ndarray,
                          settings: SSAOSettings, slices: int, *, spacing: float = 1.0,
                          progress: Progress | None = None,
                          cancel: Cancel | None = None) -> np.ndarray:
    """GTAO's continuous limit (H, W), float32, top row first: ``slices`` slices (as the
    pass lays them out, not interleaved), each side marched with a step every ``spacing``
    pixels from MIN_STEP_PIXELS out to the projected radius (gl/techniques/slices/twin.py:
    ``march_continuous``), so each side's horizon is the highest the depth buffer offers
    within the radius. As the slices grow too, this is what the pass converges to; its
    distance from the truth is the method's bias alone."""
    h, w = np.shape(position)[:2]
    params = GtaoParameters.of(replace(settings, interleave=False), projection, (w, h),
                               slices, 1)
    return march_continuous(_march, position, normal, params, spacing, progress=progress,
                            cancel=cancel)


def converged_visibility(position, normal, projection, settings: SSAOSettings,
                         quality: int | None = None, *, progress: Progress | None = None,
                         cancel: Cancel | None = None) -> np.ndarray:
    """GTAO's converged result: its continuous limit with ``quality`` slices (default
    CONVERGED_SLICES; ``continuous_visibility``), not interleaved."""
    return continuous_visibility(position, normal, projection, settings,
                                 quality or CONVERGED_SLICES, progress=progress,
                                 cancel=cancel)


# --- one pixel, for the pixel inspector -----------------------------------------------

@dataclass(kw_only=True)
class GtaoInspection(SliceInspection):
    """Every depth sample of one pixel (slice_march.SliceInspection), with each slice's
    horizons and each step's horizon cosine and whether it sets its side's horizon."""

    horizon: np.ndarray  # (S, 2): the horizon angles (side -d, side +d), clipped to the arc
    horizon_cos: np.ndarray  # (S, 2): the largest cosines found (or the arc's ends)
    sample_cos: np.ndarray  # cosine of its angle to v (blended by the falloff), NaN if none
    sets_horizon: np.ndarray  # the sample whose cosine is its side's horizon

    fields: ClassVar[tuple[SampleField, ...]] = (
        *SliceInspection.STEP_FIELDS,
        SampleField("horizon", lambda s, i: bool(s.sets_horizon[i]), "mark",
                    "this sample's cosine is its side's horizon"),
        SampleField("counts", lambda s, i: bool(s.counts[i]), "yes/no",
                    "on screen, on a surface, and within the radius of the pixel's point"),
        SampleField("horizon cos", lambda s, i: optional(s.sample_cos[i]), "number",
                    "cosine of the angle between the view vector and the way to the sample"),
        *SliceInspection.WHERE_FIELDS,
    )

    @property
    def blocked(self) -> np.ndarray:
        """The samples that set a horizon: what occludes, as far as GTAO can tell."""
        return self.sets_horizon

    def slice_record(self, k: int) -> dict:
        return {"horizon_minus": float(self.horizon[k, 0]),
                "horizon_plus": float(self.horizon[k, 1])}

    def step_record(self, i: int) -> dict:
        return {"horizon_cos": optional(self.sample_cos[i]), "counts": bool(self.counts[i]),
                "sets_horizon": bool(self.sets_horizon[i])}


def inspect_pixel(position, normal, projection, settings: SSAOSettings,
                  pixel: tuple[int, int]) -> GtaoInspection:
    """Every step of every slice of the pixel at (column, row), top row first."""
    h, w = np.shape(position)[:2]
    m = march_pixel(_march, position, normal, GtaoParameters.of(settings, projection, (w, h)),
                    pixel)
    fields = m.fields()
    k_count, counts = m.steps, fields["counts"]
    cos_h = m.per_sample("horizon_cos")
    sets = np.zeros(len(counts), dtype=bool)  # the step that sets each side's horizon
    for k, s in enumerate(m.info["slices"]):
        for side in range(2):
            base = (k * 2 + side) * k_count
            c = np.where(counts[base:base + k_count], cos_h[base:base + k_count], -np.inf)
            if np.isfinite(c).any() and c.max() > s["low"][0, side] + _F(HORIZON_EPSILON):
                sets[base + int(np.argmax(c))] = True
    return GtaoInspection(**fields, horizon=m.per_slice("horizon"),
                          horizon_cos=m.per_slice("horizon_cos"), sample_cos=cos_h,
                          sets_horizon=sets & m.ok)
