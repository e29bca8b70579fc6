"""The two references of a rendered frame (gl/truth.py), computed in a worker thread.

A request is taken from a Frame on the GUI thread (its g-buffers, projection, camera,
scene and the SSAO parameters the references depend on); the worker computes the
converged screen-space result and the ray-traced truth side by side (numpy and Embree
both release the GIL, and the machine has two cores), reporting progress through queued
signals and stopping within one batch when cancelled.

References belong to one g-buffer: ``References.stale_reason(frame)`` says why they no
longer describe a frame (the camera moved, the radius changed, ...), and the inspector
shows nothing computed from stale references.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QObject, QThread, Signal, Slot

from gl.camera import Camera
from gl.progress import Cancel, CancelledError, is_cancelled
from gl.reference import covered_pixels
from gl.scene import Scene
from gl.truth import (
    REFERENCE_DISTRIBUTION,
    OcclusionTracer,
    converged_visibility,
    raytraced_visibility,
)

from .frame import Frame, StaleFrameError

# Quick enough to wait for at the render size: at 640x480 on two cores (224 k covered
# pixels of the default scene) about 4 s for the converged result and 6-8 s for the truth,
# computed side by side. The command line's bench uses 4096 and 1024.
DEFAULT_CONVERGED_RAYS = 1024
DEFAULT_TRUTH_RAYS = 256
STAGES = ("converged", "raytraced")  # the progress signal's stage names
STAGE_TITLES = {"converged": "converged SSAO", "raytraced": "ray-traced truth"}
# Progress reaches the widgets at most this often per stage: every repaint of a window
# that holds a QOpenGLWidget is composited through GL, which on llvmpipe costs tens of
# milliseconds of both cores, so a bar moved at every batch (50 a second) would take the
# CPU from the computation it reports on.
PROGRESS_INTERVAL_S = 0.5


def ambient_buffer_of(frame: Frame) -> str:
    """The buffer the frame's final image was multiplied by (Pipeline.ambient_buffer):
    the blurred visibility when interleaved."""
    return "blurred_visibility" if frame.ssao_active and frame.settings.interleave \
        else "visibility"


@dataclass(frozen=True, eq=False)
class ReferenceRequest:
    """What the references are computed from: one frame's g-buffers and parameters."""

    scene: Scene
    camera: Camera
    size: tuple[int, int]
    projection: np.ndarray
    position: np.ndarray  # (H, W, 3) float32 eye space, top row first
    normal: np.ndarray
    radius: float
    cosine: bool
    interpolate: bool
    converged_rays: int
    truth_rays: int
    frame_version: int

    @classmethod
    def from_frame(cls, frame: Frame, converged_rays: int = DEFAULT_CONVERGED_RAYS,
                   truth_rays: int = DEFAULT_TRUTH_RAYS) -> ReferenceRequest:
        """Read on the GUI thread (the buffers come through the viewport's context);
        raises StaleFrameError or KeyError when the frame cannot give its g-buffers."""
        s = frame.settings
        return cls(
            scene=frame.scene, camera=frame.camera, size=tuple(frame.size),
            projection=np.array(frame.projection, dtype=np.float64),
            position=np.array(frame.buffer("position"), dtype=np.float32),
            normal=np.array(frame.buffer("normal"), dtype=np.float32),
            radius=float(s.radius), cosine=bool(s.cosine), interpolate=bool(s.interpolate),
            converged_rays=int(converged_rays), truth_rays=int(truth_rays),
            frame_version=frame.version,
        )


@dataclass(frozen=True, eq=False)
class References:
    """Both references of one request: (H, W) float32 visibility, top row first, 1 where
    no surface is covered; ``mask`` is the covered pixels the errors are taken over."""

    request: ReferenceRequest
    converged: np.ndarray
    raytraced: np.ndarray
    mask: np.ndarray
    converged_seconds: float
    raytraced_seconds: float
    backend: str
    extra: dict = field(default_factory=dict)

    def stale_reason(self, frame: Frame) -> str | None:
        """None if these references describe ``frame``'s g-buffers and parameters, else
        why not, in words. Compares the g-buffer itself when every parameter matches (a
        reloaded g-buffer shader changes it with nothing else changing)."""
        r, s = self.request, frame.settings
        if frame.scene is not r.scene:
            return "the scene changed"
        if tuple(frame.size) != r.size:
            return f"the render size changed ({r.size[0]}×{r.size[1]} → " \
                   f"{frame.size[0]}×{frame.size[1]})"
        if frame.camera != r.camera:
            return "the camera moved"
        if s.radius != r.radius:
            return f"the radius changed ({r.radius:g} → {s.radius:g})"
        if s.cosine != r.cosine:
            return "cosine weighting changed"
        if s.interpolate != r.interpolate:
            return "the depth lookup (nearest / linear) changed"
        if "position" in frame.available and frame.is_current:
            try:
                position = frame.buffer("position")
            except (StaleFrameError, KeyError, RuntimeError):  # a newer frame comes:
                return None  # judge that one
            if not np.array_equal(position, r.position):
                return "the g-buffer changed"
        return None

    def at(self, pixel: tuple[int, int]) -> tuple[float, float]:
        """(converged, ray-traced) visibility at (col, row)."""
        col, row = pixel
        return float(self.converged[row, col]), float(self.raytraced[row, col])


def compute_references(request: ReferenceRequest, *, progress=None, cancel: Cancel | None = None,
                       tracer: OcclusionTracer | None = None) -> References:
    """Both references of ``request``, the truth in a second thread. ``progress(stage,
    done, total)`` with stage "converged" or "raytraced" (covered pixels), from either
    thread; raises CancelledError when ``cancel`` is set (gl.progress)."""
    abort = threading.Event()  # the other half failed: stop this one too

    def stop() -> bool:
        return abort.is_set() or is_cancelled(cancel)

    def stage(name):
        return None if progress is None else (lambda done, total: progress(name, done, total))

    results: dict[str, object] = {}

    def truth() -> None:
        start = time.perf_counter()
        try:
            nonlocal tracer
            if tracer is None:
                tracer = OcclusionTracer(request.scene.world_triangles())
            results["raytraced"] = raytraced_visibility(
                None, request.camera, request.position, request.normal, request.radius,
                request.truth_rays, request.cosine, tracer=tracer,
                progress=stage("raytraced"), cancel=stop)
            results["raytraced_seconds"] = time.perf_counter() - start
        except BaseException as exc:  # handed to the calling thread below
            results["raytraced_error"] = exc
            abort.set()

    thread = threading.Thread(target=truth, name="ray-traced truth", daemon=True)
    thread.start()
    start = time.perf_counter()
    try:
        converged = converged_visibility(
            request.position, request.normal, request.projection, request.radius,
            request.cosine, request.interpolate, request.converged_rays,
            REFERENCE_DISTRIBUTION, progress=stage("converged"), cancel=stop)
    except BaseException:
        abort.set()
        raise
    finally:
        converged_seconds = time.perf_counter() - start
        thread.join()
    error = results.get("raytraced_error")
    if error is not None:
        raise error
    return References(
        request=request, converged=converged, raytraced=results["raytraced"],
        mask=covered_pixels(request.position, request.normal),
        converged_seconds=converged_seconds,
        raytraced_seconds=float(results["raytraced_seconds"]),
        backend=tracer.backend,
        extra={"rays_per_second": tracer.rays_per_second},
    )


class _Worker(QObject):
    progress = Signal(int, str, int, int)  # job, stage, done, total
    finished = Signal(int, object)  # job, References
    cancelled = Signal(int)
    failed = Signal(int, str)  # job, one-line message

    def __init__(self):
        super().__init__()
        self._tracer: OcclusionTracer | None = None
        self._tracer_scene: Scene | None = None  # the BVH is reused while the scene is

    @Slot(int, object, object)
    def compute(self, job: int, request: ReferenceRequest, cancel: threading.Event) -> None:
        if cancel.is_set():
            self.cancelled.emit(job)
            return
        try:
            if self._tracer_scene is not request.scene:
                self._tracer = OcclusionTracer(request.scene.world_triangles())
                self._tracer_scene = request.scene
            result = compute_references(
                request, cancel=cancel, tracer=self._tracer,
                progress=lambda stage, done, total: self.progress.emit(job, stage, done, total))
        except CancelledError:
            self.cancelled.emit(job)
        except Exception as exc:  # one line in the dock, never a traceback in the GUI thread
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            self.failed.emit(job, f"{type(exc).__name__}: {text}")
        else:
            self.finished.emit(job, result)


class ReferenceComputer(QObject):
    """``start(request)`` returns at once; ``finished(References)``, ``cancelled()`` or
    ``failed(message)`` follows, with ``progress(stage, done, total)`` on the way. A new
    request cancels the one running; only the latest request's result is announced."""

    started = Signal()
    progress = Signal(str, int, int)
    finished = Signal(object)
    cancelled = Signal()
    failed = Signal(str)
    busy_changed = Signal(bool)
    _request = Signal(int, object, object)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._thread = QThread()
        self._thread.setObjectName("references")
        self._worker = _Worker()
        self._worker.moveToThread(self._thread)
        self._request.connect(self._worker.compute)
        self._worker.progress.connect(self._on_progress)
        self._worker.finished.connect(self._on_finished)
        self._worker.cancelled.connect(self._on_cancelled)
        self._worker.failed.connect(self._on_failed)
        self._job = 0
        self._running: dict[int, threading.Event] = {}  # job: its cancel flag
        self._reported: dict[str, float] = {}  # stage: when its progress was last sent
        self.last_error: str | None = None
        self._thread.start()

    @property
    def busy(self) -> bool:
        return self._job in self._running

    def start(self, request: ReferenceRequest) -> None:
        for flag in self._running.values():
            flag.set()
        self._job += 1
        flag = threading.Event()
        self._running[self._job] = flag
        self.last_error = None
        self._reported = {}
        self.started.emit()
        self.busy_changed.emit(True)
        self._request.emit(self._job, request, flag)

    def cancel(self) -> None:
        """Stop the running computation (within one batch): ``cancelled`` follows."""
        for flag in self._running.values():
            flag.set()

    def _finish(self, job: int) -> bool:
        """Whether ``job`` is the latest request (whose outcome is announced)."""
        self._running.pop(job, None)
        latest = job == self._job
        if latest:
            self.busy_changed.emit(False)
        return latest

    def _on_progress(self, job: int, stage: str, done: int, total: int) -> None:
        if job != self._job or job not in self._running:
            return
        now = time.monotonic()
        if done >= total or now - self._reported.get(stage, -math.inf) >= PROGRESS_INTERVAL_S:
            self._reported[stage] = now
            self.progress.emit(stage, done, total)

    def _on_finished(self, job: int, result: References) -> None:
        if self._finish(job):
            self.finished.emit(result)

    def _on_cancelled(self, job: int) -> None:
        if self._finish(job):
            self.cancelled.emit()

    def _on_failed(self, job: int, message: str) -> None:
        if self._finish(job):
            self.last_error = message
            self.failed.emit(message)

    def shutdown(self) -> None:
        """Cancel what runs and stop the thread (waits for the current batch to end)."""
        self.cancel()
        if self._thread.isRunning():
            self._thread.quit()
            self._thread.wait()
