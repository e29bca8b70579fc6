"""What the techniques that march slices and steps declare alike (GTAO's entry and the
visibility bitmask's, gl/techniques/gtao and gl/techniques/bitmask): the kinds of their
steps, a slice's circle and arcs in eye space, the hemisphere dock's figures, the
viewport's markers along the slice lines, and ``SliceTechnique``, their common entry."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...basis import duff_basis
from ...views import BACKGROUND, OFF_SCREEN, Figure3D, Overlay, SampleKind, segments_of
from ..base import Technique
from .constants import slice_directions, slice_rotations, step_fractions

LOCAL_COLOR = (0.35, 0.7, 1.0, 1.0)
HORIZON = SampleKind("horizon", (230, 40, 40), "the step that sets its side's horizon: it "
                     "bounds the visible arc")
COUNTS = SampleKind("counts", (255, 160, 40), "within the radius, on a surface, but below "
                    "its side's horizon")
BEYOND = SampleKind("beyond radius", (40, 200, 70), "on a surface farther from the pixel's "
                    "point than the radius: it occludes nothing")
# A slice's circle: the visible arc, the occluded parts of the normal's half-circle, the
# rest of the circle (behind the surface), the projected normal.
ARC_COLORS = {"visible": (0.16, 0.85, 0.3, 1.0), "occluded": (0.95, 0.2, 0.2, 1.0),
              "behind": (0.55, 0.55, 0.6, 0.35)}
NORMAL_COLOR = (1.0, 0.85, 0.2, 1.0)
ARC_POINTS = 96  # segments of a whole circle


def degrees_text(angle) -> str:
    return f"{np.degrees(float(angle)):+.1f}°"


def slice_arc(view: np.ndarray, along: np.ndarray, start: float, end: float,
              points: int | None = None) -> np.ndarray:
    """(N, 3) points of the unit circle in the plane of ``view`` and ``along``
    (orthonormal), cos(t) view + sin(t) along for t from ``start`` to ``end``."""
    n = points or max(2, int(np.ceil(abs(end - start) / (2 * np.pi) * ARC_POINTS)) + 1)
    t = np.linspace(start, end, n)
    return np.cos(t)[:, None] * view[None, :] + np.sin(t)[:, None] * along[None, :]


def slice_figure(technique: Technique, probe, planes: list[dict], extra_segments=(),
                 extra_colors=()) -> Figure3D:
    """A horizon technique's pixel in eye space (as the camera sees it): each slice's
    circle (``planes``, as ``slice_planes`` makes them; "visible" may be a list of arcs)
    and arcs, the projected normals, the steps' directions from the pixel's point as points
    coloured by their kinds."""
    i = probe.inspection
    n = np.asarray(i.normal, dtype=np.float64)
    tangent, bitangent = (np.asarray(b, dtype=np.float64) for b in duff_basis(n))
    segments, colors = list(extra_segments), list(extra_colors)
    for plane in planes:
        visible = plane["visible"]  # one arc (GTAO's), or a list of them (a bitmask's)
        for name, arcs in (("behind", plane["behind"]), ("occluded", plane["occluded"]),
                           ("visible", visible if isinstance(visible, list) else [visible])):
            for arc in arcs:
                seg = segments_of(arc)
                segments.append(seg)
                colors.append(np.tile(ARC_COLORS[name], (len(seg), 1)))
        segments.append(np.stack([np.zeros(3), plane["normal"]]))
        colors.append(np.tile(NORMAL_COLOR, (2, 1)))
    with np.errstate(invalid="ignore", divide="ignore"):
        e = i.point.astype(np.float64) - np.asarray(i.position, dtype=np.float64)[None]
        e /= np.linalg.norm(e, axis=1, keepdims=True)
    shown = np.all(np.isfinite(e), axis=1)
    point_colors = np.array([technique.kind(k).rgba() for k in probe.kinds[shown]],
                            dtype=np.float32).reshape(-1, 4)
    return Figure3D(
        points=e[shown], point_colors=point_colors,
        segments=np.concatenate(segments) if segments else np.zeros((0, 3)),
        segment_colors=np.concatenate(colors) if colors else np.zeros((0, 4)),
        basis=np.stack([tangent, bitangent, n], axis=1), camera="slices")


def slices_pattern_figure(slices: int, steps: int, caption: str) -> Figure3D:
    """Slices and steps in the local frame: each slice a line across the hemisphere's base
    (-d to +d), its steps as points along it (at their fraction of the radius)."""
    d = slice_directions(slices).astype(np.float64)
    f = step_fractions(steps).astype(np.float64)
    flat = np.concatenate([d, np.zeros((slices, 1))], axis=1)
    points = np.concatenate([sign * f[None, :, None] * flat[:, None, :]
                             for sign in (-1.0, 1.0)], axis=1).reshape(-1, 3)
    lines = np.stack([-flat, flat], axis=1).reshape(-1, 3)
    colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(points), 1))
    return Figure3D(points=points, point_colors=colors, rays=lines, caption=caption)


def slice_overlay(inspection, kinds) -> Overlay:
    """Each on-screen step at its own (fractional) position, and each slice as a line
    between its two farthest steps."""
    i = inspection
    xy = i.image_xy
    markers = [(float(x), float(y), str(k)) for (x, y), k, on
               in zip(xy, kinds, i.on_screen, strict=True) if on]
    last = np.arange(i.slices) * 2 * i.steps + i.steps - 1  # side -d's farthest
    lines = [(tuple(map(float, xy[a])), tuple(map(float, xy[a + i.steps]))) for a in last]
    return Overlay(markers=markers, lines=lines)


def slice_kinds(inspection, horizon_mask) -> np.ndarray:
    """The kinds of a horizon technique's steps: off screen, background, those that set or
    fill the visible arc's bounds (``horizon_mask``), those that count, those beyond."""
    i = inspection
    with np.errstate(invalid="ignore"):
        background = i.on_screen & ~(i.stored_z < 0)
    kinds = np.where(i.counts, COUNTS.name, BEYOND.name).astype(object)
    kinds[horizon_mask] = HORIZON.name
    kinds[background] = BACKGROUND.name
    kinds[~i.on_screen] = OFF_SCREEN.name
    return kinds


class SliceTechnique(Technique):
    """What the techniques that march slices and steps declare alike: the steps that e and
    E step, the sample count and the names of a setting, the pattern its pass uploads (the
    slices' screen directions, the steps' fractions of the projected radius, the
    interleaved slice rotations: constants.py), the viewport's markers along the slice
    lines."""

    labels: ClassVar = {"interleave": "interleaved slices (4×4 rotations) and blur"}
    stepped = "steps"
    point_tags = "slices x steps"

    def samples_per_pixel(self, values) -> int:
        return 2 * values.slices * values.steps

    def samples_text(self, values) -> str:
        return f"{self.short} {values.slices}x{values.steps}"

    def tag(self, values) -> str:
        return f"{self.name}{values.slices}x{values.steps}"

    def point_tag(self, values) -> str:
        return f"{values.slices}x{values.steps}"

    def pattern(self, settings, override=None) -> dict:
        v = self.values(settings)
        return {"directions": slice_directions(v.slices), "fractions": step_fractions(v.steps),
                "rotations": slice_rotations(v.slices)}

    def overlay(self, inspection, kinds) -> Overlay:
        return slice_overlay(inspection, kinds)
