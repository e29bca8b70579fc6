"""Camera navigation with the mouse, for the viewport: left drag orbits, right or middle
drag (or shift + left) pans, the wheel zooms toward the point under the cursor (the way
into an interior); a left press and release closer than CLICK_SLOP_PIXELS is a click (it
selects a pixel). An orbit camera (a scene's ``orbit``, the CS5625 framework's) turns as
the framework turns it: a degree of longitude and latitude a pixel of drag, and the wheel
adds ORBIT_UNITS_PER_NOTCH to its radius a notch. While the camera moves (a drag, and the
wheel until SETTLE_MS after its last step) ``moving`` is True: big meshes are then drawn by
their proxies. It changes the state's camera only; no GL here."""

from __future__ import annotations

import math
from dataclasses import replace

from PySide6.QtCore import QObject, QPointF, Qt, QTimer, Signal

from gl.camera import ORBIT_UNITS_PER_NOTCH

from ..models.state import InspectorState

# A drag across the whole height of the viewport turns the camera this far (about 0.4 degrees
# a pixel in a 500-pixel view): the same gesture turns as much in a small or a large window.
ORBIT_DEGREES_PER_VIEW = 200.0
ZOOM_PER_WHEEL_STEP = 0.88
CLICK_SLOP_PIXELS = 3  # a press and release closer than this select a pixel, not a drag
SETTLE_MS = 300  # after the last wheel step, the camera counts as still


class CameraNavigation(QObject):
    """Mouse events in, camera changes out. ``clicked(position)`` for a click,
    ``moving_changed(moving)`` when the camera starts or stops moving."""

    clicked = Signal(QPointF)
    moving_changed = Signal(bool)

    def __init__(self, state: InspectorState, height, point_at=None,
                 parent: QObject | None = None):
        """``height()``: the view's height in widget pixels (a drag's scale);
        ``point_at(position)``: the world point drawn under a widget position, or None
        (background, no g-buffer): the wheel zooms toward it."""
        super().__init__(parent)
        self.state = state
        self.height = height
        self.point_at = point_at
        self.moving = False
        self._press: tuple[QPointF, Qt.MouseButton, Qt.KeyboardModifier] | None = None
        self._last: QPointF | None = None
        self._dragged = False
        self._settle = QTimer(self)  # the wheel has no release: moving ends after a pause
        self._settle.setSingleShot(True)
        self._settle.setInterval(SETTLE_MS)
        self._settle.timeout.connect(lambda: self.set_moving(False))

    @property
    def pressed(self) -> bool:
        return self._press is not None

    def press(self, event) -> None:
        self._press = (event.position(), event.button(), event.modifiers())
        self._last = event.position()
        self._dragged = False

    def move(self, event) -> bool:
        """A move with a button held: orbit or pan once past the click slop. False when no
        button is held (the caller shows the value under the cursor)."""
        pos = event.position()
        if self._press is None or self._last is None:
            return False
        start, button, modifiers = self._press
        if (pos - start).manhattanLength() >= CLICK_SLOP_PIXELS:
            self._dragged = True
        if not self._dragged:
            return True
        dx, dy = pos.x() - self._last.x(), pos.y() - self._last.y()
        self._last = pos
        if self.state.scene.replay is not None:
            return True  # a replayed frame is seen through its own camera
        self.set_moving(True)
        camera = self.state.camera
        pan = button in (Qt.MouseButton.RightButton, Qt.MouseButton.MiddleButton) or (
            button == Qt.MouseButton.LeftButton
            and modifiers & Qt.KeyboardModifier.ShiftModifier
        )
        height = max(1, self.height())
        if pan:
            # a drag across the widget's height moves the view by about the target distance
            scale = 2.0 * math.tan(math.radians(camera.fov) / 2.0) / height
            self.state.set_camera(camera.pan(-dx * scale, dy * scale))
        elif button == Qt.MouseButton.LeftButton and camera.orbit_about is not None:
            self.state.set_camera(camera.placed(camera.orbit_about.dragged(dx, dy)))
        elif button == Qt.MouseButton.LeftButton:
            per_pixel = ORBIT_DEGREES_PER_VIEW / height
            self.state.set_camera(camera.orbit(-dx * per_pixel, dy * per_pixel))
        return True

    def release(self, event) -> None:
        if self._press is not None and not self._dragged \
                and self._press[1] == Qt.MouseButton.LeftButton:
            self.clicked.emit(event.position())
        self._press = None
        self._last = None
        self._dragged = False
        self.set_moving(False)

    def wheel(self, event) -> None:
        """Zoom toward the point under the cursor (into an interior: the orbit's centre
        moves with it), or toward the target over the background."""
        steps = event.angleDelta().y() / 120.0
        if steps and self.state.scene.replay is None:  # a replayed frame's camera stays
            self.set_moving(True)
            self._settle.start()
            camera = self.state.camera
            orbit = camera.orbit_about
            if orbit is not None:  # the framework's wheel: away from the user comes nearer
                radius = orbit.radius - ORBIT_UNITS_PER_NOTCH * steps
                if radius >= 2.0 * camera.near:  # never through the target
                    self.state.set_camera(camera.placed(replace(orbit, radius=radius)))
                return
            factor = ZOOM_PER_WHEEL_STEP ** steps
            point = self.point_at(event.position()) if self.point_at is not None else None
            self.state.set_camera(camera.dolly(factor) if point is None
                                  else camera.zoom_toward(point, factor))

    def set_moving(self, moving: bool) -> None:
        if moving != self.moving:
            self.moving = moving
            self.moving_changed.emit(moving)
