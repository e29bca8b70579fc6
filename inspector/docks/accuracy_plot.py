"""The accuracy dock's plot: error against milliseconds, log-log, as the bench draws it
(inspector/results/plot.py), with the current setting marked. Each point's tag (its ray
count) is placed, whenever the view is resized or its range changes, where it overlaps no
other tag and no marker and stays inside the view; a tag that finds no room is hidden
rather than drawn over another. Shown in the dock, and larger in a window of its own."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, QTimer
from PySide6.QtGui import QFont
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from gl.techniques import TECHNIQUES

from ..results.records import BenchRecord
from .text import fixed_lines, set_text

# each technique's lines in its colours (gl/techniques: ``plot_lines``), as the bench's plot
# draws them, so the two pictures read alike
COLORS = {key: color for spec in TECHNIQUES.values()
          for key, (color, _) in spec.plot_lines.items()}
TITLES = {key: title for spec in TECHNIQUES.values()
          for key, (_, title) in spec.plot_lines.items()}
OTHER_COLOR = (148, 103, 189)
FRONT_COLOR = (150, 150, 150)
CURRENT_COLOR = (255, 200, 0)
METRICS = {"converged": "converged", "raytraced": "{truth}"}
EMPTY_RANGE = ((0.0, 2.0), (-3.0, 0.0))  # log10 (ms, RMSE) shown before any curve
END_GAP = 0.2  # decades of an axis's ends left unlabelled at most (where a tick is)
MARKER_RADIUS = 7  # pixels around a point kept free of tags (the front's rings: 13 across)


def positive(value) -> bool:
    return value is not None and np.isfinite(value) and value > 0


def _candidates(gap: float):
    """Pixel offsets of a tag's corner from its point: the four sides and four diagonals
    just outside the marker, then twice as far."""
    for scale, (dx, dy) in itertools.product((1, 2), ((1, -1), (1, 0), (-1, -1), (-1, 0),
                                                      (0, -1), (0, 1), (1, 1), (-1, 1))):
        yield dx * gap * scale, dy * gap * scale


class AccuracyPlot(QWidget):
    """The plot and its legend (a line of text under it: inside, it would cover curves)."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        # a bare view box with two axes: a PlotItem would leave parentless menus and
        # widgets behind when the window closes
        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setBackground("w")
        self.graphics.setMinimumSize(240, 150)
        self.view = pg.ViewBox(enableMenu=False)
        self.axes = {"bottom": LogAxis("bottom"), "left": LogAxis("left")}
        for side, axis in self.axes.items():
            axis.linkToView(self.view)
            axis.setLogMode(True)
            axis.enableAutoSIPrefix(False)
            axis.setGrid(60)
            axis.setPen((90, 90, 90))
            axis.setTextPen((60, 60, 60))
            axis.setLabel("SSAO ms (pass + blur)" if side == "bottom" else "RMSE",
                          color=(60, 60, 60))
        self.axes["bottom"].setHeight(44)  # its ticks and its title, above the legend
        self.graphics.ci.addItem(self.axes["left"], row=0, col=0)
        self.graphics.ci.addItem(self.view, row=0, col=1)
        self.graphics.ci.addItem(self.axes["bottom"], row=1, col=1)
        # two lines whatever the curves (the rest in its tooltip): its text never resizes
        # the dock
        self.legend = fixed_lines(QLabel(), 2)
        self.legend.setTextFormat(Qt.TextFormat.RichText)
        layout.addWidget(self.graphics, 1)
        layout.addWidget(self.legend)
        self.items: list = []
        self.tags: list[pg.TextItem] = []
        self.points: list[tuple[float, float]] = []  # every marker, log10 (ms, RMSE)
        self.current_item = pg.PlotDataItem(
            [], [], pen=None, symbol="star", symbolSize=20, symbolBrush=CURRENT_COLOR,
            symbolPen=pg.mkPen((0, 0, 0), width=1.2), name="current setting")
        self.current_item.setLogMode(True, True)
        self.current_item.setZValue(10)
        self.current_label = pg.TextItem("", color=(0, 0, 0), anchor=(1.08, 1.05),
                                         fill=pg.mkBrush(255, 255, 255, 190))
        self.current_label.setZValue(10)
        self.view.addItem(self.current_item)
        self.view.addItem(self.current_label, ignoreBounds=True)
        self._tag_font = QFont()
        self._tag_font.setPointSize(7)
        self._layout_timer = QTimer(self)
        self._layout_timer.setSingleShot(True)
        self._layout_timer.timeout.connect(self.place_tags)
        self.view.sigResized.connect(lambda *_: self._layout_timer.start(0))
        self.view.sigRangeChanged.connect(lambda *_: self._layout_timer.start(0))

    # --- content --------------------------------------------------------------------------
    def draw(self, records: list[BenchRecord], key: str,
             truth: str = "ray-traced truth") -> list[tuple[str, bool]]:
        """Draw the records' curves against RMSE vs reference ``key`` (``truth``: what the
        truth is, for the axis); returns the lines drawn, (distribution, interleaved), for
        the legend."""
        for item in self.items:
            self.view.removeItem(item)
        self.items, self.tags, self.points = [], [], []
        records = [r for r in records if positive(r.ssao_ms) and positive(r.rmse(key))]
        front = sorted((r.ssao_ms, r.rmse(key)) for r in records if r.pareto.get(key))
        # one staircase per front: against the converged result each technique has its own
        # (records.mark_pareto), against the truth one front of all
        groups = dict.fromkeys(r.technique if key == "converged" else "" for r in records)
        for group in groups:
            steps = sorted((r.ssao_ms, r.rmse(key)) for r in records if r.pareto.get(key)
                           and (key != "converged" or r.technique == group))
            if len(steps) < 2:
                continue
            xs, ys = [steps[0][0]], [steps[0][1]]  # the least error reachable within a time
            for x, y in steps[1:]:
                xs += [x, x]
                ys += [ys[-1], y]
            self._add(pg.PlotDataItem(xs, ys, pen=pg.mkPen(FRONT_COLOR, width=5)))
        lines = list(dict.fromkeys((r.distribution, r.interleave) for r in records))
        for d, interleaved in lines:
            rows = sorted((r for r in records
                           if (r.distribution, r.interleave) == (d, interleaved)),
                          key=lambda r: r.rays)
            color = COLORS.get(d, OTHER_COLOR)
            style = Qt.PenStyle.DashLine if interleaved else Qt.PenStyle.SolidLine
            self._add(pg.PlotDataItem(
                [r.ssao_ms for r in rows], [r.rmse(key) for r in rows],
                pen=pg.mkPen(color, width=2, style=style), symbol="s" if interleaved else "o",
                symbolSize=6, symbolBrush=color, symbolPen=None))
            for r in rows:
                tag = pg.TextItem(r.tag, color=color, anchor=(0, 0))
                tag.setFont(self._tag_font)
                point = (math.log10(r.ssao_ms), math.log10(r.rmse(key)))
                tag.setPos(*point)
                tag.point = point
                self.points.append(point)
                self.tags.append(tag)
                self._add(tag)
        if front:
            self._add(pg.PlotDataItem([x for x, _ in front], [y for _, y in front], pen=None,
                                      symbol="o", symbolSize=13, symbolBrush=None,
                                      symbolPen=pg.mkPen((0, 0, 0), width=1)))
        if not records:  # nothing to fit: a range that reads as one (1-100 ms, 0.001-1)
            self.view.setRange(xRange=EMPTY_RANGE[0], yRange=EMPTY_RANGE[1], padding=0)
        set_text(self.legend, _legend_html(lines))
        label = METRICS.get(key, key).format(truth=truth)
        self.axes["left"].setLabel(f"RMSE vs {label}", color=(60, 60, 60))
        self._layout_timer.start(0)
        return lines

    def mark(self, point: tuple[float, float] | None, label: str = "") -> None:
        """The current setting's star at ``point`` (ms, RMSE), or none."""
        if point is None:
            self.current_item.setData([], [])
            self.current_label.setText("")
        else:
            self.current_item.setData([point[0]], [point[1]])
            self.current_label.setText(label)
            x, y = math.log10(point[0]), math.log10(point[1])
            self.current_label.setPos(x, y)
            if not self.points:  # no curves: the view around the star
                self.view.setRange(xRange=(x - 1.0, x + 1.0), yRange=(y - 1.0, y + 1.0),
                                   padding=0)

    def _add(self, item) -> None:
        """Add to the plot; data items get log axes (their data stays linear)."""
        if isinstance(item, pg.PlotDataItem):
            item.setLogMode(True, True)
        self.view.addItem(item, ignoreBounds=isinstance(item, pg.TextItem))
        self.items.append(item)

    # --- tags -----------------------------------------------------------------------------
    def place_tags(self) -> None:
        """Each tag at the first candidate place (``_candidates``) inside the view that
        overlaps no tag placed before it and no marker; hidden if there is none."""
        frame = self.view.sceneBoundingRect()
        markers = []
        for x, y in self.points:
            c = self.view.mapViewToScene(QPointF(x, y))
            markers.append(QRectF(c.x() - MARKER_RADIUS, c.y() - MARKER_RADIUS,
                                  2 * MARKER_RADIUS, 2 * MARKER_RADIUS))
        placed: list[QRectF] = []
        for tag in self.tags:
            size = tag.boundingRect()  # pixels: a text item ignores the view's scaling
            w, h = size.width(), size.height()
            centre = self.view.mapViewToScene(QPointF(*tag.point))
            for dx, dy in _candidates(MARKER_RADIUS + 1):
                # the box on the side the offset points to
                left = centre.x() + dx - (w if dx < 0 else w / 2 if dx == 0 else 0)
                top = centre.y() + dy - (h if dy < 0 else h / 2 if dy == 0 else 0)
                box = QRectF(left, top, w, h)
                if frame.contains(box) and not any(box.intersects(b) for b in placed) \
                        and not any(box.intersects(m) for m in markers):
                    tag.setPos(self.view.mapSceneToView(QPointF(left, top)))
                    tag.setVisible(True)
                    placed.append(box)
                    break
            else:
                tag.setVisible(False)  # no room at this size: the enlarged plot has more


class LogAxis(pg.AxisItem):
    """A log axis labelled with plain numbers (0.005, 0.01, 0.02, 20, 50): at 1, 2 and 5
    times a power of ten where the range shows two of those, else at every tick
    (pyqtgraph's own labels every minor tick as 7·10¹)."""

    def logTickValues(self, minVal, maxVal, size, stdTicks):  # noqa: N802
        ticks = super().logTickValues(minVal, maxVal, size, stdTicks)
        if sum(len(values) for _, values in ticks) >= 2:
            return ticks
        # a range within one decade between two whole mantissas: finer steps
        for mantissas in ((1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 9), np.arange(1, 10, 0.1),
                          np.arange(1, 10, 0.01)):
            fine = [math.log10(m) + e for e in range(math.floor(minVal), math.ceil(maxVal))
                    for m in mantissas]
            fine = [v for v in fine if minVal < v < maxVal]
            if len(fine) >= 2:
                return [(None, fine)]
        return ticks

    def logTickStrings(self, values, scale, spacing):  # noqa: N802 (pyqtgraph's name)
        numbers = [10.0 ** (v * scale) for v in values]

        def at(mantissas) -> list[str]:
            out = []
            for x in numbers:
                m = x / 10.0 ** math.floor(math.log10(x) + 1e-9)
                out.append(f"{x:.3g}" if any(abs(m - k) < 1e-6 * k for k in mantissas)
                           else "")
            return out

        for mantissas in ((1, 2, 5), range(1, 10)):
            labels = at(mantissas)
            if sum(1 for t in labels if t) >= 2:
                return self._label_ends(numbers, labels)
        return [f"{x:.3g}" for x in numbers]

    def _label_ends(self, numbers: list[float], labels: list[str]) -> list[str]:
        """Label the tick nearest each end of the range as well when the 1-2-5 labels
        stop more than END_GAP decades short of it (a range up to 0.18 said nothing above
        0.1)."""
        low, high = self.range
        shown = [math.log10(x) for x, t in zip(numbers, labels, strict=True) if t]
        if not shown:
            return labels
        labels = list(labels)
        inside = [(math.log10(x), i) for i, x in enumerate(numbers)
                  if low <= math.log10(x) <= high]
        if inside and high - max(shown) > END_GAP:
            value, i = max(inside)
            if value - max(shown) > END_GAP / 2:
                labels[i] = f"{numbers[i]:.2g}"
        if inside and min(shown) - low > END_GAP:
            value, i = min(inside)
            if min(shown) - value > END_GAP / 2:
                labels[i] = f"{numbers[i]:.2g}"
        return labels


def _legend_html(lines) -> str:
    """The legend: a colour per distribution, the line's style for interleaving."""
    def swatch(color, text):
        return f"<span style='color: rgb{tuple(color)}'>■</span>&nbsp;{text}"

    names = list(dict.fromkeys(d for d, _ in lines))
    parts = [swatch(COLORS.get(d, OTHER_COLOR), TITLES.get(d, d)) for d in names]
    if any(interleaved for _, interleaved in lines):
        parts.append("dashed: interleaved")
    parts += [swatch(FRONT_COLOR, "Pareto front (ringed)"),
              f"<span style='color: rgb{CURRENT_COLOR}'>★</span>&nbsp;current setting"]
    return " &nbsp; ".join(parts)
