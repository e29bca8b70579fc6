"""What the window's status bar says (its widgets are status.py's): the latest frame's
passes (and the messages, for their time), the value under the cursor, the settings, the
frame rate; a shader that failed to build; a scene loading's progress and its Cancel. Over
the viewport, a line when the radius reaches past the picture's edge."""

from __future__ import annotations

import contextlib
import statistics

from PySide6.QtCore import QElapsedTimer, QTimer
from PySide6.QtWidgets import QLabel, QMainWindow, QProgressBar, QPushButton

from gl.reach import of_scene, off_screen_share, radius_note
from gl.settings import SHARED
from gl.techniques import follows_assignment, technique

from ..docks.gbuffers import describe_value
from ..docks.shader_log import shader_error_line
from ..results.frame import Frame, StaleFrameError
from ..results.pictures import ERROR_BUFFERS, buffer_title, depth_range_text
from ..results.probe import pixel_text
from ..results.references import truth_title
from .status import MessageField, StatusBar, StatusText

# The frame counters in the status bar are repainted at most this often: set after a
# frame, a new text is painted in a composite of the whole window of its own, which on
# llvmpipe costs about as much as the g-buffer pass (and a number that changes 30 times a
# second cannot be read anyway).
STATUS_INTERVAL_MS = 250
# the status bar's fields, left to right, and their shares of its width
STATUS_FIELDS = ("passes_label", "hover_label", "params_label", "fps_label")
STATUS_SHARES = (4, 3, 4, 2)


class StatusFields:
    """The window's status bar, its fields and what fills them (``window``: its state,
    feed, accuracy model, shader status and viewport)."""

    def __init__(self, window: QMainWindow):
        self.window = window
        bar = StatusBar()
        window.setStatusBar(bar)
        # the latest frame's passes (and the messages, for their time), the value under
        # the cursor, the settings, the frame rate: each field has its share of the width
        self.passes_label = MessageField()
        self.hover_label = StatusText()
        self.hovered_pixel: tuple[int, int] | None = None
        self.depth_range: str | None = None  # what the depth view spans, when shown
        self.params_label = StatusText()
        self.fps_label = StatusText()
        self._clock = QElapsedTimer()
        self._clock.start()
        self.status_frames: list[tuple[int, Frame]] = []  # (ms, frame) since the last update
        self._radius_checked = None  # (radius, camera, size, scene) of the last check
        self.status_timer = QTimer(window)
        self.status_timer.setSingleShot(True)
        self.status_timer.setInterval(STATUS_INTERVAL_MS)
        self.status_timer.timeout.connect(self._show_frame_counters)
        self.shader_label = QLabel()  # a shader that failed to build, until one builds
        self.shader_label.setStyleSheet("QLabel { color: #c00000; font-weight: bold; }")
        self.shader_label.hide()
        self.progress = QProgressBar()  # a scene loading: the file read, then its parts
        self.progress.setRange(0, 0)
        self.progress.setMaximumWidth(160)
        self.progress.setFormat("loading %v/%m")
        self.progress.hide()
        self.cancel_load = QPushButton("Cancel")
        self.cancel_load.setToolTip("stop loading; the current scene stays")
        self.cancel_load.hide()
        for field, share in zip(STATUS_FIELDS, STATUS_SHARES, strict=True):
            bar.add_field(getattr(self, field), share)
        bar.addPermanentWidget(self.shader_label)
        bar.addPermanentWidget(self.progress)
        bar.addPermanentWidget(self.cancel_load)

    def on_frame(self, frame: Frame) -> None:
        if frame.report.ran:  # a frame that only re-presented keeps the last account
            self.status_frames.append((self._clock.elapsed(), frame))
            if not self.status_timer.isActive():
                self.status_timer.start()
        self.depth_range = None
        if self.window.state.buffer == "depth" and "depth" in frame.available:
            with contextlib.suppress(StaleFrameError, KeyError):  # a newer frame comes
                self.depth_range = depth_range_text(frame.buffer("depth"), frame.foreground,
                                                    frame.camera.near, frame.camera.far)
        self.on_settings_changed(size=frame.size)

    def _show_frame_counters(self) -> None:
        """The passes of the latest frame that ran any; over the frames since the last
        update, the frame rate (when there are two or more) and paintGL's median time."""
        frames, self.status_frames = self.status_frames, []
        if not frames:
            return
        frame = frames[-1][1]
        self._check_radius(frame)
        report = frame.report
        text = (f"frame {frame.version}, {technique(frame.settings.technique).short}: ran "
                + ", ".join(f"{t.name} {t.ms:.1f}" for t in report.ran) + " ms")
        if report.notes:  # how a pass was drawn, when unusually (a ray count's first frame)
            text += " (" + "; ".join(report.notes.values()) + ")"
        if report.reused:
            text += " · reused " + ", ".join(report.reused)
        self.passes_label.set_own(text)
        paint = statistics.median(f.frame_ms for _, f in frames)
        span = frames[-1][0] - frames[0][0]
        if span > 0:
            rate = f"{1000.0 * (len(frames) - 1) / span:.1f} fps"
        else:  # frames are drawn when something changes: at rest there is no rate
            rate = f"idle (up to {1000.0 / max(paint, 1e-3):.1f} fps)"
        self.fps_label.setText(f"{rate} · paintGL {paint:.1f} ms")

    def _check_radius(self, frame: Frame) -> None:
        """Over the viewport, a line when the radius reaches past the picture's edge for
        most pixels of the frame (once per setting and view, after the frames stop)."""
        overlay = self.window.viewport.overlay
        problem = frame.scene.replay.problem if frame.scene.replay is not None else None
        if problem:  # a frame whose conventions look wrong: said first, whatever runs
            overlay.set_hint(f"Frame check: {problem}")
            return
        if not frame.ssao_active:
            overlay.set_hint("")
            return
        key = (frame.settings.radius, frame.camera, frame.size, frame.scene)
        if "position" not in frame.available or key == self._radius_checked:
            return
        try:
            share = off_screen_share(frame.buffer("position"), frame.projection,
                                     frame.settings.radius)
        except StaleFrameError:
            return  # a newer frame comes, and is checked
        self._radius_checked = key
        note = radius_note(frame.settings.radius, share, frame.scene.size, "a smaller radius (r)")
        overlay.set_hint(note or "")

    def on_settings_changed(self, size: tuple[int, int] | None = None) -> None:
        state, feed = self.window.state, self.window.feed
        s = state.settings
        if size is None and feed.frame is not None:
            size = feed.frame.size
        spec = technique(s.technique)
        shared = []  # the shared parameters the technique reads
        if "cosine" in spec.reads:
            shared.append("cosine" if s.cosine else "unweighted")
        if "interpolate" in spec.reads:
            shared.append(f"{'linear' if s.interpolate else 'nearest'} z")
        if "interleave" in spec.reads and s.interleave:
            shared.append("interleaved")
        if (gbuffer := SHARED["gbuffer"].status_text(s)) is not None:
            shared.append(gbuffer)
        if follows_assignment(s):
            shared.append("as the assignment")
        size_of_scene = state.scene.size
        scale = f" ({of_scene(s.radius, size_of_scene, 'the scene')})" if size_of_scene else ""
        samples = spec.status_text(s)
        ray_set = state.ray_set
        if ray_set is not None and "ray_count" in {p.name for p in spec.parameters}:
            samples = f"{ray_set.check.count} rays from {ray_set.source}"  # not the settings'
        text = (f"SSAO {'on' if s.enabled else 'off'} · radius {s.radius:g}{scale} · "
                f"{samples} · " + "".join(f"{t} · " for t in shared)
                + f"showing {buffer_title(state.buffer, truth_title(state.scene))}")
        if state.buffer == "depth" and self.depth_range:
            text += f" (distance as {self.depth_range})"
        if size is not None:
            text += f" · {size[0]}×{size[1]}"
        self.params_label.setText(text)

    def on_hovered(self, pixel) -> None:
        """The shown buffer's exact value under the cursor, in the status bar (again when
        the buffer shown changes)."""
        window = self.window
        frame = window.feed.frame
        if pixel is not None and (frame is None or not (0 <= pixel[0] < frame.size[0]
                                                        and 0 <= pixel[1] < frame.size[1])):
            pixel = None  # the hovered pixel of a larger frame than this one
        self.hovered_pixel = pixel
        if pixel is None:
            self.hover_label.setText("")
            return
        text = pixel_text(pixel)
        frame, shown = window.feed.frame, window.state.buffer
        maps = window.accuracy_model.error_maps
        if shown in ERROR_BUFFERS and maps is not None and maps[shown].shape[::-1] == \
                tuple(frame.size if frame else (0, 0)):
            text += f": {shown} {float(maps[shown][pixel[1], pixel[0]]):+.6f}"
        elif frame is not None and shown in frame.available and frame.is_current:
            with contextlib.suppress(StaleFrameError, KeyError):  # a newer frame comes
                text += f": {shown} {describe_value(shown, frame, *pixel)}"
        self.hover_label.setText(text)

    def on_shaders_reloaded(self) -> None:
        failures = self.window.shader_status.failures
        line = shader_error_line(failures)
        self.shader_label.setText(line)
        self.shader_label.setToolTip("\n\n".join(failures.values()))
        self.shader_label.setVisible(bool(line))
        if not failures:
            self.window.statusBar().showMessage("shaders reloaded", 3000)
