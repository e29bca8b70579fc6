"""The user's shader against the assignment's reference, as a model: after each frame of a
user's technique (--shader FILE), while someone shows it (the "Your shader" dock), the
reference of that frame and the floor a choice of frame allows are asked of the renderer
(models/feed.py: ``user_reference``) and set against the user's visibility
(gl/user/diagnosis.py). The floor depends on the g-buffer, the rays and the radius only: it
is made again only when one of them changes."""

from __future__ import annotations

import hashlib

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal

from gl.techniques import technique
from gl.user.diagnosis import Diagnosis, diagnose

from ..results.frame import Frame


def _rays_key(frame: Frame) -> str:
    rays = np.ascontiguousarray(frame.pattern.get("rays", np.zeros((0, 3))), np.float32)
    return hashlib.sha1(rays.tobytes()).hexdigest()


class UserDiagnosis(QObject):
    """``changed`` when ``diagnosis`` or ``message`` changes. ``message``: why there is no
    diagnosis (the technique is the project's own, SSAO is off, the renderer failed), or
    empty."""

    changed = Signal()

    def __init__(self, state, feed, shaders=None, parent: QObject | None = None):
        super().__init__(parent)
        self.state, self.feed = state, feed
        self.active = False
        self.diagnosis: Diagnosis | None = None
        self.message = ""
        self.computed = 0  # diagnoses made so far (the floor's are fewer)
        self.floors = 0
        self._key = None
        self._floor_key = None
        self._floor = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)  # after the paint that published the frame
        self._timer.timeout.connect(self.update)
        feed.frame_changed.connect(self._schedule)
        state.settings_changed.connect(self._schedule)
        if shaders is not None:  # a save of the user's shader: the same key, a new program
            shaders.changed.connect(self.refresh)

    def set_active(self, active: bool) -> None:
        """Compute only while shown."""
        self.active = bool(active)
        self._schedule()

    def refresh(self) -> None:
        self._key = None
        self._schedule()

    def _schedule(self, _frame=None) -> None:
        if self.active:
            self._timer.start()

    def _say(self, message: str, diagnosis: Diagnosis | None = None) -> None:
        if message != self.message or diagnosis is not self.diagnosis:
            self.message, self.diagnosis = message, diagnosis
            self.changed.emit()

    def update(self) -> None:
        spec = technique(self.state.settings.technique)
        user = getattr(spec, "user", None)
        if user is None:
            self._key = None
            self._say(f"The chosen technique, {spec.title}, is the project's own. Start the "
                      "window with --shader FILE (your ssao.fp, or an engine's pass) and choose "
                      "it in Controls: your shader is set against the assignment's reference "
                      "here, pixel by pixel.")
            return
        frame = self.feed.frame
        if frame is None or frame.settings != self.state.settings:
            return  # the frame of these settings is on its way
        if not frame.ssao_active:
            self._key = None
            self._say("SSAO is off (s): nothing to compare.")
            return
        rays = _rays_key(frame)
        key = (frame.settings, frame.camera, frame.size, id(frame.scene), rays)
        if key == self._key:
            return
        floor_key = (frame.camera, frame.size, id(frame.scene), rays, frame.settings.radius,
                     frame.settings.gbuffer)
        try:
            answer = self.feed.user_reference(floor=floor_key != self._floor_key)
        except RuntimeError as exc:
            self._key = None
            self._say(f"No comparison: {exc}")
            return
        if answer.spread is not None:
            self._floor, self._floor_key = answer.spread, floor_key
            self.floors += 1
        self._key = key
        self.computed += 1
        found = diagnose(answer.visibility, answer.reference, answer.foreground,
                         user.path.name, floor=self._floor)
        self._say("" if found is not None else "No surface in the picture to compare.", found)
