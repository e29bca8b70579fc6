"""What the window writes for the user: pictures of the buffers (as ``render`` names them,
in the folder last saved to, which is remembered) and the pixel inspector's samples as CSV
or JSON, each through a save dialog or straight to a path. A failure is a message in the
window; nothing is half written (inspector/results/files.py)."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QMainWindow

from gl.techniques import file_tag

from ..results.export import write_csv, write_json
from ..results.files import write_png
from ..results.frame import StaleFrameError
from ..results.pictures import ERROR_BUFFERS, to_rgb8


class Saving:
    """The window's saving and exporting (``window``: its state, feed, viewport, probe,
    accuracy model, ``output_folder``, ``show_error`` and status bar)."""

    def __init__(self, window: QMainWindow):
        self.window = window
        self.last_saved: list[Path] = []

    def _picture(self, name: str):
        window = self.window
        frame = window.feed.frame
        if frame is None:
            raise RuntimeError("nothing has been rendered yet")
        if name in ERROR_BUFFERS:  # the error map as the viewport shows it
            picture = window.accuracy_model.error_picture(name)
            if picture is None:
                note = window.accuracy_model.error_map_note()
                raise RuntimeError(f"there is no {name} map ({note})")
            return picture
        data = window.viewport.read_now([name, "position"])
        foreground = data["position"][..., 2] != 0
        return to_rgb8(name, data[name], foreground, frame.camera.near, frame.camera.far)

    def image_name(self, name: str) -> str:
        """``render``'s name for a picture of buffer ``name``: final_radius0_1_rays64.png."""
        return f"{name}_{file_tag(self.window.state.settings)}.png"

    def save_image(self, name: str, path: Path | str) -> Path | None:
        """Write the picture of buffer ``name`` to ``path``; a message (and None) if not."""
        path = Path(path)
        try:
            write_png(path, self._picture(name))
        except (OSError, RuntimeError, StaleFrameError) as exc:
            self.window.show_error(f"cannot save {path}: {exc}")
            return None
        self.last_saved = [path]
        self.window.statusBar().showMessage(f"wrote {path}", 8000)
        return path

    def ask_where(self, title: str, name: str, kind: str) -> Path | None:
        """A save dialog in the folder last saved to, ``name`` suggested; that folder is
        remembered (and saved with the settings). None when cancelled."""
        window = self.window
        path, _ = QFileDialog.getSaveFileName(window, title, str(window.output_folder / name),
                                              f"{kind.upper()} (*.{kind})")
        window.take_focus_back()
        if not path:
            return None
        path = Path(path)
        if path.suffix.lower() != f".{kind}":
            path = path.with_name(path.name + f".{kind}")
        window.output_folder = path.parent
        return path

    def save_viewport_image(self) -> Path | None:
        """Ask where, then save the buffer shown under ``render``'s name by default."""
        buffer = self.window.state.buffer
        path = self.ask_where(f"Save the {buffer} image", self.image_name(buffer), "png")
        return None if path is None else self.save_image(buffer, path)

    def save_visibility_image(self) -> Path | None:
        """Ask where, then save the SSAO buffer (visibility_radius0_05_rays50.png)."""
        path = self.ask_where("Save the SSAO buffer", self.image_name("visibility"), "png")
        return None if path is None else self.save_image("visibility", path)

    def export_dialog(self, kind: str) -> None:
        probe = self.window.probe.probe
        if probe is None:
            return
        c, r = probe.pixel
        path = self.ask_where(f"Export the samples as {kind.upper()}",
                              f"pixel_{c}_{r}_{file_tag(probe.settings)}.{kind}", kind)
        if path is not None:
            self.export_samples(path, kind)

    def export_samples(self, path: Path | str, kind: str | None = None) -> Path | None:
        """Write the selected pixel's samples (CSV or JSON, by ``kind`` or the suffix)."""
        window = self.window
        probe = window.probe.probe
        if probe is None:
            return None
        path = Path(path)
        kind = kind or path.suffix.lstrip(".").lower()
        try:
            if kind == "csv":
                write_csv(path, probe)
            elif kind == "json":
                write_json(path, probe, window.state.scene.name)
            else:
                raise ValueError(f"unknown export format {kind!r} (csv or json)")
        except (OSError, ValueError) as exc:
            window.show_error(f"cannot export {path}: {exc}")
            return None
        window.statusBar().showMessage(f"wrote {path}", 8000)
        return path
