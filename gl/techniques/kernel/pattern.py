"""The kernel SSAO's pattern: LearnOpenGL's kernel of offsets in the unit hemisphere (local
frame, +z the normal), its 4x4 tile of noise vectors, and the low-discrepancy offsets of the
converged reference; float32, as the pass takes them. The kernel's counterpart of
gl/rays.py: the technique (technique.py), its pass (passes.py) and its CPU twin (twin.py)
all take them from here.

MAX_KERNEL_SAMPLES is defined here once; the kernel shader gets it as a define.
"""

from __future__ import annotations

import numpy as np

_F = np.float32
MAX_KERNEL_SAMPLES = 128  # the pass's uniform array: a define of its shader
DEFAULT_KERNEL_SAMPLES = 64  # LearnOpenGL's kernel size
NOISE_TILE = 4  # the noise vectors' tile: 4x4 pixels, as LearnOpenGL's noise texture
# The converged reference: this many offsets from a scrambled Sobol sequence (its seed
# fixed), mapped to the kernel's distribution (``sobol_offsets``).
CONVERGED_SAMPLES = 4096
CONVERGED_WINDOW = 1024
SOBOL_SEED = 20130201


def _offsets_from_uniforms(u: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Offsets from uniforms u (N, 4) in [0, 1) and the scale's fraction i / N (N,):
    (u0 * 2 - 1, u1 * 2 - 1, 1 - u2) normalised (z in (0, 1], never 0), times u3, times
    lerp(0.1, 1, fraction^2). float32."""
    v = np.stack([u[:, 0] * 2.0 - 1.0, u[:, 1] * 2.0 - 1.0, 1.0 - u[:, 2]], axis=1)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v *= u[:, 3:4]
    v *= (0.1 + fraction ** 2 * 0.9)[:, None]
    return v.astype(_F)


def kernel_offsets(count: int, seed: int = 0) -> np.ndarray:
    """(count, 3) float32: LearnOpenGL's kernel, in the local frame (+z the normal). For
    i = 0 .. count - 1: a direction (u * 2 - 1, u * 2 - 1, u) of the unit box's upper half
    (z = 1 - u, in (0, 1]) normalised, times a further uniform u, times lerp(0.1, 1,
    (i / count)^2), so that the samples crowd near the pixel. ``numpy.random.default_rng
    ([seed, 0])`` draws the uniforms, four per offset in that order."""
    count = int(count)
    if count < 1:
        raise ValueError(f"kernel offsets: count must be at least 1, got {count!r}")
    u = np.random.default_rng([int(seed), 0]).random((count, 4))
    return _offsets_from_uniforms(u, np.arange(count) / count)


def noise_vectors(seed: int = 0) -> np.ndarray:
    """(16, 3) float32: LearnOpenGL's noise, one vector (u * 2 - 1, u * 2 - 1, 0) per place
    of the 4x4 tile, index (y % 4) * 4 + (x % 4) with (x, y) the pixel's window
    coordinates; from ``default_rng([seed, 1])``, a stream of its own, so that the noise
    does not change with the number of offsets."""
    u = np.random.default_rng([int(seed), 1]).random((NOISE_TILE * NOISE_TILE, 2))
    return np.stack([u[:, 0] * 2.0 - 1.0, u[:, 1] * 2.0 - 1.0,
                     np.zeros(len(u))], axis=1).astype(_F)


def sobol_offsets(count: int) -> np.ndarray:
    """(count, 3) float32 offsets of the kernel's distribution from a scrambled 5-D Sobol
    sequence (seed fixed): three coordinates for the direction's box, one for the length's
    uniform, one for the fraction i / N of the scale (uniform over the index as N grows).
    Low-discrepancy, so an average over them converges where random offsets wander."""
    # here, not at the top: scipy.stats takes about half a second to import, which every
    # command and the window would pay at start for a reference few of them compute
    from scipy.stats import qmc

    count = int(count)
    m = max(0, int(np.ceil(np.log2(count))))
    u = qmc.Sobol(5, scramble=True, seed=SOBOL_SEED).random_base2(m)[:count]
    return _offsets_from_uniforms(u[:, :4], u[:, 4])


def check_offsets(offsets) -> np.ndarray:
    """The offsets as the pass takes them: (N, 3) float32, 1 <= N <= MAX_KERNEL_SAMPLES,
    finite; ValueError otherwise."""
    a = np.asarray(offsets, dtype=_F)
    if not (a.ndim == 2 and a.shape[1] == 3 and 1 <= len(a) <= MAX_KERNEL_SAMPLES
            and np.all(np.isfinite(a))):
        raise ValueError(f"offsets must be finite, of shape (N, 3) with 1 <= N <= "
                         f"{MAX_KERNEL_SAMPLES}, got shape {a.shape}")
    return a


def check_noise(noise) -> np.ndarray:
    """The noise vectors as the pass takes them: (16, 3) float32, finite."""
    a = np.asarray(noise, dtype=_F)
    if a.shape != (NOISE_TILE * NOISE_TILE, 3) or not np.all(np.isfinite(a)):
        raise ValueError(f"noise must be finite, of shape (16, 3), got shape {a.shape}")
    return a
