"""A replayed frame checked for self-consistency before any technique runs on it, so that
a wrong convention is caught instead of measured: the normals rebuilt from its depth
(gl/depth_normals.py) against its stored normals, the share of covered pixels whose normal
faces the camera, and the share of its depth piled against the near or the far plane.
When the frame as declared is implausible, the plausible alternatives (another depth kind,
the other row order, the other normal space, sign or handedness) are read too, and the one
line says what looks wrong and which declaration fits better.

The figures are taken on at most CHECK_PIXELS of the picture's middle (the decoding is
the whole frame's; only the rebuilt normals' statistics are on the crop)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .depth_normals import angles, rebuilt_normals

CHECK_PIXELS = 256 * 256
AGREE_DEGREES = 10.0  # the median angle between stored and rebuilt normals of a sane frame
FACING = 0.8  # at least this share of covered pixels faces the camera
PILED = 0.5  # at most this share within 5 % of the near or the far plane


@dataclass(frozen=True)
class Figures:
    """How a reading of a frame holds together."""

    angle: float | None  # median degrees, stored normals against rebuilt (None: no normals)
    facing: float  # share of covered pixels whose normal faces the camera
    near: float  # share of covered pixels within 5 % of the near plane
    far: float  # ... of the far plane
    covered: float  # share of pixels covered

    def plausible(self) -> bool:
        return (self.covered > 0 and (self.angle is None or self.angle <= AGREE_DEGREES)
                and self.facing >= FACING and self.near <= PILED and self.far <= PILED)

    def text(self) -> str:
        parts = []
        if self.angle is not None:
            parts.append(f"the rebuilt normals agree with the stored ones to {self.angle:.1f}°")
        parts.append(f"{100 * self.facing:.0f} % face the camera")
        return ", ".join(parts)


@dataclass(frozen=True)
class FrameCheck:
    """The frame as declared (``figures``) and, when implausible, ``problem``: one line."""

    figures: Figures
    problem: str | None = None
    better: str | None = None  # the declaration that fits better ("depth_kind = ...")


def _middle(a: np.ndarray, pixels: int = CHECK_PIXELS) -> np.ndarray:
    h, w = a.shape[:2]
    side_h = min(h, max(2, int(np.sqrt(pixels * h / w))))
    side_w = min(w, max(2, pixels // side_h))
    top, left = (h - side_h) // 2, (w - side_w) // 2
    return a[top:top + side_h, left:left + side_w]


def figures(position: np.ndarray, normal: np.ndarray | None, covered: np.ndarray,
            near: float, far: float) -> Figures:
    """The figures of one reading: eye-space points and normals (None: rebuilt, nothing to
    compare), the covered pixels, the camera's clip range."""
    share = float(covered.mean()) if covered.size else 0.0
    if not covered.any():
        return Figures(None, 0.0, 0.0, 0.0, 0.0)
    w = -position[..., 2][covered]
    near_share = float(np.mean(w <= near * 1.05 + 1e-12))
    far_share = float(np.mean(w >= far * 0.95))
    if normal is None:
        return Figures(None, 1.0, near_share, far_share, share)
    view = -position[covered]
    facing = float(np.mean(np.sum(normal[covered] * view, axis=-1) > 0))
    p, n, c = _middle(position), _middle(normal), _middle(covered)
    rebuilt = rebuilt_normals(p)
    usable = c & (np.linalg.norm(rebuilt, axis=-1) > 0) & (np.linalg.norm(n, axis=-1) > 0)
    angle = float(np.median(angles(rebuilt, n, usable))) if usable.any() else None
    return Figures(angle, facing, near_share, far_share, share)


def check(declared: Figures, alternatives: dict[str, Callable[[], Figures]],
          depth_name: str) -> FrameCheck:
    """The check of a frame read as declared; ``alternatives``: {the declaration in words
    ('depth_kind = "reversed_z"'): its reading's figures, made on demand}."""
    if declared.plausible():
        return FrameCheck(declared)
    wrong = []
    if declared.near > PILED:
        wrong.append(f"{100 * declared.near:.0f} % of covered pixels within 5 % of the near "
                     "plane")
    if declared.far > PILED:
        wrong.append(f"{100 * declared.far:.0f} % within 5 % of the far plane")
    if declared.angle is not None and declared.angle > AGREE_DEGREES:
        wrong.append(f"the normals rebuilt from the {depth_name} disagree with the stored ones "
                     f"by {declared.angle:.0f}° (median)")
    if declared.facing < FACING:
        wrong.append(f"only {100 * declared.facing:.0f} % of the normals face the camera")
    best_name, best = None, None
    for name, reading in alternatives.items():
        got = reading()
        if not got.plausible():
            continue
        if best is None or _score(got) < _score(best):
            best_name, best = name, got
    what = "; ".join(wrong) or "the frame does not hold together"
    if best is None:
        return FrameCheck(declared, f"the frame as declared looks wrong: {what}; no other "
                          "reading of its depth and normals fits better (check the [frame] "
                          "and [camera] keys)")
    return FrameCheck(declared, f"the frame as declared looks wrong: {what}; with {best_name} "
                      f"{best.text()}", best_name)


def _score(f: Figures) -> float:
    return (f.angle if f.angle is not None else 0.0) + 100.0 * (1.0 - f.facing) \
        + 100.0 * (f.near + f.far)


__all__ = ["AGREE_DEGREES", "CHECK_PIXELS", "Figures", "FrameCheck", "check", "figures"]
