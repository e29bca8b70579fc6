"""GTAO, horizon-based AO (Jimenez et al. 2016, as Intel's XeGTAO ships it): per pixel,
slices (screen directions) with steps both ways; the cosine-weighted visible arc between
the two horizons of each slice, in closed form (pass passes.py, shader
shaders/gtao/gtao.glsl, twin twin.py, parameters params.py; the slices family, which the
bitmask shares: gl/techniques/slices)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...views import BACKGROUND, OFF_SCREEN, Figure3D
from ..base import BenchAxis, ConvergedReference
from ..slices.technique import (
    BEYOND,
    COUNTS,
    HORIZON,
    SliceTechnique,
    degrees_text,
    slice_arc,
    slice_figure,
    slice_kinds,
    slices_pattern_figure,
)
from . import twin
from .params import PARAMETERS
from .passes import GtaoFloorPass, GtaoPass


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
                     f"γ {degrees_text(i.gamma[k])} · horizons {degrees_text(i.horizon[k, 0])} "
                     f"(−d), {degrees_text(i.horizon[k, 1])} (+d) · visibility "
                     f"{float(i.slice_visibility[k]):.4f}")
    return lines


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
    # its continuous limit: a step at every pixel of each slice (gl/techniques/gtao/twin.py)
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
