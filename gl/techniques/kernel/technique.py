"""The kernel SSAO (Crytek 2007, as John Chapman's 2013 tutorial, LearnOpenGL's SSAO chapter
and three.js's SSAOPass write it): a kernel of offsets inside the normal-oriented
hemisphere, crowded near the pixel; a sample is occluded where the stored surface is at
least a bias in front of it, weighted by a range check (pass passes.py, shader
shaders/kernel/kernel.glsl, twin twin.py, pattern pattern.py, parameters params.py; the point
sampling it shares with the hemisphere: gl/techniques/points).
Its noise (a 4x4 tile of random rotation vectors) and the 4x4 box blur are the shared
``interleave`` toggle."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...views import BACKGROUND, OFF_SCREEN, Figure3D, Overlay, SampleKind, rays_to
from ..base import BenchAxis, ConvergedReference, Technique
from . import pattern as kernels
from . import twin
from .params import PARAMETERS
from .passes import KernelFloorPass, KernelPass

LOCAL_COLOR = (0.35, 0.7, 1.0, 1.0)  # the offsets in their own frame, no pixel
OCCLUDED = SampleKind("occluded", (230, 40, 40),
                      "the stored surface is at or in front of it by the bias, within the "
                      "radius of the pixel's depth: it takes off a whole sample")
FADED = SampleKind("faded", (255, 160, 40),
                   "occluded, but the stored surface is farther than the radius from the "
                   "pixel's depth: the range check takes off less than a whole sample")
OPEN = SampleKind("open", (40, 200, 70),
                  "the stored surface lies behind it (or in front by less than the bias)")


class Kernel(Technique):
    name = PARAMETERS.key
    title = "kernel SSAO (LearnOpenGL / Crytek)"
    short = "kernel"
    parameters = PARAMETERS
    pass_type = KernelPass
    floor_type = KernelFloorPass
    # not cosine-weighted: every offset counts 1 (times its range check)
    reads = ("interpolate", "interleave")
    labels: ClassVar = {"interleave": "noise (4×4 random rotation vectors) and 4×4 box blur"}
    blur = "box"
    stepped = "samples"
    bench_axes = (
        BenchAxis("--kernel-samples", ("samples",),
                  ((4,), (8,), (16,), (32,), (64,), (128,)), "kernel: samples per pixel"),
    )
    # Sobol offsets of the kernel's own distribution: low-discrepancy, so the average
    # settles where random offsets wander (tests/test_kernel.py measures it)
    converged_reference = ConvergedReference(bench=kernels.CONVERGED_SAMPLES,
                                             window=kernels.CONVERGED_WINDOW, low=16,
                                             high=1 << 16, flag="--kernel-converged",
                                             unit="samples")
    kinds = (OCCLUDED, FADED, OPEN, BACKGROUND, OFF_SCREEN)
    plot_lines: ClassVar = {PARAMETERS.key: ((148, 103, 189), "kernel SSAO (samples)")}
    figure_label = "At the selected pixel (eye space, occluded in red, faded in orange)"
    point_tags = "samples"

    def samples_per_pixel(self, values) -> int:
        return values.samples

    def samples_text(self, values) -> str:
        return f"kernel {values.samples}"

    def tag(self, values) -> str:
        return f"kernel{values.samples}"

    def point_tag(self, values) -> str:
        return str(values.samples)

    def converged_text(self, quality: int) -> str:
        return f"{quality} Sobol kernel offsets"

    # --- computation ----------------------------------------------------------------------
    def pattern(self, settings, override=None) -> dict:
        # what its pass uploads: the kernel's offsets (local frame) and the noise vectors
        # of the 4x4 tile; a captured frame may bring either
        v = self.values(settings)
        override = override or {}
        offsets = kernels.check_offsets(override["offsets"]) if "offsets" in override \
            else kernels.kernel_offsets(v.samples, v.seed)
        noise = kernels.check_noise(override["noise"]) if "noise" in override \
            else kernels.noise_vectors(v.seed)
        return {"offsets": offsets, "noise": noise}

    def visibility(self, position, normal, projection, settings, pattern, *, progress=None,
                   cancel=None) -> np.ndarray:
        s = settings
        return twin.kernel_visibility(
            position, normal, projection, pattern["offsets"], pattern["noise"], s.radius,
            self.values(s).bias, s.interpolate, s.interleave, progress=progress,
            cancel=cancel)

    def inspect(self, position, normal, projection, settings, pattern, pixel):
        s = settings
        return twin.inspect_pixel(position, normal, projection, pattern["offsets"],
                                  pattern["noise"], s.radius, self.values(s).bias, pixel,
                                  interpolate=s.interpolate, noise_on=s.interleave)

    def converged(self, position, normal, projection, settings, quality=None, *,
                  progress=None, cancel=None) -> np.ndarray:
        # without noise: the converged result is the plain algorithm's limit
        s = settings
        return twin.converged_visibility(
            position, normal, projection, s.radius, self.values(s).bias, s.interpolate,
            quality or self.converged_reference.bench, progress=progress, cancel=cancel)

    # --- views --------------------------------------------------------------------------
    def sample_kinds(self, inspection) -> np.ndarray:
        i = inspection
        with np.errstate(invalid="ignore"):
            background = i.on_screen & ~(i.stored_z < 0)
        kinds = np.where(i.occluded, OCCLUDED.name, OPEN.name).astype(object)
        kinds[i.occluded & (i.range_weight < 1)] = FADED.name
        kinds[background] = BACKGROUND.name
        kinds[~i.on_screen] = OFF_SCREEN.name
        return kinds

    def near_ties(self, inspection, settings, tolerance: float) -> np.ndarray:
        # the depth test decided within rounding: stored z against sample z + bias
        i = inspection
        stored = i.stored_z
        with np.errstate(invalid="ignore"):
            scale = np.maximum(1.0, np.abs(stored))
            close = np.abs(stored - i.threshold) <= tolerance * scale
        return np.nonzero(i.on_screen & (stored < 0) & close)[0]

    def pixel_summary(self, inspection, settings) -> str:
        i = inspection
        occluded = int(np.count_nonzero(i.occluded))
        faded = int(np.count_nonzero(i.occluded & (i.range_weight < 1)))
        return f"{occluded} of {i.sample_count} occluded, {faded} faded"

    def overlay(self, inspection, kinds) -> Overlay:
        return Overlay(markers=[(c + 0.5, r + 0.5, str(k)) for (c, r), k
                                in zip(inspection.texel, kinds, strict=True) if c >= 0])

    def pattern_figure(self, settings, pattern) -> Figure3D:
        offsets = np.asarray(pattern["offsets"], dtype=np.float64)
        colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(offsets), 1))
        n = len(offsets)
        mean = float(np.linalg.norm(offsets, axis=1).mean())
        return Figure3D(points=offsets, point_colors=colors, rays=rays_to(offsets),
                        caption=f"{n} kernel offsets inside the unit hemisphere (seed "
                        f"{self.values(settings).seed}): a random direction times a "
                        f"random length times lerp(0.1, 1, (i/{n})²); mean length "
                        f"{mean:.3f}")

    def pixel_figure(self, probe) -> Figure3D:
        i = probe.inspection
        basis = np.stack([i.tangent, i.bitangent, i.normal], axis=1).astype(np.float64)
        points = i.direction.astype(np.float64)  # (s - p) / radius, eye space
        colors = np.array([self.kind(k).rgba() for k in probe.kinds], dtype=np.float32)
        gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
        return Figure3D(points=points, point_colors=colors.reshape(-1, 4),
                        rays=rays_to(points), basis=basis, camera="pixel",
                        pixel_text=f"pixel {probe.pixel}: "
                        f"{self.pixel_summary(i, probe.settings)}; visibility CPU "
                        f"{i.visibility:.6f}, GPU {gpu}")


KERNEL = Kernel()
