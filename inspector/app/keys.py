"""The window's keys: the assignment's (s, r/R, e/E, 0-6) and the rest, as window-wide
actions, and the help dialog that lists them (F1)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QLabel, QVBoxLayout, QWidget

from gl.techniques import TECHNIQUES

from ..models.state import BUFFER_KEYS, RADIUS_STEP, SAMPLE_STEP, InspectorState


@dataclass(frozen=True)
class KeyBinding:
    shortcut: str  # QKeySequence text
    label: str  # as the help shows it
    help: str
    run: Callable[[InspectorState], None]  # what the key does to the state


def _buffer_binding(key: str, name: str) -> KeyBinding:
    what = {"visibility": "the SSAO (visibility) buffer alone", "final": "the final image"}
    return KeyBinding(key, key, f"show {what.get(name, name)}",
                      lambda state, name=name: state.set_buffer(name))


# what e and E step, per technique: "hemisphere rays: rays; GTAO: steps"
_STEPPED = "; ".join(f"{t.short}: {t.parameters[t.stepped].label}" for t in TECHNIQUES.values())

KEY_BINDINGS = (
    KeyBinding("S", "s", "SSAO on / off (off at start)", lambda state: state.toggle_ssao()),
    KeyBinding("R", "r", f"decrease the radius by {RADIUS_STEP}",
               lambda state: state.step_radius(-1)),
    KeyBinding("Shift+R", "R", f"increase the radius by {RADIUS_STEP}",
               lambda state: state.step_radius(+1)),
    KeyBinding("E", "e", f"{SAMPLE_STEP} sample step fewer, and a new sample set ({_STEPPED})",
               lambda state: state.step_samples(-1)),
    KeyBinding("Shift+E", "E", f"{SAMPLE_STEP} sample step more, and a new sample set "
               f"({_STEPPED})", lambda state: state.step_samples(+1)),
    *(_buffer_binding(k, BUFFER_KEYS[k]) for k in "123456"),
    _buffer_binding("0", "final"),
    KeyBinding("Home", "Home", "reset the camera", lambda state: state.reset_camera()),
)
# The selected pixel's keys: (shortcut, the move, or None to clear). Window-wide while a
# pixel is selected, like the keys above (a text field being edited keeps its own keys).
PIXEL_KEYS = (("Left", (-1, 0)), ("Right", (1, 0)), ("Up", (0, -1)), ("Down", (0, 1)),
              ("Esc", None))
OTHER_KEYS = (
    ("arrow keys", "move the selected pixel by one pixel"),
    ("Esc", "clear the selection"),
    ("left drag", "orbit"),
    ("right / middle drag, shift + left drag", "pan"),
    ("wheel", "zoom toward the point under the cursor (walks into an interior)"),
    ("Ctrl+Shift+C", "copy the camera as a scene file's [camera] table"),
    ("left click", "select a pixel (viewport or a G-buffer view)"),
    ("double click a G-buffer view", "show that buffer in the viewport"),
    ("Ctrl+O, or drop a file", "open a scene (.toml) or a mesh"),
    ("F5", "reload the shaders (done by itself when a .glsl file changes; "
           "a shader that fails keeps its last good program)"),
    ("F1", "this help"),
)


def help_html() -> str:
    rows = [(b.label, b.help) for b in KEY_BINDINGS] + list(OTHER_KEYS)
    body = "".join(f"<tr><td><b>{k}</b>&nbsp;&nbsp;</td><td>{v}</td></tr>" for k, v in rows)
    return f"<h3>SSAO Inspector: keys and mouse</h3><table>{body}</table>"


class HelpDialog(QDialog):
    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("SSAO Inspector keys")
        layout = QVBoxLayout(self)
        self.text = QLabel(help_html())
        self.text.setTextFormat(Qt.TextFormat.RichText)
        layout.addWidget(self.text)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.close)
        layout.addWidget(buttons)
