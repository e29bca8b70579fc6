"""Your shader dock: the user's shader (--shader FILE) against the assignment's reference
on the frame shown (models/user_diagnosis.py): RMSE and bias set against the floor a choice
of frame allows, the difference map (yours - reference: blue darker, red lighter), and the
pixels that differ most, as a list; a click on a row, or on the map, selects that pixel
for the pixel inspector, which runs each of its rays through your shader alone."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDockWidget,
    QHeaderView,
    QLabel,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..models.subscriptions import Subscriptions
from ..models.user_diagnosis import UserDiagnosis
from ..results.pictures import ERROR_LIMIT, error_rgb8
from .text import fixed_lines, set_text

COLUMNS = ("column", "row", "yours", "reference", "difference")


class UserShaderDock(QDockWidget):
    def __init__(self, model: UserDiagnosis, state, parent: QWidget | None = None):
        super().__init__("Your shader", parent)
        self.setObjectName("user_shader_dock")
        self.model, self.state = model, state
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(4, 4, 4, 4)
        self.summary = fixed_lines(QLabel(), 3)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.floor = fixed_lines(QLabel(), 4)
        self.floor.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setBackground((40, 40, 44))
        self.graphics.setMinimumSize(120, 90)
        self.map_title = pg.LabelItem(f"yours − reference: blue darker, red lighter "
                                      f"(±{ERROR_LIMIT:g})", color=(200, 200, 205), size="8pt")
        self.graphics.addItem(self.map_title, row=0, col=0)
        self.view = self.graphics.addViewBox(row=1, col=0, enableMenu=False, invertY=True,
                                             lockAspect=True)
        self.image = pg.ImageItem(axisOrder="row-major")
        self.view.addItem(self.image)
        self.marks = pg.ScatterPlotItem(size=10, symbol="o", pen=pg.mkPen((255, 215, 0), width=2),
                                        brush=None, pxMode=True)
        self.view.addItem(self.marks)
        self.image.mouseClickEvent = self._on_map_clicked
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.table.setToolTip("the pixels where yours differs most from the reference: click "
                              "one to inspect it ray by ray")
        self.table.cellClicked.connect(self._on_row_clicked)
        split = QSplitter(Qt.Orientation.Vertical)
        split.addWidget(self.graphics)
        split.addWidget(self.table)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        layout.addWidget(self.summary)
        layout.addWidget(self.floor)
        layout.addWidget(split, 1)
        self.setWidget(body)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(model.changed, self.show_diagnosis)
        self.visibilityChanged.connect(model.set_active)
        self.show_diagnosis()

    def rows(self) -> list[tuple[int, int]]:
        """The pixels listed, in order."""
        d = self.model.diagnosis
        return [] if d is None else [(w.column, w.row) for w in d.worst]

    def show_diagnosis(self) -> None:
        d = self.model.diagnosis
        if d is None:
            set_text(self.summary, self.model.message)
            set_text(self.floor, "")
            self.image.clear()
            self.marks.setData([], [])
            self.table.setRowCount(0)
            return
        set_text(self.summary, d.summary())
        set_text(self.floor, d.judgement() or "")
        foreground = np.isfinite(d.difference)
        shape = self.image.image.shape[:2] if self.image.image is not None else None
        self.image.setImage(error_rgb8(np.nan_to_num(d.difference), foreground),
                            autoLevels=False, levels=(0, 255))
        if shape != d.difference.shape:
            self.view.autoRange(padding=0)
        self.marks.setData([w.column + 0.5 for w in d.worst], [w.row + 0.5 for w in d.worst])
        self.table.setRowCount(len(d.worst))
        for i, w in enumerate(d.worst):
            for j, value in enumerate((w.column, w.row, w.yours, w.reference, w.difference)):
                text = str(value) if j < 2 else f"{value:+.3f}" if j == 4 else f"{value:.3f}"
                item = QTableWidgetItem(text)
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(i, j, item)

    def _on_row_clicked(self, row: int, _column: int) -> None:
        pixels = self.rows()
        if 0 <= row < len(pixels):
            self.state.select_pixel(pixels[row])

    def _on_map_clicked(self, event) -> None:
        d = self.model.diagnosis
        if d is None:
            return
        p = event.pos()
        col, row = int(p.x()), int(p.y())
        h, w = d.difference.shape
        if 0 <= col < w and 0 <= row < h:
            self.state.select_pixel((col, row))
            event.accept()
