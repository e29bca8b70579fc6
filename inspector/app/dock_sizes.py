"""The docks' sizes across a window's resizing: what the user (or the first layout) gave
each dock, given back when the window grows again (Qt gives all the new room to the
central widget and leaves docks shrunk by a small window a strip)."""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QDockWidget, QMainWindow


class DockSizes:
    """The size each docked dock should have (its width and height): taken when the layout
    settles (after the first layout, a restored one, or a separator dragged), and given
    back, as far as the window has room, each time the window grows. Shrinking is Qt's:
    the viewport gives up room first, down to its minimum, then the docks down to
    theirs."""

    def __init__(self, window: QMainWindow):
        self.window = window
        self.wanted: dict[QDockWidget, tuple[int, int]] = {}
        self._timer = QTimer(window)
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)
        self._timer.timeout.connect(self._give_back)
        self._settle = QTimer(window)
        self._settle.setSingleShot(True)
        self._settle.setInterval(0)
        self._settle.timeout.connect(self.remember)
        self.forget()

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

    def window_resized(self, old, new) -> None:
        if self.wanted and old.isValid() and (new.width() > old.width()
                                              or new.height() > old.height()):
            self._timer.start()

    def _give_back(self) -> None:
        for axis, orientation in enumerate((Qt.Orientation.Horizontal,
                                            Qt.Orientation.Vertical)):
            docks = [dock for dock in self._docked() if dock in self.wanted]
            if any(dock.size().toTuple()[axis] < self.wanted[dock][axis] for dock in docks):
                # all of them: neighbours in one area share its room as they did
                self.window.resizeDocks(docks, [self.wanted[d][axis] for d in docks],
                                        orientation)
