"""Shader log dock: the compiler's log of the shaders that did not build on the last reload.

It shows text only and subscribes to the shader status; reloading is the viewport's (it
has the GL context).
"""

from __future__ import annotations

import re

from PySide6.QtGui import QFontDatabase
from PySide6.QtWidgets import QDockWidget, QPlainTextEdit, QWidget

from ..models.shader_watch import ShaderStatus
from ..models.subscriptions import Subscriptions

# gl.programs turns the compiler's "0:90(12)" into "hemisphere.glsl:90(12)"
_LOCATION = re.compile(r"([\w.-]+\.glsl):(\d+)")


def shader_error_line(failures: dict[str, str]) -> str:
    """One line for the status bar: where each failed pass's first error is, and that
    the picture goes on with the last good program. Empty when nothing failed."""
    if not failures:
        return ""
    places = []
    for name, log in failures.items():
        match = _LOCATION.search(log)
        if match:
            places.append(f"{match.group(1)}:{match.group(2)}")
        else:  # no line (a file that could not be read is its own key)
            places.append(name if name.endswith(".glsl") else f"the {name} pass")
    if len(places) == 1:
        return f"shader error in {places[0]} — keeping the last good program"
    return f"shader errors in {', '.join(places)} — keeping the last good programs"


class ShaderLogDock(QDockWidget):
    """Hidden until a reload fails; shown with the log then, and hidden again when the
    shaders build (unless the user had opened it)."""

    def __init__(self, shaders: ShaderStatus, parent: QWidget | None = None):
        super().__init__("Shader log", parent)
        self.setObjectName("shader_log_dock")
        self.view = QPlainTextEdit()
        self.view.setReadOnly(True)
        self.view.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        self.view.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.view.setPlaceholderText("every shader built")
        self.setWidget(self.view)
        self._shown_for_error = False
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(shaders.changed, lambda: self.set_failures(shaders.failures))

    def text(self) -> str:
        return self.view.toPlainText()

    def set_failures(self, failures: dict[str, str]) -> None:
        """{pass name: compiler log} of the last reload; empty clears the log."""
        if failures:
            self.view.setPlainText("\n\n".join(
                f"— {name} —\n{log.strip()}" for name, log in failures.items()))
            if self.isHidden():
                self._shown_for_error = True
                self.show()
            self.raise_()
        else:
            self.view.clear()
            if self._shown_for_error:
                self.hide()
            self._shown_for_error = False
