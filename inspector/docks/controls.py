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
from gl.slices import MAX_SLICES, MAX_STEPS
from gl.techniques import TECHNIQUES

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
        self.form = form
        self.ssao = QCheckBox("SSAO  (s)")
        self.technique = QComboBox()
        for name, t in TECHNIQUES.items():
            self.technique.addItem(t.title, name)
        self.technique.setToolTip("the AO technique: its pass writes the SSAO buffer, its CPU "
                                  "twin answers the pixel inspector")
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
        self.slices = QSpinBox()
        self.slices.setRange(1, MAX_SLICES)
        self.slices.setKeyboardTracking(False)
        self.slices.setToolTip("GTAO's screen directions per pixel (each has two sides)")
        self.steps = QSpinBox()
        self.steps.setRange(1, MAX_STEPS)
        self.steps.setKeyboardTracking(False)
        self.steps.setToolTip("GTAO's depth samples per side of a slice")
        self.falloff = QDoubleSpinBox()
        self.falloff.setDecimals(3)
        self.falloff.setRange(0.0, 1.0)
        self.falloff.setSingleStep(0.05)
        self.falloff.setKeyboardTracking(False)
        self.falloff.setToolTip("the fraction of the radius over which a sample's weight "
                                "fades before the cutoff (0: a hard cutoff, as the truth's)")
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
        form.addRow("technique", self.technique)
        form.addRow("radius  (r / R)", self.radius)
        form.addRow("rays  (e / E)", self.rays)
        form.addRow("distribution", self.distribution)
        form.addRow("seed", self.seed)
        form.addRow("slices", self.slices)
        form.addRow("steps  (e / E)", self.steps)
        form.addRow("falloff", self.falloff)
        # the rows each technique reads: the other's are hidden
        self.technique_rows = {"hemisphere": (self.rays, self.distribution, self.seed),
                               "gtao": (self.slices, self.steps, self.falloff)}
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
        self.technique.currentIndexChanged.connect(
            lambda i: self._update(technique=self.technique.itemData(i)))
        self.slices.valueChanged.connect(lambda v: self._update(slices=int(v)))
        self.steps.valueChanged.connect(lambda v: self._update(steps=int(v)))
        self.falloff.valueChanged.connect(lambda v: self._update(falloff=float(v)))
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
                  (self.interleave, s.interleave), (self.slices, s.slices),
                  (self.steps, s.steps), (self.falloff, s.falloff))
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
        with QSignalBlocker(self.technique):
            index = self.technique.findData(s.technique)
            if self.technique.currentIndex() != index:
                self.technique.setCurrentIndex(index)
        for name, widgets in self.technique_rows.items():
            for widget in widgets:
                if self.form.isRowVisible(widget) != (name == s.technique):
                    self.form.setRowVisible(widget, name == s.technique)
        gtao = s.technique == "gtao"
        self.interleave.setText("interleaved slices (4×4 rotations) and blur" if gtao
                                else "interleaved rays (4×4 rotations) and blur")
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
