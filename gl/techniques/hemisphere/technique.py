"""The hemisphere technique, the assignment's SSAO: rays on the surface of the
normal-oriented hemisphere, projected; blocked where the stored surface is in front of the
sample (pass passes.py, shader shaders/hemisphere/hemisphere.glsl, twin twin.py,
parameters params.py; the point sampling it shares with the kernel: gl/techniques/points)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...rays import DISTRIBUTIONS, MAX_RAYS, interleave_rotations, sample_rays
from ...uniformity import RANDOM_DISTRIBUTIONS, uniformity
from ...views import BACKGROUND, OFF_SCREEN, Figure3D, Overlay, SampleKind, rays_to
from ..base import BenchAxis, ConvergedReference, Technique
from . import twin
from .params import PARAMETERS
from .passes import HemisphereFloorPass, HemispherePass

LOCAL_COLOR = (0.35, 0.7, 1.0, 1.0)  # the rays in their own frame, no pixel
UNBLOCKED = SampleKind("unblocked", (40, 200, 70), "nothing stored in front of it")
BLOCKED = SampleKind("blocked", (230, 40, 40),
                     "the surface stored at its texel is in front of it (stored z > sample z)")
# the plot colours of the distributions (matplotlib's tab10, as the bench has always drawn)
LINE_COLORS = {"uniform": (214, 39, 40), "hammersley": (31, 119, 180),
               "fibonacci": (44, 160, 44)}


def describe_uniformity(rays: np.ndarray, distribution: str) -> str:
    """How evenly the rays cover the hemisphere, in words (gl/uniformity.py)."""
    u = uniformity(rays)
    text = (f"{u.count} rays, {distribution}: mean z = {u.mean_z:.4f} "
            f"(area-uniform: {u.mean_z_expected} ± {u.mean_z_error:.4f})")
    if u.chi_square is None:
        text += "; too few rays for a chi-square"
    elif distribution in RANDOM_DISTRIBUTIONS:
        text += (f"; χ² = {u.chi_square:.1f} over {u.z_bins}×{u.phi_bins} equal-area bins "
                 f"(a random set: {u.dof} ± {u.chi_square_spread:.1f})")
    else:
        text += (f"; χ² = {u.chi_square:.1f} over {u.z_bins}×{u.phi_bins} bins: a "
                 f"low-discrepancy set is more even than random, χ² does not apply")
    return text


class Hemisphere(Technique):
    name = PARAMETERS.key
    title = "hemisphere rays (the assignment's SSAO)"
    short = "hemisphere rays"
    parameters = PARAMETERS
    pass_type = HemispherePass
    floor_type = HemisphereFloorPass
    labels: ClassVar = {"interleave": "interleaved rays (4×4 rotations) and blur"}
    stepped = "ray_count"
    bench_axes = (  # every ray count of every distribution, the distributions outermost
        BenchAxis("--distributions", ("distribution",), tuple((d,) for d in DISTRIBUTIONS),
                  "hemisphere: ray distributions"),
        BenchAxis("--rays", ("ray_count",), ((4,), (8,), (16,), (32,), (64,), (128,)),
                  "hemisphere: ray counts"),
    )
    # 4096 Fibonacci rays: their error falls like N^-0.78 against N^-0.52 for random rays (the
    # bench's curves, docs/pages/results/rays.md), so they leave a residual far below any
    # setting's error
    converged_reference = ConvergedReference(bench=twin.CONVERGED_RAYS, window=1024, low=16,
                                             high=1 << 16, flag="--converged-rays",
                                             unit="rays")
    kinds = (UNBLOCKED, BLOCKED, BACKGROUND, OFF_SCREEN)
    plot_lines: ClassVar = {d: (c, d) for d, c in LINE_COLORS.items()}
    figure_label = "At the selected pixel (eye space, blocked in red)"
    point_tags = "rays"

    def samples_per_pixel(self, values) -> int:
        return values.ray_count

    def samples_text(self, values) -> str:
        return f"{values.ray_count} {values.distribution} rays"

    def tag(self, values) -> str:
        return f"rays{values.ray_count}"

    def plot_line(self, values) -> str:
        return values.distribution

    def converged_text(self, quality: int) -> str:
        return f"{quality} {twin.CONVERGED_DISTRIBUTION} rays"

    # --- computation ----------------------------------------------------------------------
    def pattern(self, settings, override=None) -> dict:
        # what its pass uploads: the rays in the local frame, and the interleaved rotation
        # of each place in the 4x4 tile (gl/rays.py); a captured frame may bring its rays
        rotations = interleave_rotations()
        if override is not None and "rays" in override:
            rays = np.asarray(override["rays"], dtype=np.float32)
            if not (rays.ndim == 2 and rays.shape[1] == 3 and 1 <= len(rays) <= MAX_RAYS):
                raise ValueError(f"rays must have shape (N, 3) with 1 <= N <= {MAX_RAYS}, "
                                 f"got {rays.shape}")
            return {"rays": rays, "rotations": rotations}
        v = self.values(settings)
        return {"rays": sample_rays(v.ray_count, v.distribution, v.seed),
                "rotations": rotations}

    def visibility(self, position, normal, projection, settings, pattern, *, progress=None,
                   cancel=None) -> np.ndarray:
        s = settings
        return twin.hemisphere_visibility(
            position, normal, projection, pattern["rays"], s.radius, s.cosine, s.interpolate,
            interleave=s.interleave, own_texel=self.values(s).own_texel, progress=progress,
            cancel=cancel)

    def inspect(self, position, normal, projection, settings, pattern, pixel):
        s = settings
        return twin.inspect_pixel(position, normal, projection, pattern["rays"], s.radius,
                                  pixel, cosine=s.cosine, interpolate=s.interpolate,
                                  interleave=s.interleave,
                                  own_texel=self.values(s).own_texel)

    def converged(self, position, normal, projection, settings, quality=None, *,
                  progress=None, cancel=None) -> np.ndarray:
        # without interleaving: the converged result is the plain algorithm's limit
        s = settings
        return twin.converged_visibility(
            position, normal, projection, s.radius, s.cosine, s.interpolate,
            quality or self.converged_reference.bench, own_texel=self.values(s).own_texel,
            progress=progress, cancel=cancel)

    # --- views --------------------------------------------------------------------------
    def sample_kinds(self, inspection) -> np.ndarray:
        i = inspection
        with np.errstate(invalid="ignore"):
            background = i.on_screen & ~(i.stored_z < 0)
        kinds = np.where(i.blocked, BLOCKED.name, UNBLOCKED.name).astype(object)
        kinds[background] = BACKGROUND.name
        kinds[~i.on_screen] = OFF_SCREEN.name
        return kinds

    def near_ties(self, inspection, settings, tolerance: float) -> np.ndarray:
        # a depth test decided within rounding: sample z against the stored z
        i = inspection
        stored = i.stored_z
        with np.errstate(invalid="ignore"):
            scale = np.maximum(1.0, np.abs(stored))
            close = np.abs(i.sample[:, 2] - stored) <= tolerance * scale
        return np.nonzero(i.on_screen & (stored < 0) & close)[0]

    def pixel_summary(self, inspection, settings) -> str:
        return f"{int(np.count_nonzero(inspection.blocked))} of {inspection.sample_count} blocked"

    def overlay(self, inspection, kinds) -> Overlay:
        return Overlay(markers=[(c + 0.5, r + 0.5, str(k)) for (c, r), k
                                in zip(inspection.texel, kinds, strict=True) if c >= 0])

    def pattern_figure(self, settings, pattern) -> Figure3D:
        rays = np.asarray(pattern["rays"], dtype=np.float64)
        colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(rays), 1))
        return Figure3D(points=rays, point_colors=colors, rays=rays_to(rays),
                        caption=describe_uniformity(pattern["rays"],
                                                    self.values(settings).distribution))

    def pixel_figure(self, probe) -> Figure3D:
        i = probe.inspection
        basis = np.stack([i.tangent, i.bitangent, i.normal], axis=1).astype(np.float64)
        points = i.direction.astype(np.float64)
        colors = np.array([self.kind(k).rgba() for k in probe.kinds], dtype=np.float32)
        gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
        blocked = int(np.count_nonzero(i.blocked))
        return Figure3D(points=points, point_colors=colors.reshape(-1, 4),
                        rays=rays_to(points), basis=basis, camera="pixel",
                        pixel_text=f"pixel {probe.pixel}: {blocked} of {len(i.rays)} samples "
                        f"blocked; visibility CPU {i.visibility:.6f}, GPU {gpu}")


HEMISPHERE = Hemisphere()
