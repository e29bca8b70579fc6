"""Pixel inspector dock: every sample of the selected pixel, as the CPU twin of the frame's
technique computes it (the probe: models/probe.py), and the CPU visibility next to the
GPU's. Its columns are the inspection's own ``fields``, its rows coloured by the kinds the
technique declares, and the lines above the table (one per slice, say) the technique's own
(gl/techniques: ``pixel_summary``, ``pixel_lines``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, QSortFilterProxyModel, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QDockWidget,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPlainTextEdit,
    QSplitter,
    QTableView,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from gl.techniques.inspection import SampleField

from ..models.probe import PixelProbe
from ..models.state import InspectorState
from ..models.subscriptions import Subscriptions
from ..results.probe import AGREEMENT_TOLERANCE, Probe, pixel_text
from ..results.references import RAYTRACED_TITLE
from .text import fixed_lines, set_text

DETAIL_LINES_SHOWN = 3  # the technique's lines (one per slice, say) shown at first


def _vector(v) -> str:
    return "(" + ", ".join(f"{float(x):+.5f}" for x in v) + ")"


def _number(x) -> str:
    x = float(x)
    return "—" if np.isnan(x) else f"{x:.6g}"


# How a sample field of each kind (gl/twin/*: the inspection's ``fields``) is shown.
TEXT_OF_KIND: dict[str, Callable[[object], str]] = {
    "index": str,
    "vector": _vector,
    "window": lambda v: f"({v[0]:.2f}, {v[1]:.2f})",
    "texel": lambda v: "off screen" if v[0] < 0 else f"({v[0]}, {v[1]})",
    "number": lambda v: "—" if v is None else _number(v),
    "text": str,
    "yes/no": lambda v: "yes" if v else "no",
    "mark": lambda v: "yes" if v else "",
}


def row_colors(probe: Probe) -> dict[str, QColor]:
    """A row's background by its sample's kind: the kind's colour, pale (gl/views.py)."""
    return {k.name: QColor(*k.pale()) for k in probe.spec.kinds}


SORT_ROLE = Qt.ItemDataRole.UserRole + 1  # what a click on the header sorts by


def sort_key(value) -> object:
    """A value the table can sort by: a number as it is, a pair (a texel) by its first
    coordinate, a flag as 0/1, None or NaN below every number."""
    if isinstance(value, (tuple, list, np.ndarray)):
        value = value[0] if len(value) else None
    if value is None:
        return -math.inf
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return -math.inf if math.isnan(float(value)) else float(value)
    return str(value)


def user_fields(match) -> tuple[SampleField, ...]:
    """The columns a user's shader adds: its verdict for each ray alone, the reference's
    at its best turn of the frame, and whether the two differ."""
    return (
        SampleField("yours", lambda s, i: not bool(match.yours_open[i]), "yes/no",
                    "blocked in your shader, run with this ray alone at the pixel"),
        SampleField("reference (turned)", lambda s, i: not bool(match.reference_open[i]),
                    "yes/no", "blocked in the assignment's reference with its frame turned "
                    f"{match.turn_degrees:g}°{' and mirrored' if match.mirrored else ''} "
                    "(the turn that agrees best)"),
        SampleField("differs", lambda s, i: bool(match.yours_open[i] != match.reference_open[i]),
                    "mark", "your verdict and the reference's differ at its best turn: a "
                    "mistake, not a choice of frame"),
    )


class SampleTableModel(QAbstractTableModel):
    """Rows: samples; DisplayRole gives the text, UserRole the raw number (or tuple),
    SORT_ROLE a key to sort by. Texts and keys are made once per probe (a table repainted,
    sized or sorted asks for them many times)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.probe: Probe | None = None
        self.colors: dict[str, QColor] = {}
        self.texts: list[list[str]] = []
        self.keys: list[list[object]] = []

    def set_probe(self, probe: Probe | None) -> None:
        self.beginResetModel()
        self.probe = probe
        self.colors = {} if probe is None else row_colors(probe)
        values = [] if probe is None else [
            [column.value(probe.inspection, row) for column in self.fields]
            for row in range(probe.inspection.sample_count)]
        self.texts = [[TEXT_OF_KIND[column.kind](v) for column, v in zip(self.fields, row,
                                                                         strict=True)]
                      for row in values]
        self.keys = [[sort_key(v) for v in row] for row in values]
        self.endResetModel()

    @property
    def fields(self):
        if self.probe is None:
            return ()
        own = type(self.probe.inspection).fields
        match = self.probe.user_match
        if match is None:
            return own
        index, rest = own[:1], own[1:]  # the sample's number first, as always
        return (*index, *user_fields(match), *rest)

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: N802, B008 (Qt's API)
        return 0 if self.probe is None or parent.isValid() else \
            self.probe.inspection.sample_count

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: N802, B008 (Qt's API)
        return 0 if parent.isValid() else len(self.fields)

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        if self.probe is None or not index.isValid():
            return None
        column, row = self.fields[index.column()], index.row()
        if role == Qt.ItemDataRole.DisplayRole:
            return self.texts[row][index.column()]
        if role == Qt.ItemDataRole.UserRole:
            return column.value(self.probe.inspection, row)
        if role == SORT_ROLE:
            return self.keys[row][index.column()]
        if role == Qt.ItemDataRole.BackgroundRole:
            return self.colors.get(self.probe.kinds[row])
        if role == Qt.ItemDataRole.ForegroundRole:
            return QColor(20, 20, 20)
        if role == Qt.ItemDataRole.ToolTipRole:
            return f"{self.probe.kinds[row]}: {column.tip}"
        return None

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if orientation != Qt.Orientation.Horizontal or section >= len(self.fields):
            return None
        if role == Qt.ItemDataRole.DisplayRole:
            return self.fields[section].title
        if role == Qt.ItemDataRole.ToolTipRole:
            return self.fields[section].tip
        return None


def describe_probe(probe: Probe) -> tuple[str, str]:
    """(summary text, verdict text) for the dock's header."""
    i = probe.inspection
    head = (f"{pixel_text(i.pixel)} · {i.status} · position {_vector(i.position)}"
            f" · normal {_vector(i.normal)} · ")
    lookup = f"stored z {'linear' if i.interpolate else 'nearest'}"
    summary = head + f"{probe.spec.pixel_summary(i, probe.settings)} · {lookup}"
    spec = probe.spec
    cpu = f"{spec.cpu_title} {i.visibility:.6f}"
    refs = probe.references
    if refs is None:
        truth = ""
    elif math.isnan(refs.raytraced):
        truth = "no truth (none in the replayed frame)"
    elif refs.truth_title == RAYTRACED_TITLE:
        truth = f"ray-traced {refs.raytraced:.6f} ({refs.truth_rays} rays)"
    else:
        truth = f"{refs.truth_title} {refs.raytraced:.6f}"
    references = "" if refs is None else (
        f" · references: converged {refs.converged:.6f} ({refs.converged_text}), {truth}")
    if probe.gpu_visibility is None:
        return summary, f"{cpu} · GPU: SSAO is off (press s), nothing to compare{references}"
    gpu = f"{spec.gpu_title} {probe.gpu_visibility:.6f}"
    if not spec.twin_of_pass:  # the user's shader against the reference: no twin to agree
        match = "" if probe.user_match is None else f" · {probe.user_match.text()}"
        return summary, (f"{gpu} · {cpu} · difference {probe.gpu_visibility - i.visibility:+.6f}"
                         f"{match}{references}")
    if probe.agree:
        return summary, f"{cpu} · {gpu} · agree (|Δ| = {probe.difference:.1e}){references}"
    ties = probe.near_ties()
    why = (f"; samples {', '.join(map(str, ties))} are decided within float32 rounding"
           if len(ties) else "")
    return summary, (f"{cpu} · {gpu} · DIFFER by {probe.difference:.6f} "
                     f"(> {AGREEMENT_TOLERANCE:g}){why}{references}")


class PixelInspectorDock(QDockWidget):
    export_requested = Signal(str)  # "csv" or "json"

    def __init__(self, probe: PixelProbe, state: InspectorState, parent: QWidget | None = None):
        super().__init__("Pixel inspector", parent)
        self.setObjectName("pixel_inspector_dock")
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(2, 2, 2, 2)
        self.summary = fixed_lines(QLabel("Click a pixel of the viewport or of a buffer view."),
                                   2)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.verdict = fixed_lines(QLabel(""), 2)  # the references' values make it long
        self.verdict.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        # the technique's own lines: GTAO's one per slice (direction, gamma, horizons,
        # visibility), ...
        self.details = QPlainTextEdit()
        self.details.setReadOnly(True)
        self.details.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        line = self.details.fontMetrics().lineSpacing()
        self.details.setMinimumHeight(line + 12)
        self.details.hide()
        self.model = SampleTableModel(self)
        # a click on a column's header sorts by it (the raw values, not their texts)
        self.sorted = QSortFilterProxyModel(self)
        self.sorted.setSourceModel(self.model)
        self.sorted.setSortRole(SORT_ROLE)
        self.table = QTableView()
        self.table.setModel(self.sorted)
        self.table.setSortingEnabled(True)
        self.table.sortByColumn(0, Qt.SortOrder.AscendingOrder)  # sample order
        self.table.setAlternatingRowColors(False)
        self.table.verticalHeader().setVisible(False)
        self.table.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 4)
        # sized to the contents when the columns change (another technique), not with
        # every probe: sizing reads every cell, which made each arrow key 40 ms slower
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self._columns: tuple = ()
        # beside the verdict, short: the table keeps the dock's height (at 1366x768 a GTAO
        # pixel showed 2 rows of it)
        buttons = QHBoxLayout()
        buttons.setSpacing(2)
        self.export_csv = QToolButton()
        self.export_csv.setText("CSV…")
        self.export_csv.setToolTip("export the table (and the pixel and settings) as CSV")
        self.export_json = QToolButton()
        self.export_json.setText("JSON…")
        self.export_json.setToolTip("export the probe (samples, lines, settings) as JSON")
        self.clear = QToolButton()
        self.clear.setText("Clear")
        self.clear.setToolTip("clear the selection (Esc)")
        for button in (self.export_csv, self.export_json):
            button.setEnabled(False)
        self.export_csv.clicked.connect(lambda: self.export_requested.emit("csv"))
        self.export_json.clicked.connect(lambda: self.export_requested.emit("json"))
        self.clear.clicked.connect(lambda: state.select_pixel(None))
        buttons.addWidget(self.export_csv)
        buttons.addWidget(self.export_json)
        buttons.addWidget(self.clear)
        verdict_row = QHBoxLayout()
        verdict_row.addWidget(self.verdict, 1)
        verdict_row.addLayout(buttons)
        # the technique's lines over the table, the split between them the user's
        self.split = QSplitter(Qt.Orientation.Vertical)
        self.split.addWidget(self.details)
        self.split.addWidget(self.table)
        self.split.setChildrenCollapsible(False)
        self.split.setStretchFactor(1, 1)
        self.split.setSizes([DETAIL_LINES_SHOWN * line + 12, 10 * line])
        layout.addWidget(self.summary)
        layout.addLayout(verdict_row)
        layout.addWidget(self.split, 1)
        self.setWidget(body)
        self.probe: Probe | None = None
        self.detail_lines: list[str] = []
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(probe.probed, self.set_probe)

    def set_probe(self, probe: Probe | None) -> None:
        self.probe = probe
        self.model.set_probe(probe)
        columns = tuple(f.title for f in self.model.fields)
        if probe is not None and columns != self._columns:
            self._columns = columns
            self.table.resizeColumnsToContents()
        for button in (self.export_csv, self.export_json):
            button.setEnabled(probe is not None)
        if probe is None:
            set_text(self.summary, "Click a pixel of the viewport or of a buffer view "
                                 "(arrow keys move it by one pixel).")
            set_text(self.verdict, "")
            self.verdict.setStyleSheet("")
            self._show_details([])
            return
        summary, verdict = describe_probe(probe)
        set_text(self.summary, summary)
        set_text(self.verdict, verdict)
        agree = probe.agree if probe.spec.twin_of_pass else None  # no twin: no verdict
        color = {True: "#1f7a33", False: "#b3261e", None: "#555555"}[agree]
        self.verdict.setStyleSheet(f"color: {color}; font-weight: bold;")
        self._show_details(probe.spec.pixel_lines(probe.inspection))

    def _show_details(self, lines: list[str]) -> None:
        self.detail_lines = lines
        text = "\n".join(lines)
        if self.details.toPlainText() != text:
            self.details.setPlainText(text)
        self.details.setVisible(bool(lines))
