"""The viewport's marker overlay: the selected pixel's samples, where the frame's technique
says (gl/techniques: ``overlay``, as gl/views.py Overlay), and the selection cross, painted
over the GL picture by QPainter (a child widget, so no GL state is shared with the
pipeline). It subscribes to the probe (the markers) and the state (the selection)."""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QPainter, QPen
from PySide6.QtWidgets import QWidget

from gl.views import OFF_SCREEN

from ..models.probe import PixelProbe
from ..models.state import InspectorState
from ..models.subscriptions import Subscriptions
from ..results.probe import Probe

SELECTION_COLOR = QColor(255, 215, 0)


class MarkerOverlay(QWidget):
    """``markers``: (x, y, kind) at image positions (pixels from the image's top-left
    corner, a texel's centre at +0.5), ``lines`` between two image positions (a slice's
    extent), ``colors`` each kind's colour; the selection's cross on its texel."""

    def __init__(self, viewport, state: InspectorState, probe: PixelProbe):
        super().__init__(viewport)
        self.viewport = viewport
        self.state = state
        self.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self.setAttribute(Qt.WidgetAttribute.WA_NoSystemBackground)
        self.markers: list[tuple[float, float, str]] = []
        self.lines: list[tuple[tuple[float, float], tuple[float, float]]] = []
        self.line_color = QColor(80, 170, 255, 200)
        self.colors: dict[str, QColor] = {}
        self.selection: tuple[int, int] | None = None
        self.note = ""  # a line over the picture (why an error map is not shown)
        self.hint = ""  # a line under it (the radius is too large for the view)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(probe.probed, self._on_probed)
        self.subscriptions.connect(state.selection_changed, self._on_selection_changed)

    def _on_probed(self, probe: Probe | None) -> None:
        if probe is None:
            self.set_markers([], self.state.selected_pixel)
            return
        spec = probe.spec
        overlay = spec.overlay(probe.inspection, probe.kinds)
        self.colors = {k.name: QColor(*k.color) for k in spec.kinds}
        self.line_color = QColor(*overlay.line_color)
        self.set_markers(overlay.markers, probe.pixel, overlay.lines)

    def _on_selection_changed(self) -> None:
        selected = self.state.selected_pixel
        keep = selected is not None
        self.set_markers(self.markers if keep else [], selected, self.lines if keep else [])

    def set_markers(self, markers: Iterable[tuple[float, float, str]],
                    selection: tuple[int, int] | None,
                    lines: Iterable[tuple[tuple[float, float], tuple[float, float]]] = ()
                    ) -> None:
        self.markers = list(markers)
        self.lines = list(lines)
        self.selection = selection
        self.update()

    def set_hint(self, text: str) -> None:
        if text != self.hint:
            self.hint = text
            self.update()

    def paintEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        viewport = self.viewport
        if viewport.display_rect is None:
            return
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        if self.hint:  # at the bottom, wrapped to the view's width
            flags = int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignBottom
                        | Qt.TextFlag.TextWordWrap)
            box = painter.boundingRect(self.rect().adjusted(8, 8, -8, -8), flags, self.hint)
            painter.fillRect(box.adjusted(-4, -2, 4, 2), QColor(255, 243, 205, 225))
            painter.setPen(QColor(90, 60, 0))
            painter.drawText(box, flags, self.hint)
        if self.note:
            box = painter.boundingRect(self.rect().adjusted(8, 8, -8, -8),
                                       int(Qt.AlignmentFlag.AlignLeft), self.note)
            painter.fillRect(box.adjusted(-4, -2, 4, 2), QColor(255, 255, 255, 210))
            painter.setPen(QColor(20, 20, 20))
            painter.drawText(box, int(Qt.AlignmentFlag.AlignLeft), self.note)
        scale = viewport.texel_scale()
        radius = max(2.5, 0.5 * scale)
        if self.lines:
            painter.setPen(QPen(self.line_color, 1.5))
            for a, b in self.lines:
                painter.drawLine(viewport.image_point(*a), viewport.image_point(*b))
        off = QColor(*OFF_SCREEN.color)
        for x, y, kind in self.markers:
            center = viewport.image_point(x, y)
            painter.setPen(QPen(QColor(0, 0, 0, 160), 1.0))
            painter.setBrush(self.colors.get(kind, off))
            painter.drawEllipse(center, radius, radius)
        if self.selection is not None:
            center = viewport.texel_center(*self.selection)
            half = max(1.0, 0.5 * scale)
            painter.setBrush(Qt.BrushStyle.NoBrush)
            painter.setPen(QPen(QColor(0, 0, 0, 200), 3.0))
            painter.drawRect(QRectF(center.x() - half - 2, center.y() - half - 2,
                                    2 * half + 4, 2 * half + 4))
            painter.setPen(QPen(SELECTION_COLOR, 1.5))
            painter.drawRect(QRectF(center.x() - half - 2, center.y() - half - 2,
                                    2 * half + 4, 2 * half + 4))
            x, y = center.x(), center.y()
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                painter.drawLine(QPointF(x + dx * (half + 4), y + dy * (half + 4)),
                                 QPointF(x + dx * (half + 12), y + dy * (half + 12)))
        painter.end()
