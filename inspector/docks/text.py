"""Text in a dock that changes without changing the dock's size: a dock whose content
asked for more room would take it from the viewport, whose render size then changes (and
references computed for the old size go stale by themselves)."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFrame, QLabel, QScrollArea, QSizePolicy, QWidget


def fixed_lines(label: QLabel, lines: int) -> QLabel:
    """Make a word-wrapped ``label`` exactly ``lines`` lines high, whatever its text (what
    does not fit is in its tooltip: ``set_text``)."""
    label.setWordWrap(True)
    margins = label.contentsMargins()
    label.setFixedHeight(label.fontMetrics().lineSpacing() * lines + margins.top()
                         + margins.bottom() + 2)
    label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
    return label


def set_text(label: QLabel, text: str) -> None:
    """The text, and the same as the tooltip (a fixed-height label may cut it)."""
    label.setText(text)
    label.setToolTip(text)


def scrolling(body: QWidget) -> QScrollArea:
    """``body`` in a scroll area: the dock's size no longer follows its content."""
    area = QScrollArea()
    area.setWidget(body)
    area.setWidgetResizable(True)
    # as wide as the dock: the content fits its width, and only scrolls down
    area.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
    area.setFrameShape(QFrame.Shape.NoFrame)
    return area

