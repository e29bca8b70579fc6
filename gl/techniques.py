"""The AO techniques: what each one is made of, and the registry the pipeline, the bench,
the references and the window ask.

A technique is a unit: one pass class (gl/passes/<name>.py) with one shader file
(shaders/<name>.glsl), one CPU twin (gl/twin/<name>.py) and one entry here. Its pass writes
the ``visibility`` buffer that the final image is multiplied by; its twin computes the same
in numpy (whole frames, and every sample of one pixel for the pixel inspector); its
converged reference is its own algorithm at a high setting; the ray-traced truth
(gl/references.py) is shared by all.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .passes.base import Pass
from .passes.gtao import GtaoFloorPass, GtaoPass
from .passes.hemisphere import HemisphereFloorPass, HemispherePass
from .rays import sample_rays
from .settings import SSAOSettings
from .twin import gtao as gtao_twin
from .twin import hemisphere as hemisphere_twin


@dataclass(frozen=True)
class Technique:
    """One AO technique.

    Every callable takes the g-buffers as ``Pipeline.read`` gives them (position, normal:
    (H, W, 3) float32, eye space, top row first), the projection (clip = P @ (x, y, z, 1)),
    the settings, and the frame's sample set (``FrameState.rays``; None: from the
    settings).
    """

    name: str
    title: str
    pass_type: type[Pass]  # writes "visibility"
    floor_type: type[Pass]  # the same texel fetches and no other work (the bench's floor)
    visibility: Callable[..., np.ndarray]  # (..., settings, samples) -> (H, W) float32
    inspect: Callable[..., object]  # (..., settings, samples, pixel) -> an inspection
    converged: Callable[..., np.ndarray]  # (..., settings, quality) -> (H, W) float32
    converged_quality: int  # the converged reference's default sample count
    samples_per_pixel: Callable[[SSAOSettings], int]  # depth samples a pixel reads
    quality_text: Callable[[int], str]  # its converged reference at a quality, in words


def _hemisphere_rays(settings: SSAOSettings, rays) -> np.ndarray:
    if rays is not None:
        return np.asarray(rays, dtype=np.float32)
    return sample_rays(settings.ray_count, settings.distribution, settings.seed)


def _hemisphere_visibility(position, normal, projection, settings: SSAOSettings, rays=None,
                           *, progress=None, cancel=None) -> np.ndarray:
    return hemisphere_twin.hemisphere_visibility(
        position, normal, projection, _hemisphere_rays(settings, rays), settings.radius,
        settings.cosine, settings.interpolate, interleave=settings.interleave,
        progress=progress, cancel=cancel)


def _hemisphere_inspect(position, normal, projection, settings: SSAOSettings, rays,
                        pixel: tuple[int, int]):
    return hemisphere_twin.inspect_pixel(
        position, normal, projection, _hemisphere_rays(settings, rays), settings.radius,
        pixel, cosine=settings.cosine, interpolate=settings.interpolate,
        interleave=settings.interleave)


def _hemisphere_converged(position, normal, projection, settings: SSAOSettings,
                          quality: int | None = None, *, progress=None,
                          cancel=None) -> np.ndarray:
    # without interleaving: the converged result is the plain algorithm's limit
    return hemisphere_twin.converged_visibility(
        position, normal, projection, settings.radius, settings.cosine, settings.interpolate,
        quality or hemisphere_twin.CONVERGED_RAYS, progress=progress, cancel=cancel)


HEMISPHERE = Technique(
    name="hemisphere",
    title="hemisphere rays (the assignment's SSAO)",
    pass_type=HemispherePass,
    floor_type=HemisphereFloorPass,
    visibility=_hemisphere_visibility,
    inspect=_hemisphere_inspect,
    converged=_hemisphere_converged,
    converged_quality=hemisphere_twin.CONVERGED_RAYS,
    samples_per_pixel=lambda settings: settings.ray_count,
    quality_text=lambda q: f"{q} {hemisphere_twin.CONVERGED_DISTRIBUTION} rays",
)


def _gtao_visibility(position, normal, projection, settings: SSAOSettings, samples=None,
                     *, progress=None, cancel=None) -> np.ndarray:
    return gtao_twin.gtao_visibility(position, normal, projection, settings,
                                     progress=progress, cancel=cancel)


def _gtao_inspect(position, normal, projection, settings: SSAOSettings, samples,
                  pixel: tuple[int, int]):
    return gtao_twin.inspect_pixel(position, normal, projection, settings, pixel)


GTAO = Technique(
    name="gtao",
    title="GTAO (horizon-based, Jimenez et al. 2016)",
    pass_type=GtaoPass,
    floor_type=GtaoFloorPass,
    visibility=_gtao_visibility,
    inspect=_gtao_inspect,
    converged=gtao_twin.converged_visibility,  # quality: slices = steps
    converged_quality=gtao_twin.CONVERGED_SLICES,
    samples_per_pixel=lambda settings: 2 * settings.slices * settings.steps,
    quality_text=lambda q: f"{q}x{q} GTAO",
)

TECHNIQUES: dict[str, Technique] = {t.name: t for t in (HEMISPHERE, GTAO)}
DEFAULT_TECHNIQUE = SSAOSettings().technique


def technique(name: str) -> Technique:
    """The registered technique called ``name``; ValueError naming the known ones."""
    try:
        return TECHNIQUES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown AO technique {name!r} (expected one of "
                         f"{', '.join(TECHNIQUES)})") from None
