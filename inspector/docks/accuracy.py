"""Accuracy vs cost dock: error against milliseconds, log-log, as the bench plots it, with
the current setting marked live; the references it is measured against (computed in a
worker thread, cancellable); a sweep of settings or a bench JSON file for the curves.

It shows what the accuracy model (models/accuracy.py) holds, subscribed to its signals,
and asks it to compute; no GL here.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDockWidget,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from gl.techniques import TECHNIQUES

from ..bench.config import MAX_REFERENCE_RAYS
from ..models.accuracy import SWEEP_REPEAT, SWEEP_TECHNIQUES, AccuracyModel, setting_text
from ..models.subscriptions import Subscriptions
from ..results.references import RAYTRACED_TITLE, STAGE_TITLES, STAGES
from .accuracy_plot import AccuracyPlot, positive
from .text import fixed_lines, scrolling, set_text

# {truth}: what the truth is, the scene's triangles ray-traced or a replayed frame's own AO
# pass (inspector/results/references.py: truth_title)
REFERENCES = {"converged": "converged SSAO (sampling error)",
              "raytraced": "{truth} (total error)"}
ERROR_LIMITS = (0.05, 0.1, 0.25, 0.5, 1.0)
INTERLEAVE_CHOICES = {"plain": (False,), "interleaved": (True,), "both": (False, True)}
NUMBER_LINES = 3  # the current setting, and a line for each reference


class AccuracyDock(QDockWidget):
    def __init__(self, model: AccuracyModel, parent: QWidget | None = None):
        super().__init__("Accuracy vs cost", parent)
        self.setObjectName("accuracy_dock")
        self.model = model
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.setSpacing(4)

        # references: each technique's converged quality, the truth's rays
        self.qualities: dict[str, QSpinBox] = {}
        rays_row = QGridLayout()
        rays_row.setContentsMargins(0, 0, 0, 0)
        for k, (name, spec) in enumerate(TECHNIQUES.items()):
            c = spec.converged_reference
            box = QSpinBox()
            box.setRange(c.low, c.high)
            box.setValue(model.quality_of(name))
            box.setPrefix(f"{spec.short}: ")
            box.setToolTip(f"{spec.short}'s converged reference, {c.unit}: "
                           f"{spec.converged_text(box.value())} now; the bench uses "
                           f"{spec.converged_text(c.bench)}")
            self.qualities[name] = box
            rays_row.addWidget(box, k // 2, 1 + k % 2)
        rays_row.addWidget(QLabel("converged"), 0, 0)
        self.truth_rays = QSpinBox()
        self.truth_rays.setRange(1, MAX_REFERENCE_RAYS)
        self.truth_rays.setValue(model.truth_rays)
        self.truth_rays.setToolTip("rays per pixel of the ray-traced truth; the bench uses 1024")
        self.truth_rays.setSuffix(" rays")
        truth_row = (len(TECHNIQUES) + 1) // 2
        self.truth_label = QLabel("ray-traced")
        rays_row.addWidget(self.truth_label, truth_row, 0)
        rays_row.addWidget(self.truth_rays, truth_row, 1)
        rays_row.setColumnStretch(1, 1)
        rays_row.setColumnStretch(2, 1)
        buttons = QHBoxLayout()
        self.compute = QPushButton("Compute references")
        self.compute.setToolTip("both references of the frame on screen, at the render size, "
                                "in a worker thread")
        self.cancel = QPushButton("Cancel")
        self.cancel.setEnabled(False)
        buttons.addWidget(self.compute, 1)
        buttons.addWidget(self.cancel)
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.status.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.bars: dict[str, QProgressBar] = {}
        bars = QHBoxLayout()
        for stage in STAGES:
            bar = QProgressBar()
            bar.setFormat(f"{STAGE_TITLES[stage]} %p%")
            bar.setRange(0, 1)
            bar.hide()
            bars.addWidget(bar)
            self.bars[stage] = bar
        fixed_lines(self.status, 2)
        self.sweep_bar = QProgressBar()  # one row with the references' bars
        self.sweep_bar.setFormat("sweep %v of %m")
        self.sweep_bar.hide()
        bars.addWidget(self.sweep_bar)
        layout.addLayout(buttons)
        # the references' bars or the sweep's, in a row that keeps its height when they
        # are hidden: the plot does not move when they come and go
        bars_row = QWidget()
        bars_row.setLayout(bars)
        bars.setContentsMargins(0, 0, 0, 0)
        bars_row.setFixedHeight(self.sweep_bar.sizeHint().height())
        layout.addWidget(bars_row)
        layout.addWidget(self.status)
        references_page = QWidget()
        references_layout = QVBoxLayout(references_page)
        references_layout.setContentsMargins(4, 4, 4, 4)
        references_layout.addLayout(rays_row)

        # sweep or file: each technique's bench axes, as text the bench's flags take
        sweep = QGridLayout()
        sweep.setContentsMargins(0, 0, 0, 0)
        self.sweep_repeat = QSpinBox()
        self.sweep_repeat.setRange(1, 15)
        self.sweep_repeat.setValue(SWEEP_REPEAT)
        self.sweep_repeat.setToolTip("timed runs per setting; the median is kept")
        self.axes: dict[str, QLineEdit] = {}  # by the axis flag's name
        for spec in TECHNIQUES.values():
            for axis in spec.bench_axes:
                edit = QLineEdit(axis.text(axis.default))
                edit.setToolTip(f"{axis.help} of the sweep, as the bench's {axis.flag}")
                self.axes[axis.dest] = edit
        self.interleave = QComboBox()
        for text, choice in INTERLEAVE_CHOICES.items():
            self.interleave.addItem(text, choice)
        self.interleave.setCurrentText("both")
        self.interleave.setToolTip("interleaved SSAO (4×4 rotations and the blur): without, "
                                   "with, or both as separate lines")
        self.techniques = {name: QCheckBox(name) for name in TECHNIQUES}
        for name, box in self.techniques.items():
            box.setChecked(name in SWEEP_TECHNIQUES)
            box.setToolTip(TECHNIQUES[name].title)
        techniques_row = QHBoxLayout()
        techniques_row.addWidget(QLabel("sweep"))
        for box in self.techniques.values():
            techniques_row.addWidget(box)
        techniques_row.addStretch(1)
        sweep.addLayout(techniques_row, 0, 0, 1, 4)
        row = 1
        for spec in TECHNIQUES.values():
            for axis in spec.bench_axes:
                sweep.addWidget(QLabel(axis.flag.lstrip("-")), row, 0)
                sweep.addWidget(self.axes[axis.dest], row, 1, 1, 3)
                row += 1
        sweep.addWidget(QLabel("runs"), row, 0)
        sweep.addWidget(self.sweep_repeat, row, 1)
        sweep.addWidget(self.interleave, row, 2, 1, 2)
        sweep.setColumnStretch(1, 1)
        self.run_sweep = QPushButton("Run sweep")
        self.run_sweep.setToolTip("render every setting through the viewport, time it and "
                                  "measure it against the references; your setting is "
                                  "restored after each step")
        self.load = QPushButton("Load bench JSON…")
        self.load.setToolTip("the records of ssao-inspector bench --json")
        sweep_buttons = QHBoxLayout()
        sweep_buttons.addWidget(self.run_sweep, 1)
        sweep_buttons.addWidget(self.load, 1)
        sweep_page = QWidget()
        sweep_layout = QVBoxLayout(sweep_page)
        sweep_layout.setContentsMargins(4, 4, 4, 4)
        sweep_layout.addLayout(sweep)
        sweep_layout.addLayout(sweep_buttons)
        self.sweep_note = fixed_lines(QLabel(), 2)
        sweep_layout.addWidget(self.sweep_note)
        sweep_layout.addStretch(1)

        # the plot
        choose = QHBoxLayout()
        choose.setContentsMargins(0, 0, 0, 0)
        self.reference = QComboBox()
        for key, text in REFERENCES.items():
            self.reference.addItem(f"RMSE vs {text.format(truth=RAYTRACED_TITLE)}", key)
        self.error_limit = QComboBox()
        for v in ERROR_LIMITS:
            self.error_limit.addItem(f"±{v:g}", v)
        self.error_limit.setCurrentIndex(ERROR_LIMITS.index(model.error_limit))
        self.error_limit.setToolTip("range of the error maps in the G-buffers dock (blue: "
                                    "SSAO darker than the reference, red: brighter)")
        maps_row = QHBoxLayout()
        maps_row.addWidget(QLabel("error maps in the G-buffers dock"))
        maps_row.addWidget(self.error_limit)
        maps_row.addStretch(1)
        references_layout.addLayout(maps_row)
        references_layout.addStretch(1)
        # shows what fits (its list the whole text): a long entry does not widen the dock
        self.reference.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.reference.setMinimumContentsLength(18)
        self.truth_named: tuple[str, str] | None = None  # what the texts name the truth
        choose.addWidget(self.reference, 1)
        self.plot = AccuracyPlot()
        self.enlarge = QPushButton("Enlarge…")
        self.enlarge.setToolTip("the plot in a window of its own, with room for every label")
        self.enlarged: PlotWindow | None = None
        self.source = fixed_lines(QLabel(), 2)
        self.source.setStyleSheet("color: #555;")
        self.numbers = fixed_lines(QLabel(), NUMBER_LINES)
        self.numbers.setTextFormat(Qt.TextFormat.RichText)
        self.numbers.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        choose.addWidget(self.enlarge)
        plot_page = QWidget()
        plot_layout = QVBoxLayout(plot_page)
        plot_layout.setContentsMargins(2, 2, 2, 2)
        plot_layout.setSpacing(2)
        plot_layout.addLayout(choose)
        plot_layout.addWidget(self.plot, 1)
        plot_layout.addWidget(self.source)
        plot_layout.addWidget(self.numbers)
        # three pages, so that the plot has the dock's height (at 1366x768 it had 20 px
        # below the controls); the pages that only hold controls scroll if they must
        self.tabs = QTabWidget()
        self.tabs.setDocumentMode(True)
        self.tabs.addTab(plot_page, "Plot")
        self.tabs.addTab(scrolling(references_page), "References")
        self.tabs.addTab(scrolling(sweep_page), "Sweep")
        layout.addWidget(self.tabs, 1)
        self.setWidget(body)
        self.pictured_curves = None  # the curves object last drawn
        self.current_point: tuple[float, float] | None = None  # (ms, RMSE) marked

        self.compute.clicked.connect(self._on_compute_clicked)
        self.cancel.clicked.connect(model.cancel)
        self.run_sweep.clicked.connect(self._on_sweep_clicked)
        self.load.clicked.connect(self._on_load_clicked)
        self.enlarge.clicked.connect(self.show_enlarged)
        self.reference.currentIndexChanged.connect(lambda _: self._draw(force=True))
        self.error_limit.currentIndexChanged.connect(
            lambda i: model.set_error_limit(float(self.error_limit.itemData(i))))
        self.subscriptions = Subscriptions()
        for signal, slot in ((model.changed, self._draw),
                             # new or stale references: a sweep's refusal no longer applies
                             (model.references_changed, lambda: self._draw(force=True)),
                             (model.progress, self._on_progress),
                             (model.computer.busy_changed, self._on_busy),
                             (model.sweep.progress, self._on_sweep_progress),
                             (model.sweep.finished, self._on_busy)):
            self.subscriptions.connect(signal, slot)
        self._on_busy()
        self._draw(force=True)

    # --- actions ------------------------------------------------------------------------
    def _on_compute_clicked(self) -> None:
        self.model.compute_references({name: box.value() for name, box in
                                       self.qualities.items()}, self.truth_rays.value())

    def sweep_settings(self):
        """The settings the sweep controls describe (ValueError if they describe none)."""
        techniques = [name for name, box in self.techniques.items() if box.isChecked()]
        if not techniques:
            raise ValueError("tick at least one technique")
        grids = {}
        for name in techniques:
            spec = TECHNIQUES[name]
            for axis in spec.bench_axes:
                grids[axis.dest] = axis.parse(spec.parameters, self.axes[axis.dest].text())
        return self.model.sweep_settings(techniques, grids, self.interleave.currentData())

    def _on_sweep_clicked(self) -> None:
        try:
            self.model.run_sweep(self.sweep_settings(), self.sweep_repeat.value())
        except (ValueError, RuntimeError) as exc:
            self._refused(f"Sweep: {exc}")
            return
        self.tabs.setCurrentIndex(0)  # the plot, where its curves come
        self._on_busy()

    def _on_load_clicked(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load a bench result", "",
                                              "Bench JSON (*.json);;All files (*)")
        if path:
            self.load_file(path)

    def load_file(self, path) -> bool:
        try:
            self.model.load_curves(path)
        except ValueError as exc:
            self._refused(str(exc))
            return False
        self.tabs.setCurrentIndex(0)
        return True

    def _refused(self, text: str) -> None:
        """A refusal in red, on the plot's page and on the sweep's (where the button is)."""
        html = f"<span style='color:#b3261e'>{text}</span>"
        set_text(self.source, html)
        set_text(self.sweep_note, html)

    # --- progress -----------------------------------------------------------------------
    def _on_busy(self, _=None) -> None:
        computing = self.model.computer.busy
        sweeping = self.model.sweep.busy
        self.cancel.setEnabled(computing or sweeping)
        self.compute.setEnabled(not sweeping)
        self.run_sweep.setEnabled(not (computing or sweeping))
        for bar in self.bars.values():
            if computing and not bar.isVisible():
                # not a busy indicator: its animation would repaint the window all along
                bar.setRange(0, 1)
                bar.setValue(0)
            bar.setVisible(computing)
        self.sweep_bar.setVisible(sweeping)
        self._draw()

    def _on_progress(self, stage: str, done: int, total: int) -> None:
        bar = self.bars.get(stage)
        if bar is not None:
            bar.setRange(0, max(1, total))
            bar.setValue(done)

    def _on_sweep_progress(self, done: int, total: int) -> None:
        self.sweep_bar.setRange(0, max(1, total))
        self.sweep_bar.setValue(done)
        self.sweep_bar.setVisible(done < total)

    # --- drawing ------------------------------------------------------------------------
    @property
    def reference_key(self) -> str:
        return self.reference.currentData()

    def _draw(self, force: bool = False) -> None:
        model = self.model
        status = model.message
        if model.references is not None and model.stale_reason is not None:
            size = model.references.request.size
            status = (f"<span style='color:#b3261e'><b>Stale</b>: {model.stale_reason}; "
                      f"kept for {size[0]}×{size[1]} and that view (current again when the "
                      "frame is, or compute again): the maps and the marker are hidden."
                      "</span> " + model.message)
        elif model.references is None and not model.busy:
            status = model.message + " Compute them to see the error of this setting."
        set_text(self.status, status)
        self._name_truth()
        if force or model.curves is not self.pictured_curves:
            self._draw_curves()
        self._draw_current()

    def _name_truth(self) -> None:
        """The truth named as what it is: the plot's curves were measured against theirs
        (a bench file's or a sweep's), the references' controls against the scene's."""
        curves = self.model.curves
        truth = curves.truth if curves is not None else self.model.truth_title
        scene_truth = self.model.truth_title
        if (truth, scene_truth) == self.truth_named:
            return
        self.truth_named = (truth, scene_truth)
        for i in range(self.reference.count()):
            text = REFERENCES[self.reference.itemData(i)].format(truth=truth)
            self.reference.setItemText(i, f"RMSE vs {text}")
        self.reference.setToolTip("the error the plot shows: against each technique's "
                                  f"converged result (sampling error) or {truth} (total "
                                  "error)")
        traced = scene_truth == RAYTRACED_TITLE
        self.truth_rays.setEnabled(traced)
        self.truth_label.setText("ray-traced" if traced else "truth")
        self.truth_label.setToolTip("" if traced else "a replayed frame's truth is its own "
                                    "AO pass (the other renderer's): no rays to trace")

    @property
    def plots(self) -> list[AccuracyPlot]:
        """The dock's plot, and the enlarged one while it is open."""
        shown = self.enlarged is not None and self.enlarged.isVisible()
        return [self.plot, self.enlarged.plot] if shown else [self.plot]

    def show_enlarged(self) -> None:
        if self.enlarged is None:
            self.enlarged = PlotWindow(self)
        self.enlarged.show()
        self.enlarged.raise_()
        self._draw(force=True)

    def _draw_curves(self) -> None:
        curves, key = self.model.curves, self.reference_key
        self.pictured_curves = curves
        truth = self.model.truth_title if curves is None else curves.truth
        for plot in self.plots:
            plot.draw([] if curves is None else curves.records, key, truth)
        if self.enlarged is not None:
            self.enlarged.setWindowTitle(f"Accuracy vs cost — {self.reference.currentText()}")
        if curves is None:
            set_text(self.source, "No curves yet: run a sweep, or load a bench JSON.")
            return
        size = curves.size
        frame = self.model.frame
        where = f"{curves.scene}, {size[0]}×{size[1]}" if size else curves.scene
        what = "sweep" if curves.source == "sweep" else f"file {curves.source}"
        text = f"{what}: {where}, {len(curves.records)} settings"
        if size and frame is not None and tuple(size) != tuple(frame.size):
            text += (f". <b>Its size differs from the render size ({frame.size[0]}×"
                     f"{frame.size[1]}): times and errors do not compare with the marker.</b>")
        set_text(self.source, text)
        self.sweep_note.setText("")

    def _draw_current(self) -> None:
        current, key = self.model.current, self.reference_key
        point = None
        if current is not None and current.ssao_ms is not None \
                and positive(current.rmse(key)):
            point = (current.ssao_ms, current.rmse(key))
        self.current_point = point
        label = ""
        if point is not None:
            label = setting_text(current.settings)
        for plot in self.plots:
            plot.mark(point, label)
        html, tip = self._numbers_html()
        self.numbers.setText(html)
        self.numbers.setToolTip(f"{tip}<br>{html}" if tip else html)

    def _numbers_html(self) -> tuple[str, str]:
        """The current setting's errors (three lines), and what its tooltip adds."""
        model, current = self.model, self.model.current
        if model.references is None or model.stale_reason is not None:
            return "", ""
        if current is None:
            return "SSAO is off (press s): nothing to measure.", ""
        s = current.settings
        ms = "—" if current.ssao_ms is None else f"{current.ssao_ms:.2f} ms"
        # one line each (the dock keeps NUMBER_LINES): the radius and the pixel count are
        # in the tooltip, the radius in the status bar too
        lines = [f"<b>current</b>: {setting_text(s)} · SSAO {ms}"]
        for key, name in (("converged", "converged"), ("raytraced", "truth")):
            stats = getattr(current, key)  # short: a line of a 330 px dock
            lines.append(f"{name}: RMSE <b>{stats.rmse:.4f}</b> · bias {stats.bias:+.4f}"
                         f" · p99 {stats.p99:.4f}")
        tip = (f"{setting_text(s)}, radius {s.radius:g}: SSAO {ms}, over "
               f"{current.converged.pixels} covered pixels; RMSE, bias and the 99th "
               f"percentile of |error| against the converged result and {model.truth_title}")
        return "<br>".join(lines), tip


class PlotWindow(QDialog):
    """The accuracy plot, larger, in a window of its own (the dock draws into it)."""

    def __init__(self, dock: AccuracyDock):
        super().__init__(dock)
        self.setWindowTitle("Accuracy vs cost")
        self.plot = AccuracyPlot()
        layout = QVBoxLayout(self)
        layout.addWidget(self.plot)
        self.resize(960, 640)
