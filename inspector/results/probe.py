"""A pixel probe: the CPU twin's account of one pixel of a frame, every sample of it, next
to the value the GPU wrote there (and, when the frame has them, the references' values).
The pixel inspector, the ray hemisphere and the viewport's markers all show one probe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gl.settings import SSAOSettings
from gl.techniques import technique
from gl.twin.gtao import GtaoInspection
from gl.twin.hemisphere import HemisphereInspection

from .frame import Frame

# The CPU twin repeats the shader's float32 expressions in order, and the visibility
# is a float32 sum of at most 128 weights: beyond a few float32 ulps of 1 the two differ
# in a sample's outcome, not in rounding.
AGREEMENT_TOLERANCE = 1e-5
# A sample whose depth test is decided within this (relative) distance may come out the
# other way on the GPU, where a multiply and an add can be fused.
TIE_TOLERANCE = 1e-5
PROBE_BUFFERS = ("position", "normal", "visibility")


def pixel_text(pixel: tuple[int, int]) -> str:
    """A pixel as every part of the window names it: (x, y) = (column, row), counted from
    the image's top-left corner, with that convention said."""
    return f"pixel ({pixel[0]}, {pixel[1]}) from top-left"


# The kinds a sample can be, per technique (sample_kinds), in the order a legend lists them.
HEMISPHERE_KINDS = ("unblocked", "blocked", "background", "off screen")
GTAO_KINDS = ("horizon", "counts", "beyond radius", "background", "off screen")


def sample_kinds(inspection: HemisphereInspection | GtaoInspection) -> np.ndarray:
    """Per sample, what it found.

    Hemisphere rays: "off screen" (or behind the camera), "background" (no surface stored
    at its texel), "blocked" or "unblocked".

    GTAO steps: "off screen", "background", "horizon" (the step that sets its side's
    horizon), "counts" (within the radius, on a surface, but lower than the horizon) or
    "beyond radius" (on a surface, farther from the pixel's point than the radius: it does
    not occlude)."""
    stored = inspection.stored_z
    with np.errstate(invalid="ignore"):
        background = inspection.on_screen & ~(stored < 0)
    if isinstance(inspection, GtaoInspection):
        kinds = np.where(inspection.counts, "counts", "beyond radius").astype(object)
        kinds[inspection.sets_horizon] = "horizon"
    else:
        kinds = np.where(inspection.blocked, "blocked", "unblocked").astype(object)
    kinds[background] = "background"
    kinds[~inspection.on_screen] = "off screen"
    return kinds


@dataclass(frozen=True)
class PixelReferences:
    """The references' visibility at the probed pixel (inspector/results/references.py)."""

    converged: float
    raytraced: float
    converged_rays: int
    truth_rays: int
    converged_text: str  # what the converged reference is: "1024 fibonacci rays"


@dataclass(frozen=True)
class Probe:
    inspection: HemisphereInspection | GtaoInspection
    gpu_visibility: float | None  # None when the SSAO pass did not run (SSAO off)
    settings: SSAOSettings
    frame_version: int
    kinds: np.ndarray
    references: PixelReferences | None = None  # when references of this frame exist

    @property
    def pixel(self) -> tuple[int, int]:
        return self.inspection.pixel

    @property
    def cpu_visibility(self) -> float:
        return self.inspection.visibility

    @property
    def difference(self) -> float | None:
        if self.gpu_visibility is None:
            return None
        return abs(self.gpu_visibility - self.cpu_visibility)

    @property
    def agree(self) -> bool | None:
        """CPU and GPU visibility equal within AGREEMENT_TOLERANCE; None with SSAO off."""
        difference = self.difference
        return None if difference is None else difference <= AGREEMENT_TOLERANCE

    @property
    def technique(self) -> str:
        return self.settings.technique

    def near_ties(self) -> np.ndarray:
        """Indices of samples whose outcome is decided within float32 rounding: for the
        hemisphere rays, a depth test (sample z against stored z); for GTAO steps, the
        radius cutoff (distance against radius) or the horizon itself (a cosine within
        rounding of its side's largest)."""
        i = self.inspection
        stored = i.stored_z
        if isinstance(i, GtaoInspection):
            radius = float(self.settings.radius)
            with np.errstate(invalid="ignore"):
                surface = i.on_screen & (stored < 0)
                cutoff = np.abs(i.distance - radius) <= TIE_TOLERANCE * max(1.0, radius)
                # per (slice, side): the largest cosine among the counted steps
                k = i.steps
                cos = np.where(i.counts, i.sample_cos, -np.inf).reshape(-1, k)
                best = np.max(cos, axis=1, keepdims=True)
                close = (np.abs(cos - best) <= TIE_TOLERANCE) & np.isfinite(cos) \
                    & ~i.sets_horizon.reshape(-1, k)
            return np.nonzero(surface & (cutoff | close.ravel()))[0]
        with np.errstate(invalid="ignore"):
            scale = np.maximum(1.0, np.abs(stored))
            close = np.abs(i.sample[:, 2] - stored) <= TIE_TOLERANCE * scale
        return np.nonzero(i.on_screen & (stored < 0) & close)[0]


def probe_frame(frame: Frame, pixel: tuple[int, int],
                references: PixelReferences | None = None) -> Probe:
    """Inspect ``pixel`` (col, row; top row first) of a frame on the CPU, with the CPU twin
    of the frame's AO technique."""
    s = frame.settings
    inspection = technique(s.technique).inspect(
        frame.buffer("position"), frame.buffer("normal"), frame.projection, s, frame.rays,
        pixel)
    gpu = None  # the AO pass's own output: with interleaving, before the blur
    if frame.ssao_active:
        gpu = float(frame.buffer("visibility")[pixel[1], pixel[0]])
    return Probe(inspection, gpu, s, frame.version, sample_kinds(inspection), references)
