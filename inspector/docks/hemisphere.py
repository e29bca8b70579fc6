"""Ray hemisphere dock: the current rays as points on the unit hemisphere (pyqtgraph's GL
view), with figures of how evenly they cover it.

With a pixel selected, the rays are shown as that pixel's SSAO pass uses them: turned into
the basis of its normal (eye space, seen roughly as the camera sees it) and coloured by
what each sample found: green unblocked, red blocked, grey background or off screen.

With GTAO, the dock shows its slices instead: without a pixel, the S screen directions on
the hemisphere's base with the steps along them; with a pixel, each slice's circle in eye
space (the plane of the view vector and the slice's direction), its visible arc between
the two horizons in green, the occluded ends of the normal's half-circle in red, the
projected normal (its length L) and the steps' directions from the pixel's point.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph.opengl as pgl
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QCheckBox, QDockWidget, QLabel, QVBoxLayout, QWidget

from gl.basis import duff_basis
from gl.slices import slice_directions, step_fractions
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
    # GTAO's steps (inspector/results/probe.py sample_kinds)
    "horizon": (0.9, 0.16, 0.16, 1.0),
    "counts": (1.0, 0.63, 0.16, 1.0),
    "beyond radius": (0.16, 0.78, 0.27, 1.0),
    "background": (0.6, 0.6, 0.6, 1.0),
    "off screen": (0.6, 0.6, 0.6, 1.0),
}
# GTAO's slice circles: the visible arc, the occluded parts of the normal's half-circle,
# the rest of the circle (behind the surface), the projected normal
ARC_COLORS = {"visible": (0.16, 0.85, 0.3, 1.0), "occluded": (0.95, 0.2, 0.2, 1.0),
              "behind": (0.55, 0.55, 0.6, 0.35)}
NORMAL_COLOR = (1.0, 0.85, 0.2, 1.0)
AT_PIXEL_TEXT = {
    "hemisphere": "At the selected pixel (eye space, blocked in red)",
    "gtao": "At the selected pixel (eye space, occluded arcs red)",
}
ARC_POINTS = 96  # segments of a whole circle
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


def slice_arc(view: np.ndarray, along: np.ndarray, start: float, end: float,
              points: int | None = None) -> np.ndarray:
    """(N, 3) points of the unit circle in the plane of ``view`` and ``along``
    (orthonormal), cos(t) view + sin(t) along for t from ``start`` to ``end``."""
    n = points or max(2, int(np.ceil(abs(end - start) / (2 * np.pi) * ARC_POINTS)) + 1)
    t = np.linspace(start, end, n)
    return np.cos(t)[:, None] * view[None, :] + np.sin(t)[:, None] * along[None, :]


def slice_planes(inspection) -> list[dict]:
    """Per GTAO slice, in eye space: ``along`` (the unit vector of the slice plane
    orthogonal to the view vector, towards +d), and its arcs: ``visible`` (between the two
    horizons), ``occluded`` (the normal's half-circle outside them: a list of arcs),
    ``behind`` (the rest of the circle) and ``normal`` (the projected normal, length L)."""
    i = inspection
    v = np.asarray(i.view, dtype=np.float64)
    out = []
    for k in range(len(i.direction)):
        d = np.array([float(i.direction[k, 0]), float(i.direction[k, 1]), 0.0])
        o = d - np.dot(d, v) * v
        o /= max(np.linalg.norm(o), 1e-12)
        a0, b0 = (float(x) for x in i.arc[k])
        h1, h2 = (float(x) for x in i.horizon[k])
        gamma, length = float(i.gamma[k]), float(i.normal_length[k])
        occluded = [slice_arc(v, o, a, b) for a, b in ((a0, h1), (h2, b0)) if b - a > 1e-6]
        behind = [slice_arc(v, o, a, b) for a, b in ((-np.pi, a0), (b0, np.pi)) if b - a > 1e-6]
        out.append({
            "along": o, "angles": (a0, h1, h2, b0),
            "visible": slice_arc(v, o, h1, h2) if h2 > h1 else np.zeros((0, 3)),
            "occluded": occluded, "behind": behind,
            "normal": length * (np.cos(gamma) * v + np.sin(gamma) * o),
        })
    return out


def _segments(polyline: np.ndarray) -> np.ndarray:
    """A polyline (N, 3) as line segments (2 (N - 1), 3)."""
    if len(polyline) < 2:
        return np.zeros((0, 3))
    return np.stack([polyline[:-1], polyline[1:]], axis=1).reshape(-1, 3)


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
        self.arc_lines = pgl.GLLinePlotItem(mode="lines", width=3.0, antialias=True)
        for item in (self.wireframe, self.axes, self.ray_lines, self.arc_lines, self.points):
            self.view.addItem(item)
        self.at_pixel = QCheckBox(AT_PIXEL_TEXT["hemisphere"])
        self.at_pixel.setChecked(True)
        self.at_pixel.setToolTip("rays: blocked red, unblocked green. GTAO: each slice's "
                                 "circle, visible arc green, occluded red, the rest grey; "
                                 "yellow lines the projected normals, points the steps")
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
        self.pattern: tuple = ("hemisphere",)  # ("gtao", slices, steps) for GTAO's slices
        self.slices: list[dict] = []  # with a GTAO pixel: slice_planes of its inspection
        self.probe: Probe | None = None
        self.mode = "local"
        self._camera = "local"  # the GL view's camera: "local", "pixel" or "slices"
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

    @staticmethod
    def pattern_of(frame: Frame) -> tuple:
        s = frame.settings
        return ("gtao", s.slices, s.steps) if s.technique == "gtao" else ("hemisphere",)

    def _draws(self, frame: Frame) -> bool:
        pattern = self.pattern_of(frame)
        return pattern == self.pattern and (
            pattern[0] == "gtao" or (frame.settings.distribution == self.distribution
                                     and np.array_equal(frame.rays, self.rays)))

    def _on_frame(self, frame: Frame) -> None:
        if self._draws(frame):
            return  # the same rays (slices): nothing to draw again
        self._pending = frame
        self._timer.start()

    def shows(self, frame: Frame) -> bool:
        """Whether the rays (GTAO: slices) drawn are ``frame``'s (they follow quick frames
        late)."""
        return self._pending is None and self._draws(frame)

    def _show_pending(self) -> None:
        frame, self._pending = self._pending, None
        if frame is None:
            return
        pattern = self.pattern_of(frame)
        if pattern[0] == "gtao":
            self.set_slices(*pattern[1:])
        else:
            self.pattern = pattern
            self.set_rays(frame.rays, frame.settings.distribution, force=True)

    def set_slices(self, slices: int, steps: int) -> None:
        """Show GTAO's pattern: ``slices`` directions with ``steps`` steps a side."""
        self.pattern = ("gtao", int(slices), int(steps))
        set_text(self.figures, self.caption)
        self._redraw()

    @property
    def caption(self) -> str:
        if self.pattern[0] != "gtao":
            return describe_uniformity(self.rays, self.distribution)
        _, slices, steps = self.pattern
        return (f"GTAO {slices} slices x {steps} steps: {2 * slices * steps} depth samples "
                f"a pixel, slices every {180 / slices:g}° of the screen, steps at "
                f"((j + ½) / {steps})² of the radius on both sides")

    def set_rays(self, rays: np.ndarray, distribution: str, force: bool = False) -> None:
        rays = np.asarray(rays, dtype=np.float32)
        if (not force and distribution == self.distribution and rays.shape == self.rays.shape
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
        elif mode == "slices":  # GTAO's slice planes all hold the view vector: from aside
            self.view.setCameraPosition(distance=3.6, elevation=30, azimuth=-35)
        else:
            self.view.setCameraPosition(distance=3.4, elevation=28, azimuth=-55)

    def _redraw(self) -> None:
        probe = self.probe
        mode = "pixel" if probe is not None and self.at_pixel.isChecked() else "local"
        camera = "slices" if mode == "pixel" and probe.technique == "gtao" else mode
        gtao = self.pattern[0] == "gtao" or (probe is not None and probe.technique == "gtao")
        label = AT_PIXEL_TEXT["gtao" if gtao else "hemisphere"]
        if self.at_pixel.text() != label:
            self.at_pixel.setText(label)
        if mode != self.mode or camera != self._camera:
            self._set_camera(camera)
            self.mode, self._camera = mode, camera
        arcs, arc_colors = np.zeros((0, 3)), np.zeros((0, 4))
        self.slices = []
        if mode == "pixel" and probe.technique == "gtao":
            points, colors, wire, axes, lines, (arcs, arc_colors) = self._gtao_pixel(probe)
        elif mode == "pixel":
            i = probe.inspection
            basis = np.stack([i.tangent, i.bitangent, i.normal], axis=1).astype(np.float64)
            to_view = EYE_TO_VIEW @ basis  # local frame -> eye space -> view
            points = (EYE_TO_VIEW @ i.direction.astype(np.float64).T).T
            colors = np.array([KIND_COLORS[k] for k in probe.kinds], dtype=np.float32)
            wire = (to_view @ self._wireframe.T.astype(np.float64)).T
            axes = [to_view[:, 0], to_view[:, 1], to_view[:, 2]]
            lines = _rays_to(points)
            blocked = int(np.count_nonzero(i.blocked))
            gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
            set_text(self.pixel_figures,
                     f"pixel {probe.pixel}: {blocked} of {len(i.rays)} samples blocked; "
                     f"visibility CPU {i.visibility:.6f}, GPU {gpu}")
        elif self.pattern[0] == "gtao":
            points, lines = self._gtao_local()
            colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(points), 1))
            wire = self._wireframe
            axes = [np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])]
            set_text(self.pixel_figures, "" if probe is None else
                                       "Tick the box to see the selected pixel's slices.")
        else:
            points = self.rays.astype(np.float64)
            colors = np.tile(np.array(LOCAL_COLOR, dtype=np.float32), (len(points), 1))
            wire = self._wireframe
            axes = [np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])]
            lines = _rays_to(points)
            set_text(self.pixel_figures, "" if probe is None else
                                       "Tick the box to see the selected pixel's samples.")
        self.points.setData(pos=np.ascontiguousarray(points, dtype=np.float32),
                            color=np.ascontiguousarray(colors, dtype=np.float32),
                            size=POINT_SIZE)
        origin = np.zeros(3)
        self.ray_lines.setData(pos=np.asarray(lines, dtype=np.float32), mode="lines")
        self.arc_lines.setData(pos=np.asarray(arcs, dtype=np.float32),
                               color=np.asarray(arc_colors, dtype=np.float32), mode="lines")
        self.wireframe.setData(pos=np.asarray(wire, dtype=np.float32), mode="lines")
        axis_colors = [(0.95, 0.3, 0.3, 1.0), (0.3, 0.9, 0.3, 1.0), (0.4, 0.6, 1.0, 1.0)]
        axis_pos = np.array([p for a in axes for p in (origin, 1.25 * a)], dtype=np.float32)
        axis_col = np.array([c for c in axis_colors for _ in range(2)], dtype=np.float32)
        self.axes.setData(pos=axis_pos, color=axis_col, mode="lines")

    def _gtao_local(self):
        """GTAO's pattern in the local frame: each slice a line across the hemisphere's
        base (-d to +d), its steps as points along it (at their fraction of the radius)."""
        _, slices, steps = self.pattern
        d = slice_directions(slices).astype(np.float64)
        f = step_fractions(steps).astype(np.float64)
        flat = np.concatenate([d, np.zeros((slices, 1))], axis=1)
        points = np.concatenate([sign * f[None, :, None] * flat[:, None, :]
                                 for sign in (-1.0, 1.0)], axis=1).reshape(-1, 3)
        lines = np.stack([-flat, flat], axis=1).reshape(-1, 3)
        return points, lines

    def _gtao_pixel(self, probe: Probe):
        """A GTAO pixel in eye space (as the camera sees it): slice circles and arcs, the
        projected normals, the steps' directions from the pixel's point."""
        i = probe.inspection
        self.slices = slice_planes(i)
        n = np.asarray(i.normal, dtype=np.float64)
        tangent, bitangent = (np.asarray(b, dtype=np.float64) for b in duff_basis(n))
        to_view = EYE_TO_VIEW @ np.stack([tangent, bitangent, n], axis=1)
        wire = (to_view @ self._wireframe.T.astype(np.float64)).T
        axes = [to_view[:, 0], to_view[:, 1], to_view[:, 2]]
        segments, seg_colors = [], []
        for plane in self.slices:
            for name, arcs in (("behind", plane["behind"]), ("occluded", plane["occluded"]),
                               ("visible", [plane["visible"]])):
                for arc in arcs:
                    seg = _segments(arc)
                    segments.append(seg)
                    seg_colors.append(np.tile(ARC_COLORS[name], (len(seg), 1)))
            segments.append(np.stack([np.zeros(3), plane["normal"]]))
            seg_colors.append(np.tile(NORMAL_COLOR, (2, 1)))
        arcs = (EYE_TO_VIEW @ np.concatenate(segments).T).T if segments else np.zeros((0, 3))
        arc_colors = np.concatenate(seg_colors) if seg_colors else np.zeros((0, 4))
        # each step's direction from the pixel's point, on the unit sphere
        with np.errstate(invalid="ignore", divide="ignore"):
            e = i.point.astype(np.float64) - np.asarray(i.position, dtype=np.float64)[None]
            e /= np.linalg.norm(e, axis=1, keepdims=True)
        shown = np.all(np.isfinite(e), axis=1)
        points = (EYE_TO_VIEW @ e[shown].T).T
        colors = np.array([KIND_COLORS[k] for k in probe.kinds[shown]],
                          dtype=np.float32).reshape(-1, 4)
        lines = np.zeros((0, 3))
        horizons = int(np.count_nonzero(i.sets_horizon))
        gpu = "SSAO off" if probe.gpu_visibility is None else f"{probe.gpu_visibility:.6f}"
        set_text(self.pixel_figures,
                 f"pixel {probe.pixel}, {probe.settings.samples}: horizons on {horizons}/"
                 f"{2 * i.slices} sides; visibility CPU {i.visibility:.6f}, GPU {gpu}")
        return points, colors, wire, axes, lines, (arcs, arc_colors)

    @property
    def point_count(self) -> int:
        return len(self.points.pos)


def _rays_to(points: np.ndarray) -> np.ndarray:
    """Line segments from the origin to each point."""
    if not len(points):
        return np.zeros((0, 3))
    return np.stack([np.zeros_like(points), points], axis=1).reshape(-1, 3)
