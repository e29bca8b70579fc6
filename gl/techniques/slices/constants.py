"""GTAO's sampling pattern: the screen directions of its slices, where its steps fall along
them, and the terms that take a texel and its eye z back to an eye-space point. Defined
once here in float32; the shader (shaders/gtao/gtao.glsl) gets them as uniforms and the CPU twin
(gl/techniques/gtao/twin.py) uses the same arrays, so both march through the same texels.

Choices follow Intel's XeGTAO where the paper leaves them open: steps spread quadratically
(its sample distribution power 2), every step at least 1.3 pixels out (its "pixel too close"
threshold: no sample reads the pixel's own texel), the slice and step noise at its mean (a
fixed pattern; interleaving turns the slices per pixel of a 4x4 tile instead).
"""

from __future__ import annotations

import numpy as np

from ...camera import perspective_terms
from ...rays import BAYER_4X4

MAX_SLICES = 16
MAX_STEPS = 32
DEFAULT_SLICES = 4
DEFAULT_STEPS = 8  # 4 x 8 x 2 sides: 64 depth samples a pixel, as the default 64 rays
MIN_STEP_PIXELS = 1.3  # XeGTAO's pixelTooCloseThreshold
STEP_POWER = 2.0  # XeGTAO's SampleDistributionPower
# A step raises its side's horizon only by more than this (in cosine): float32 rounding of a
# point on the pixel's own tangent plane, relative to its eye distance, becomes up to a few
# 1e-6 in the cosine of a step 1.3 pixels away, so that an open plane read at the steps'
# exact positions is exactly 1. On a real occluder it changes the visibility by < 2e-5.
HORIZON_EPSILON = 2.0 ** -16


def slice_directions(slices: int) -> np.ndarray:
    """(S, 2) float32 unit screen directions (x right, y up), at angles (k + 1/2) pi / S:
    a slice covers both senses of its direction, so S of them split a half turn evenly.

    The angle is taken in half turns (u = (k + 1/2) / S) and its cosine and sine from the
    octant it lies in, so that a direction along an axis is exact: with an odd count the
    middle slice is vertical, and cos(pi/2) computed as such is 6.1e-17, not 0, which made
    a step of it leave the screen in the last column (its reach limit divided 0 by it)."""
    u = (np.arange(slices, dtype=np.float64) + 0.5) / slices  # in half turns, (0, 1)
    # cos(pi u) = sin(pi (1/2 - u)): each from the smaller of the two angles, which is exact
    # at 0 (np.sin(0.0) is 0); sin(pi u) = sin(pi (1 - u)) for u > 1/2, exact at 1/2 via 1/2
    cos = np.where(u <= 0.25, np.cos(np.pi * u), np.sin(np.pi * (0.5 - u)))
    cos = np.where(u >= 0.75, -np.cos(np.pi * (1.0 - u)), cos)
    sin = np.where(u <= 0.5, np.sin(np.pi * u), np.sin(np.pi * (1.0 - u)))
    sin = np.where(np.abs(u - 0.5) <= 0.25, np.cos(np.pi * (u - 0.5)), sin)
    return np.stack([cos, sin], axis=1).astype(np.float32)


def step_fractions(steps: int) -> np.ndarray:
    """(K,) float32: step j lies ((j + 1/2) / K)^2 of the projected radius out (plus
    MIN_STEP_PIXELS): dense near the pixel, where the horizon changes fastest."""
    return (((np.arange(steps, dtype=np.float64) + 0.5) / steps) ** STEP_POWER).astype(
        np.float32)


def slice_rotations(slices: int) -> np.ndarray:
    """(16, 2) float32 (cos, sin) per position in the 4x4 tile, index (y % 4) * 4 + (x % 4):
    interleaved GTAO turns every slice of that pixel by ((b + 1/2) / 16 - 1/2) pi / S, with b
    the tile's Bayer rank, so that 16 neighbours cover the gap between two slices."""
    angle = ((BAYER_4X4.ravel() + 0.5) / BAYER_4X4.size - 0.5) * np.pi / slices
    return np.stack([np.cos(angle), np.sin(angle)], axis=1).astype(np.float32)


def unproject_terms(projection: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(kx, cx, ky, cy) float32: the eye-space point seen at window position (px, py) with
    eye z ``z`` is (-z (px kx + cx), -z (py ky + cy), z) (clip w = -z; ndc = 2 px / W - 1)."""
    p00, p02, p11, p12 = perspective_terms(projection)
    w, h = size
    return np.array([2.0 / (w * p00), (p02 - 1.0) / p00, 2.0 / (h * p11), (p12 - 1.0) / p11],
                    dtype=np.float32)


def pixel_radius_scale(projection: np.ndarray, size: tuple[int, int], radius: float) -> float:
    """radius * P11 * H / 2: the radius's length in pixels at eye z is this over -z."""
    return float(np.float32(radius * perspective_terms(projection)[2] * size[1] / 2.0))


def falloff_terms(radius: float, falloff: float) -> np.ndarray:
    """(mul, add) float32: with a falloff, a sample at distance r has the weight
    clamp(r mul + add, 0, 1): 1 up to (1 - falloff) radius, 0 from the radius on (XeGTAO's
    falloff; its default range is 0.615). Zeros without one (the hard cutoff)."""
    if falloff <= 0:
        return np.zeros(2, dtype=np.float32)
    span = np.float32(falloff) * np.float32(radius)
    mul = np.float32(-1.0) / span
    add = (np.float32(radius) - span) / span + np.float32(1.0)
    return np.array([mul, add], dtype=np.float32)


# acos as both the shader and the CPU twin compute it: Abramowitz & Stegun 4.4.46,
# acos(x) = sqrt(1 - x) (a0 + a1 x + ... + a7 x^7) on [0, 1], |error| <= 2e-8, and
# pi - acos(-x) below 0. GLSL's acos and atan are approximations of their own on Mesa; one
# polynomial written out in both keeps the two to float32 rounding.
ACOS_COEFFICIENTS = (1.5707963050, -0.2145988016, 0.0889789874, -0.0501743046,
                     0.0308918810, -0.0170881256, 0.0066700901, -0.0012624911)


# A&S 4.4.45, the short one: |error| <= 6.7e-5 (0.0007 of a bitmask sector), for angles
# that only pick sectors (shaders/slices/slice_march.glsl: short_acos).
SHORT_ACOS_COEFFICIENTS = (1.5707288, -0.2121144, 0.0742610, -0.0187293)


def polynomial_acos(x: np.ndarray, coefficients=ACOS_COEFFICIENTS) -> np.ndarray:
    """acos of float32 ``x`` in [-1, 1] (clamp first) as shaders/slices/slice_march.glsl computes
    it (``coefficients``: ACOS_COEFFICIENTS, or SHORT_ACOS_COEFFICIENTS: short_acos)."""
    f = np.float32
    x = np.asarray(x, dtype=f)
    ax = np.abs(x)
    poly = np.full_like(ax, f(coefficients[-1]))
    for a in coefficients[-2::-1]:
        poly = poly * ax + f(a)
    r = np.sqrt(f(1.0) - ax) * poly
    return np.where(x >= 0, r, f(np.pi) - r).astype(f)


def short_acos(x: np.ndarray) -> np.ndarray:
    """acos to 6.7e-5 (A&S 4.4.45), as shaders/slices/slice_march.glsl's short_acos."""
    return polynomial_acos(x, SHORT_ACOS_COEFFICIENTS)
