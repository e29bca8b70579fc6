"""What the CPU twins of the passes that sample a point set about the normal share (the
hemisphere's rays, the kernel's offsets): the inspection of one pixel's samples."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(kw_only=True)
class PointInspection:
    """What every inspection of a pass that samples a point set about the normal holds (the
    hemisphere's rays, HemisphereInspection; the kernel's offsets, gl/techniques/kernel/twin.py
    KernelInspection): every sample of one pixel, as the pixel inspector shows it.

    Per-sample arrays have one row per point. Pixel coordinates are the window's one
    convention, from the image's top-left corner: ``pixel`` and ``texel`` are (column, row),
    ``image_xy`` the sample's projected position (x, y) in pixels (its texel is their floor;
    (-1, -1) when off screen or behind the camera). ``window`` is the same position in GL's
    window coordinates (origin bottom-left), as the shader computes it. ``contribution``
    is what the sample takes off the visibility.
    """

    pixel: tuple[int, int]  # (column, row), top row first
    status: str  # "ok", "background" or "invalid normal"
    position: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    bitangent: np.ndarray
    direction: np.ndarray  # (N, 3) eye space: the point turned into the normal's frame
    sample: np.ndarray  # (N, 3) eye space: p + radius direction
    sample_z: np.ndarray  # the eye z the depth test used (as the shader computes it)
    clip: np.ndarray
    window: np.ndarray
    texel: np.ndarray
    stored_z_nearest: np.ndarray
    stored_z_linear: np.ndarray
    on_screen: np.ndarray
    contribution: np.ndarray
    visibility: float
    interpolate: bool
    image_size: tuple[int, int] = (0, 0)  # (width, height) of the buffers

    @property
    def points(self) -> np.ndarray:
        """(N, 3) the pattern's points in the normal's frame (+z the normal)."""
        raise NotImplementedError

    @property
    def image_xy(self) -> np.ndarray:
        """(N, 2) float32: each sample's projected position (x, y) in pixels from the
        image's top-left corner (NaN where it is behind the camera)."""
        return np.stack([self.window[:, 0], np.float32(self.image_size[1]) - self.window[:, 1]],
                        axis=1)

    @property
    def sample_count(self) -> int:
        return len(self.points)

    @property
    def stored_z(self) -> np.ndarray:
        """The stored z the depth test used."""
        return self.stored_z_linear if self.interpolate else self.stored_z_nearest

    # a technique's own values in a sample's record: its point, its depth test, its verdict
    def point_record(self, i: int) -> dict:
        return {}

    def depth_record(self, i: int) -> dict:
        return {}

    def verdict_record(self, i: int) -> dict:
        return {}

    def records(self) -> list[dict]:
        """One plain dict per sample (for tables, CSV and JSON)."""
        return [{
            "index": i, **self.point_record(i),
            "direction": self.direction[i].tolist(),
            "sample": self.sample[i].tolist(),
            "image_xy": self.image_xy[i].tolist(),
            "texel": self.texel[i].tolist(),
            "stored_z_nearest": float(self.stored_z_nearest[i]),
            "stored_z_linear": float(self.stored_z_linear[i]),
            "sample_z": float(self.sample_z[i]), **self.depth_record(i),
            "on_screen": bool(self.on_screen[i]), **self.verdict_record(i),
            "contribution": float(self.contribution[i]),
        } for i in range(self.sample_count)]
