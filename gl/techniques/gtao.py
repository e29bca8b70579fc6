"""GTAO, horizon-based AO (Jimenez et al. 2016, as Intel's XeGTAO ships it): per pixel,
slices (screen directions) with steps both ways; the cosine-weighted visible arc between
the two horizons of each slice, in closed form (pass gl/passes/gtao.py, shader
shaders/gtao.glsl, twin gl/twin/gtao.py, parameters gl/params/gtao.py, the pattern and
constants shader and twin share gl/slices.py)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..basis import duff_basis
from ..params.gtao import PARAMETERS
from ..passes.gtao import GtaoFloorPass, GtaoPass
from ..slices import slice_directions, slice_rotations, step_fractions
from ..twin import gtao as twin
from ..views import BACKGROUND, OFF_SCREEN, Figure3D, Overlay, SampleKind, segments_of
from .base import BenchAxis, ConvergedReference, Technique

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


def _degrees(angle) -> str:
    return f"{np.degrees(float(angle)):+.1f}°"


def slice_arc(view: np.ndarray, along: np.ndarray, start: float, end: float,
              points: int | None = None) -> np.ndarray:
    """(N, 3) points of the unit circle in the plane of ``view`` and ``along``
    (orthonormal), cos(t) view + sin(t) along for t from ``start`` to ``end``."""
    n = points or max(2, int(np.ceil(abs(end - start) / (2 * np.pi) * ARC_POINTS)) + 1)
    t = np.linspace(start, end, n)
    return np.cos(t)[:, None] * view[None, :] + np.sin(t)[:, None] * along[None, :]


def slice_planes(inspection) -> list[dict]:
    """Per slice of a GTAO inspection, in eye space: ``along`` (the unit vector of the slice
    plane orthogonal to the view vector, towards +d), ``angles`` (a0, h1, h2, b0: the
    normal's half-circle and the horizons) and its arcs: ``visible`` (between the two
    horizons), ``occluded`` (the half-circle outside them: a list of arcs), ``behind`` (the
    rest of the circle) and ``normal`` (the projected normal, length L)."""
    i = inspection
    v = np.asarray(i.view, dtype=np.float64)
    out = []
    for k in range(len(i.direction)):
        d = np.array([float(i.direction[k, 0]), float(i.direction[k, 1]), 0.0])
        o = d - np.dot(d, v) * v
        o /= max(np.linalg.norm(o), 1e-12)
        a0, b0 = (float(x) for x in i.arc[k])
        h1, h2 = (float(x) for x in i.horizon[k])
        gamma, length = float(i.gamma[k]), float(i.normal_length[k])
        occluded = [slice_arc(v, o, a, b) for a, b in ((a0, h1), (h2, b0)) if b - a > 1e-6]
        behind = [slice_arc(v, o, a, b) for a, b in ((-np.pi, a0), (b0, np.pi)) if b - a > 1e-6]
        out.append({
            "along": o, "angles": (a0, h1, h2, b0),
            "visible": slice_arc(v, o, h1, h2) if h2 > h1 else np.zeros((0, 3)),
            "occluded": occluded, "behind": behind,
            "normal": length * (np.cos(gamma) * v + np.sin(gamma) * o),
        })
    return out


def slice_lines(inspection) -> list[str]:
    """One line per slice: its screen direction's angle, the projected normal's angle
    gamma, both horizons (side -d, side +d) in degrees from the view vector, and the
    slice's visibility."""
    i = inspection
    lines = []
    for k in range(len(i.direction)):
        dx, dy = (float(v) for v in i.direction[k])
        lines.append(f"slice {k}: direction {np.degrees(np.arctan2(dy, dx)):.1f}° · "
                     f"γ {_degrees(i.gamma[k])} · horizons {_degrees(i.horizon[k, 0])} "
                     f"(−d), {_degrees(i.horizon[k, 1])} (+d) · visibility "
                     f"{float(i.slice_visibility[k]):.4f}")
    return lines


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
    """What the techniques that march GTAO's slices and steps declare alike (GTAO's entry
    and the visibility bitmask's, gl/techniques/bitmask.py): the steps that e and E step,
    the sample count and the names of a setting, the pattern its pass uploads (the slices'
    screen directions, the steps' fractions of the projected radius, the interleaved slice
    rotations: gl/slices.py), the viewport's markers along the slice lines."""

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


class Gtao(SliceTechnique):
    name = PARAMETERS.key
    title = "GTAO (horizon-based, Jimenez et al. 2016)"
    short = "GTAO"
    parameters = PARAMETERS
    pass_type = GtaoPass
    floor_type = GtaoFloorPass
    peer_conventions = True  # XeGTAO's main pass does the same work

    def peer_counts(self, values) -> tuple[int, int]:
        return values.slices, values.steps

    def peer_aligned(self, settings, falloff_range: float):
        return self.configure(settings, falloff=falloff_range)

    bench_axes = (
        # slices x steps: 4 to 256 depth samples a pixel, as the default ray counts span
        BenchAxis("--gtao-settings", ("slices", "steps"), ((1, 2), (2, 4), (4, 8), (8, 16)),
                  "GTAO: slices x steps"),
        BenchAxis("--gtao-azimuth-weights", ("azimuth_weights",), ((False,),),
                  "GTAO: azimuth weights off, on or both (off,on)"),
    )
    # its continuous limit: a step at every pixel of each slice (gl/twin/gtao.py)
    converged_reference = ConvergedReference(
        bench=twin.CONVERGED_SLICES, window=32, low=2, high=256, flag="--gtao-converged",
        unit="slices, a step at every pixel of each")
    kinds = (HORIZON, COUNTS, BEYOND, BACKGROUND, OFF_SCREEN)
    plot_lines: ClassVar = {PARAMETERS.key: ((255, 127, 14), "GTAO (slices×steps)"),
                            f"{PARAMETERS.key} weighted": ((166, 86, 40),
                                                           "GTAO, azimuth-weighted")}
    figure_label = "At the selected pixel (eye space, occluded arcs red)"

    def converged_text(self, quality: int) -> str:
        return f"GTAO's limit, {quality} slices"

    def visibility(self, position, normal, projection, settings, pattern, *, progress=None,
                   cancel=None) -> np.ndarray:
        return twin.gtao_visibility(position, normal, projection, settings,
                                    progress=progress, cancel=cancel)

    def inspect(self, position, normal, projection, settings, pattern, pixel):
        return twin.inspect_pixel(position, normal, projection, settings, pixel)

    def plot_line(self, values) -> str:
        return f"{self.name} weighted" if values.azimuth_weights else self.name

    def converged(self, position, normal, projection, settings, quality=None, *,
                  progress=None, cancel=None) -> np.ndarray:
        return twin.converged_visibility(position, normal, projection, settings, quality,
                                         progress=progress, cancel=cancel)

    # --- views --------------------------------------------------------------------------
    def sample_kinds(self, inspection) -> np.ndarray:
        return slice_kinds(inspection, inspection.sets_horizon)

    def near_ties(self, inspection, settings, tolerance: float) -> np.ndarray:
        # the radius cutoff (distance against radius) or the horizon itself (a cosine within
        # rounding of its side's largest)
        i = inspection
        radius = float(settings.radius)
        with np.errstate(invalid="ignore"):
            surface = i.on_screen & (i.stored_z < 0)
            cutoff = np.abs(i.distance - radius) <= tolerance * max(1.0, radius)
            k = i.steps
            cos = np.where(i.counts, i.sample_cos, -np.inf).reshape(-1, k)
            best = np.max(cos, axis=1, keepdims=True)
            close = (np.abs(cos - best) <= tolerance) & np.isfinite(cos) \
                & ~i.sets_horizon.reshape(-1, k)
        return np.nonzero(surface & (cutoff | close.ravel()))[0]

    def pixel_summary(self, inspection, settings) -> str:
        i = inspection
        return (f"{self.samples_text(self.values(settings))}: {i.sample_count} steps, "
                f"{int(np.count_nonzero(i.sets_horizon))} set a horizon · "
                f"radius {i.pixel_radius:.1f} px")

    def pixel_lines(self, inspection) -> list[str]:
        return slice_lines(inspection)

    def export_fields(self, inspection) -> dict:
        i = inspection
        return {"slices": [
            {"slice": k, "direction": i.direction[k].tolist(), "gamma": float(i.gamma[k]),
             "normal_length": float(i.normal_length[k]), "horizon": i.horizon[k].tolist(),
             "arc": i.arc[k].tolist(), "visibility": float(i.slice_visibility[k])}
            for k in range(len(i.direction))]}

    def pattern_figure(self, settings, pattern) -> Figure3D:
        v = self.values(settings)
        return slices_pattern_figure(
            v.slices, v.steps,
            f"GTAO {v.slices} slices x {v.steps} steps: {self.samples_per_pixel(v)} depth "
            f"samples a pixel, slices every {180 / v.slices:g}° of the screen, steps at "
            f"((j + ½) / {v.steps})² of the radius on both sides")

    def pixel_figure(self, probe) -> Figure3D:
        i = probe.inspection
        figure = slice_figure(self, probe, slice_planes(i))
        horizons = int(np.count_nonzero(i.sets_horizon))
        gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
        setting = self.samples_text(self.values(probe.settings))
        figure.pixel_text = (f"pixel {probe.pixel}, {setting}: horizons on {horizons}/"
                             f"{2 * i.slices} sides; visibility CPU {i.visibility:.6f}, GPU "
                             f"{gpu}")
        return figure


GTAO = Gtao()
