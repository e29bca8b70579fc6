"""The pixel probe: the CPU reference's account of the selected pixel, next to the value
the GPU wrote there. The pixel inspector, the ray hemisphere and the viewport's markers
all show the same probe.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from PySide6.QtCore import QObject, Signal

from gl.reference import PixelInspection, inspect_pixel
from gl.settings import SSAOSettings

from .frame import Frame, StaleFrameError
from .state import InspectorState

# The CPU reference repeats the shader's float32 expressions in order, and the visibility
# is a float32 sum of at most 128 weights: beyond a few float32 ulps of 1 the two differ
# in a sample's outcome, not in rounding.
AGREEMENT_TOLERANCE = 1e-5
# A sample whose depth test is decided within this (relative) distance may come out the
# other way on the GPU, where a multiply and an add can be fused.
TIE_TOLERANCE = 1e-5
PROBE_BUFFERS = ("position", "normal", "visibility")


def sample_kinds(inspection: PixelInspection) -> np.ndarray:
    """Per sample: "off screen" (or behind the camera), "background" (no surface stored at
    its texel), "blocked" or "unblocked"."""
    stored = inspection.stored_z
    with np.errstate(invalid="ignore"):
        background = inspection.on_screen & ~(stored < 0)
    kinds = np.where(inspection.blocked, "blocked", "unblocked").astype(object)
    kinds[background] = "background"
    kinds[~inspection.on_screen] = "off screen"
    return kinds


@dataclass(frozen=True)
class PixelReferences:
    """The references' visibility at the probed pixel (inspector/references.py)."""

    converged: float
    raytraced: float
    converged_rays: int
    truth_rays: int


@dataclass(frozen=True)
class Probe:
    inspection: PixelInspection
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

    def near_ties(self) -> np.ndarray:
        """Indices of samples whose depth test is decided within float32 rounding."""
        i = self.inspection
        stored = i.stored_z
        with np.errstate(invalid="ignore"):
            scale = np.maximum(1.0, np.abs(stored))
            close = np.abs(i.sample[:, 2] - stored) <= TIE_TOLERANCE * scale
        return np.nonzero(i.on_screen & (stored < 0) & close)[0]


def probe_frame(frame: Frame, pixel: tuple[int, int]) -> Probe:
    """Inspect ``pixel`` (col, row; top row first) of a frame on the CPU."""
    s = frame.settings
    inspection = inspect_pixel(
        frame.buffer("position"), frame.buffer("normal"), frame.projection, frame.rays,
        s.radius, pixel, cosine=s.cosine, interpolate=s.interpolate, interleave=s.interleave,
    )
    gpu = None  # the SSAO pass's own output: with interleaving, before the blur
    if frame.ssao_active:
        gpu = float(frame.buffer("visibility")[pixel[1], pixel[0]])
    return Probe(inspection, gpu, s, frame.version, sample_kinds(inspection))


class PixelProbe(QObject):
    """Re-inspects the selected pixel after every frame that changed it."""

    probed = Signal(object)  # Probe, or None when nothing is selected

    def __init__(self, state: InspectorState, parent: QObject | None = None):
        super().__init__(parent)
        self.state = state
        self.probe: Probe | None = None
        self.frame: Frame | None = None
        self._key: tuple | None = None
        # (frame, pixel) -> PixelReferences or None: set by the accuracy model
        self.reference_lookup: Callable[[Frame, tuple[int, int]], PixelReferences | None] \
            | None = None
        state.selection_changed.connect(self._update)

    def refresh(self) -> None:
        """Probe again (the references changed: computed, or stale)."""
        self._key = None
        self._update()

    def on_frame(self, frame: Frame) -> None:
        self.frame = frame
        self._update()

    def _update(self) -> None:
        pixel, frame = self.state.selected_pixel, self.frame
        if pixel is None or frame is None or not frame.is_current:
            if pixel is None and self.probe is not None:
                self.probe, self._key = None, None
                self.probed.emit(None)
            return
        width, height = frame.size
        if not (0 <= pixel[0] < width and 0 <= pixel[1] < height):
            self.state.select_pixel(None)
            return
        needed = PROBE_BUFFERS if frame.ssao_active else ("position", "normal")
        if not all(name in frame.available for name in needed):
            return  # the next frame brings them (the viewport was asked to)
        key = (frame.version, pixel, frame.settings)
        if key == self._key:
            return
        try:
            probe = probe_frame(frame, pixel)
            if self.reference_lookup is not None:
                probe = replace(probe, references=self.reference_lookup(frame, pixel))
        except StaleFrameError:
            return
        self.probe = probe
        self._key = key
        self.probed.emit(self.probe)
