"""G-buffers dock: every buffer side by side, mapped for the eye as the PNG files are
(inspector.results.pictures.to_rgb8), with the exact stored values under the cursor; and
the error maps (SSAO minus each reference, pictures.error_rgb8) once references exist.

A click on any view selects that pixel; a double click shows the buffer in the viewport.
The views are linked: zooming one zooms all, so one spot can be compared across buffers.
It subscribes to the frames, the state (the selection) and the accuracy model (the maps).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QFont, QFontMetricsF, QTextOption
from PySide6.QtWidgets import QDockWidget, QLabel, QSizePolicy, QVBoxLayout, QWidget

from gl.buffers import VIEW_OF

from ..models.accuracy import AccuracyModel
from ..models.feed import FrameFeed
from ..models.state import InspectorState
from ..models.subscriptions import Subscriptions
from ..results.frame import Frame, StaleFrameError
from ..results.pictures import (
    BUFFERS,
    ERROR_BUFFERS,
    buffer_about,
    buffer_title,
    depth_range_text,
    error_rgb8,
    linear_depth,
    to_rgb8,
)
from ..results.probe import pixel_text
from .text import fixed_lines

COLUMNS = 5
VIEWS = (*BUFFERS, *ERROR_BUFFERS)
# the error maps' titles on lines short enough for a column
TITLES = {"error_converged": "SSAO − conv.", "error_raytraced": "SSAO − truth"}
TITLE_SIZE = "8pt"
TITLE_LINES = 2  # every title this high, so that the views keep their height
MIN_VIEW_HEIGHT = 40  # px: the dock's minimum size keeps each view this high (at 4:3)
# Frames arriving faster than this (a drag) are pictured once, after the last. When frames
# keep coming more slowly (a key held on a busy machine), the wait grows to twice their
# interval, up to REFRESH_WAIT_MAX_MS, so that the views still wait for the burst's end
# rather than ask the window for a composite of their own between its frames.
REFRESH_DELAY_MS = 60
REFRESH_WAIT_MAX_MS = 400


def _vector(v) -> str:
    return "(" + ", ".join(f"{float(x):+.5f}" for x in v) + ")"


def describe_value(name: str, frame: Frame, col: int, row: int) -> str:
    """The exact stored value of a buffer at (col, row), as text, by its display mapping
    (gl/buffers.py)."""
    value = frame.buffer(name)[row, col]
    view = VIEW_OF[name]
    if view.display == "depth":
        d = float(value)
        distance = float(linear_depth(np.array([d]), frame.camera.near, frame.camera.far)[0])
        return f"{d:.7f} (distance {distance:.5g})" if d < 1.0 else f"{d:.7f} (background)"
    if view.display == "material":
        return str(int(value))
    if view.writer == "ssao" and not frame.ssao_active:
        return f"{float(value):.6f} (SSAO off)"
    if np.ndim(value) == 0:
        return f"{float(value):.6f}"
    return _vector(value)


class Title(pg.LabelItem):
    """A view's title that never sets its column's width and wraps to it: pyqtgraph makes
    a label as wide as its text, and a wide title would widen its column and shrink every
    linked view. Its row is TITLE_LINES lines high whatever the text (a third line took
    the views' height, down to nothing at 1366x768): what does not fit is cut, and the
    whole text is the tooltip."""

    def __init__(self, text: str, about: str = "", **options):
        self.about = about  # what the view holds, after the title in its tooltip
        super().__init__(text, **options)
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
        self.setFlag(self.GraphicsItemFlag.ItemClipsChildrenToShape)
        self.item.document().setDefaultTextOption(QTextOption(Qt.AlignmentFlag.AlignHCenter))
        self.item.document().setDocumentMargin(1)

    def setText(self, text: str, **args) -> None:  # noqa: N802 (pyqtgraph's name)
        super().setText(text, **args)
        tip = text.replace("<br>", " ")
        self.setToolTip(f"{tip}: {self.about}" if self.about else tip)

    def resizeEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.item.setTextWidth(max(self.rect().width(), 1.0))
        super().resizeEvent(event)

    def updateMin(self) -> None:  # noqa: N802 (pyqtgraph's name)
        super().updateMin()
        font = QFont(self.item.font())
        font.setPointSizeF(float(TITLE_SIZE.removesuffix("pt")))  # the text's size
        height = QFontMetricsF(font).lineSpacing() * TITLE_LINES + 2 * \
            self.item.document().documentMargin()
        self.setMinimumWidth(0)
        self.setMinimumHeight(height)
        self.setMaximumHeight(height)
        for hint in (Qt.SizeHint.MinimumSize, Qt.SizeHint.PreferredSize):
            self._sizeHint[hint] = (0, height)


class GBufferDock(QDockWidget):
    """The frames bring every buffer pictured here only while the dock asks (the frame at
    hand lacks some: with SSAO off, a frame asked for the final image alone draws only
    that). It asks only when it is about to picture (after a burst of frames) and
    withdraws after, so that frames in a drag stay cheap."""

    def __init__(self, state: InspectorState, feed: FrameFeed, accuracy: AccuracyModel,
                 parent: QWidget | None = None):
        super().__init__("G-buffers", parent)
        self.setObjectName("gbuffers_dock")
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(2, 2, 2, 2)
        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setBackground((40, 40, 44))
        # bare view boxes with titles: a PlotItem would make a dozen parentless menus
        self.views: dict[str, pg.ViewBox] = {}
        self.images: dict[str, pg.ImageItem] = {}
        self.markers: dict[str, pg.ScatterPlotItem] = {}
        self.titles: dict[str, pg.LabelItem] = {}
        first = None
        for i, name in enumerate(VIEWS):
            row, col = divmod(i, COLUMNS)
            self.titles[name] = Title(TITLES.get(name, name), buffer_about(name),
                                      color=(200, 200, 205), size=TITLE_SIZE)
            self.graphics.addItem(self.titles[name], row=2 * row, col=col)
            view = self.graphics.addViewBox(row=2 * row + 1, col=col, enableMenu=False,
                                            invertY=True, lockAspect=True)
            image = pg.ImageItem(axisOrder="row-major")
            view.addItem(image)
            marker = pg.ScatterPlotItem(size=14, symbol="s", pen=pg.mkPen((255, 215, 0), width=2),
                                        brush=None, pxMode=True)
            view.addItem(marker)
            if first is None:
                first = view
            else:
                view.setXLink(first)
                view.setYLink(first)
            self.views[name], self.images[name], self.markers[name] = view, image, marker
        for col in range(COLUMNS):
            self.graphics.ci.layout.setColumnStretchFactor(col, 1)
        self.graphics.ci.layout.setSpacing(2)
        self.graphics.ci.setContentsMargins(2, 2, 2, 2)
        # the dock is never so short that a view is smaller than MIN_VIEW_HEIGHT
        rows = -(-len(VIEWS) // COLUMNS)
        title = Title("")
        self.graphics.setMinimumSize(
            int(COLUMNS * (MIN_VIEW_HEIGHT * 4 / 3 + 4) + 8),
            int(rows * (title.minimumHeight() + MIN_VIEW_HEIGHT + 4) + 8))
        self.value_label = fixed_lines(
            QLabel("Hover over a buffer for its values; click to inspect a pixel."), 2)
        self.value_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        layout.addWidget(self.graphics, 1)
        layout.addWidget(self.value_label)
        self.setWidget(body)
        self.frame: Frame | None = None
        self.pictured_version: int | None = None
        self._pending: Frame | None = None
        self._selection: tuple[int, int] | None = None
        self.hovered: tuple[str, int, int] | None = None  # (view, col, row) under the cursor
        # error maps: {name: (H, W) visibility - reference}, the covered pixels, and what
        # to say when there are none (no references, stale, SSAO off)
        self.state, self.feed, self.accuracy = state, feed, accuracy
        self.error_maps: dict[str, np.ndarray] | None = None
        self.error_mask: np.ndarray | None = None
        self.error_limit = accuracy.error_limit
        self.pictured_errors: object = None  # the maps last pictured
        self._error_note = "no references"
        self.asking = False  # the frames are asked to bring every buffer pictured here
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(REFRESH_DELAY_MS)
        self._timer.timeout.connect(self.refresh)
        self._last_frame_at: float | None = None
        self._before_click: tuple[int, int] | None = None  # the selection a click replaced
        self.graphics.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.graphics.scene().sigMouseClicked.connect(self._on_mouse_clicked)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(feed.frame_changed, self.on_frame)
        self.subscriptions.connect(state.selection_changed,
                                   lambda: self.set_selection(state.selected_pixel))
        self.subscriptions.connect(accuracy.changed, self._on_accuracy_changed)
        self.subscriptions.connect(accuracy.error_limit_changed, self.set_error_limit)
        self._on_accuracy_changed()

    def _on_accuracy_changed(self) -> None:
        model = self.accuracy
        self.set_error_maps(model.error_maps,
                            None if model.references is None else model.references.mask,
                            model.error_map_note())

    # --- frames ----------------------------------------------------------------------------
    def on_frame(self, frame: Frame) -> None:
        if frame.version == self.pictured_version and self.frame is not None:
            self.frame = frame  # same buffers; newer settings for the value text
            self._describe_hovered()
            return
        self._pending = frame
        now = time.monotonic()
        interval_ms = (now - self._last_frame_at) * 1e3 if self._last_frame_at else None
        self._last_frame_at = now
        wait = REFRESH_DELAY_MS
        if interval_ms is not None and interval_ms < REFRESH_WAIT_MAX_MS:
            wait = int(min(REFRESH_WAIT_MAX_MS, max(REFRESH_DELAY_MS, 2 * interval_ms)))
        if self.isVisible():
            self._timer.start(wait)

    def set_error_maps(self, maps: dict[str, np.ndarray] | None, mask: np.ndarray | None,
                       note: str = "") -> None:
        """The error maps to show (None: none, with ``note`` saying why in the titles)."""
        self.error_maps, self.error_mask = maps, mask
        self._error_note = note
        if self.isVisible():
            self._picture_errors()

    def set_error_limit(self, limit: float) -> None:
        self.error_limit = float(limit)
        self.pictured_errors = None
        self._picture_errors()

    def _picture_errors(self) -> None:
        maps = self.error_maps
        if maps is not None and maps is self.pictured_errors:
            return
        truth = self.accuracy.truth_title  # the scene's: ray-traced, or the frame's AO pass
        for name in ERROR_BUFFERS:
            title = buffer_title(name, truth)
            if maps is None:
                self.images[name].clear()
                # the note on a line of its own, so that each line fits a column
                self.titles[name].setText(f"{TITLES[name]}<br>{self._error_note}")
                self.titles[name].setToolTip(f"{title}: {self._error_note}")
            else:
                rgb = error_rgb8(maps[name], self.error_mask, self.error_limit)
                self.images[name].setImage(rgb, autoLevels=False, levels=(0, 255))
                self.titles[name].setText(f"{TITLES[name]}<br>(±{self.error_limit:g})")
                self.titles[name].setToolTip(f"{title}, blue below −{self.error_limit:g}, "
                                             f"red above +{self.error_limit:g}")
        self.pictured_errors = maps

    def refresh(self) -> None:
        """Picture the latest frame now."""
        self._picture_errors()
        frame = self._pending
        if frame is None or not frame.is_current:
            return
        if not all(name in frame.available for name in BUFFERS):
            self._ask(True)  # the next frame brings them
            return
        try:
            data = {name: frame.buffer(name) for name in BUFFERS}
        except StaleFrameError:
            return  # a newer frame is on its way
        foreground = data["position"][..., 2] != 0
        near, far = frame.camera.near, frame.camera.far
        for name in BUFFERS:
            rgb = to_rgb8(name, data[name], foreground, near, far)
            self.images[name].setImage(rgb, autoLevels=False, levels=(0, 255))
        # what the depth colours span, on a line of its own (each line fits a column)
        span = depth_range_text(data["depth"], foreground, near, far)
        kind, _, values = span.partition(", ")  # "1/d, 2.11–11.4": a line each that fits
        self.titles["depth"].setText(f"depth {kind}<br>{values}" if values else
                                     f"depth<br>{kind}")
        first = self.views[BUFFERS[0]]
        if self.pictured_version is None or (self.frame and self.frame.size != frame.size):
            first.setRange(xRange=(0, frame.size[0]), yRange=(0, frame.size[1]), padding=0.02)
        self.frame = frame
        self.pictured_version = frame.version
        self._pending = None
        self._draw_selection()
        self._describe_hovered()
        self._ask(False)

    def _ask(self, on: bool) -> None:
        if on != self.asking:
            self.asking = on
            self.feed.want("gbuffers", BUFFERS if on else (), repaint=on)

    def hideEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        super().hideEvent(event)
        self._ask(False)  # hidden: no frame needs to bring its buffers

    def showEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        super().showEvent(event)
        self._picture_errors()  # maps that changed while the dock was hidden
        if self._pending is not None:
            self._timer.start()

    # --- selection -------------------------------------------------------------------------
    def set_selection(self, pixel: tuple[int, int] | None) -> None:
        self._selection = pixel
        self._draw_selection()

    def _draw_selection(self) -> None:
        for marker in self.markers.values():
            if self._selection is None:
                marker.setData([], [])
            else:
                marker.setData([self._selection[0] + 0.5], [self._selection[1] + 0.5])

    # --- mouse -----------------------------------------------------------------------------
    def _pixel_at(self, scene_pos) -> tuple[str, int, int] | None:
        if self.frame is None:
            return None
        for name, view in self.views.items():
            if view.sceneBoundingRect().contains(scene_pos):
                point = view.mapSceneToView(scene_pos)
                col, row = math.floor(point.x()), math.floor(point.y())
                width, height = self.frame.size
                if 0 <= col < width and 0 <= row < height:
                    return name, col, row
                return None
        return None

    def _on_mouse_moved(self, scene_pos) -> None:
        self.hovered = self._pixel_at(scene_pos)
        self._describe_hovered()

    def _describe_hovered(self) -> None:
        """The values under the cursor, again with each frame pictured: a value that could
        not be read (the frame went stale under the cursor) is read from the next one."""
        if self.hovered is not None and self.frame is not None:
            self.value_label.setText(self.describe(*self.hovered))

    def describe(self, name: str, col: int, row: int) -> str:
        """The values of every buffer (and error map) at (col, row), the hovered one first."""
        frame = self.frame
        values: dict[str, str] = {}
        try:
            for other in BUFFERS:
                values[other] = describe_value(other, frame, col, row)
        except (StaleFrameError, KeyError):
            return self.value_label.text()
        if self.error_maps is not None and self.error_maps[ERROR_BUFFERS[0]].shape == \
                (frame.size[1], frame.size[0]):
            for other in ERROR_BUFFERS:
                values[other] = f"{float(self.error_maps[other][row, col]):+.6f}"
        elif name in ERROR_BUFFERS:
            values[name] = f"— ({self._error_note})"
        parts = [f"<b>{name} {values.pop(name)}</b>"] if name in values else []
        parts += [f"{other} {text}" for other, text in values.items()]
        return f"{pixel_text((col, row))}: " + " · ".join(parts)

    def _on_mouse_clicked(self, event) -> None:
        if event.button() != Qt.MouseButton.LeftButton:
            return
        hit = self._pixel_at(event.scenePos())
        if hit is None:
            return
        name, col, row = hit
        if event.double():
            self.state.set_buffer(name)  # an error map too: the viewport shows it large
            # the double click's first click selected a pixel: the selection goes back
            self.state.select_pixel(self._before_click)
        else:
            self._before_click = self.state.selected_pixel
            self.state.select_pixel((col, row))
