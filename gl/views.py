"""What a technique asks the window's views to draw, as plain data (no Qt, no GL): the
kinds its samples come in and their colours, the markers and lines over the viewport, and
the 3D figure of the ray hemisphere dock. Each technique fills these from its pattern and
its pixel inspections (gl/techniques/<name>.py); the views draw whatever they are given.

Image positions are in pixels from the image's top-left corner (x right, y down), so that
texel (column c, row r) covers [c, c + 1] x [r, r + 1] and its centre is (c + 0.5, r + 0.5).
3D figures are in the dock's own frame: eye space (x right, y up, z towards the viewer) or
a local frame whose +z is the normal, as ``frame`` says.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Color = tuple[int, int, int]  # 0-255 RGB


@dataclass(frozen=True)
class SampleKind:
    """What a sample found ("blocked", "horizon", ...): its colour on the viewport's
    markers and the dock's points, and a short meaning for tooltips and legends."""

    name: str
    color: Color
    meaning: str

    def rgba(self, alpha: float = 1.0) -> tuple[float, float, float, float]:
        return (*(c / 255 for c in self.color), alpha)

    def pale(self, strength: float = 0.22) -> Color:
        """The colour on white, as a table row's background."""
        return tuple(round(255 - (255 - c) * strength) for c in self.color)


# Kinds every technique's samples can be besides its own.
OFF_SCREEN = SampleKind("off screen", (150, 150, 150), "off screen or behind the camera: "
                        "occludes nothing")
BACKGROUND = SampleKind("background", (150, 150, 150), "no surface stored at its texel: "
                        "occludes nothing")


@dataclass
class Overlay:
    """Over the viewport: ``markers`` (x, y, kind) at image positions, ``lines`` between two
    image positions (a slice's extent), drawn in ``line_color``."""

    markers: list[tuple[float, float, str]] = field(default_factory=list)
    lines: list[tuple[tuple[float, float], tuple[float, float]]] = field(default_factory=list)
    line_color: tuple[int, int, int, int] = (80, 170, 255, 200)


@dataclass
class Figure3D:
    """The ray hemisphere dock's picture. ``points`` (N, 3) coloured ``point_colors``
    (N, 4, 0-1 RGBA); ``rays`` line segments (2K, 3) in one faint colour (from the origin
    to each point, say); ``segments`` (2M, 3) with ``segment_colors`` (2M, 4) (arcs, the
    projected normals). ``basis`` (3x3, columns x, y, z) places the unit hemisphere's
    wireframe and the axes (identity: the local frame). ``camera`` is "local" (the
    hemisphere from above and aside), "pixel" (eye space as the camera sees it) or
    "slices" (eye space from aside). ``caption`` describes the pattern (three lines at
    most), ``pixel_text`` the selected pixel (two lines), ``legend`` the colours."""

    points: np.ndarray
    point_colors: np.ndarray
    rays: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    segment_colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    basis: np.ndarray = field(default_factory=lambda: np.eye(3))
    camera: str = "local"
    caption: str = ""
    pixel_text: str = ""
    legend: str = ""


def segments_of(polyline: np.ndarray) -> np.ndarray:
    """A polyline (N, 3) as line segments (2 (N - 1), 3)."""
    polyline = np.asarray(polyline, dtype=np.float64)
    if len(polyline) < 2:
        return np.zeros((0, 3))
    return np.stack([polyline[:-1], polyline[1:]], axis=1).reshape(-1, 3)


def rays_to(points: np.ndarray) -> np.ndarray:
    """Line segments from the origin to each point."""
    points = np.asarray(points, dtype=np.float64)
    if not len(points):
        return np.zeros((0, 3))
    return np.stack([np.zeros_like(points), points], axis=1).reshape(-1, 3)
