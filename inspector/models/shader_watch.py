"""Watching the shader folder, so that an edited shader shows up in the window at once.

``ShaderWatcher`` sends ``changed`` once per burst of edits to the folder's ``*.glsl``
files, its subfolders' too (a technique's shaders are in shaders/<name>/). It knows nothing
of GL: the window answers the signal by asking the viewport to reload (with its context
current), which reports to ``ShaderStatus``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from PySide6.QtCore import QFileSystemWatcher, QObject, QTimer, Signal

DEBOUNCE_MS = 200


def _shader_files(folder: Path, names: tuple[str, ...] = ()) -> list[Path]:
    """The folder's shader files (its subfolders' too), or only ``names`` in it (the
    user's own shader, whatever its suffix)."""
    if names:
        return [folder / n for n in names if (folder / n).is_file()]
    return sorted(folder.rglob("*.glsl"))


def _folders(folder: Path, names: tuple[str, ...] = ()) -> list[Path]:
    """The folder and its subfolders (a file added to one is seen there); the folder
    alone when only ``names`` are watched."""
    if names:
        return [folder]
    return [folder, *sorted(p for p in folder.rglob("*") if p.is_dir())]


def _snapshot(folder: Path, names: tuple[str, ...] = ()) -> dict[str, str]:
    """{path in the folder: digest of its bytes} of the shader files (unreadable: "")."""
    digests = {}
    for path in _shader_files(folder, names):
        name = path.relative_to(folder).as_posix()
        try:
            digests[name] = hashlib.sha1(path.read_bytes()).hexdigest()
        except OSError:  # gone between the listing and the read: an editor is saving
            digests[name] = ""
    return digests


class ShaderWatcher(QObject):
    """Sends ``changed`` when a ``*.glsl`` file in ``folder`` was edited, added or removed.

    An editor's save is several events (truncate and write; or write a temporary file and
    rename it over the original, which takes the original out of the watch), so events
    only restart a ``debounce_ms`` timer. When it runs out, every shader file is watched
    again and ``changed`` is sent if their contents differ from the last time: a swap
    file appearing beside them, or a save that changed nothing, reloads nothing.
    """

    changed = Signal()

    def __init__(self, folder: Path | str, debounce_ms: int = DEBOUNCE_MS,
                 parent: QObject | None = None, names: tuple[str, ...] = ()):
        super().__init__(parent)
        self.folder = Path(folder)
        self.names = tuple(names)  # only these files of the folder (a user's shader)
        self._watcher = QFileSystemWatcher(self)
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(debounce_ms)
        self._watcher.fileChanged.connect(self._on_path_changed)
        self._watcher.directoryChanged.connect(self._on_path_changed)
        self._timer.timeout.connect(self._on_settled)
        self._digests = _snapshot(self.folder, self.names)
        self._watch()

    @property
    def watched(self) -> list[str]:
        """The paths watched now (the folder and its shader files)."""
        return sorted(self._watcher.directories() + self._watcher.files())

    def _watch(self) -> None:
        if not self.folder.is_dir():
            return
        wanted = [str(p) for p in _folders(self.folder, self.names)
                  + _shader_files(self.folder, self.names)]
        have = set(self._watcher.directories()) | set(self._watcher.files())
        missing = [p for p in wanted if p not in have]
        if missing:  # addPaths warns on an empty list
            self._watcher.addPaths(missing)

    def _on_path_changed(self, _path: str) -> None:
        self._timer.start()  # (re)start: wait until the editor is done

    def _on_settled(self) -> None:
        self._watch()  # a file replaced by a rename is a new file: watch it again
        digests = _snapshot(self.folder, self.names)
        if digests != self._digests:
            self._digests = digests
            self.changed.emit()

    def stop(self) -> None:
        self._timer.stop()
        paths = self.watched
        if paths:
            self._watcher.removePaths(paths)


class ShaderStatus(QObject):
    """Which shaders failed to build on the last reload, as a model: the viewport reloads
    (in its GL context) and reports here; the shader log and the status bar subscribe to
    ``changed``."""

    changed = Signal()

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.failures: dict[str, str] = {}  # {pass: compiler log} of the last reload
        self.reloads = 0

    def set_failures(self, failures: dict[str, str]) -> None:
        self.failures = dict(failures)
        self.reloads += 1
        self.changed.emit()
