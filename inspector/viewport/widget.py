"""The viewport: a QOpenGLWidget that hosts the engine's pipeline.

The moderngl context wraps the one Qt makes for the widget (``initializeGL``); Qt renders
the widget into a framebuffer object of its own that it may recreate on any resize, so it
is detected again in every ``paintGL``. Every GL object belongs to the pipeline and is
released when Qt is about to destroy the context (the widget is reparented or closed), with
the context current. This module issues no GL calls of its own and holds no shader: it
asks the pipeline to render and to present.

It is the one view that holds GL: it renders the state (models/state.py), publishes each
frame to the frame feed (models/feed.py), brings the buffers the feed's subscribers ask
for, answers the feed's measurement requests (a sweep's settings) in its context, and
reports shader reloads to the shader status. Its marker overlay (overlay.py) subscribes to
the probe; the mouse's camera navigation is navigation.py's (a click selects a pixel; the
keys are the window's, app/keys.py).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable
from pathlib import Path

import moderngl
import numpy as np
from PySide6.QtCore import QPoint, QPointF, Qt, QTimer, Signal
from PySide6.QtOpenGLWidgets import QOpenGLWidget
from PySide6.QtWidgets import QWidget

from gl.buffers import NEUTRAL_VALUES
from gl.pipeline import Pipeline
from gl.present import fit_rect
from gl.programs import ShaderError
from gl.scene.model import MAX_MATERIALS
from gl.user.diagnosis import reference_run
from gl.user.inspect import ray_verdicts

from ..models.accuracy import AccuracyModel
from ..models.feed import FrameFeed, Measurement
from ..models.probe import PixelProbe
from ..models.shader_watch import ShaderStatus
from ..models.state import InspectorState
from ..models.subscriptions import Subscriptions
from ..results.frame import Frame, StaleFrameError
from ..results.pictures import ERROR_BUFFERS, depth_lut, material_palette, value_range
from .navigation import CameraNavigation
from .overlay import MarkerOverlay

log = logging.getLogger(__name__)

# After this long with no frame, the pipeline builds (and draws once, off screen) a program
# the next frames may need: the neighbouring ray counts, so that e / E do not wait for one.
IDLE_BUILD_MS = 250


def collect_garbage(ctx: moderngl.Context) -> int:
    """Release the GL objects whose Python side was collected (gc_mode "context_gc").

    moderngl also queues objects that were released explicitly before they were collected;
    releasing those a second time raises, so they are dropped first.
    """
    queued = [obj for obj in ctx.objects if not isinstance(obj, moderngl.InvalidObject)]
    ctx.objects.clear()
    ctx.objects.extend(queued)
    return ctx.gc()


MINIMUM_SIZE = (320, 240)  # px: the viewport stays at least this large


class Viewport(QOpenGLWidget):
    """Renders the state's scene with the pipeline and shows ``state.buffer``."""

    gl_failed = Signal(str)
    hovered = Signal(object)  # (col, row) under the cursor, or None

    def __init__(self, state: InspectorState, feed: FrameFeed, probe: PixelProbe,
                 shaders: ShaderStatus, accuracy: AccuracyModel,
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.state = state
        self.feed = feed
        self.shaders = shaders
        self.accuracy = accuracy  # the error maps, when one is the buffer shown
        self.ctx: moderngl.Context | None = None
        self.pipeline: Pipeline | None = None
        self.display_rect: tuple[int, int, int, int] | None = None  # framebuffer px, GL
        self.framebuffer_size: tuple[int, int] = (1, 1)
        self.frame: Frame | None = None
        self.failure: str | None = None
        self.render_error: str | None = None  # the last frame's failure, if it failed
        self.paint_count = 0
        self.gl_errors: list[str] = []
        self._version = 0
        self._cache: dict[str, np.ndarray] = {}
        self._ranges: dict[tuple, object] = {}
        self._lut = depth_lut()
        self._palette = material_palette(MAX_MATERIALS)
        # the camera moves (a drag, the wheel): big meshes by their proxies
        self.navigation = CameraNavigation(state, self.height, self.world_point_at, self)
        self.navigation.clicked.connect(self._on_clicked)
        self.navigation.moving_changed.connect(self._on_moving_changed)
        self._announce_pending = False
        self.overlay = MarkerOverlay(self, state, probe)
        self._idle = QTimer(self)
        self._idle.setSingleShot(True)
        self._idle.setInterval(IDLE_BUILD_MS)
        self._idle.timeout.connect(self._build_ahead)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setMouseTracking(True)
        self.setMinimumSize(*MINIMUM_SIZE)  # the docks give way before it gets smaller
        self.subscriptions = Subscriptions()
        for signal in (state.scene_changed, state.camera_changed, state.settings_changed,
                       state.buffer_changed, state.render_size_changed, state.rays_changed):
            self.subscriptions.connect(signal, self.update)
        self.subscriptions.connect(feed.wants_changed, self._on_wants_changed)
        self.subscriptions.connect(feed.measure_requested, self.measure)
        self.subscriptions.connect(feed.verdicts_requested, self.answer_verdicts)
        self.subscriptions.connect(feed.reference_requested, self.answer_reference)
        self.subscriptions.connect(accuracy.changed, self._on_accuracy_changed)
        self.subscriptions.connect(accuracy.error_limit_changed, self._on_accuracy_changed)

    # --- what to render -------------------------------------------------------------------
    @property
    def render_size(self) -> tuple[int, int] | None:
        """The state's fixed render size (shown scaled to fit); None: the widget's size."""
        return self.state.render_size

    def _on_wants_changed(self, repaint: bool) -> None:
        if repaint:
            self.update()

    def _on_accuracy_changed(self, *_) -> None:
        if self.state.buffer in ERROR_BUFFERS:  # the map shown changed
            self.update()

    def outputs(self) -> tuple[str, ...]:
        shown = self.state.buffer
        wanted = set(self.feed.wanted())
        if shown in ERROR_BUFFERS:  # made by the accuracy model from these
            wanted |= {"position", "normal", "visibility", "final"}
        else:
            wanted.add(shown)
        if shown in ("normal", "position", "depth"):
            wanted.add("position")  # the foreground mask and the value range
        return tuple(sorted(wanted))

    # --- GL lifetime ----------------------------------------------------------------------
    def initializeGL(self) -> None:  # noqa: N802 (Qt's name)
        self.failure = None
        try:
            ctx = moderngl.create_context(require=330)
        except Exception as exc:  # no usable GL behind Qt's context
            self._fail(f"no OpenGL 3.3 context for the viewport ({exc})")
            return
        ctx.gc_mode = "context_gc"  # Qt owns the context: GL objects die only through it
        self.context().aboutToBeDestroyed.connect(self._release_gl)
        self._make_pipeline(ctx)

    def _make_pipeline(self, ctx: moderngl.Context) -> dict[str, str]:
        """Build the pipeline (the context current). A shader that does not build leaves
        the viewport without one, but with its context, so that a fixed file brings it
        back on the next reload; returns {shader: log} of what failed."""
        self.ctx = ctx
        try:
            self.pipeline = Pipeline(ctx, self.state.scene, self.state.settings,
                                     self._target_size((self.width(), self.height())))
        except (ShaderError, moderngl.Error, ValueError) as exc:
            collect_garbage(ctx)
            self._fail(str(exc).strip().splitlines()[0])
            name = exc.name if isinstance(exc, ShaderError) else "pipeline"
            return {name: exc.log if isinstance(exc, ShaderError) else str(exc)}
        self.failure = None
        self._version += 1
        self._cache = {}
        self._ranges.clear()
        return {}

    def _fail(self, message: str) -> None:
        self.failure = message
        log.error("viewport: %s", message)
        QTimer.singleShot(0, lambda: self.gl_failed.emit(message))

    def _release_gl(self) -> None:
        """Free every GL object, with the context current (Qt is about to destroy it)."""
        if self.pipeline is None and self.ctx is None:
            return
        self.makeCurrent()
        try:
            if self.pipeline is not None:
                self.pipeline.release()
            if self.ctx is not None:
                collect_garbage(self.ctx)
        finally:
            self.pipeline = None
            self.ctx = None
            self.frame = None
            self._version += 1  # every frame handed out is stale now
            self._cache = {}
            self.doneCurrent()

    def release_gl(self) -> None:
        """Release the pipeline now (before closing) and stop listening to the models;
        safe to call twice."""
        self._release_gl()
        self.subscriptions.disconnect_all()
        self.overlay.subscriptions.disconnect_all()

    def reload_shaders(self) -> dict[str, str] | None:
        """Rebuild the pipeline's programs from the shader files, with the context current,
        and paint again. Returns (and reports to the shader status) {pass name: compiler
        log} of the passes that keep their last good program; None with no pipeline yet
        (one made later reads the files anyway)."""
        if self.ctx is None:
            return None
        self.makeCurrent()
        try:
            if self.pipeline is None:  # it failed to build: try again with the new files
                failures = self._make_pipeline(self.ctx)
            else:
                failures = self.pipeline.reload_shaders()
        except (OSError, UnicodeDecodeError) as exc:
            # a file that is gone or half written while an editor saves: the passes not
            # rebuilt keep their programs, and the save's next event reloads again
            name = getattr(exc, "filename", None) or "shaders"
            failures = {Path(name).name: f"{Path(name).name}: cannot read ({exc})"}
        finally:
            error = self.ctx.error
            self.doneCurrent()
        if error != "GL_NO_ERROR":
            self.gl_errors.append(error)
            log.error("viewport: %s after reloading the shaders", error)
        for name, text in failures.items():
            log.warning("viewport: %s keeps its last good program:\n%s", name, text)
        self.update()  # every pass runs again in the next frame
        self.shaders.set_failures(failures)
        return dict(failures)

    # --- painting -------------------------------------------------------------------------
    def _target_size(self, framebuffer_size: tuple[int, int]) -> tuple[int, int]:
        if self.render_size is not None:
            return self.render_size
        return max(1, framebuffer_size[0]), max(1, framebuffer_size[1])

    def paintGL(self) -> None:  # noqa: N802 (Qt's name)
        if self.pipeline is None or self.ctx is None:
            return
        self.paint_count += 1
        start = time.perf_counter()
        ctx, pipeline, state = self.ctx, self.pipeline, self.state
        screen = ctx.detect_framebuffer(self.defaultFramebufferObject())
        self.framebuffer_size = screen.size
        try:
            report = self._render(self.outputs())
        except Exception as exc:  # an engine failure must not become an endless traceback
            self._render_failed(exc)
            screen.use()
            screen.clear(0.3, 0.05, 0.05, 1.0)
            return
        self.render_error = None
        size = pipeline.size
        shown = state.buffer
        mapping = {"lut": self._lut, "palette": self._palette}
        if shown in ("position", "depth"):
            mapping["value_range"] = self._value_range(shown)
        # a fixed render size, or a replayed frame's own, is shown scaled to fit, with its
        # aspect ratio (a frame rendered at the widget's size fills it)
        rect = fit_rect(size, screen.size)
        if shown in ERROR_BUFFERS:
            picture = self.accuracy.error_picture(shown)
            if picture is not None and picture.shape[1::-1] == tuple(size):
                pipeline.present_picture(screen, picture, rect)
                self.overlay.note = ""
            else:  # none to show: say why, over the plain final image
                pipeline.present(screen, "final", rect)
                self.overlay.note = (f"{shown}: {self.accuracy.error_map_note() or 'not yet'}"
                                     " (Accuracy vs cost: compute the references)")
        else:
            pipeline.present(screen, shown, rect, **mapping)
            self.overlay.note = ""
        self.display_rect = rect
        self._finish_gl()
        self._make_frame(report, start)
        if not self._announce_pending:
            self._announce_pending = True
            QTimer.singleShot(0, self._announce)

    def _finish_gl(self) -> None:
        collect_garbage(self.ctx)
        self.ctx.finish()
        error = self.ctx.error
        if error != "GL_NO_ERROR":
            self.gl_errors.append(error)
            log.error("viewport: %s after a frame", error)

    def _make_frame(self, report, start: float) -> None:
        """The frame the pipeline holds now, as the models see it."""
        pipeline, state = self.pipeline, self.state
        last = pipeline.last_frame
        version = self._version
        self.frame = Frame(
            version=version, size=pipeline.size, scene=state.scene, camera=state.camera,
            settings=state.settings, projection=last.projection, pattern=last.pattern,
            report=report, frame_ms=(time.perf_counter() - start) * 1e3,
            available=self._available(report), ssao_active=pipeline.is_active("visibility"),
            proxy=last.proxies, blur=last.blur,
            reader=self._read_buffer, still_current=lambda: self._version == version,
            read_buffers=self._cache,
        )
        self._idle.start()  # (again): build ahead once the frames stop

    def _build_ahead(self) -> None:
        """One program the next frames may need, built while nothing else happens; again
        after a pause while there are more."""
        if self.pipeline is None or self.ctx is None or self.failure:
            return
        self.makeCurrent()
        try:
            built = self.pipeline.build_ahead()
        except (ShaderError, moderngl.Error, OSError) as exc:  # the frame that needs it says
            log.warning("viewport: could not build ahead: %s", exc)
            built = False
        finally:
            self.doneCurrent()
        if built:
            self._idle.start()

    def _render(self, outputs: Iterable[str]):
        """Bring the pipeline to the state and render (the context is current)."""
        pipeline, state = self.pipeline, self.state
        if pipeline.scene is not state.scene:
            pipeline.scene = state.scene
        pipeline.camera = state.camera
        pipeline.settings = state.settings
        pipeline.pattern_override = state.pattern_override  # the user's rays, if loaded
        pipeline.proxies = self.navigation.moving
        size = pipeline.size
        pipeline.resize(self._target_size(self.framebuffer_size))
        report = pipeline.render(tuple(outputs))
        # a resize with no pass to run (only neutral buffers shown) changes the buffers too
        if report.ran or pipeline.size != size:
            self._version += 1
            self._cache = {}
        return report

    def read_now(self, names: Iterable[str]) -> dict[str, np.ndarray]:
        """Render what ``names`` need for the current state and read them back, outside a
        paint (saving an image of a buffer the viewport does not show)."""
        if self.pipeline is None:
            raise RuntimeError(self.failure or "the viewport has no GL context yet")
        names = list(names)
        version = self._version
        self.makeCurrent()
        try:
            self._render(names)
            data = {name: self._read_buffer(name, current=True) for name in names}
        finally:
            self.doneCurrent()
        if self._version != version:
            self.update()  # the frame on screen is no longer the latest
        return data

    def measure(self, measurement: Measurement) -> None:
        """Answer the feed's request: render the state's scene and camera with other SSAO
        settings (a step of the accuracy dock's sweep), outside a paint: one untimed run
        (it may compile a program), then ``repeat`` forced runs; their reports and the
        ambient buffer of the last (blurred when interleaved) go into ``measurement``. The
        state is untouched: the next paint renders its own settings again (the passes'
        keys differ, so they re-run)."""
        if self.pipeline is None:
            measurement.error = self.failure or "the viewport has no GL context yet"
            return
        pipeline = self.pipeline
        self.makeCurrent()
        try:
            self._render(())  # scene, camera and size of the state
            pipeline.settings = measurement.settings
            ambient = pipeline.ambient_buffer()
            pipeline.render((ambient,), force=True)
            measurement.reports = [pipeline.render((ambient,), force=True)
                                   for _ in range(measurement.repeat)]
            measurement.visibility = pipeline.read(ambient)
        except Exception as exc:  # a shader that fails to build, a lost context
            measurement.error = f"{type(exc).__name__}: {exc}"
        finally:
            pipeline.settings = self.state.settings
            self._version += 1  # the textures hold the sweep's setting: no frame reads them
            self._cache = {}
            self.doneCurrent()
        self.update()

    def answer_verdicts(self, request) -> None:
        """Answer the feed's request: the user's shader at ``request.pixel`` with each ray
        alone (gl/user/inspect.py), on the state's frame, outside a paint; the pixel's own
        value is drawn back."""
        if self.pipeline is None:
            request.error = self.failure or "the viewport has no GL context yet"
            return
        self.makeCurrent()
        try:
            self._render(("visibility",))  # the state's frame (the passes reused)
            request.verdicts = ray_verdicts(self.pipeline, request.pixel)
        except Exception as exc:  # not a user's shader now, a lost context
            request.error = f"{type(exc).__name__}: {exc}"
        finally:
            self.doneCurrent()

    def answer_reference(self, request) -> None:
        """Answer the feed's request: the state's frame (the user's shader), then the
        assignment's reference of it and the floor (gl/user/diagnosis.py), outside a
        paint. The user's pass is run again after the reference, so that its texture holds
        what the frame showed: the frame stays current."""
        if self.pipeline is None:
            request.error = self.failure or "the viewport has no GL context yet"
            return
        pipeline, version = self.pipeline, self._version
        self.makeCurrent()
        try:
            self._render(("visibility", "position", "normal"))
            request.visibility = pipeline.read("visibility")
            request.foreground = pipeline.read("position")[..., 2] != 0
            request.reference, request.spread = reference_run(pipeline, floor=request.floor)
            pipeline.render(("visibility",))  # the same pass on the same inputs: the same
        except Exception as exc:  # not a user's shader now, a lost context
            request.error = f"{type(exc).__name__}: {exc}"
            self._version += 1  # what the textures hold is not known
            self._cache = {}
        finally:
            self.doneCurrent()
        if self._version != version:
            self.update()

    def _render_failed(self, exc: Exception) -> None:
        message = f"rendering failed: {type(exc).__name__}: {str(exc).strip().splitlines()[0]}" \
            if str(exc).strip() else f"rendering failed: {type(exc).__name__}"
        if message != self.render_error:  # once per distinct failure, not once per frame
            self.render_error = message
            log.exception("viewport: %s", message)
            QTimer.singleShot(0, lambda: self.gl_failed.emit(message))

    def _available(self, report) -> frozenset[str]:
        pipeline = self.pipeline
        done = {t.name for t in report.ran} | set(report.reused)
        names = {out for name in done for out in pipeline.passes[name].outputs}
        names |= {name for name in NEUTRAL_VALUES if not pipeline.is_active(name)}
        return frozenset(names)

    def _value_range(self, name: str):
        key = (self._version, name)
        if key not in self._ranges:
            self._ranges.clear()
            data = self._read_buffer(name, current=True)
            position = data if name == "position" else self._read_buffer("position", True)
            self._ranges[key] = value_range(name, data, position[..., 2] != 0)
        return self._ranges[key]

    def _read_buffer(self, name: str, current: bool = False) -> np.ndarray:
        if name in self._cache:
            return self._cache[name]
        if self.pipeline is None:
            raise RuntimeError("the viewport has no GL context")
        if not current:
            self.makeCurrent()
        try:
            data = self.pipeline.read(name)
        finally:
            if not current:
                self.doneCurrent()
        self._cache[name] = data
        return data

    def _announce(self) -> None:
        self._announce_pending = False
        if self.frame is not None:
            self.feed.publish(self.frame)

    def resizeEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        super().resizeEvent(event)
        self.overlay.setGeometry(self.rect())

    # --- picture <-> widget coordinates ---------------------------------------------------
    def _rect_top_left(self) -> tuple[float, float, float, float]:
        """The picture's rectangle in device pixels from the widget's top-left corner."""
        x, y, w, h = self.display_rect
        return x, self.framebuffer_size[1] - (y + h), w, h

    def texel_scale(self) -> float:
        """Widget (logical) pixels per texel."""
        if self.display_rect is None or self.frame is None:
            return 1.0
        return self.display_rect[2] / self.frame.size[0] / self.devicePixelRatioF()

    def pixel_at(self, pos: QPointF | QPoint) -> tuple[int, int] | None:
        """(col, row) of the render buffers under a widget position, or None outside."""
        if self.display_rect is None or self.frame is None:
            return None
        dpr = self.devicePixelRatioF()
        x0, top, w, h = self._rect_top_left()
        width, height = self.frame.size
        u = (pos.x() * dpr - x0) * width / w
        v = (pos.y() * dpr - top) * height / h
        if not (0 <= u < width and 0 <= v < height):
            return None
        return math.floor(u), math.floor(v)

    def world_point_at(self, pos: QPointF | QPoint) -> np.ndarray | None:
        """The world point the latest frame drew under a widget position (from its
        eye-space position buffer), or None: background, or no g-buffer in that frame."""
        pixel, frame = self.pixel_at(pos), self.frame
        if pixel is None or frame is None or "position" not in frame.available:
            return None
        try:
            p = frame.buffer("position")[pixel[1], pixel[0], :3].astype(np.float64)
        except (StaleFrameError, KeyError):
            return None
        if p[2] == 0.0:
            return None
        to_world = np.linalg.inv(frame.camera.view())
        return to_world[:3, :3] @ p + to_world[:3, 3]

    def texel_center(self, col: float, row: float) -> QPointF:
        """Widget position of a texel's centre."""
        return self.image_point(col + 0.5, row + 0.5)

    def image_point(self, x: float, y: float) -> QPointF:
        """Widget position of an image position (pixels from the image's top-left corner:
        texel (c, r) covers [c, c + 1] x [r, r + 1])."""
        dpr = self.devicePixelRatioF()
        x0, top, w, h = self._rect_top_left()
        width, height = self.frame.size if self.frame else (w, h)
        return QPointF((x0 + x * w / width) / dpr, (top + y * h / height) / dpr)

    # --- mouse ---------------------------------------------------------------------------
    @property
    def moving(self) -> bool:
        """The camera moves (a drag, the wheel): big meshes are drawn by their proxies."""
        return self.navigation.moving

    def set_moving(self, moving: bool) -> None:
        """While the camera moves, big meshes are drawn by their proxies; when it stops,
        the meshes are drawn again (a frame the models use)."""
        self.navigation.set_moving(moving)

    def _on_moving_changed(self, moving: bool) -> None:
        if not moving and self.frame is not None and self.frame.proxy:
            self.update()

    def _on_clicked(self, position: QPointF) -> None:
        pixel = self.pixel_at(position)
        if pixel is not None:
            self.state.select_pixel(pixel)

    def mousePressEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.navigation.press(event)
        self.setFocus()

    def mouseMoveEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        if not self.navigation.move(event):
            # the value under the cursor reads the buffer back: not for every step of a drag
            self.hovered.emit(self.pixel_at(event.position()))

    def mouseReleaseEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.navigation.release(event)

    def wheelEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.navigation.wheel(event)

    def leaveEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.hovered.emit(None)
        super().leaveEvent(event)
