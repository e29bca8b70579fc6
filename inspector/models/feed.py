"""The frames the window shows, as a model: the viewport publishes each frame it renders
here, and every other part (docks, the probe, the accuracy model, the status bar)
subscribes to ``frame_changed``. What the frames must bring, and other renders the models
need (a sweep's settings), are asked for here too; the viewport, subscribed, answers. So
no model and no dock holds the viewport or its GL context.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, Signal

from gl.frame import FrameReport
from gl.settings import SSAOSettings

from ..results.frame import Frame


@dataclass
class Measurement:
    """A render of the state's scene and camera with other settings (answered by the
    viewport): one untimed run, then ``repeat`` forced runs."""

    settings: SSAOSettings
    repeat: int
    reports: list[FrameReport] | None = None  # of the forced runs
    visibility: np.ndarray | None = None  # the ambient buffer of the last, top row first
    error: str | None = None  # why it could not be made, in one line


@dataclass
class VerdictRequest:
    """A request to the renderer: each ray's verdict at ``pixel`` from the user's shader,
    run with that ray alone (gl/user/inspect.py: ray_verdicts)."""

    pixel: tuple[int, int]
    verdicts: np.ndarray | None = None
    error: str | None = None


@dataclass
class ReferenceRequest:
    """A request to the renderer: the assignment's reference of the state's frame, whose
    technique is the user's shader, and the floor a choice of frame allows
    (gl/user/diagnosis.py: reference_run), with the user's own visibility they were set
    against and the frame's covered pixels (top row first)."""

    floor: bool = True
    visibility: np.ndarray | None = None
    reference: np.ndarray | None = None
    foreground: np.ndarray | None = None
    spread: object | None = None  # gl/user/floor.py Floor
    error: str | None = None


def _ask(signal, request, answer: str):
    """``request`` sent to the renderer through ``signal`` (answered before emit returns),
    once its field ``answer`` is filled; RuntimeError with the renderer's error, or when
    nothing answered."""
    signal.emit(request)
    if request.error is not None:
        raise RuntimeError(request.error)
    if getattr(request, answer) is None:
        raise RuntimeError("no viewport renders the frames")
    return request


class FrameFeed(QObject):
    """``frame_changed(frame)`` after each paint (the latest of a quick burst) of the
    scene's meshes; ``frame_drawn(frame)`` after each paint, one drawn by proxies of big
    meshes while the camera moves too (what the status bar shows; the models wait for the
    meshes); ``wants_changed(repaint)`` when the buffers frames must bring change;
    ``measure_requested(measurement)``, ``verdicts_requested(request)`` and
    ``reference_requested(request)`` for the renderer to fill in, synchronously."""

    frame_changed = Signal(object)
    frame_drawn = Signal(object)
    wants_changed = Signal(bool)
    measure_requested = Signal(object)
    verdicts_requested = Signal(object)
    reference_requested = Signal(object)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.frame: Frame | None = None  # the latest of the meshes
        self.drawn: Frame | None = None  # the latest shown, by proxies or not
        self.published = 0  # frames of the meshes published so far
        self.shown = 0  # frames published so far, by proxies or not
        self._wants: dict[str, frozenset[str]] = {}

    def publish(self, frame: Frame) -> None:
        self.drawn = frame
        self.shown += 1
        self.frame_drawn.emit(frame)
        if frame.proxy:
            return
        self.frame = frame
        self.published += 1
        self.frame_changed.emit(frame)

    def want(self, key: str, buffers: Iterable[str], repaint: bool = True) -> None:
        """Ask every frame to bring ``buffers`` up to date too (``key`` names who asks);
        an empty list withdraws the request. ``repaint``: render a frame for it now."""
        buffers = frozenset(buffers)
        if buffers:
            self._wants[key] = buffers
        else:
            self._wants.pop(key, None)
        self.wants_changed.emit(repaint)

    def wanted(self, key: str | None = None) -> frozenset[str]:
        """The buffers asked for (by ``key``, or by anyone)."""
        if key is not None:
            return self._wants.get(key, frozenset())
        return frozenset().union(*self._wants.values())

    def ray_verdicts(self, pixel: tuple[int, int]) -> np.ndarray:
        """Each ray's verdict at ``pixel`` from the user's shader, through the renderer;
        RuntimeError when nothing answers or it failed."""
        return _ask(self.verdicts_requested, VerdictRequest(pixel), "verdicts").verdicts

    def user_reference(self, floor: bool = True) -> ReferenceRequest:
        """The assignment's reference of the state's frame (the user's shader), through the
        renderer; RuntimeError when nothing answers or it failed."""
        return _ask(self.reference_requested, ReferenceRequest(floor), "reference")

    def measure(self, settings: SSAOSettings, repeat: int = 1) -> Measurement:
        """Render ``settings`` through the renderer and time it (a sweep step); the
        state is untouched. RuntimeError when nothing answers or it failed."""
        return _ask(self.measure_requested, Measurement(settings, max(1, int(repeat))),
                    "reports")
