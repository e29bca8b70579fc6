"""Ray hemisphere dock: the current rays as points on the unit hemisphere (pyqtgraph's GL
view), with figures of how evenly they cover it.

With a pixel selected, the rays are shown as that pixel's SSAO pass uses them: turned into
the basis of its normal (eye space, seen roughly as the camera sees it) and coloured by
what each sample found: green unblocked, red blocked, grey background or off screen.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph.opengl as pgl
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QCheckBox, QDockWidget, QLabel, QVBoxLayout, QWidget

from gl.uniformity import RANDOM_DISTRIBUTIONS, uniformity

from ..models.feed import FrameFeed
from ..models.probe import PixelProbe
from ..models.subscriptions import Subscriptions
from ..results.frame import Frame
from ..results.probe import Probe
from .text import fixed_lines, set_text

POINT_SIZE = 9
REDRAW_DELAY_MS = 60
LOCAL_COLOR = (0.35, 0.7, 1.0, 1.0)
KIND_COLORS = {
    "unblocked": (0.16, 0.78, 0.27, 1.0),
    "blocked": (0.9, 0.16, 0.16, 1.0),
    "background": (0.6, 0.6, 0.6, 1.0),
    "off screen": (0.6, 0.6, 0.6, 1.0),
}
# Eye space (x right, y up, z towards the viewer) in the GL view's frame (z up).
EYE_TO_VIEW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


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


def describe_uniformity(rays: np.ndarray, distribution: str) -> str:
    u = uniformity(rays)
    text = (f"{u.count} rays, {distribution}: mean z = {u.mean_z:.4f} "
            f"(area-uniform: {u.mean_z_expected} ± {u.mean_z_error:.4f})")
    if u.chi_square is None:
        text += "; too few rays for a chi-square"
    elif distribution in RANDOM_DISTRIBUTIONS:
        text += (f"; χ² = {u.chi_square:.1f} over {u.z_bins}×{u.phi_bins} equal-area bins "
                 f"(a random set: {u.dof} ± {u.chi_square_spread:.1f})")
    else:
        text += (f"; χ² = {u.chi_square:.1f} over {u.z_bins}×{u.phi_bins} bins: a "
                 f"low-discrepancy set is more even than random, χ² does not apply")
    return text


class HemisphereDock(QDockWidget):
    """Subscribes to the frames (their rays) and to the probe (the selected pixel's)."""

    def __init__(self, feed: FrameFeed, probe: PixelProbe, parent: QWidget | None = None):
        super().__init__("Ray hemisphere", parent)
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
        for item in (self.wireframe, self.axes, self.ray_lines, self.points):
            self.view.addItem(item)
        self.at_pixel = QCheckBox("At the selected pixel (eye space, blocked in red)")
        self.at_pixel.setChecked(True)
        self.at_pixel.setEnabled(False)
        self.at_pixel.toggled.connect(self._redraw)
        self.figures = fixed_lines(QLabel(), 3)
        self.pixel_figures = fixed_lines(QLabel(), 2)
        layout.addWidget(self.view, 1)
        layout.addWidget(self.at_pixel)
        layout.addWidget(self.figures)
        layout.addWidget(self.pixel_figures)
        self.setWidget(body)
        self.rays = np.zeros((0, 3), dtype=np.float32)
        self.distribution = ""
        self.probe: Probe | None = None
        self.mode = "local"
        self._set_camera("local")
        # the rays of frames that come quickly (e / E held, a sweep) are drawn once they
        # stop: redrawing this GL view costs about as much as the frame's SSAO pass
        self._pending: Frame | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(REDRAW_DELAY_MS)
        self._timer.timeout.connect(self._show_pending)
        self.subscriptions = Subscriptions()
        self.subscriptions.connect(feed.frame_changed, self._on_frame)
        self.subscriptions.connect(probe.probed, self.set_probe)

    def _on_frame(self, frame: Frame) -> None:
        if frame.settings.distribution == self.distribution and \
                np.array_equal(frame.rays, self.rays):
            return  # the same rays: nothing to draw again
        self._pending = frame
        self._timer.start()

    def shows(self, frame: Frame) -> bool:
        """Whether the rays drawn are ``frame``'s (they follow quick frames late)."""
        return self._pending is None and np.array_equal(frame.rays, self.rays)

    def _show_pending(self) -> None:
        frame, self._pending = self._pending, None
        if frame is not None:
            self.set_rays(frame.rays, frame.settings.distribution)

    def set_rays(self, rays: np.ndarray, distribution: str) -> None:
        rays = np.asarray(rays, dtype=np.float32)
        if (distribution == self.distribution and rays.shape == self.rays.shape
                and np.array_equal(rays, self.rays)):
            return
        self.rays, self.distribution = rays, distribution
        set_text(self.figures, describe_uniformity(rays, distribution))
        self._redraw()

    def set_probe(self, probe: Probe | None) -> None:
        self.probe = probe
        self.at_pixel.setEnabled(probe is not None)
        self._redraw()

    def _set_camera(self, mode: str) -> None:
        if mode == "pixel":  # from +z of eye space, a little above: as the camera sees it
            self.view.setCameraPosition(distance=3.4, elevation=12, azimuth=-90)
        else:
            self.view.setCameraPosition(distance=3.4, elevation=28, azimuth=-55)

    def _redraw(self) -> None:
        probe = self.probe
        mode = "pixel" if probe is not None and self.at_pixel.isChecked() else "local"
        if mode != self.mode:
            self._set_camera(mode)
            self.mode = mode
        if mode == "pixel":
            i = probe.inspection
            basis = np.stack([i.tangent, i.bitangent, i.normal], axis=1).astype(np.float64)
            to_view = EYE_TO_VIEW @ basis  # local frame -> eye space -> view
            points = (EYE_TO_VIEW @ i.direction.astype(np.float64).T).T
            colors = np.array([KIND_COLORS[k] for k in probe.kinds], dtype=np.float32)
            wire = (to_view @ self._wireframe.T.astype(np.float64)).T
            axes = [to_view[:, 0], to_view[:, 1], to_view[:, 2]]
            blocked = int(np.count_nonzero(i.blocked))
            gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
            set_text(self.pixel_figures,
                     f"pixel {probe.pixel}: {blocked} of {len(i.rays)} samples blocked; "
                     f"visibility CPU {i.visibility:.6f}, GPU {gpu}")
        else:
            points = self.rays.astype(np.float64)
            colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(points), 1))
            wire = self._wireframe
            axes = [np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])]
            set_text(self.pixel_figures, "" if probe is None else
                                       "Tick the box to see the selected pixel's samples.")
        self.points.setData(pos=np.ascontiguousarray(points, dtype=np.float32),
                            color=colors, size=POINT_SIZE)
        origin = np.zeros(3)
        self.ray_lines.setData(pos=np.stack([np.zeros_like(points), points], axis=1)
                               .reshape(-1, 3).astype(np.float32) if len(points) else
                               np.zeros((0, 3), np.float32), mode="lines")
        self.wireframe.setData(pos=np.asarray(wire, dtype=np.float32), mode="lines")
        axis_colors = [(0.95, 0.3, 0.3, 1.0), (0.3, 0.9, 0.3, 1.0), (0.4, 0.6, 1.0, 1.0)]
        axis_pos = np.array([p for a in axes for p in (origin, 1.25 * a)], dtype=np.float32)
        axis_col = np.array([c for c in axis_colors for _ in range(2)], dtype=np.float32)
        self.axes.setData(pos=axis_pos, color=axis_col, mode="lines")

    @property
    def point_count(self) -> int:
        return len(self.points.pos)
