"""Controls dock: the SSAO settings and the buffer shown, bound to the state.

Its rows are derived from the declarations: the technique (the registry, gl/techniques),
the shared parameters the technique reads (gl/settings.py) and every technique's own
parameters (gl/techniques/<name>/params.py), a widget each by its type and range; only the current
technique's rows are shown. Each control writes the state; the state's signals write the
controls back (under a signal blocker, so a key press that changes the radius does not echo
as a second change). A value the state refuses puts the control back.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QSignalBlocker, Qt, Signal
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

from gl.params import Parameter
from gl.settings import EVERY_TECHNIQUE, SHARED
from gl.techniques import DEPARTURES, TECHNIQUES, follows_assignment, technique

from ..models.state import BUFFER_KEYS, SHOWABLE, InspectorState
from ..models.subscriptions import Subscriptions
from ..results.pictures import buffer_about, buffer_title
from ..results.references import truth_title
from .text import scrolling

RENDER_SIZES = {"window": None, "640×480": (640, 480), "320×240": (320, 240),
                "1280×720": (1280, 720), "160×120": (160, 120)}
_KEY_OF_BUFFER = {name: key for key, name in BUFFER_KEYS.items()}
_KEYS = {"radius": "r / R"}  # a shared parameter's keys, shown in its label
COMBO_CHARACTERS = 16  # what a choice box shows of its entry (its list shows it whole)
SCROLL_BAR = 16  # px the dock keeps for its scroll bar


def size_label(size: tuple[int, int] | None) -> str:
    return "window" if size is None else f"{size[0]}×{size[1]}"


def parameter_widget(p: Parameter, on_change: Callable[[object], None]) -> QWidget:
    """The control of one parameter, by its type and range, calling ``on_change(value)``
    when the user changes it: a check box (bool), a combo box (choices), a spin box."""
    if p.kind is bool:
        widget = QCheckBox(p.label)
        widget.toggled.connect(on_change)
    elif p.kind is str:
        widget = QComboBox()
        widget.addItems(list(p.choices))
        widget.currentTextChanged.connect(on_change)
    elif p.kind is int:
        widget = QSpinBox()
        widget.setRange(int(p.low if p.low is not None else -2**31),
                        int(p.high if p.high is not None else 2**31 - 1))
        widget.setKeyboardTracking(False)
        widget.valueChanged.connect(lambda v: on_change(int(v)))
    else:
        widget = QDoubleSpinBox()
        widget.setDecimals(p.decimals)
        low = p.low if p.low is not None else -1e9
        widget.setRange(low + (10.0 ** -p.decimals if p.above else 0.0),
                        p.high if p.high is not None else 1e4)
        if p.step is not None:
            widget.setSingleStep(p.step)
        widget.setKeyboardTracking(False)
        widget.valueChanged.connect(lambda v: on_change(float(v)))
    widget.setToolTip(f"{p.help} ({p.allowed()}; {p.flag} on the command line)")
    return widget


def show_value(widget: QWidget, value) -> None:
    """Set ``widget`` to ``value`` without its signal, only if it differs (a spin box
    repaints on every setValue, and every repaint in the window costs a texture upload on
    llvmpipe)."""
    with QSignalBlocker(widget):
        if isinstance(widget, QCheckBox):
            if widget.isChecked() != value:
                widget.setChecked(value)
        elif isinstance(widget, QComboBox):
            if widget.currentText() != value:
                widget.setCurrentText(value)
        elif widget.value() != value:
            widget.setValue(value)


class ControlsDock(QDockWidget):
    save_viewport_requested = Signal()
    load_rays_requested = Signal()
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
        self.assignment = QCheckBox("As the assignment")
        self.assignment.setToolTip(
            "follow the assignment's text alone: the hemisphere rays with cosine weighting and "
            "nearest reads, and where the inspector departs from the text, the text's way:\n"
            + "\n".join(f"• {d.assignment} (the inspector: {d.inspector})"
                        for d in DEPARTURES) + "\n(--as-assignment on the command line)")
        form.addRow(self.ssao)
        form.addRow(self.assignment)
        form.addRow("technique", self.technique)
        # the shared parameters (their own labels for each technique; bools as check boxes)
        self.shared: dict[str, QWidget] = {}
        for name, p in SHARED.items():
            widget = parameter_widget(p, lambda v, name=name: self._update(**{name: v}))
            self.shared[name] = widget
            if p.kind is bool:
                form.addRow(widget)
            else:
                keys = f"  ({_KEYS[name]})" if name in _KEYS else ""
                form.addRow(p.label + keys, widget)
        self.radius = self.shared["radius"]
        self.cosine, self.interpolate, self.interleave = (
            self.shared[n] for n in ("cosine", "interpolate", "interleave"))
        # every technique's own parameters; the current technique's rows are shown
        self.parameters: dict[tuple[str, str], QWidget] = {}
        for spec in TECHNIQUES.values():
            for p in spec.parameters:
                widget = parameter_widget(
                    p, lambda v, t=spec.name, n=p.name: self._update_values(t, **{n: v}))
                self.parameters[spec.name, p.name] = widget
                if p.kind is bool:
                    form.addRow(widget)
                else:
                    keys = "  (e / E)" if p.name == spec.stepped else ""
                    form.addRow(p.label + keys, widget)
        self.buffer = QComboBox()
        for name in SHOWABLE:
            self.buffer.addItem(name, name)
        self._name_buffers()
        self._sizes = dict(RENDER_SIZES)
        self.render_size = QComboBox()
        self.render_size.addItems(list(self._sizes))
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
        rays = QHBoxLayout()
        self.load_rays = QPushButton("Load rays…")
        self.load_rays.setToolTip("your own rays (text: one x y z a line, commas allowed; or "
                                  ".npy N×3) for the hemisphere pass or your shader, checked "
                                  "first; the findings are on the Ray hemisphere dock")
        self.clear_rays = QPushButton("Settings' rays")
        self.clear_rays.setToolTip("back to the rays the settings make (count, distribution)")
        rays.addWidget(self.load_rays)
        rays.addWidget(self.clear_rays)
        outer.addLayout(rays)
        outer.addWidget(self.reset_camera)
        outer.addStretch(1)
        # a long entry (a technique's title, an error map's name) does not widen the dock:
        # the boxes show what fits, their lists the whole text
        for box in body.findChildren(QComboBox):
            box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            box.setMinimumContentsLength(COMBO_CHARACTERS)
            box.view().setTextElideMode(Qt.TextElideMode.ElideNone)
        # the rows a technique shows do not set the window's minimum height either: the
        # controls scroll where the dock is shorter than them
        self.setWidget(scrolling(body))
        self.setMinimumWidth(body.minimumSizeHint().width() + SCROLL_BAR)

        self.ssao.toggled.connect(lambda on: self._update(enabled=on))
        self.assignment.toggled.connect(self._on_assignment_toggled)
        self.technique.currentIndexChanged.connect(
            lambda i: self._update(technique=self.technique.itemData(i)))
        self.buffer.currentIndexChanged.connect(
            lambda i: state.set_buffer(self.buffer.itemData(i)))
        self.render_size.currentTextChanged.connect(
            lambda t: state.set_render_size(self._sizes[t]))
        self.save_viewport.clicked.connect(self.save_viewport_requested)
        self.save_visibility.clicked.connect(self.save_visibility_requested)
        self.reset_camera.clicked.connect(state.reset_camera)
        self.load_rays.clicked.connect(self.load_rays_requested)
        self.clear_rays.clicked.connect(lambda: state.set_ray_set(None))
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(state.settings_changed, self._on_settings_changed)
        self.subscriptions.connect(state.buffer_changed, self._on_buffer_changed)
        self.subscriptions.connect(state.scene_changed, self._name_buffers)
        self.subscriptions.connect(state.render_size_changed, self._on_render_size_changed)
        self.subscriptions.connect(state.rays_changed, self._on_rays_changed)
        self._on_settings_changed()
        self._on_buffer_changed()
        self._on_render_size_changed()

    def widget(self, technique_name: str, parameter: str) -> QWidget:
        """The control of technique ``technique_name``'s ``parameter``."""
        return self.parameters[technique_name, parameter]

    def _update(self, **changes) -> None:
        try:
            self.state.update_settings(**changes)
        except ValueError:
            self._on_settings_changed()  # put the control back to the valid value

    def _update_values(self, technique_name: str, **changes) -> None:
        try:
            self.state.update_values(technique_name, **changes)
        except ValueError:
            self._on_settings_changed()

    def _on_assignment_toggled(self, on: bool) -> None:
        try:
            self.state.follow_assignment(on)
        except ValueError:  # a value the scene does not take
            self._on_settings_changed()

    def _on_settings_changed(self) -> None:
        """Show the state's settings, the current technique's rows only."""
        s = self.state.settings
        spec = technique(s.technique)
        show_value(self.ssao, s.enabled)
        show_value(self.assignment, follows_assignment(s))  # derived from the settings
        for name, widget in self.shared.items():
            show_value(widget, getattr(s, name))
        for p in spec.shared_parameters():  # its own labels for the shared ones
            widget = self.shared[p.name]
            if isinstance(widget, QCheckBox) and widget.text() != p.label:
                widget.setText(p.label)
        self._on_rays_changed()
        reads = {*EVERY_TECHNIQUE, *spec.reads}
        for name, widget in self.shared.items():
            if self.form.isRowVisible(widget) != (name in reads):
                self.form.setRowVisible(widget, name in reads)
        for (name, parameter), widget in self.parameters.items():
            own = name == s.technique
            if own:
                values = spec.values(s)
                show_value(widget, getattr(values, parameter))
                p = spec.parameters[parameter]
                applies = p.applies(values)
                widget.setEnabled(applies)
                widget.setToolTip(f"{p.help} ({p.allowed()}; {p.flag} on the command line)"
                                  if applies else f"{p.label} does not matter with these "
                                  "values")
            if self.form.isRowVisible(widget) != own:
                self.form.setRowVisible(widget, own)
        with QSignalBlocker(self.technique):
            index = self.technique.findData(s.technique)
            if self.technique.currentIndex() != index:
                self.technique.setCurrentIndex(index)

    def _on_buffer_changed(self) -> None:
        with QSignalBlocker(self.buffer):
            self.buffer.setCurrentIndex(self.buffer.findData(self.state.buffer))

    def _on_rays_changed(self) -> None:
        """The ray buttons follow the technique (only the ray passes take rays) and the
        state (loaded or not)."""
        takes = "ray_count" in {p.name for p in technique(self.state.settings.technique)
                                .parameters}
        self.load_rays.setEnabled(takes)
        self.clear_rays.setEnabled(takes and self.state.ray_set is not None)
        ray_set = self.state.ray_set
        self.load_rays.setText("Load rays…" if ray_set is None
                               else f"Rays: {ray_set.source} ({ray_set.check.count})")

    def _on_render_size_changed(self) -> None:
        size = self.state.render_size
        label = size_label(size)
        with QSignalBlocker(self.render_size):
            if self.render_size.findText(label) < 0:
                self.render_size.addItem(label)
                self._sizes[label] = size
            self.render_size.setCurrentText(label)

    def _name_buffers(self) -> None:
        """Each buffer's title, key and tooltip; an error map's names the scene's truth (a
        replayed frame's is its AO pass, not ray-traced)."""
        truth = truth_title(self.state.scene)
        for i in range(self.buffer.count()):
            name = self.buffer.itemData(i)
            key = _KEY_OF_BUFFER.get(name)
            title = buffer_title(name, truth)
            self.buffer.setItemText(i, f"{title}  ({key})" if key else title)
            self.buffer.setItemData(i, buffer_about(name, truth), Qt.ItemDataRole.ToolTipRole)
