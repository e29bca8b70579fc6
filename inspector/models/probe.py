"""The pixel probe as a model: the selected pixel of the latest frame, inspected on the CPU
again after every frame that changed it (inspector/results/probe.py), with the
references' values at that pixel when current references exist."""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import QObject, Signal

from gl.techniques import technique
from gl.user.reference import best_turn

from ..results.frame import Frame, StaleFrameError
from ..results.probe import PROBE_BUFFERS, Probe, probe_frame
from .accuracy import AccuracyModel
from .feed import FrameFeed
from .state import InspectorState


class PixelProbe(QObject):
    """``probed(probe)`` (None when nothing is selected) whenever the probe changes; it
    asks the frames for the buffers it reads while a pixel is selected."""

    probed = Signal(object)

    def __init__(self, state: InspectorState, feed: FrameFeed,
                 accuracy: AccuracyModel | None = None, parent: QObject | None = None):
        super().__init__(parent)
        self.state = state
        self.feed = feed
        self.accuracy = accuracy
        self.probe: Probe | None = None
        self._key: tuple | None = None
        state.selection_changed.connect(self._on_selection_changed)
        feed.frame_changed.connect(self._update)
        if accuracy is not None:
            accuracy.references_changed.connect(self.refresh)

    def _user_match(self, frame: Frame, pixel: tuple[int, int]):
        """The user's verdicts ray by ray beside the reference's at its best turn; None
        when the renderer cannot give them (the frame it drew is another's by now)."""
        try:
            verdicts = self.feed.ray_verdicts(pixel)
        except RuntimeError:
            return None
        return best_turn(frame.buffer("position"), frame.buffer("normal"), frame.projection,
                         pixel, frame.pattern["rays"], frame.settings.radius, verdicts)

    def refresh(self) -> None:
        """Probe again (the references changed: computed, or stale)."""
        self._key = None
        self._update()

    def _on_selection_changed(self) -> None:
        selected = self.state.selected_pixel is not None
        self.feed.want("probe", PROBE_BUFFERS if selected else ())
        self._update()

    def _update(self, _frame: Frame | None = None) -> None:
        pixel, frame = self.state.selected_pixel, self.feed.frame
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
            return  # the next frame brings them (they are asked for)
        key = (frame.version, pixel, frame.settings)
        if key == self._key:
            return
        references = None if self.accuracy is None else \
            self.accuracy.pixel_references(frame, pixel)
        try:
            probe = probe_frame(frame, pixel, references)
            spec = technique(frame.settings.technique)
            if getattr(spec, "user", None) is not None and probe.gpu_visibility is not None:
                probe = replace(probe, user_match=self._user_match(frame, pixel))
        except StaleFrameError:
            return
        self.probe = probe
        self._key = key
        self.probed.emit(self.probe)
