"""Comparing the scene with an example image from the window: the ``compare`` command
(inspector/commands/compare.py) run in a process of its own, so that its renders never
share the viewport's GL context and Cancel stops it at once. Its figures come back as the
command's JSON, its pictures as files; a bad image is the command's one line."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from PySide6.QtCore import QObject, QProcess, Signal

from gl.settings import SSAOSettings
from gl.techniques import NAMED_BY_EXAMPLES, settings_flags

from ..results.compare import VISIBILITY_NAME


class ImageComparison(QObject):
    """``start(image, scene_path, settings)`` returns at once; ``finished(figures, report,
    side)`` follows (the JSON as a dict, the command's report lines, the side-by-side
    picture's path: example, inspector, difference), or ``failed(message)``."""

    finished = Signal(dict, str, str)
    failed = Signal(str)
    busy_changed = Signal(bool)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._process: QProcess | None = None
        self._folder: tempfile.TemporaryDirectory | None = None
        self._image: Path | None = None

    @property
    def busy(self) -> bool:
        return self._process is not None

    def command(self, image: Path, scene_path: Path | None, settings: SSAOSettings,
                out: Path) -> list[str]:
        """The compare command's arguments (after the Python interpreter)."""
        scene = [] if scene_path is None else [str(scene_path)]
        # what the example's name gives (its radius and ray count) is the name's
        named = VISIBILITY_NAME.search(Path(image).stem)
        leave = NAMED_BY_EXAMPLES if named else ()
        return ["-m", "inspector", "compare", str(image), *scene,
                *settings_flags(settings, leave), "--out", str(out), "--json",
                str(out / "compare.json")]

    def start(self, image: Path | str, scene_path: Path | None, settings: SSAOSettings) -> None:
        self.cancel()
        self._folder = tempfile.TemporaryDirectory(prefix="ssao-compare-")
        self._image = Path(image)
        process = QProcess(self)
        process.setProgram(sys.executable)
        process.setArguments(self.command(self._image, scene_path, settings,
                                          Path(self._folder.name)))
        process.finished.connect(self._on_finished)
        self._process = process
        process.start()
        self.busy_changed.emit(True)

    def cancel(self) -> None:
        process, self._process = self._process, None
        if process is not None:
            process.finished.disconnect(self._on_finished)
            process.kill()
            process.waitForFinished(5000)
            self.busy_changed.emit(False)

    def _on_finished(self, code: int, _status) -> None:
        process, self._process = self._process, None
        self.busy_changed.emit(False)
        if process is None:
            return
        out = bytes(process.readAllStandardOutput()).decode("utf-8", "replace")
        err = bytes(process.readAllStandardError()).decode("utf-8", "replace")
        folder = Path(self._folder.name)
        figures = folder / "compare.json"
        if code != 0 or not figures.is_file():
            lines = [line.removeprefix("error: ") for line in err.splitlines()
                     if line.startswith("error: ")]
            self.failed.emit(lines[0] if lines else f"compare stopped (exit {code}): "
                             + (err.strip().splitlines() or ["no message"])[-1])
            return
        side = folder / f"side_{self._image.stem}.png"
        report = "\n".join(line for line in out.splitlines() if not line.startswith("wrote "))
        self.finished.emit(json.loads(figures.read_text(encoding="utf-8")), report, str(side))

    def shutdown(self) -> None:
        self.cancel()
        if self._folder is not None:
            self._folder.cleanup()
            self._folder = None
