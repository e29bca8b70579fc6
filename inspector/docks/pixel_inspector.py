"""Pixel inspector dock: every sample of the selected pixel, as the CPU reference
(gl.reference.inspect_pixel) computes it, and the CPU visibility next to the GPU's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QDockWidget,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from ..probe import AGREEMENT_TOLERANCE, Probe


def _vector(v) -> str:
    return "(" + ", ".join(f"{float(x):+.5f}" for x in v) + ")"


def _number(x) -> str:
    x = float(x)
    return "—" if np.isnan(x) else f"{x:.6g}"


@dataclass(frozen=True)
class Column:
    title: str
    value: Callable  # (inspection, i) -> raw value
    text: Callable  # raw value -> display text
    tip: str


COLUMNS = (
    Column("#", lambda s, i: i, str, "sample (ray) index"),
    Column("ray (local)", lambda s, i: tuple(s.rays[i].tolist()), _vector,
           "the ray in the normal's frame: +z is the normal"),
    Column("direction (eye)", lambda s, i: tuple(s.direction[i].tolist()), _vector,
           "d = T r.x + B r.y + N r.z, eye space"),
    Column("sample point", lambda s, i: tuple(s.sample[i].tolist()), _vector,
           "p + radius d, eye space"),
    Column("window", lambda s, i: tuple(s.window[i].tolist()),
           lambda v: f"({v[0]:.2f}, {v[1]:.2f})",
           "projected position in window pixels, origin bottom-left"),
    Column("texel", lambda s, i: tuple(int(v) for v in s.texel[i]),
           lambda v: "off screen" if v[0] < 0 else f"({v[0]}, {v[1]})",
           "the (column, row) read, top row first"),
    Column("stored z nearest", lambda s, i: float(s.stored_z_nearest[i]), _number,
           "eye-space z stored at the texel (nearest)"),
    Column("stored z linear", lambda s, i: float(s.stored_z_linear[i]), _number,
           "eye-space z bilinearly interpolated there"),
    Column("sample z", lambda s, i: float(s.sample[i, 2]), _number, "the sample point's z"),
    Column("blocked", lambda s, i: bool(s.blocked[i]), lambda v: "yes" if v else "no",
           "stored z < 0 and sample z < stored z"),
    Column("own texel", lambda s, i: bool(s.own_texel[i]), lambda v: "yes" if v else "",
           "in the pixel's own texel on a camera-facing surface: never blocked"),
    Column("weight", lambda s, i: float(s.weight[i]), _number,
           "dot(N, d) with cosine weighting, else 1"),
    Column("contribution", lambda s, i: float(s.contribution[i]), _number,
           "what this sample takes off the visibility"),
)
ROW_COLORS = {
    "unblocked": QColor(205, 240, 210),
    "blocked": QColor(250, 205, 205),
    "background": QColor(225, 225, 225),
    "off screen": QColor(225, 225, 225),
}


class SampleTableModel(QAbstractTableModel):
    """Rows: samples; DisplayRole gives the text, UserRole the raw number (or tuple)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.probe: Probe | None = None

    def set_probe(self, probe: Probe | None) -> None:
        self.beginResetModel()
        self.probe = probe
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: N802, B008 (Qt's API)
        return 0 if self.probe is None or parent.isValid() else len(self.probe.inspection.rays)

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: N802, B008 (Qt's API)
        return 0 if parent.isValid() else len(COLUMNS)

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        if self.probe is None or not index.isValid():
            return None
        column, row = COLUMNS[index.column()], index.row()
        if role == Qt.ItemDataRole.DisplayRole:
            return column.text(column.value(self.probe.inspection, row))
        if role == Qt.ItemDataRole.UserRole:
            return column.value(self.probe.inspection, row)
        if role == Qt.ItemDataRole.BackgroundRole:
            return ROW_COLORS.get(self.probe.kinds[row])
        if role == Qt.ItemDataRole.ForegroundRole:
            return QColor(20, 20, 20)
        if role == Qt.ItemDataRole.ToolTipRole:
            return f"{self.probe.kinds[row]}: {column.tip}"
        return None

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if role == Qt.ItemDataRole.DisplayRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section].title
        if role == Qt.ItemDataRole.ToolTipRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section].tip
        return None


def describe_probe(probe: Probe) -> tuple[str, str]:
    """(summary text, verdict text) for the dock's header."""
    i = probe.inspection
    summary = (f"pixel ({i.pixel[0]}, {i.pixel[1]}) · {i.status} · position {_vector(i.position)}"
               f" · normal {_vector(i.normal)} · {int(np.count_nonzero(i.blocked))} of "
               f"{len(i.rays)} blocked · stored z {'linear' if i.interpolate else 'nearest'}")
    cpu = f"CPU visibility {i.visibility:.6f}"
    refs = probe.references
    references = "" if refs is None else (
        f" · references: converged {refs.converged:.6f} ({refs.converged_rays} rays), "
        f"ray-traced {refs.raytraced:.6f} ({refs.truth_rays} rays)")
    if probe.gpu_visibility is None:
        return summary, f"{cpu} · GPU: SSAO is off (press s), nothing to compare{references}"
    gpu = f"GPU {probe.gpu_visibility:.6f}"
    if probe.agree:
        return summary, f"{cpu} · {gpu} · agree (|Δ| = {probe.difference:.1e}){references}"
    ties = probe.near_ties()
    why = (f"; samples {', '.join(map(str, ties))} are decided within float32 rounding"
           if len(ties) else "")
    return summary, (f"{cpu} · {gpu} · DIFFER by {probe.difference:.6f} "
                     f"(> {AGREEMENT_TOLERANCE:g}){why}{references}")


class PixelInspectorDock(QDockWidget):
    export_requested = Signal(str)  # "csv" or "json"
    clear_requested = Signal()

    def __init__(self, parent: QWidget | None = None):
        super().__init__("Pixel inspector", parent)
        self.setObjectName("pixel_inspector_dock")
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(2, 2, 2, 2)
        self.summary = QLabel("Click a pixel of the viewport or of a buffer view.")
        self.summary.setWordWrap(True)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.verdict = QLabel("")
        self.verdict.setWordWrap(True)  # the references' values make it long
        self.verdict.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.model = SampleTableModel(self)
        self.table = QTableView()
        self.table.setModel(self.model)
        self.table.setAlternatingRowColors(False)
        self.table.verticalHeader().setVisible(False)
        self.table.verticalHeader().setDefaultSectionSize(20)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        buttons = QHBoxLayout()
        self.export_csv = QPushButton("Export CSV…")
        self.export_json = QPushButton("Export JSON…")
        self.clear = QPushButton("Clear selection")
        for button in (self.export_csv, self.export_json):
            button.setEnabled(False)
        self.export_csv.clicked.connect(lambda: self.export_requested.emit("csv"))
        self.export_json.clicked.connect(lambda: self.export_requested.emit("json"))
        self.clear.clicked.connect(self.clear_requested)
        buttons.addWidget(self.export_csv)
        buttons.addWidget(self.export_json)
        buttons.addStretch(1)
        buttons.addWidget(self.clear)
        layout.addWidget(self.summary)
        layout.addWidget(self.verdict)
        layout.addWidget(self.table, 1)
        layout.addLayout(buttons)
        self.setWidget(body)
        self.probe: Probe | None = None

    def set_probe(self, probe: Probe | None) -> None:
        self.probe = probe
        self.model.set_probe(probe)
        for button in (self.export_csv, self.export_json):
            button.setEnabled(probe is not None)
        if probe is None:
            self.summary.setText("Click a pixel of the viewport or of a buffer view "
                                 "(arrow keys move it by one pixel).")
            self.verdict.setText("")
            self.verdict.setStyleSheet("")
            return
        summary, verdict = describe_probe(probe)
        self.summary.setText(summary)
        self.verdict.setText(verdict)
        color = {True: "#1f7a33", False: "#b3261e", None: "#555555"}[probe.agree]
        self.verdict.setStyleSheet(f"color: {color}; font-weight: bold;")
