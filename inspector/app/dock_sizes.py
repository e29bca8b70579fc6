"""The docks' sizes across a window's resizing: what the user (or the first layout) gave
each dock, given back when the window grows again (Qt gives all the new room to the
central widget and leaves docks shrunk by a small window a strip)."""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import QDockWidget, QMainWindow

SEPARATOR_CURSORS = (Qt.CursorShape.SplitHCursor, Qt.CursorShape.SplitVCursor)


class DockSizes(QObject):
    """The size each docked dock should have (its width and height): taken when the layout
    settles (the window first shown, a layout restored, a dock separator let go), and
    given back, as far as the window has room, each time the window grows. Shrinking is
    Qt's: the viewport gives up room first, down to its minimum, then the docks down to
    theirs. It watches the window's own events (an event filter)."""

    def __init__(self, window: QMainWindow):
        super().__init__(window)
        self.window = window
        self.wanted: dict[QDockWidget, tuple[int, int]] = {}
        self._dragging = False  # a press on a dock separator, until its release
        self._give_back_timer = self._timer(self._give_back)
        self._settle = self._timer(self.remember)
        window.installEventFilter(self)

    def _timer(self, slot) -> QTimer:
        timer = QTimer(self)
        timer.setSingleShot(True)
        timer.setInterval(0)  # once the window has laid itself out
        timer.timeout.connect(slot)
        return timer

    def eventFilter(self, watched, event) -> bool:  # noqa: N802 (Qt's name)
        kind = event.type()
        if kind == QEvent.Type.Resize:
            old, new = event.oldSize(), event.size()
            if self.wanted and old.isValid() and (new.width() > old.width()
                                                  or new.height() > old.height()):
                self._give_back_timer.start()
        elif kind == QEvent.Type.Show and not self.wanted:
            self.forget()  # taken once the first layout is on screen
        elif kind == QEvent.Type.MouseButtonPress:  # Qt shows its cursor over a separator
            self._dragging = self.window.cursor().shape() in SEPARATOR_CURSORS
        elif kind == QEvent.Type.MouseButtonRelease and self._dragging:
            self._dragging = False
            self._settle.start()  # the user's sizes, once the separator has moved
        return False

    def _docked(self) -> list[QDockWidget]:
        """The docks shown in the window (of tabified ones, the tab in front)."""
        return [dock for dock in self.window.findChildren(QDockWidget)
                if dock.isVisible() and not dock.isFloating()
                and not dock.visibleRegion().isEmpty()]

    def forget(self) -> None:
        """Take the sizes again once the layout has settled."""
        self.wanted = {}
        self._settle.start()

    def remember(self) -> None:
        """Each shown dock's size, and the same for the docks in tabs behind it (they
        share its place: the one in front when the window grows gets it back)."""
        self.wanted = {}
        for dock in self._docked():
            size = (dock.width(), dock.height())
            for other in (dock, *self.window.tabifiedDockWidgets(dock)):
                self.wanted[other] = size

    def _give_back(self) -> None:
        for axis, orientation in enumerate((Qt.Orientation.Horizontal,
                                            Qt.Orientation.Vertical)):
            docks = [dock for dock in self._docked() if dock in self.wanted]
            if any(dock.size().toTuple()[axis] < self.wanted[dock][axis] for dock in docks):
                # all of them: neighbours in one area share its room as they did
                self.window.resizeDocks(docks, [self.wanted[d][axis] for d in docks],
                                        orientation)
