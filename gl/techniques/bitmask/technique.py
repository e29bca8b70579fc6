"""The visibility bitmask (Therrien, Levesque, Gilet 2023, "Screen Space Indirect Lighting
with Visibility Bitmask", its AO): GTAO's slices and steps with a bitmask of sectors per
slice, each step occluding the sectors between its point and the point a thickness behind
it, so that light passes behind thin things (pass passes.py, shader
shaders/bitmask/bitmask.glsl, twin twin.py, parameters params.py; the slice march it shares
with GTAO: gl/techniques/slices, shaders/slices)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...views import BACKGROUND, OFF_SCREEN, Figure3D, SampleKind
from ..base import BenchAxis, ConvergedReference
from ..slices.technique import SliceTechnique, slice_arc, slice_figure, slices_pattern_figure
from . import twin
from .params import PARAMETERS, SECTORS, sector_offsets
from .passes import BitmaskFloorPass, BitmaskPass

OCCLUDES = SampleKind("occludes", (230, 40, 40), "marks sectors no nearer step of its slice "
                      "had marked")
SHADOWED = SampleKind("shadowed", (255, 160, 40), "marks only sectors nearer steps had "
                      "marked already")
NO_SECTOR = SampleKind("no sector", (120, 170, 230), "counts, but its interval covers no "
                       "sector of the normal's half circle (below it, or thinner than a "
                       "sector's sliver)")
BEYOND = SampleKind("beyond radius", (40, 200, 70), "on a surface farther from the pixel's "
                    "point than the radius: it occludes nothing")


def _degrees(angle) -> str:
    return f"{np.degrees(float(angle)):+.1f}°"


def sector_planes(inspection) -> list[dict]:
    """Per slice, in eye space, as gl/techniques/gtao/technique.py slice_planes: ``along``, the
    half circle's ``angles`` (a0, b0), its open sectors as ``visible`` arcs and occluded
    ones as ``occluded`` arcs, ``behind`` (the rest of the circle), ``normal``."""
    i = inspection
    v = np.asarray(i.view, dtype=np.float64)
    offsets = sector_offsets().astype(np.float64)
    out = []
    for k in range(len(i.direction)):
        d = np.array([float(i.direction[k, 0]), float(i.direction[k, 1]), 0.0])
        o = d - np.dot(d, v) * v
        o /= max(np.linalg.norm(o), 1e-12)
        gamma, length = float(i.gamma[k]), float(i.normal_length[k])
        edges = np.clip(gamma + offsets, -np.pi, np.pi)
        visible, occluded = [], []
        for s in range(SECTORS):
            a, b = edges[s], edges[s + 1]
            if b - a > 1e-9:
                arc = slice_arc(v, o, a, b, points=3)
                (occluded if (int(i.mask[k]) >> s) & 1 else visible).append(arc)
        a0, b0 = (float(x) for x in i.arc[k])
        behind = [slice_arc(v, o, a, b) for a, b in ((-np.pi, a0), (b0, np.pi)) if b - a > 1e-6]
        out.append({"along": o, "angles": (a0, b0), "visible": visible, "occluded": occluded,
                    "behind": behind,
                    "normal": length * (np.cos(gamma) * v + np.sin(gamma) * o)})
    return out


class Bitmask(SliceTechnique):
    name = PARAMETERS.key
    title = "visibility bitmask (Therrien et al. 2023)"
    short = "bitmask"
    parameters = PARAMETERS
    pass_type = BitmaskPass
    floor_type = BitmaskFloorPass
    bench_axes = (
        BenchAxis("--bitmask-settings", ("slices", "steps"),
                  ((1, 2), (2, 4), (4, 8), (8, 16)), "bitmask: slices x steps"),
        BenchAxis("--bitmask-thickness", ("thickness",), ((PARAMETERS["thickness"].default,),),
                  "bitmask: thicknesses"),
    )
    converged_reference = ConvergedReference(
        bench=twin.CONVERGED_SLICES, window=16, low=2, high=256, flag="--bitmask-converged",
        unit="slices, a step at every pixel of each")
    kinds = (OCCLUDES, SHADOWED, NO_SECTOR, BEYOND, BACKGROUND, OFF_SCREEN)
    # a line per thickness, named by it (a bench may hold several): the default's in the
    # technique's colour
    plot_lines: ClassVar = {f"bitmask t{PARAMETERS['thickness'].default:g}":
                            ((23, 190, 207), "bitmask (slices×steps)")}
    figure_label = "At the selected pixel (eye space, occluded sectors red)"

    def converged_text(self, quality: int) -> str:
        return f"the bitmask's limit, {quality} slices"

    def plot_line(self, values) -> str:
        return f"{self.name} t{values.thickness:g}"

    def visibility(self, position, normal, projection, settings, pattern, *, progress=None,
                   cancel=None) -> np.ndarray:
        return twin.bitmask_visibility(position, normal, projection, settings,
                                       progress=progress, cancel=cancel)

    def inspect(self, position, normal, projection, settings, pattern, pixel):
        return twin.inspect_pixel(position, normal, projection, settings, pixel)

    def converged(self, position, normal, projection, settings, quality=None, *,
                  progress=None, cancel=None) -> np.ndarray:
        return twin.converged_visibility(position, normal, projection, settings, quality,
                                         progress=progress, cancel=cancel)

    # --- views --------------------------------------------------------------------------
    def sample_kinds(self, inspection) -> np.ndarray:
        i = inspection
        with np.errstate(invalid="ignore"):
            background = i.on_screen & ~(i.stored_z < 0)
        marks = i.end > i.start
        kinds = np.where(i.counts, NO_SECTOR.name, BEYOND.name).astype(object)
        kinds[i.counts & marks] = SHADOWED.name
        kinds[i.counts & (i.new_bits > 0)] = OCCLUDES.name
        kinds[background] = BACKGROUND.name
        kinds[~i.on_screen] = OFF_SCREEN.name
        return kinds

    def near_ties(self, inspection, settings, tolerance: float) -> np.ndarray:
        # the radius cutoff, or an interval's end within rounding of a sector boundary
        i = inspection
        radius = float(settings.radius)
        with np.errstate(invalid="ignore"):
            surface = i.on_screen & (i.stored_z < 0)
            cutoff = np.abs(i.distance - radius) <= tolerance * max(1.0, radius)
            gamma = np.repeat(i.gamma, 2 * i.steps)
            edge = np.zeros(len(i.front), dtype=bool)
            for angle in (i.front, i.back):
                u = ((angle - gamma) + np.pi / 2) / np.pi * SECTORS
                edge |= np.abs(u - np.round(u)) <= tolerance * SECTORS * 10
        return np.nonzero(surface & (cutoff | edge))[0]

    def pixel_summary(self, inspection, settings) -> str:
        i = inspection
        v = self.values(settings)
        marking = int(np.count_nonzero(i.new_bits > 0))
        return (f"{self.samples_text(v)}, thickness {v.thickness:g}: {i.sample_count} steps, "
                f"{marking} occlude new sectors · radius {i.pixel_radius:.1f} px")

    def pixel_lines(self, inspection) -> list[str]:
        i = inspection
        lines = []
        for k in range(len(i.direction)):
            dx, dy = (float(x) for x in i.direction[k])
            lines.append(f"slice {k}: direction {np.degrees(np.arctan2(dy, dx)):.1f}° · "
                         f"γ {_degrees(i.gamma[k])} · −d {twin.mask_text(int(i.mask[k]))} +d "
                         f"· visibility {float(i.slice_visibility[k]):.4f}")
        return lines

    def export_fields(self, inspection) -> dict:
        i = inspection
        return {"slices": [
            {"slice": k, "direction": i.direction[k].tolist(), "gamma": float(i.gamma[k]),
             "normal_length": float(i.normal_length[k]), "mask": twin.mask_text(int(i.mask[k])),
             "mask_bits": int(i.mask[k]), "arc": i.arc[k].tolist(),
             "visibility": float(i.slice_visibility[k])} for k in range(len(i.direction))],
            "sectors": SECTORS, "thickness": i.thickness}

    def pattern_figure(self, settings, pattern) -> Figure3D:
        v = self.values(settings)
        return slices_pattern_figure(
            v.slices, v.steps,
            f"bitmask {v.slices} slices x {v.steps} steps, {SECTORS} sectors a slice, "
            f"thickness {v.thickness:g}: {self.samples_per_pixel(v)} depth samples a pixel, "
            f"steps at ((j + ½) / {v.steps})² of the radius on both sides")

    def pixel_figure(self, probe) -> Figure3D:
        i = probe.inspection
        figure = slice_figure(self, probe, sector_planes(i))
        occluded = sum(bin(int(m)).count("1") for m in i.mask)
        gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
        setting = self.samples_text(self.values(probe.settings))
        figure.pixel_text = (f"pixel {probe.pixel}, {setting}: {occluded} of "
                             f"{SECTORS * i.slices} sectors occluded; visibility CPU "
                             f"{i.visibility:.6f}, GPU {gpu}")
        return figure


BITMASK = Bitmask()
