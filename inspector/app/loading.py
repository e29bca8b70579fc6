"""Opening scenes: the open dialogs (a scene or mesh file, a folder a scene reads), drag and
drop, the loader's worker thread (models/loader.py) with its progress and Cancel, what
happens when a scene has come (its own radius, a saved view, the status bar's word on its
notes), the mesh files' up axis and normal maps (File > Z is up, Normal maps: the scene is
read again) and File > Scene notes…."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSignalBlocker
from PySide6.QtWidgets import QFileDialog, QMainWindow, QMessageBox

from gl.ray_file import RayFileError, load_ray_set
from gl.rays import MAX_RAYS
from gl.resources import scene_dir
from gl.scene.assets import MESH_SUFFIXES
from gl.scene.model import Scene
from gl.techniques import technique
from gl.user.passes import PREFLIGHT_SIZE
from gl.user.preflight import FRAME_LIMIT_S, preflight
from gl.user.shader import UserShaderError, read_user_shader
from gl.user.technique import register_user_shader

SCENE_FILTER = "Scenes and meshes (*.toml {});;All files (*)".format(
    " ".join(f"*{s}" for s in MESH_SUFFIXES))
RAYS_FILTER = "Rays (*.txt *.csv *.npy);;All files (*)"
SHADER_FILTER = "Fragment shaders (*.fp *.frag *.glsl *.fs);;All files (*)"


class Loading:
    """The window's scene loading (``window``: its state, loader, status bar, the progress
    and menu actions, ``show_error`` and ``take_focus_back``)."""

    def __init__(self, window: QMainWindow):
        self.window = window
        scene = window.state.scene
        self.up_axis = scene.up  # mesh files are read with it (File > Z is up)
        self.normal_maps = scene.normal_maps  # and their normal maps read or not
        self._notes_box: QMessageBox | None = None
        self._camera_for = None  # (path, camera) to see a scene through once it comes
        self._own_radius_for: Path | None = None  # the scene loading takes its own radius

    def open_scene_dialog(self) -> None:
        window = self.window
        state = window.state
        start = str(state.scene_path.parent if state.scene_path else scene_dir())
        path, _ = QFileDialog.getOpenFileName(window, "Open a scene or a mesh", start,
                                              SCENE_FILTER)
        window.take_focus_back()
        if path:
            self.load_scene(path)

    def load_rays_dialog(self) -> None:
        """Controls: Load rays…: the user's rays for the ray passes (the hemisphere's, the
        user's shader's), checked first; a file that is not N x 3 finite numbers, or has
        more rays than the pass holds, is a message and changes nothing."""
        window = self.window
        state = window.state
        path, _ = QFileDialog.getOpenFileName(window, "Load rays (one x y z a line, or .npy "
                                              "N×3)", str(window.output_folder), RAYS_FILTER)
        window.take_focus_back()
        if not path:
            return
        spec = technique(state.settings.technique)
        user = getattr(spec, "user", None)
        most = user.max_rays if user is not None and user.max_rays else MAX_RAYS
        try:
            ray_set = load_ray_set(path, most)
        except RayFileError as exc:
            window.show_error(f"{exc} (the rays in use stay)")
            return
        state.set_ray_set(ray_set)
        window.statusBar().showMessage(ray_set.text(), 15000)

    def open_shader_dialog(self) -> None:
        """File > Open your shader…: the user's SSAO fragment shader as a technique."""
        window = self.window
        start = str(window.state.scene_path.parent if window.state.scene_path else Path.cwd())
        path, _ = QFileDialog.getOpenFileName(window, "Open your SSAO shader (the assignment's "
                                              "ssao.fp, or an engine's pass)", start,
                                              SHADER_FILTER)
        window.take_focus_back()
        if path:
            self.open_shader(path)

    def open_shader(self, path):
        """The user's shader at ``path`` (gui --shader FILE, from the window): checked and
        drawn once where it can be stopped (gl/user/preflight.py), then the window is made
        again with it as the technique, so that every dock lists it; the scene, camera,
        settings, rays, selection and layout come along (the references are computed
        again). A file of neither contract, or one too slow for a frame, is a message and
        changes nothing. The new window, or None."""
        window = self.window
        size = window.viewport.pipeline.size if window.viewport.pipeline is not None \
            else PREFLIGHT_SIZE
        try:
            shader = read_user_shader(path)
            preflight(path, size, FRAME_LIMIT_S)
        except UserShaderError as exc:
            window.show_error(f"{exc} (the technique in use stays)")
            return None
        return window.remade(register_user_shader(shader).name)

    def clear_rays(self) -> None:
        """Back to the settings' own rays."""
        self.window.state.set_ray_set(None)

    def open_folder_dialog(self) -> None:
        window = self.window
        start = str(window.state.scene_path or scene_dir())
        path = QFileDialog.getExistingDirectory(window, "Open a folder a scene reads", start)
        window.take_focus_back()
        if path:
            self.load_scene(path)

    def load_scene(self, path: Path | str, up: str | None = None,
                   own_radius: bool = True) -> None:
        """Load in the worker thread; the current scene stays until the new one is ready.
        ``up``: the mesh files' up axis (the scene's own, else the Z-up menu item's);
        ``own_radius``: take the scene's own AO radius, if it has one (not for the saved
        scene of the last session, which comes with its saved radius)."""
        self._own_radius_for = Path(path) if own_radius else None
        self.window.statusBar().showMessage(f"loading {path} …")
        self.window.loader.load(path, up or self.up_axis, self.normal_maps)

    def on_loading(self, busy: bool) -> None:
        window = self.window
        if busy:
            window.progress.setRange(0, 0)  # until the first step is counted
        window.progress.setVisible(busy)
        window.cancel_load.setVisible(busy)

    def on_load_progress(self, done: int, total: int) -> None:
        self.window.progress.setRange(0, total)
        self.window.progress.setValue(done)

    def on_load_cancelled(self, path: str) -> None:
        self.window.statusBar().showMessage(f"loading {path} cancelled; the current scene "
                                            "stays", 8000)

    def camera_for(self, path: Path, camera) -> None:
        """See the scene ``path`` through ``camera`` when it comes (a saved view)."""
        self._camera_for = None if camera is None else (Path(path), camera)

    def on_scene_loaded(self, scene: Scene, path: str) -> None:
        state = self.window.state
        state.set_scene(scene)
        if self._own_radius_for == Path(path):
            # its own starting values: a frame's AO pass's radius, a view's, a scene file's
            # [ssao] (the framework's radius and ray count)
            state.take_scene_values()
        wanted = self._camera_for
        self._camera_for = None
        if wanted is not None and wanted[0] == Path(path):
            state.set_camera(wanted[1])
        parts = len(scene.objects)
        text = f"loaded {path}: " + (f"a replayed frame, {scene.replay.size[0]}×"
                                     f"{scene.replay.size[1]}" if scene.replay is not None
                                     else f"{scene.triangle_count:,} triangles, {parts} objects")
        if scene.notes:
            text += " · " + notes_summary(scene.notes)
        self.window.statusBar().showMessage(text, 12000)

    def on_scene_failed(self, message: str, path: str) -> None:
        self.window.show_error(f"{message} (the current scene stays)")

    def on_scene_changed(self) -> None:
        window = self.window
        scene = window.state.scene
        window.notes_action.setEnabled(bool(scene.notes))
        window.setWindowTitle(f"SSAO Inspector — {scene.name}")
        self.up_axis = scene.up
        with QSignalBlocker(window.z_up_action):
            window.z_up_action.setChecked(scene.up == "z")

    def show_scene_notes(self) -> QMessageBox:
        """What loading the scene changed or left out, one line each (File > Scene
        notes…), in a box that stays until closed."""
        window = self.window
        notes = window.state.scene.notes
        box = QMessageBox(QMessageBox.Icon.Information, "SSAO Inspector — scene notes",
                          f"{window.state.scene.name}: {len(notes)} "
                          f"note{'s' if len(notes) != 1 else ''} on loading",
                          QMessageBox.StandardButton.Close, window)
        box.setInformativeText("\n".join(f"• {note}" for note in notes) or "none")
        box.setModal(False)
        box.show()
        self._notes_box = box
        return box

    def set_normal_maps(self, on: bool) -> None:
        """Read the files' normal maps or not; the current scene is read again."""
        if on == self.normal_maps:
            return
        self.normal_maps = on
        with QSignalBlocker(self.window.normal_maps_action):
            self.window.normal_maps_action.setChecked(on)
        path = self.window.state.scene_path
        if path is not None:
            self.load_scene(path, self.up_axis)

    def set_up_axis(self, up: str) -> None:
        """The up axis of mesh files ("y" or "z"); the scene is read again with it."""
        if up == self.up_axis:
            return
        self.up_axis = up
        with QSignalBlocker(self.window.z_up_action):
            self.window.z_up_action.setChecked(up == "z")
        path = self.window.state.scene_path
        if path is not None:
            self.load_scene(path, up)

    # --- drag and drop (the window's dragEnterEvent and dropEvent) ----------------------------
    def drag_enter(self, event) -> None:
        if any(url.isLocalFile() for url in event.mimeData().urls()):
            event.acceptProposedAction()

    def drop(self, event) -> None:
        paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
        if paths:
            event.acceptProposedAction()
            self.load_scene(paths[0])


def notes_summary(notes: list[str]) -> str:
    """The status bar's word on a scene's notes: how many, and the first."""
    more = f" (+{len(notes) - 1} more: File > Scene notes…)" if len(notes) > 1 else ""
    return f"note: {notes[0]}{more}"
