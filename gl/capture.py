"""A captured g-buffer, replayed through the SSAO and final passes instead of the scene.

This is how a frame saved by ``render --npz`` is debugged again later, and how the tests
feed the GPU hand-made hard cases (normals at the basis's trouble spots, zero and NaN
normals, ray sets whose weights sum to zero) that no mesh produces on purpose.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# ``render --npz`` names the arrays of the technique's sample pattern in this array
PATTERN_KEYS = "pattern_keys"
# the window depth of a covered texel at most: below the background's 1 in a 24-bit depth too
COVERED_DEPTH_MAX = 1.0 - 2.0 ** -23


def unit_normals(normal: np.ndarray) -> np.ndarray:
    """(H, W, 3) float32: each normal of a usable length (1e-6 to 1e6, the passes' own
    bounds) that is not unit scaled to unit length; the others (too short or long to use,
    non-finite, unit already) as they are."""
    n = np.asarray(normal, dtype=np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        length = np.linalg.norm(n.astype(np.float64), axis=-1, keepdims=True)
        off = np.isfinite(length) & (length > 1e-6) & (length < 1e6) \
            & (np.abs(length - 1.0) > 1e-6)  # float32's own rounding left as it is
        if not off.any():
            return n
        return np.where(off, n / np.where(off, length, 1.0), n).astype(np.float32)


@dataclass(frozen=True, eq=False)
class Capture:
    """Buffers top row first, eye space, float32, as ``Pipeline.read`` gives them."""

    position: np.ndarray  # (H, W, 3); background z = 0
    normal: np.ndarray  # (H, W, 3)
    projection: np.ndarray  # (4, 4), clip = projection @ (x, y, z, 1)
    # arrays of the AO technique's sample pattern that replace its own (the hemisphere's
    # "rays": (N, 3) in the local frame); each technique checks the arrays it reads
    pattern: Mapping[str, np.ndarray] | None = None
    diffuse: np.ndarray | None = None  # (H, W, 3) in [0, 1]
    material: np.ndarray | None = None  # (H, W) int32

    def __post_init__(self) -> None:
        h, w = self.size[1], self.size[0]
        for name in ("position", "normal", "diffuse"):
            value = getattr(self, name)
            if value is not None and np.shape(value) != (h, w, 3):
                raise ValueError(f"capture {name} must have shape ({h}, {w}, 3)")
        if self.material is not None and np.shape(self.material) != (h, w):
            raise ValueError(f"capture material must have shape ({h}, {w})")
        if np.shape(self.projection) != (4, 4):
            raise ValueError("capture projection must be 4x4")
        # one normalisation for every frame a capture brings (an npz's, an EXR's, a test's):
        # the passes and their twins read unit normals; a zero or non-finite one stays as it
        # is (the techniques give its pixel no hemisphere)
        object.__setattr__(self, "normal", unit_normals(self.normal))

    @property
    def size(self) -> tuple[int, int]:
        h, w = np.shape(self.position)[:2]
        return w, h

    @classmethod
    def from_npz(cls, path: Path | str) -> Capture:
        """A capture from ``render --npz`` output."""
        with np.load(path) as data:
            missing = {"position", "normal", "projection"} - set(data.files)
            if missing:
                raise ValueError(f"{path}: missing arrays {', '.join(sorted(missing))}")
            # the pattern's arrays, as named; files before the names were written: the rays
            names = [str(n) for n in data[PATTERN_KEYS]] if PATTERN_KEYS in data.files \
                else [n for n in ("rays",) if n in data.files]
            return cls(
                position=data["position"], normal=data["normal"],
                projection=data["projection"].astype(np.float64),
                pattern={n: np.array(data[n]) for n in names} or None,
                diffuse=data["diffuse"] if "diffuse" in data.files else None,
                material=data["material"] if "material" in data.files else None,
            )

    def window_depth(self) -> np.ndarray:
        """(H, W) float64: the window depth of the stored points (the projection's), the
        background at the far plane's 1."""
        covered = self.position[..., 2] != 0
        p = self.projection
        z = np.where(covered, self.position[..., 2], -1.0).astype(np.float64)
        return np.where(covered, ((p[2, 2] * z + p[2, 3]) / -z) * 0.5 + 0.5, 1.0)

    def texture_bytes(self) -> dict[str, bytes]:
        """Each g-buffer as the bytes of its texture (bottom row first)."""
        covered = self.position[..., 2] != 0
        position = np.concatenate([self.position, covered[..., None]], axis=-1)
        normal = np.concatenate([self.normal, self.position[..., 2:3]], axis=-1)
        diffuse = self.diffuse if self.diffuse is not None else np.full_like(self.position, 0.8)
        diffuse = np.concatenate([diffuse, np.ones_like(diffuse[..., :1])], axis=-1)
        material = self.material if self.material is not None else covered.astype(np.int32)
        depth = self.window_depth()  # for the depth view; background at the far plane
        # a covered texel stays nearer than the background (a point beyond the far plane
        # too): the AO passes run where it is (passes/base.py: ScreenPass, covered_only)
        depth = np.where(covered, np.minimum(depth, COVERED_DEPTH_MAX), depth)

        def flip(a, dtype):
            return np.ascontiguousarray(a[::-1], dtype=dtype).tobytes()

        return {
            "position": flip(position, np.float32),
            "view_z": flip(self.position[..., 2], np.float32),
            "normal": flip(normal, np.float32),
            "diffuse": flip(np.round(np.clip(diffuse, 0, 1) * 255), np.uint8),
            "material": flip(material, np.int32),
            "depth": flip(np.clip(depth, 0, 1), np.float32),
        }
