"""Controls dock: the SSAO parameters and the buffer shown, bound to the state.

Each control writes the state; the state's signals write the controls back (under a
signal blocker, so a key press that changes the radius does not echo as a second change).
"""

from __future__ import annotations

from PySide6.QtCore import QSignalBlocker, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDockWidget,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from gl.rays import DISTRIBUTIONS, MAX_RAYS

from ..models.state import BUFFER_KEYS, RADIUS_STEP, SHOWABLE, InspectorState
from ..models.subscriptions import Subscriptions

RENDER_SIZES = {"window": None, "640×480": (640, 480), "320×240": (320, 240),
                "1280×720": (1280, 720), "160×120": (160, 120)}
_KEY_OF_BUFFER = {name: key for key, name in BUFFER_KEYS.items()}


def size_label(size: tuple[int, int] | None) -> str:
    return "window" if size is None else f"{size[0]}×{size[1]}"


class ControlsDock(QDockWidget):
    save_viewport_requested = Signal()
    save_visibility_requested = Signal()

    def __init__(self, state: InspectorState, parent: QWidget | None = None):
        super().__init__("Controls", parent)
        self.setObjectName("controls_dock")
        self.state = state
        body = QWidget()
        outer = QVBoxLayout(body)
        outer.setContentsMargins(4, 4, 4, 4)
        form = QFormLayout()
        self.ssao = QCheckBox("SSAO  (s)")
        self.radius = QDoubleSpinBox()
        self.radius.setDecimals(4)
        self.radius.setRange(0.0001, 1000.0)
        self.radius.setSingleStep(RADIUS_STEP)
        self.radius.setKeyboardTracking(False)
        self.rays = QSpinBox()
        self.rays.setRange(1, MAX_RAYS)
        self.rays.setKeyboardTracking(False)
        self.distribution = QComboBox()
        self.distribution.addItems(DISTRIBUTIONS)
        self.seed = QSpinBox()
        self.seed.setRange(0, 2**31 - 1)
        self.seed.setKeyboardTracking(False)
        self.cosine = QCheckBox("cosine weighting (dot(N, d))")
        self.interpolate = QCheckBox("linear depth lookup (else nearest)")
        self.interleave = QCheckBox("interleaved rays (4×4 rotations) and blur")
        self.buffer = QComboBox()
        for name in SHOWABLE:
            key = _KEY_OF_BUFFER.get(name)
            self.buffer.addItem(f"{name}  ({key})" if key else name, name)
        self._sizes = dict(RENDER_SIZES)
        self.render_size = QComboBox()
        self.render_size.addItems(list(self._sizes))
        form.addRow(self.ssao)
        form.addRow("radius  (r / R)", self.radius)
        form.addRow("rays  (e / E)", self.rays)
        form.addRow("distribution", self.distribution)
        form.addRow("seed", self.seed)
        form.addRow(self.cosine)
        form.addRow(self.interpolate)
        form.addRow(self.interleave)
        form.addRow("buffer shown", self.buffer)
        form.addRow("render size", self.render_size)
        outer.addLayout(form)
        row = QHBoxLayout()
        self.save_viewport = QPushButton("Save viewport…")
        self.save_visibility = QPushButton("Save SSAO buffer…")
        self.reset_camera = QPushButton("Reset camera")
        row.addWidget(self.save_viewport)
        row.addWidget(self.save_visibility)
        outer.addLayout(row)
        outer.addWidget(self.reset_camera)
        outer.addStretch(1)
        self.setWidget(body)

        self.ssao.toggled.connect(lambda on: self._update(enabled=on))
        self.radius.valueChanged.connect(lambda v: self._update(radius=float(v)))
        self.rays.valueChanged.connect(lambda v: self._update(ray_count=int(v)))
        self.distribution.currentTextChanged.connect(lambda t: self._update(distribution=t))
        self.seed.valueChanged.connect(lambda v: self._update(seed=int(v)))
        self.cosine.toggled.connect(lambda on: self._update(cosine=on))
        self.interpolate.toggled.connect(lambda on: self._update(interpolate=on))
        self.interleave.toggled.connect(lambda on: self._update(interleave=on))
        self.buffer.currentIndexChanged.connect(
            lambda i: state.set_buffer(self.buffer.itemData(i)))
        self.render_size.currentTextChanged.connect(
            lambda t: state.set_render_size(self._sizes[t]))
        self.save_viewport.clicked.connect(self.save_viewport_requested)
        self.save_visibility.clicked.connect(self.save_visibility_requested)
        self.reset_camera.clicked.connect(state.reset_camera)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(state.settings_changed, self._on_settings_changed)
        self.subscriptions.connect(state.buffer_changed, self._on_buffer_changed)
        self.subscriptions.connect(state.render_size_changed, self._on_render_size_changed)
        self._on_settings_changed()
        self._on_buffer_changed()
        self._on_render_size_changed()

    def _update(self, **changes) -> None:
        try:
            self.state.update_settings(**changes)
        except ValueError:
            self._on_settings_changed()  # put the control back to the valid value

    def _on_settings_changed(self) -> None:
        """Show the state's settings. Only the controls whose value differs are set: a
        spin box repaints on every setValue, and every repaint in the window costs a
        texture upload on llvmpipe."""
        s = self.state.settings
        random_set = s.distribution == "uniform"  # the others are the same for every seed
        values = ((self.ssao, s.enabled), (self.radius, s.radius), (self.rays, s.ray_count),
                  (self.distribution, s.distribution), (self.seed, s.seed),
                  (self.cosine, s.cosine), (self.interpolate, s.interpolate),
                  (self.interleave, s.interleave))
        for widget, value in values:
            with QSignalBlocker(widget):
                if isinstance(widget, QCheckBox):
                    if widget.isChecked() != value:
                        widget.setChecked(value)
                elif isinstance(widget, QComboBox):
                    if widget.currentText() != value:
                        widget.setCurrentText(value)
                elif widget.value() != value:
                    widget.setValue(value)
        self.seed.setEnabled(random_set)
        self.seed.setToolTip("" if random_set else f"{s.distribution} rays do not depend on "
                             "the seed")

    def _on_buffer_changed(self) -> None:
        with QSignalBlocker(self.buffer):
            self.buffer.setCurrentIndex(self.buffer.findData(self.state.buffer))

    def _on_render_size_changed(self) -> None:
        size = self.state.render_size
        label = size_label(size)
        with QSignalBlocker(self.render_size):
            if self.render_size.findText(label) < 0:
                self.render_size.addItem(label)
                self._sizes[label] = size
            self.render_size.setCurrentText(label)
