"""How far a radius reaches on screen: the share of a frame's covered pixels whose sample
disc (the radius projected at the pixel's depth) reaches past the picture's edge, where
every technique loses its samples (a screen-space method sees nothing there, and GTAO's
slices stop short). A radius set for a small object is a tenth of a building seen from
inside it; this says so."""

from __future__ import annotations

import numpy as np

# above this share of covered pixels the radius is called too large for the view
TOO_LARGE_SHARE = 0.5


def off_screen_share(position: np.ndarray, projection: np.ndarray, radius: float) -> float | None:
    """Of the covered pixels of an (H, W, 3+) eye-space position buffer (top row first,
    z < 0 in front, 0 for the background), the share whose disc of ``radius`` around the
    surface point, projected with ``projection`` (4x4, OpenGL clip), reaches past the
    picture's edge; None with no covered pixel."""
    z = np.asarray(position[..., 2], dtype=np.float64)
    covered = z < 0
    if not covered.any():
        return None
    height, width = z.shape
    depth = -z[covered]
    # half the picture is projection[i, i] at distance 1: pixels per unit at the depth
    reach_x = radius * projection[0, 0] * width / 2.0 / depth
    reach_y = radius * projection[1, 1] * height / 2.0 / depth
    rows, cols = np.nonzero(covered)
    x, y = cols + 0.5, rows + 0.5
    past = (x - reach_x < 0) | (x + reach_x > width) | (y - reach_y < 0) | (y + reach_y > height)
    return float(past.mean())


def of_scene(radius: float, scene_size: float, what: str = "the scene's size") -> str:
    """The radius against the scene's size, in words: "8% of the scene's size" (two
    figures), or "4e+05 times the scene's size" from ten times on (a percentage of 32
    digits says nothing)."""
    ratio = radius / scene_size
    if ratio >= 10:
        return f"{ratio:.2g} times {what}"
    percent = 100 * ratio
    return f"{percent:.2g}% of {what}" if percent < 10 else f"{percent:.0f}% of {what}"


def radius_note(radius: float, share: float | None, scene_size: float | None,
                smaller: str = "a smaller --radius") -> str | None:
    """A line when the radius is too large for the view (None when it is not); ``smaller``
    says how to make it smaller."""
    if share is None or share <= TOO_LARGE_SHARE:
        return None
    size = f", {of_scene(radius, scene_size)}" if scene_size else ""
    return (f"radius {radius:g}{size}: the samples of {share:.0%} of the pixels reach past "
            f"the picture's edge, where they see nothing; {smaller} suits this view")
