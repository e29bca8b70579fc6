"""The user's visibility against the assignment's reference (the project's hemisphere pass
following the assignment's text, at the same rays, radius and g-buffer) and, where one is
given, the truth: RMSE, bias, the floor a choice of frame allows (gl/user/floor.py), the
difference map and the pixels that differ most. ``render --shader`` prints its lines; the
window's "Your shader" dock shows them, the map and the worst pixels as a list that selects
them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..capture import Capture
from .floor import Floor, reference_floor
from .technique import reference_settings

WORST = 10  # the worst pixels listed
FLOOR_PIXELS = 320 * 240  # the floor's g-buffer at most (floor_capture)
SPACING = 8  # pixels: each listed one this far (in x or y) from those listed before it


@dataclass(frozen=True)
class WorstPixel:
    column: int
    row: int
    yours: float
    reference: float

    @property
    def difference(self) -> float:
        return self.yours - self.reference


@dataclass(frozen=True)
class Diagnosis:
    """``name``'s visibility against the reference on ``covered`` pixels."""

    name: str
    covered: int
    rmse: float
    bias: float
    difference: np.ndarray  # (H, W) float32: yours - reference, NaN where not covered
    worst: tuple[WorstPixel, ...]
    floor: Floor | None = None
    truth: tuple[tuple[str, float, float], ...] = ()  # (what, RMSE, bias) against the truth

    def summary(self) -> str:
        return (f"{self.name} against the assignment's reference (the hemisphere pass as "
                f"the text asks, the same rays and radius): RMSE {self.rmse:.4f}, bias "
                f"{self.bias:+.4f}")

    def judgement(self) -> str | None:
        """The floor and the user's figures set against it, in words; None without it."""
        if self.floor is None:
            return None
        return f"the floor: {self.floor.text()}; {self.name}: " \
               f"{self.floor.judge(self.rmse, self.bias)}"

    def lines(self) -> list[str]:
        lines = [self.summary()]
        judgement = self.judgement()
        if judgement is not None:
            lines.append(judgement)
        lines.append("worst pixels (column, row: yours, reference): " + "; ".join(
            f"({w.column}, {w.row}): {w.yours:.3f}, {w.reference:.3f}" for w in self.worst))
        lines.extend(f"{what} against the truth: RMSE {rmse:.4f}, bias {bias:+.4f}"
                     for what, rmse, bias in self.truth)
        return lines


def _stats(diff: np.ndarray) -> tuple[float, float]:
    return float(np.sqrt(np.mean(diff ** 2))), float(np.mean(diff))


def _worst_places(magnitude: np.ndarray, count: int) -> list[tuple[int, int]]:
    """(row, column) of the ``count`` largest values >= 0, largest first, each at least
    SPACING pixels (in x or y) from those taken before it: a blotch is one place, not ten
    neighbours."""
    left = np.array(magnitude, np.float64)
    taken: list[tuple[int, int]] = []
    while len(taken) < count:
        r, c = (int(i) for i in np.unravel_index(int(np.argmax(left)), left.shape))
        if left[r, c] < 0:
            break
        taken.append((r, c))
        left[max(r - SPACING + 1, 0):r + SPACING, max(c - SPACING + 1, 0):c + SPACING] = -1.0
    return taken


def diagnose(visibility: np.ndarray, reference: np.ndarray, foreground: np.ndarray,
             name: str, *, floor: Floor | None = None, truth: np.ndarray | None = None,
             worst: int = WORST) -> Diagnosis | None:
    """The diagnosis of ``visibility`` (H, W) against ``reference`` on the ``foreground``
    pixels where both are finite; None when there is no such pixel."""
    diff = np.asarray(visibility, np.float64) - np.asarray(reference, np.float64)
    covered = np.asarray(foreground, bool) & np.isfinite(diff)
    if not covered.any():
        return None
    rmse, bias = _stats(diff[covered])
    pixels = tuple(WorstPixel(c, r, float(visibility[r, c]), float(reference[r, c]))
                   for r, c in _worst_places(np.where(covered, np.abs(diff), -1.0), worst))
    against = ()
    if truth is not None:
        against = tuple((what, *_stats((np.asarray(values, np.float64) - truth)[covered]))
                        for what, values in ((name, visibility), ("the reference", reference)))
    return Diagnosis(name, int(covered.sum()), rmse, bias,
                     np.where(covered, diff, np.nan).astype(np.float32), pixels, floor, against)


def reference_run(pipeline, *, floor: bool = True) -> tuple[np.ndarray, Floor | None]:
    """The reference of the user's frame ``pipeline`` rendered last (its settings the
    user's technique): the hemisphere pass as the assignment asks, with that frame's rays,
    and the floor on its g-buffer (``floor``). The pipeline's settings and pattern are
    given back; its buffers hold the reference's visibility until it renders again."""
    frame = pipeline.last_frame
    rays = np.asarray(frame.pattern["rays"], np.float32)
    settings, override = pipeline.settings, pipeline.pattern_override
    position, normal = pipeline.read("position"), pipeline.read("normal")
    try:
        pipeline.pattern_override = {"rays": rays}
        pipeline.settings = reference_settings(settings)
        pipeline.render(("visibility",), force=True)
        reference = pipeline.read("visibility")
    finally:
        pipeline.settings, pipeline.pattern_override = settings, override
    spread = None
    if floor:
        spread = reference_floor(pipeline.ctx, floor_capture(
            position, normal, np.asarray(frame.projection, np.float64)), rays, settings.radius)
    return reference, spread


def floor_capture(position: np.ndarray, normal: np.ndarray, projection: np.ndarray,
                  pixels: int = FLOOR_PIXELS) -> Capture:
    """The g-buffer the floor is measured on: the frame's own, or every k-th texel of it
    (the centre one of each k x k block) where it holds more than ``pixels``. The floor is
    a statistic of the frame (how far the reference moves when its frame turns), not a
    picture: at the framework's 1280x962 the whole frame took 10 s, a window's wait."""
    h, w = position.shape[:2]
    k = max(1, math.ceil(math.sqrt(w * h / pixels)))
    start = k // 2
    return Capture(np.ascontiguousarray(position[start::k, start::k, :3]),
                   np.ascontiguousarray(normal[start::k, start::k, :3]), projection)


__all__ = ["FLOOR_PIXELS", "SPACING", "WORST", "Diagnosis", "WorstPixel", "diagnose",
           "floor_capture", "reference_run"]
