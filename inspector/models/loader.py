"""Loading a scene or mesh in a worker thread, so that a large mesh never freezes the
window; with progress (the file's parts made so far) and Cancel. Results come back to the
GUI thread through queued signals."""

from __future__ import annotations

import threading
from pathlib import Path

from PySide6.QtCore import QObject, QThread, Signal, Slot

from gl.progress import CancelledError
from gl.replay import frame_scene, is_frame, load_frame
from gl.scene.loading import SceneError, load_scene


class _Worker(QObject):
    loaded = Signal(object, int)  # Scene, the request's number
    failed = Signal(str, int)  # one-line message, the request's number
    cancelled = Signal(int)
    progressed = Signal(int, int, int)  # done, total, the request's number

    def __init__(self, cancel: threading.Event):
        super().__init__()
        self.cancel = cancel

    @Slot(int, str, str, bool)
    def load(self, number: int, path: str, up: str, normal_maps: bool) -> None:
        try:
            if is_frame(path):  # another renderer's frame, replayed
                self.loaded.emit(frame_scene(load_frame(path)), number)
                return
            scene = load_scene(Path(path), up or None,
                               progress=lambda done, total: self.progressed.emit(
                                   done, total, number),
                               cancel=self.cancel, proxies=True, normal_maps=normal_maps)
        except CancelledError:
            self.cancelled.emit(number)
        except SceneError as exc:
            self.failed.emit(str(exc).strip().splitlines()[0], number)
        except MemoryError:
            self.failed.emit(f"{path}: not enough memory to load it", number)
        except Exception as exc:  # a reader's own failure: still one line, never a traceback
            message = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            self.failed.emit(f"{path}: cannot load ({type(exc).__name__}: {message})", number)
        else:
            self.loaded.emit(scene, number)


class SceneLoader(QObject):
    """``load(path, up, normal_maps)`` returns at once; ``loaded`` or ``failed`` follows, or
    ``cancelled`` after ``cancel()``, with ``progress(done, total)`` meanwhile. Only the
    latest request counts: the result of an earlier one that finishes later is dropped."""

    loaded = Signal(object, str)  # Scene, path
    failed = Signal(str, str)  # message, path
    cancelled = Signal(str)  # path
    progress = Signal(int, int)  # done, total
    busy_changed = Signal(bool)
    _request = Signal(int, str, str, bool)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._cancel = threading.Event()
        self._thread = QThread()
        self._thread.setObjectName("scene loader")
        self._worker = _Worker(self._cancel)
        self._worker.moveToThread(self._thread)
        self._request.connect(self._worker.load)
        self._worker.loaded.connect(self._on_loaded)
        self._worker.failed.connect(self._on_failed)
        self._worker.cancelled.connect(self._on_cancelled)
        self._worker.progressed.connect(self._on_progressed)
        self._pending: dict[int, str] = {}  # request number -> path
        self._latest = 0
        self._thread.start()

    @property
    def busy(self) -> bool:
        return bool(self._pending)

    def load(self, path: Path | str, up: str | None = None, normal_maps: bool = True) -> None:
        self._latest += 1
        self._cancel.clear()
        self._pending[self._latest] = str(path)
        if len(self._pending) == 1:
            self.busy_changed.emit(True)
        self._request.emit(self._latest, str(path), up or "", bool(normal_maps))

    def cancel(self) -> None:
        """Stop the loads in progress (the worker stops at its next step); the current
        scene stays. ``cancelled`` follows at once."""
        if not self._pending:
            return
        self._cancel.set()
        path = self._pending.get(self._latest, "")
        self._pending.clear()
        self.busy_changed.emit(False)
        self.cancelled.emit(path)

    def _finish(self, number: int) -> str | None:
        """The path of request ``number`` if it is the latest one still wanted."""
        path = self._pending.pop(number, None)
        if path is not None and not self._pending:
            self.busy_changed.emit(False)
        return path if number == self._latest else None

    def _on_loaded(self, scene, number: int) -> None:
        path = self._finish(number)
        if path is not None:
            self.loaded.emit(scene, path)

    def _on_failed(self, message: str, number: int) -> None:
        path = self._finish(number)
        if path is not None:
            self.failed.emit(message, path)

    def _on_cancelled(self, number: int) -> None:
        self._finish(number)  # said already, by cancel()

    def _on_progressed(self, done: int, total: int, number: int) -> None:
        if number == self._latest and number in self._pending:
            self.progress.emit(done, total)

    def shutdown(self) -> None:
        """Stop the thread (a load in progress is cancelled and waited for)."""
        self._cancel.set()
        if self._thread.isRunning():
            self._thread.quit()
            self._thread.wait()
