"""File > Compare with image…: an example image (a capture of the framework's window, or a
picture of its canvas) against the inspector's picture of the scene's own view, shown side
by side (example, inspector, difference) with the figures the ``compare`` command reports
(inspector/models/compare.py runs it)."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtGui import QFontDatabase, QPixmap
from PySide6.QtWidgets import (
    QDialog,
    QFileDialog,
    QGridLayout,
    QLabel,
    QMainWindow,
    QPlainTextEdit,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from ..models.compare import ImageComparison

IMAGE_FILTER = "Images (*.png *.jpg *.jpeg *.bmp);;All files (*)"
PANES = ("example", "inspector", "inspector − example (±0.1: blue darker, red lighter)")
PANE_WIDTH = 420  # px each picture is shown at (the whole, scaled; its file is full size)


class CompareDialog(QDialog):
    """The three pictures side by side, over the report."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("SSAO Inspector — compare with image")
        self.setModal(False)
        layout = QVBoxLayout(self)
        grid = QGridLayout()
        self.titles, self.pictures = [], []
        for i, title in enumerate(PANES):
            label = QLabel(title)
            label.setAlignment(Qt.AlignmentFlag.AlignCenter)
            picture = QLabel()
            picture.setAlignment(Qt.AlignmentFlag.AlignCenter)
            picture.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Ignored)
            picture.setMinimumSize(160, 120)
            grid.addWidget(label, 0, i)
            grid.addWidget(picture, 1, i)
            self.titles.append(label)
            self.pictures.append(picture)
        grid.setRowStretch(1, 1)
        layout.addLayout(grid, 1)
        self.report = QPlainTextEdit()
        self.report.setReadOnly(True)
        self.report.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        self.report.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.report.setMaximumHeight(220)
        layout.addWidget(self.report)
        close = QPushButton("Close")
        close.clicked.connect(self.close)
        layout.addWidget(close, alignment=Qt.AlignmentFlag.AlignRight)
        self._panes: list[QPixmap] = []
        self.figures: dict = {}

    def show_result(self, figures: dict, report: str, side: str) -> None:
        """The side-by-side picture cut in its three panes, and the report."""
        self.figures = figures
        whole = QPixmap(side)
        w = whole.width() // 3
        self._panes = [whole.copy(i * w, 0, w, whole.height()) for i in range(3)]
        self.report.setPlainText(report)
        if not self.isVisible():
            width, height = 3 * PANE_WIDTH + 40, int(PANE_WIDTH * whole.height() /
                                                     max(1, w)) + 320
            screen = self.screen().availableGeometry()
            self.resize(min(width, screen.width() - 40), min(height, screen.height() - 60))
        self.show()
        self.raise_()
        self._fit()

    def _fit(self) -> None:
        for label, pane in zip(self.pictures, self._panes, strict=False):
            label.setPixmap(pane.scaled(label.size(), Qt.AspectRatioMode.KeepAspectRatio,
                                        Qt.TransformationMode.SmoothTransformation))

    def resizeEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        super().resizeEvent(event)
        self._fit()


class Comparing:
    """The window's comparisons (``window``: its state, status bar, ``show_error`` and
    ``take_focus_back``)."""

    def __init__(self, window: QMainWindow):
        self.window = window
        self.model = ImageComparison(window)
        self.dialog: CompareDialog | None = None
        self.folder: Path | None = None  # where the last image was picked
        self.model.finished.connect(self._on_finished)
        self.model.failed.connect(self._on_failed)

    def ask(self) -> None:
        """A dialog for the image, then the comparison."""
        window = self.window
        start = str(self.folder or window.output_folder)
        path, _ = QFileDialog.getOpenFileName(window, "Compare with an example image", start,
                                              IMAGE_FILTER)
        window.take_focus_back()
        if path:
            self.compare(path)

    def compare(self, image: Path | str) -> None:
        window = self.window
        self.folder = Path(image).parent
        state = window.state
        window.statusBar().showMessage(f"comparing {Path(image).name} with "
                                       f"{state.scene.name} at its own camera …", 60000)
        self.model.start(image, state.scene_path, state.settings)

    def _on_finished(self, figures: dict, report: str, side: str) -> None:
        if self.dialog is None:
            self.dialog = CompareDialog(self.window)
        self.dialog.show_result(figures, report, side)
        self.window.statusBar().showMessage(
            f"compared {Path(figures['image']).name}: RMSE {figures['rmse']:.4f}, noise "
            f"floor {figures['noise_floor']:.4f} (ratio {figures['ratio']:.2f})", 15000)

    def _on_failed(self, message: str) -> None:
        self.window.show_error(message)
