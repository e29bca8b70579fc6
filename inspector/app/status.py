"""Status-bar text that changes often, without costing a window repaint per change."""

from __future__ import annotations

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QPainter, QPalette
from PySide6.QtWidgets import QSizePolicy, QWidget


class StatusText(QWidget):
    """One line of status-bar text that changes often (frame counters, the value under
    the cursor). Unlike a QLabel, a new text only repaints it: a QLabel asks for a new
    layout with every text, and the status bar answers a layout request by repainting all
    of itself after the frame, one more window composite per frame (on llvmpipe as costly
    as the g-buffer pass). Its size hint grows only when a text needs more room than it has
    had, and an empty text gives the room back (the cursor left the view: its neighbours
    are no longer cut for it); a text wider than the widget is elided, unless it is to be
    kept ``whole``: then the widget never gets less room than the widest text it has
    shown."""

    SLACK = 32  # pixels to spare when it grows
    PADDING = 3

    def __init__(self, whole: bool = False):
        super().__init__()
        self.whole = whole
        self._text = ""
        self._room = 0
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)

    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:  # noqa: N802 (Qt's name)
        if text == self._text:
            return
        self._text = text
        need = self.fontMetrics().horizontalAdvance(text) + 2 * self.PADDING
        if not text and not self.whole and self._room:
            self._room = 0
            self.updateGeometry()
        elif need > self._room:
            self._room = need + self.SLACK
            self.updateGeometry()
        self.update()

    def sizeHint(self) -> QSize:  # noqa: N802 (Qt's name)
        return QSize(self._room, self.fontMetrics().height() + 2 * self.PADDING)

    def minimumSizeHint(self) -> QSize:  # noqa: N802 (Qt's name)
        return QSize(self._room if self.whole else min(self._room, 48), self.sizeHint().height())

    @property
    def elided(self) -> bool:
        """Whether the text is cut to fit the widget."""
        area = self.width() - 2 * self.PADDING
        return self.fontMetrics().horizontalAdvance(self._text) > area

    def paintEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        painter = QPainter(self)
        painter.setPen(self.palette().color(QPalette.ColorRole.WindowText))
        area = self.rect().adjusted(self.PADDING, 0, -self.PADDING, 0)
        text = self.fontMetrics().elidedText(self._text, Qt.TextElideMode.ElideRight,
                                             area.width())
        painter.drawText(area, int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter),
                         text)
        painter.end()
