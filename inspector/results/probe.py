"""A pixel probe: the CPU twin's account of one pixel of a frame, every sample of it, next
to the value the GPU wrote there (and, when the frame has them, the references' values).
The pixel inspector, the ray hemisphere and the viewport's markers all show one probe; what
each shows of it the frame's technique declares (gl/techniques)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gl.settings import SSAOSettings
from gl.techniques import Technique, technique

from .frame import Frame

# The CPU twin repeats the shader's float32 expressions in order, and the visibility
# is a float32 sum of at most 128 weights: beyond a few float32 ulps of 1 the two differ
# in a sample's outcome, not in rounding.
AGREEMENT_TOLERANCE = 1e-5
# A sample whose outcome is decided within this (relative) distance may come out the
# other way on the GPU, where a multiply and an add can be fused.
TIE_TOLERANCE = 1e-5
PROBE_BUFFERS = ("position", "normal", "visibility")


def pixel_text(pixel: tuple[int, int]) -> str:
    """A pixel as every part of the window names it: (x, y) = (column, row), counted from
    the image's top-left corner, with that convention said."""
    return f"pixel ({pixel[0]}, {pixel[1]}) from top-left"


@dataclass(frozen=True)
class PixelReferences:
    """The references' visibility at the probed pixel (inspector/results/references.py)."""

    converged: float
    raytraced: float
    converged_rays: int
    truth_rays: int
    converged_text: str  # what the converged reference is: "1024 fibonacci rays"
    truth_title: str = "ray-traced truth"  # or a replayed frame's AO pass (references.py)


@dataclass(frozen=True)
class Probe:
    inspection: object  # the technique's inspection of the pixel (gl/techniques/<name>/twin.py)
    gpu_visibility: float | None  # None when the SSAO pass did not run (SSAO off)
    settings: SSAOSettings
    frame_version: int
    kinds: np.ndarray  # per sample, its kind's name (the technique's ``kinds``)
    references: PixelReferences | None = None  # when references of this frame exist
    # a user's shader: its verdict ray by ray (each ray alone through it) set beside the
    # reference's at its best turn of the frame (gl/user/reference.py: TurnMatch)
    user_match: object | None = None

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

    @property
    def spec(self) -> Technique:
        """The technique that made the inspection (what the views draw of it)."""
        return technique(self.settings.technique)

    def near_ties(self) -> np.ndarray:
        """Indices of samples whose outcome is decided within float32 rounding (the
        technique says which: a depth test, a radius cutoff, a horizon)."""
        return self.spec.near_ties(self.inspection, self.settings, TIE_TOLERANCE)


def probe_frame(frame: Frame, pixel: tuple[int, int],
                references: PixelReferences | None = None) -> Probe:
    """Inspect ``pixel`` (col, row; top row first) of a frame on the CPU, with the CPU twin
    of the frame's AO technique."""
    s = frame.settings
    spec = technique(s.technique)
    inspection = spec.inspect(frame.buffer("position"), frame.buffer("normal"),
                              frame.projection, s, frame.pattern, pixel)
    gpu = None  # the AO pass's own output: with interleaving, before the blur
    if frame.ssao_active:
        gpu = float(frame.buffer("visibility")[pixel[1], pixel[0]])
    return Probe(inspection, gpu, s, frame.version, spec.sample_kinds(inspection), references)
