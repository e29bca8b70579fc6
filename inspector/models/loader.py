"""Loading a scene or mesh in a worker thread, so that a large mesh never freezes the
window. Results come back to the GUI thread through queued signals."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, QThread, Signal, Slot

from gl.scene.loading import SceneError, load_scene


class _Worker(QObject):
    loaded = Signal(object, str)  # Scene, the path asked for
    failed = Signal(str, str)  # one-line message, the path asked for

    @Slot(str)
    def load(self, path: str) -> None:
        try:
            scene = load_scene(Path(path))
        except SceneError as exc:
            self.failed.emit(str(exc).strip().splitlines()[0], path)
        except Exception as exc:  # a reader's own failure: still one line, never a traceback
            message = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            self.failed.emit(f"{path}: cannot load ({type(exc).__name__}: {message})", path)
        else:
            self.loaded.emit(scene, path)


class SceneLoader(QObject):
    """``load(path)`` returns at once; ``loaded`` or ``failed`` follows. Only the latest
    request counts: the result of an earlier one that finishes later is dropped."""

    loaded = Signal(object, str)
    failed = Signal(str, str)
    busy_changed = Signal(bool)
    _request = Signal(str)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._thread = QThread()
        self._thread.setObjectName("scene loader")
        self._worker = _Worker()
        self._worker.moveToThread(self._thread)
        self._request.connect(self._worker.load)
        self._worker.loaded.connect(self._on_loaded)
        self._worker.failed.connect(self._on_failed)
        self._pending: list[str] = []
        self._thread.start()

    @property
    def busy(self) -> bool:
        return bool(self._pending)

    def load(self, path: Path | str) -> None:
        self._pending.append(str(path))
        if len(self._pending) == 1:
            self.busy_changed.emit(True)
        self._request.emit(str(path))

    def _finish(self, path: str) -> bool:
        """Whether this result is the latest request's."""
        latest = self._pending[-1] if self._pending else None
        if path in self._pending:
            self._pending.remove(path)
        if not self._pending:
            self.busy_changed.emit(False)
        return path == latest

    def _on_loaded(self, scene, path: str) -> None:
        if self._finish(path):
            self.loaded.emit(scene, path)

    def _on_failed(self, message: str, path: str) -> None:
        if self._finish(path):
            self.failed.emit(message, path)

    def shutdown(self) -> None:
        """Stop the thread (waits for a load in progress to end)."""
        if self._thread.isRunning():
            self._thread.quit()
            self._thread.wait()
