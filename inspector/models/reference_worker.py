"""The references of a frame (inspector/results/references.py) computed in a worker
thread, so that the window answers meanwhile: progress through queued signals (at most
every PROGRESS_INTERVAL_S per stage), a cancel that takes effect within one batch, and
only the latest request's outcome announced."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, replace

from PySide6.QtCore import QObject, QThread, Signal, Slot

from gl.progress import CancelledError
from gl.references import OcclusionTracer, converged_reference
from gl.scene.model import Scene
from gl.settings import SSAOSettings

from ..results.references import ReferenceRequest, References, compute_references

# Progress reaches the widgets at most this often per stage: every repaint of a window
# that holds a QOpenGLWidget is composited through GL, which on llvmpipe costs tens of
# milliseconds of both cores, so a bar moved at every batch (50 a second) would take the
# CPU from the computation it reports on.
PROGRESS_INTERVAL_S = 0.5


@dataclass(frozen=True, eq=False)
class ConvergedRequest:
    """Another converged reference (of another technique, or other model values) of the
    g-buffer ``base`` was computed from: the ray-traced truth is the same for every
    technique, so it is kept, not traced again."""

    base: References
    settings: SSAOSettings  # whose converged reference: its technique and model values
    quality: int  # its sample count (gl/references.py converged_reference)

    @property
    def technique(self) -> str:
        return self.settings.technique


def converged_for(request: ConvergedRequest, *, progress=None, cancel=None) -> References:
    """``request.base`` with the converged reference of ``request.settings`` instead."""
    base = request.base
    r = replace(base.request, settings=request.settings, converged_rays=request.quality)
    start = time.perf_counter()
    converged = converged_reference(
        r.position, r.normal, r.projection, r.settings, request.quality, cancel=cancel,
        progress=None if progress is None else (
            lambda done, total: progress("converged", done, total)))
    return References(request=r, converged=converged, raytraced=base.raytraced,
                      mask=base.mask, converged_seconds=time.perf_counter() - start,
                      raytraced_seconds=base.raytraced_seconds, backend=base.backend,
                      extra={**base.extra, "truth_of": base})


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
            if isinstance(request, ConvergedRequest):
                result = converged_for(request, cancel=cancel, progress=lambda stage, done,
                                       total: self.progress.emit(job, stage, done, total))
                self.finished.emit(job, result)
                return
            if self._tracer_scene is not request.scene and request.scene.replay is None:
                self._tracer = OcclusionTracer.for_scene(request.scene)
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

    def start(self, request: ReferenceRequest | ConvergedRequest) -> None:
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
