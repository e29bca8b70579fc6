"""The status bar: fields of fixed room side by side, whose texts change often without
costing a window repaint per change, and messages that take the first field's place for
their time (never drawn over another field)."""

from __future__ import annotations

from PySide6.QtCore import QSize, Qt, QTimer
from PySide6.QtGui import QPainter, QPalette
from PySide6.QtWidgets import QSizePolicy, QStatusBar, QWidget


class StatusText(QWidget):
    """One field of status-bar text that changes often (frame counters, the value under
    the cursor). Unlike a QLabel, a new text only repaints it: a QLabel asks for a new
    layout with every text, and the status bar answers a layout request by repainting all
    of itself after the frame, one more window composite per frame (on llvmpipe as costly
    as the g-buffer pass). Its room is fixed, whatever its text: the bar shares its width
    among the fields by their stretch (``StatusBar.add_field``), a text wider than its
    field is elided, and the whole text is the tooltip."""

    PADDING = 3
    MINIMUM = 40  # px: every field keeps this much however narrow the window

    def __init__(self):
        super().__init__()
        self._text = ""
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)

    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:  # noqa: N802 (Qt's name)
        if text == self._text:
            return
        self._text = text
        self.setToolTip(text)
        self.update()

    def sizeHint(self) -> QSize:  # noqa: N802 (Qt's name)
        return QSize(self.MINIMUM, self.fontMetrics().height() + 2 * self.PADDING)

    def minimumSizeHint(self) -> QSize:  # noqa: N802 (Qt's name)
        return self.sizeHint()

    @property
    def elided(self) -> bool:
        """Whether the text is cut to fit the field."""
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


class MessageField(StatusText):
    """A field that shows a message for a while in place of its own text."""

    def __init__(self):
        super().__init__()
        self.own = ""  # the field's text when no message is shown
        self.message = ""
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self.clear_message)

    def set_own(self, text: str) -> None:
        self.own = text
        if not self.message:
            self.setText(text)

    def show_message(self, text: str, timeout_ms: int = 0) -> None:
        self.message = text
        self.setText(text or self.own)
        if text and timeout_ms > 0:
            self._timer.start(timeout_ms)
        else:
            self._timer.stop()

    def clear_message(self) -> None:
        self.show_message("")


class StatusBar(QStatusBar):
    """Every field is a permanent widget of fixed share; ``showMessage`` shows its text in
    the first field (the frame's passes) for its time, elided there. QStatusBar's own
    message area (drawn over the fields it hides) is never used: on a restart it drew a
    message over a field that was not yet shown when the message came."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setSizeGripEnabled(False)
        self.first: MessageField | None = None

    def add_field(self, field: QWidget, stretch: int) -> None:
        if self.first is None and isinstance(field, MessageField):
            self.first = field
        self.addPermanentWidget(field, stretch)

    def showMessage(self, text: str, timeout: int = 0) -> None:  # noqa: N802 (Qt's name)
        if self.first is not None:
            self.first.show_message(text, timeout)

    def clearMessage(self) -> None:  # noqa: N802 (Qt's name)
        if self.first is not None:
            self.first.clear_message()

    def currentMessage(self) -> str:  # noqa: N802 (Qt's name)
        return self.first.message if self.first is not None else ""
