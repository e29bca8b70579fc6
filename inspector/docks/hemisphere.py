"""Ray hemisphere dock: the frame's sample pattern on the unit hemisphere (pyqtgraph's GL
view), and with a pixel selected that pixel's samples in eye space.

What it draws is what the frame's technique declares (gl/techniques: ``pattern_figure``
and ``pixel_figure``, as gl/views.py Figure3D): the hemisphere rays as points with figures
of how evenly they cover it, then a pixel's rays in its normal's basis coloured by what
each sample found; GTAO's slices and steps, then each slice's circle with its visible arc;
and so on for every technique. This dock draws any such figure: points, faint rays,
coloured segments, a wireframe and axes in the figure's basis.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph.opengl as pgl
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QCheckBox, QDockWidget, QLabel, QSizePolicy, QVBoxLayout, QWidget

from gl.techniques import technique
from gl.views import Figure3D

from ..models.feed import FrameFeed
from ..models.probe import PixelProbe
from ..models.subscriptions import Subscriptions
from ..results.frame import Frame
from ..results.probe import Probe
from .text import fixed_lines, set_text

POINT_SIZE = 9
REDRAW_DELAY_MS = 60
# Eye space (x right, y up, z towards the viewer) in the GL view's frame (z up).
EYE_TO_VIEW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
CAMERAS = {  # the GL view's camera for each kind of figure
    "local": {"distance": 3.4, "elevation": 28, "azimuth": -55},
    "pixel": {"distance": 3.4, "elevation": 12, "azimuth": -90},  # from +z of eye space
    "slices": {"distance": 3.6, "elevation": 30, "azimuth": -35},  # planes holding v: aside
}
AXIS_COLORS = [(0.95, 0.3, 0.3, 1.0), (0.3, 0.9, 0.3, 1.0), (0.4, 0.6, 1.0, 1.0)]


def hemisphere_wireframe(latitudes: int = 4, longitudes: int = 12, steps: int = 48) -> np.ndarray:
    """Line segments (2K, 3) of the unit hemisphere z >= 0: circles of latitude and
    half meridians."""
    segments = []
    t = np.linspace(0.0, 2.0 * np.pi, steps + 1)
    for k in range(latitudes):
        z = k / latitudes
        r = np.sqrt(1.0 - z * z)
        ring = np.stack([r * np.cos(t), r * np.sin(t), np.full_like(t, z)], axis=1)
        segments.append(np.stack([ring[:-1], ring[1:]], axis=1).reshape(-1, 3))
    a = np.linspace(0.0, np.pi / 2.0, steps // 4 + 1)
    for k in range(longitudes):
        phi = 2.0 * np.pi * k / longitudes
        arc = np.stack([np.cos(a) * np.cos(phi), np.cos(a) * np.sin(phi), np.sin(a)], axis=1)
        segments.append(np.stack([arc[:-1], arc[1:]], axis=1).reshape(-1, 3))
    return np.concatenate(segments).astype(np.float32)


def _f32(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64), dtype=np.float32)


class HemisphereDock(QDockWidget):
    """Subscribes to the frames (their pattern) and to the probe (the selected pixel's)."""

    def __init__(self, feed: FrameFeed, probe: PixelProbe, parent: QWidget | None = None,
                 state=None):
        super().__init__("Ray hemisphere", parent)
        self.state = state  # its user's rays, when loaded (their findings under the figure)
        self.setObjectName("hemisphere_dock")
        body = QWidget()
        layout = QVBoxLayout(body)
        layout.setContentsMargins(2, 2, 2, 2)
        self.view = pgl.GLViewWidget()
        self.view.setBackgroundColor((30, 30, 34))
        self.view.setMinimumSize(220, 200)
        self._wireframe = hemisphere_wireframe()
        self.wireframe = pgl.GLLinePlotItem(pos=self._wireframe, mode="lines",
                                            color=(0.55, 0.55, 0.6, 0.45), antialias=True)
        self.axes = pgl.GLLinePlotItem(mode="lines", width=2.0, antialias=True)
        self.ray_lines = pgl.GLLinePlotItem(mode="lines", color=(0.8, 0.8, 0.8, 0.25))
        self.points = pgl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=POINT_SIZE, pxMode=True)
        self.arc_lines = pgl.GLLinePlotItem(mode="lines", width=3.0, antialias=True)
        for item in (self.wireframe, self.axes, self.ray_lines, self.arc_lines, self.points):
            self.view.addItem(item)
        self.at_pixel = QCheckBox("At the selected pixel (eye space)")
        self.at_pixel.setChecked(True)
        self.at_pixel.setToolTip("the selected pixel's samples as its technique shows them "
                                 "(rays: blocked red; GTAO: each slice's circle, visible arc "
                                 "green, occluded red)")
        self.at_pixel.setEnabled(False)
        # each technique has its own label: it never sets the dock's width (it is cut
        # where the dock is narrower, and its tooltip says it)
        self.at_pixel.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.at_pixel.toggled.connect(self._redraw)
        self.figures = fixed_lines(QLabel(), 3)
        self.pixel_figures = fixed_lines(QLabel(), 2)
        layout.addWidget(self.view, 1)
        layout.addWidget(self.at_pixel)
        layout.addWidget(self.figures)
        layout.addWidget(self.pixel_figures)
        self.setWidget(body)
        self.frame: Frame | None = None  # whose pattern is drawn
        self.pattern_key: tuple | None = None
        self.figure: Figure3D | None = None  # what is drawn now
        self.probe: Probe | None = None
        self.mode = "local"
        self._camera = "local"
        self._set_camera("local")
        # the patterns of frames that come quickly (e / E held, a sweep) are drawn once
        # they stop: redrawing this GL view costs about as much as the frame's SSAO pass
        self._pending: Frame | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(REDRAW_DELAY_MS)
        self._timer.timeout.connect(self._show_pending)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(feed.frame_changed, self._on_frame)
        self.subscriptions.connect(probe.probed, self.set_probe)

    @staticmethod
    def key_of(frame: Frame) -> tuple:
        s = frame.settings
        return technique(s.technique).pattern_key(s, frame.pattern)

    def _on_frame(self, frame: Frame) -> None:
        if self.key_of(frame) == self.pattern_key:
            return  # the same pattern: nothing to draw again
        self._pending = frame
        self._timer.start()

    def shows(self, frame: Frame) -> bool:
        """Whether the pattern drawn is ``frame``'s (it follows quick frames late)."""
        return self._pending is None and self.key_of(frame) == self.pattern_key

    def _show_pending(self) -> None:
        frame, self._pending = self._pending, None
        if frame is not None:
            self.show_frame(frame)

    def show_frame(self, frame: Frame) -> None:
        """Draw ``frame``'s pattern (at once)."""
        self.frame, self.pattern_key = frame, self.key_of(frame)
        self._redraw()

    def set_probe(self, probe: Probe | None) -> None:
        self.probe = probe
        self.at_pixel.setEnabled(probe is not None)
        self._redraw()

    def _set_camera(self, mode: str) -> None:
        self.view.setCameraPosition(**CAMERAS[mode])

    def _redraw(self) -> None:
        probe = self.probe
        pixel = probe is not None and self.at_pixel.isChecked()
        settings = probe.settings if pixel else (self.frame.settings if self.frame else None)
        if settings is None:
            return
        spec = technique(settings.technique)
        if self.at_pixel.text() != spec.figure_label:
            self.at_pixel.setText(spec.figure_label)
            self.at_pixel.setToolTip(f"{spec.figure_label}: the selected pixel's samples as "
                                     "its technique shows them")
        pattern_figure = None
        if self.frame is not None and self.frame.settings.technique == spec.name:
            pattern_figure = spec.pattern_figure(self.frame.settings, self.frame.pattern)
        if pixel:
            figure = spec.pixel_figure(probe)
            caption = pattern_figure.caption if pattern_figure else ""
        elif pattern_figure is not None:
            figure = pattern_figure
            caption = figure.caption
            figure.pixel_text = "" if probe is None else \
                "Tick the box to see the selected pixel's samples."
        else:
            return
        self.mode = "pixel" if pixel else "local"
        if figure.camera != self._camera:
            self._set_camera(figure.camera)
            self._camera = figure.camera
        ray_set = None if self.state is None else self.state.ray_set
        if ray_set is not None and "rays" in (self.frame.pattern if self.frame else {}):
            caption = f"{ray_set.text()}\n{caption}"
        set_text(self.figures, caption)
        set_text(self.pixel_figures, figure.pixel_text)
        self.draw(figure)

    def draw(self, figure: Figure3D) -> None:
        """Draw ``figure``: in eye space (a pixel's) turned into the GL view's frame."""
        self.figure = figure
        turn = np.eye(3) if figure.camera == "local" else EYE_TO_VIEW

        def view(points) -> np.ndarray:
            points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
            return _f32((turn @ points.T).T)

        basis = turn @ np.asarray(figure.basis, dtype=np.float64)
        self.points.setData(pos=view(figure.points), color=_f32(figure.point_colors).reshape(
            -1, 4), size=POINT_SIZE)
        self.ray_lines.setData(pos=view(figure.rays), mode="lines")
        self.arc_lines.setData(pos=view(figure.segments),
                               color=_f32(figure.segment_colors).reshape(-1, 4), mode="lines")
        self.wireframe.setData(pos=_f32((basis @ self._wireframe.T.astype(np.float64)).T),
                               mode="lines")
        origin = np.zeros(3)
        axis_pos = np.array([p for k in range(3) for p in (origin, 1.25 * basis[:, k])])
        axis_col = np.array([c for c in AXIS_COLORS for _ in range(2)], dtype=np.float32)
        self.axes.setData(pos=_f32(axis_pos), color=axis_col, mode="lines")

    @property
    def point_count(self) -> int:
        return len(self.points.pos)
