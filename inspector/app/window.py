"""The main window: the viewport in the middle, the docks around it, the keys, the status
bar, opening scenes (file dialog, drag and drop, a worker thread) and reloading the shaders
when a file in shaders/ changes.

The window makes the models (models/) and the views, and wires what is not a view's own
subscription (menus, file dialogs, messages); it owns no GL object (the viewport's pipeline
does) and no SSAO state (InspectorState does). What it saves between runs is
persistence.py's, what it writes for the user saving.py's. Every view subscribes to the
models it shows and is detached when the window closes.
"""

from __future__ import annotations

import contextlib
import logging
import statistics
import traceback
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import (
    QElapsedTimer,
    QEvent,
    QEventLoop,
    QSignalBlocker,
    Qt,
    QTimer,
)
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QPushButton,
    QWidget,
)

from gl import programs
from gl.reach import off_screen_share, radius_note
from gl.resources import scene_dir
from gl.scene.assets import MESH_SUFFIXES
from gl.scene.model import Scene
from gl.settings import SHARED, SSAOSettings
from gl.techniques import follows_assignment, technique

from ..docks.accuracy import AccuracyDock
from ..docks.controls import ControlsDock
from ..docks.gbuffers import GBufferDock, describe_value
from ..docks.hemisphere import HemisphereDock
from ..docks.pixel_inspector import PixelInspectorDock
from ..docks.shader_log import ShaderLogDock, shader_error_line
from ..models.accuracy import AccuracyModel
from ..models.feed import FrameFeed
from ..models.loader import SceneLoader
from ..models.probe import PixelProbe
from ..models.shader_watch import ShaderStatus, ShaderWatcher
from ..models.state import InspectorState, initial_settings
from ..results.frame import Frame, StaleFrameError
from ..results.pictures import ERROR_BUFFERS, buffer_title, depth_range_text
from ..results.probe import pixel_text
from ..viewport import Viewport
from .comparing import Comparing
from .dock_sizes import DockSizes
from .keys import KEY_BINDINGS, PIXEL_KEYS, HelpDialog
from .persistence import APPLICATION, LAYOUT_VERSION, ORGANIZATION, WindowSettings
from .saving import Saving
from .status import MessageField, StatusBar, StatusText

log = logging.getLogger(__name__)
# The frame counters in the status bar are repainted at most this often: set after a
# frame, a new text is painted in a composite of the whole window of its own, which on
# llvmpipe costs about as much as the g-buffer pass (and a number that changes 30 times a
# second cannot be read anyway).
STATUS_INTERVAL_MS = 250
# the status bar's fields, left to right, and their shares of its width
STATUS_FIELDS = ("passes_label", "hover_label", "params_label", "fps_label")
STATUS_SHARES = (4, 3, 4, 2)
# The first window (before any saved geometry): this size, or 90 % of the screen where that
# is smaller (a laptop's 1366x768 screen gets a window that fits on it).
WINDOW_SIZE = (1600, 1000)
BOTTOM_SHARE = 0.36  # of the window's height, the bottom docks' at the first start
SCENE_FILTER = "Scenes and meshes (*.toml {});;All files (*)".format(
    " ".join(f"*{s}" for s in MESH_SUFFIXES))


class MainWindow(QMainWindow):
    def __init__(self, scene: Scene, settings: SSAOSettings | None = None, *,
                 persist: bool = True, restore: bool = True, restore_scene: bool = True,
                 parent: QWidget | None = None):
        """``restore``: the saved layout and parameters (and, with ``restore_scene``, the
        last scene in place of the default one); ``persist``: save them on close."""
        super().__init__(parent)
        self.persist = persist
        self.settings_store = WindowSettings(self)
        self.saving = Saving(self)
        self.comparing = Comparing(self)
        # the models
        self.state = InspectorState(scene, settings or initial_settings(), self)
        self.feed = FrameFeed(self)
        self.accuracy_model = AccuracyModel(self.state, self.feed, self)
        self.probe = PixelProbe(self.state, self.feed, self.accuracy_model, self)
        self.shader_status = ShaderStatus(self)
        self.loader = SceneLoader(self)
        self.up_axis = scene.up  # mesh files are read with it (File > Z is up)
        self.normal_maps = scene.normal_maps  # and their normal maps read or not
        # the views, each subscribed to the models it shows
        self.viewport = Viewport(self.state, self.feed, self.probe, self.shader_status,
                                 self.accuracy_model)
        self.setCentralWidget(self.viewport)
        self.output_folder = Path.cwd() / "out"
        self.last_error: str | None = None
        self._error_box: QMessageBox | None = None
        self._help: HelpDialog | None = None
        self._notes_box: QMessageBox | None = None
        self._camera_for = None  # (path, camera) to see a scene through once it comes
        self._own_radius_for: Path | None = None  # the scene loading takes its own radius
        self._closed = False

        self.controls = ControlsDock(self.state, self)
        self.hemisphere = HemisphereDock(self.feed, self.probe, self)
        self.gbuffers = GBufferDock(self.state, self.feed, self.accuracy_model, self)
        self.inspector = PixelInspectorDock(self.probe, self.state, self)
        self.shader_log = ShaderLogDock(self.shader_status, self)
        self.accuracy = AccuracyDock(self.accuracy_model, self)
        # the right column (the ray hemisphere, the accuracy plot) takes the window's height:
        # at 1366x768 the plot had a 20 px strip above the bottom docks
        self.setCorner(Qt.Corner.BottomRightCorner, Qt.DockWidgetArea.RightDockWidgetArea)
        self.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, self.controls)
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.hemisphere)
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.gbuffers)
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.inspector)
        self.splitDockWidget(self.gbuffers, self.inspector, Qt.Orientation.Horizontal)
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.shader_log)
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.accuracy)
        self.tabifyDockWidget(self.hemisphere, self.accuracy)
        self.hemisphere.raise_()  # in front of the accuracy dock
        self.resizeDocks([self.controls, self.hemisphere], [290, 340], Qt.Orientation.Horizontal)
        self.resizeDocks([self.gbuffers, self.inspector], [600, 600], Qt.Orientation.Horizontal)
        movable = QDockWidget.DockWidgetFeature
        for dock in self.docks:
            dock.setFeatures(movable.DockWidgetMovable | movable.DockWidgetClosable
                             | movable.DockWidgetFloatable)

        self._build_status_bar()
        self._build_menus()
        self._connect()
        self.setAcceptDrops(True)
        self.resize(*initial_window_size(self.screen().availableGeometry().size().toTuple()))
        self.resizeDocks([self.gbuffers], [int(BOTTOM_SHARE * self.height())],
                         Qt.Orientation.Vertical)
        # the first layout, for Docks > Reset layout (and for a saved one that no longer fits)
        self._initial_layout = self.saveState(LAYOUT_VERSION)
        self._initially_hidden = [dock for dock in self.docks if dock.isHidden()]
        # the docks' sizes as the user (or the first layout) left them: a window shrunk
        # and grown again gives the docks back their room (Qt would give it all to the
        # viewport, and leave the bottom docks a strip)
        self.dock_sizes = DockSizes(self)
        self._on_scene_changed()
        self._on_settings_changed()
        if restore and persist:
            self.settings_store.restore(restore_scene)
            self.dock_sizes.forget()
        self.shader_log.hide()  # until a reload fails (a saved layout may have it open)
        # through gl.programs, whose shader_dir is where the pipeline reads (tests move it)
        self.shader_watcher = ShaderWatcher(programs.shader_dir(), parent=self)
        self.shader_watcher.changed.connect(self.reload_shaders)
        if scene.notes:  # however the scene came (the command line, the last session)
            self.statusBar().showMessage(f"{scene.name}: {notes_summary(scene.notes)}", 15000)

    @property
    def docks(self):
        return (self.controls, self.hemisphere, self.gbuffers, self.inspector, self.shader_log,
                self.accuracy)

    # --- building ----------------------------------------------------------------------------
    def _build_status_bar(self) -> None:
        bar = StatusBar()
        self.setStatusBar(bar)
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
        self.status_timer = QTimer(self)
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

    def _build_menus(self) -> None:
        file_menu = self.menuBar().addMenu("&File")
        self.open_action = QAction("&Open scene or mesh…", self)
        self.open_action.setShortcut(QKeySequence.StandardKey.Open)
        self.open_action.triggered.connect(self.open_scene_dialog)
        file_menu.addAction(self.open_action)
        self.open_folder_action = QAction("Open &folder…", self)
        self.open_folder_action.setToolTip("a folder the project's scenes read: the CS5625 "
                                           "PA4 framework's source folder opens its scene")
        self.open_folder_action.triggered.connect(lambda _=False: self.open_folder_dialog())
        file_menu.addAction(self.open_folder_action)
        self.compare_action = QAction("&Compare with image…", self)
        self.compare_action.setToolTip("an example image (a capture of the framework's window) "
                                       "against the scene's own view, side by side")
        self.compare_action.triggered.connect(lambda _=False: self.comparing.ask())
        file_menu.addAction(self.compare_action)
        self.reload_shaders_action = QAction("&Reload shaders", self)
        self.reload_shaders_action.setShortcut(QKeySequence(Qt.Key.Key_F5))
        self.reload_shaders_action.triggered.connect(lambda _=False: self.reload_shaders())
        file_menu.addAction(self.reload_shaders_action)
        self.z_up_action = QAction("&Z is up (mesh files)", self)
        self.z_up_action.setCheckable(True)
        self.z_up_action.setToolTip("read mesh files as Z-up (CAD, STL exports) and open the "
                                    "current one again")
        self.z_up_action.toggled.connect(lambda on: self.set_up_axis("z" if on else "y"))
        file_menu.addAction(self.z_up_action)
        self.normal_maps_action = QAction("&Normal maps", self)
        self.normal_maps_action.setCheckable(True)
        self.normal_maps_action.setChecked(self.normal_maps)
        self.normal_maps_action.setToolTip("bend the normals by the files' normal maps (the "
                                           "g-buffer, the techniques and the truth use the "
                                           "bent normal) and open the current scene again")
        self.normal_maps_action.toggled.connect(self.set_normal_maps)
        file_menu.addAction(self.normal_maps_action)
        self.notes_action = QAction("Scene &notes…", self)
        self.notes_action.setToolTip("what loading the scene changed or left out")
        self.notes_action.triggered.connect(lambda _=False: self.show_scene_notes())
        file_menu.addAction(self.notes_action)
        for text, slot in (("Save &viewport image…", self.saving.save_viewport_image),
                           ("Save &SSAO buffer…", self.saving.save_visibility_image)):
            action = QAction(text, self)
            action.triggered.connect(lambda _=False, slot=slot: slot())
            file_menu.addAction(action)
        file_menu.addSeparator()
        quit_action = QAction("&Quit", self)
        quit_action.setShortcut(QKeySequence.StandardKey.Quit)
        quit_action.triggered.connect(self.close)
        file_menu.addAction(quit_action)

        view_menu = self.menuBar().addMenu("&SSAO")
        self.key_actions: dict[str, QAction] = {}
        for binding in KEY_BINDINGS:
            action = QAction(binding.help, self)
            action.setShortcut(QKeySequence(binding.shortcut))
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            action.triggered.connect(lambda _=False, b=binding: b.run(self.state))
            view_menu.addAction(action)
            self.key_actions[binding.shortcut] = action
        self.pixel_actions: list[QAction] = []
        for shortcut, move in PIXEL_KEYS:
            action = QAction(f"selected pixel: {shortcut}", self)
            action.setShortcut(QKeySequence(shortcut))
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            action.setEnabled(False)  # while a pixel is selected
            action.triggered.connect(lambda _=False, move=move: self._move_selection(move))
            self.addAction(action)  # window-wide, not in a menu
            self.pixel_actions.append(action)
        camera_menu = self.menuBar().addMenu("&Camera")
        self.copy_camera_action = QAction("&Copy camera as TOML", self)
        self.copy_camera_action.setShortcut(QKeySequence("Ctrl+Shift+C"))
        self.copy_camera_action.setToolTip("the current camera as a scene file's [camera] "
                                           "table (and the render/bench flags), to the "
                                           "clipboard")
        self.copy_camera_action.triggered.connect(lambda _=False: self.copy_camera())
        camera_menu.addAction(self.copy_camera_action)
        reset = QAction("&Reset camera (Home)", self)
        reset.triggered.connect(lambda _=False: self.state.reset_camera())
        camera_menu.addAction(reset)
        docks_menu = self.menuBar().addMenu("&Docks")
        for dock in self.docks:
            docks_menu.addAction(dock.toggleViewAction())
        docks_menu.addSeparator()
        self.reset_layout_action = QAction("&Reset layout", self)
        self.reset_layout_action.setToolTip("the docks as at the first start, the window sized "
                                            "to the screen")
        self.reset_layout_action.triggered.connect(lambda _=False: self.reset_layout())
        docks_menu.addAction(self.reset_layout_action)
        help_menu = self.menuBar().addMenu("&Help")
        help_action = QAction("&Keys…", self)
        help_action.setShortcut(QKeySequence.StandardKey.HelpContents)
        help_action.triggered.connect(self.show_help)
        help_menu.addAction(help_action)

    def _connect(self) -> None:
        state, viewport = self.state, self.viewport
        self.feed.frame_drawn.connect(self._on_frame)
        viewport.gl_failed.connect(self.show_error)
        viewport.hovered.connect(self._on_hovered)
        self.shader_status.changed.connect(self._on_shaders_reloaded)
        state.scene_changed.connect(self._on_scene_changed)
        state.settings_changed.connect(self._on_settings_changed)
        state.buffer_changed.connect(self._on_settings_changed)
        state.buffer_changed.connect(lambda: self._on_hovered(self.hovered_pixel))
        state.render_size_changed.connect(self._on_settings_changed)
        state.selection_changed.connect(self._on_selection_changed)
        self.loader.loaded.connect(self._on_scene_loaded)
        self.loader.failed.connect(self._on_scene_failed)
        self.loader.busy_changed.connect(self._on_loading)
        self.loader.progress.connect(self._on_load_progress)
        self.loader.cancelled.connect(self._on_load_cancelled)
        self.cancel_load.clicked.connect(self.loader.cancel)
        self.inspector.export_requested.connect(self.saving.export_dialog)
        self.controls.save_viewport_requested.connect(self.saving.save_viewport_image)
        self.controls.save_visibility_requested.connect(self.saving.save_visibility_image)

    # --- reacting ----------------------------------------------------------------------------
    def _move_selection(self, move: tuple[int, int] | None) -> None:
        frame = self.feed.frame
        if move is None:
            self.state.select_pixel(None)
        elif frame is not None:
            self.state.move_selection(*move, frame.size)

    def _on_selection_changed(self) -> None:
        for action in self.pixel_actions:
            action.setEnabled(self.state.selected_pixel is not None)

    def _on_frame(self, frame: Frame) -> None:
        if frame.report.ran:  # a frame that only re-presented keeps the last account
            self.status_frames.append((self._clock.elapsed(), frame))
            if not self.status_timer.isActive():
                self.status_timer.start()
        self.depth_range = None
        if self.state.buffer == "depth" and "depth" in frame.available:
            with contextlib.suppress(StaleFrameError, KeyError):  # a newer frame comes
                self.depth_range = depth_range_text(frame.buffer("depth"), frame.foreground,
                                                    frame.camera.near, frame.camera.far)
        self._on_settings_changed(size=frame.size)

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
        if not frame.ssao_active:
            self.viewport.overlay.set_hint("")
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
        self.viewport.overlay.set_hint(note or "")

    def _on_settings_changed(self, size: tuple[int, int] | None = None) -> None:
        s = self.state.settings
        if size is None and self.feed.frame is not None:
            size = self.feed.frame.size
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
        size_of_scene = self.state.scene.size
        scale = f" ({100 * s.radius / size_of_scene:.2g}% of the scene)" if size_of_scene else ""
        text = (f"SSAO {'on' if s.enabled else 'off'} · radius {s.radius:g}{scale} · "
                f"{spec.status_text(s)} · " + "".join(f"{t} · " for t in shared)
                + f"showing {buffer_title(self.state.buffer)}")
        if self.state.buffer == "depth" and self.depth_range:
            text += f" (distance as {self.depth_range})"
        if size is not None:
            text += f" · {size[0]}×{size[1]}"
        self.params_label.setText(text)

    def _on_scene_changed(self) -> None:
        scene = self.state.scene
        self.notes_action.setEnabled(bool(scene.notes))
        self.setWindowTitle(f"SSAO Inspector — {scene.name}")
        self.up_axis = scene.up
        with QSignalBlocker(self.z_up_action):
            self.z_up_action.setChecked(scene.up == "z")

    def _on_hovered(self, pixel) -> None:
        """The shown buffer's exact value under the cursor, in the status bar (again when
        the buffer shown changes)."""
        frame = self.feed.frame
        if pixel is not None and (frame is None or not (0 <= pixel[0] < frame.size[0]
                                                        and 0 <= pixel[1] < frame.size[1])):
            pixel = None  # the hovered pixel of a larger frame than this one
        self.hovered_pixel = pixel
        if pixel is None:
            self.hover_label.setText("")
            return
        text = pixel_text(pixel)
        frame, shown = self.feed.frame, self.state.buffer
        maps = self.accuracy_model.error_maps
        if shown in ERROR_BUFFERS and maps is not None and maps[shown].shape[::-1] == \
                tuple(frame.size if frame else (0, 0)):
            text += f": {shown} {float(maps[shown][pixel[1], pixel[0]]):+.6f}"
        elif frame is not None and shown in frame.available and frame.is_current:
            with contextlib.suppress(StaleFrameError, KeyError):  # a newer frame comes
                text += f": {shown} {describe_value(shown, frame, *pixel)}"
        self.hover_label.setText(text)

    # --- scenes ------------------------------------------------------------------------------
    def open_scene_dialog(self) -> None:
        start = str(self.state.scene_path.parent if self.state.scene_path else scene_dir())
        path, _ = QFileDialog.getOpenFileName(self, "Open a scene or a mesh", start, SCENE_FILTER)
        self.take_focus_back()
        if path:
            self.load_scene(path)

    def open_folder_dialog(self) -> None:
        start = str(self.state.scene_path or scene_dir())
        path = QFileDialog.getExistingDirectory(self, "Open a folder a scene reads", start)
        self.take_focus_back()
        if path:
            self.load_scene(path)

    def take_focus_back(self) -> None:
        """After a dialog: the window active again and the viewport focused, so that the
        next key is the window's (without a window manager nobody else gives it back)."""
        self.activateWindow()
        self.raise_()
        self.viewport.setFocus(Qt.FocusReason.ActiveWindowFocusReason)

    def load_scene(self, path: Path | str, up: str | None = None,
                   own_radius: bool = True) -> None:
        """Load in the worker thread; the current scene stays until the new one is ready.
        ``up``: the mesh files' up axis (the scene's own, else the Z-up menu item's);
        ``own_radius``: take the scene's own AO radius, if it has one (not for the saved
        scene of the last session, which comes with its saved radius)."""
        self._own_radius_for = Path(path) if own_radius else None
        self.statusBar().showMessage(f"loading {path} …")
        self.loader.load(path, up or self.up_axis, self.normal_maps)

    def _on_loading(self, busy: bool) -> None:
        if busy:
            self.progress.setRange(0, 0)  # until the first step is counted
        self.progress.setVisible(busy)
        self.cancel_load.setVisible(busy)

    def _on_load_progress(self, done: int, total: int) -> None:
        self.progress.setRange(0, total)
        self.progress.setValue(done)

    def _on_load_cancelled(self, path: str) -> None:
        self.statusBar().showMessage(f"loading {path} cancelled; the current scene stays",
                                     8000)

    def camera_for(self, path: Path, camera) -> None:
        """See the scene ``path`` through ``camera`` when it comes (a saved view)."""
        self._camera_for = None if camera is None else (Path(path), camera)

    def _on_scene_loaded(self, scene: Scene, path: str) -> None:
        self.state.set_scene(scene)
        if self._own_radius_for == Path(path):
            # its own starting values: a frame's AO pass's radius, a view's, a scene file's
            # [ssao] (the framework's radius and ray count)
            self.state.take_scene_values()
        wanted = self._camera_for
        self._camera_for = None
        if wanted is not None and wanted[0] == Path(path):
            self.state.set_camera(wanted[1])
        parts = len(scene.objects)
        text = f"loaded {path}: " + (f"a replayed frame, {scene.replay.size[0]}×"
                                     f"{scene.replay.size[1]}" if scene.replay is not None
                                     else f"{scene.triangle_count:,} triangles, {parts} objects")
        if scene.notes:
            text += " · " + notes_summary(scene.notes)
        self.statusBar().showMessage(text, 12000)

    def show_scene_notes(self) -> QMessageBox:
        """What loading the scene changed or left out, one line each (File > Scene
        notes…), in a box that stays until closed."""
        notes = self.state.scene.notes
        box = QMessageBox(QMessageBox.Icon.Information, "SSAO Inspector — scene notes",
                          f"{self.state.scene.name}: {len(notes)} "
                          f"note{'s' if len(notes) != 1 else ''} on loading",
                          QMessageBox.StandardButton.Close, self)
        box.setInformativeText("\n".join(f"• {note}" for note in notes) or "none")
        box.setModal(False)
        box.show()
        self._notes_box = box
        return box

    def copy_camera(self) -> str:
        """The current camera as a [camera] table, and the flags that give it to render,
        bench and gui, on the clipboard (returned too)."""
        camera = self.state.camera

        def flag(v) -> str:
            return ",".join(f"{float(x):.6g}" for x in v)

        text = (camera.as_toml() + f"# render/bench/gui: --eye={flag(camera.eye)} "
                f"--target={flag(camera.target)} --fov {camera.fov:.6g}\n")
        QApplication.clipboard().setText(text)
        self.statusBar().showMessage("camera copied as TOML (a scene file's [camera] table, "
                                     "and the flags)", 6000)
        return text

    def set_normal_maps(self, on: bool) -> None:
        """Read the files' normal maps or not; the current scene is read again."""
        if on == self.normal_maps:
            return
        self.normal_maps = on
        with QSignalBlocker(self.normal_maps_action):
            self.normal_maps_action.setChecked(on)
        path = self.state.scene_path
        if path is not None:
            self.load_scene(path, self.up_axis)

    def set_up_axis(self, up: str) -> None:
        """The up axis of mesh files ("y" or "z"); the scene is read again with it."""
        if up == self.up_axis:
            return
        self.up_axis = up
        with QSignalBlocker(self.z_up_action):
            self.z_up_action.setChecked(up == "z")
        path = self.state.scene_path
        if path is not None:
            self.load_scene(path, up)

    def _on_scene_failed(self, message: str, path: str) -> None:
        self.show_error(f"{message} (the current scene stays)")

    def dragEnterEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        if any(url.isLocalFile() for url in event.mimeData().urls()):
            event.acceptProposedAction()

    def dropEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
        if paths:
            event.acceptProposedAction()
            self.load_scene(paths[0])

    def report_unexpected(self, kind, error, trace) -> None:
        """``sys.excepthook`` while the window runs: an exception that escaped a slot is a
        bug; the window says what it was, the traceback goes to stderr for a report, and
        the window goes on."""
        traceback.print_exception(kind, error, trace)
        self.show_error(f"unexpected error, {kind.__name__}: {error} (a bug: the details "
                        "are on stderr)")

    def show_error(self, message: str) -> None:
        """A one-line message in the status bar and a (non-blocking) message box."""
        self.last_error = message
        log.warning("%s", message)
        self.statusBar().showMessage(message, 15000)
        if self._error_box is None:
            self._error_box = QMessageBox(QMessageBox.Icon.Warning, "SSAO Inspector", "",
                                          QMessageBox.StandardButton.Ok, self)
            self._error_box.setWindowModality(Qt.WindowModality.WindowModal)
        self._error_box.setText(message)
        self._error_box.open()

    # --- shaders -----------------------------------------------------------------------------
    def reload_shaders(self) -> dict[str, str] | None:
        """Rebuild the shaders from disk (F5, and the watcher after an edit); returns
        {pass: compiler log} of those that failed, None if the viewport has no GL yet."""
        failures = self.viewport.reload_shaders()
        if failures is None:
            self.statusBar().showMessage("no GL pipeline to reload the shaders into", 5000)
        return failures

    @property
    def shader_failures(self) -> dict[str, str]:
        """{pass: compiler log} of the passes that failed to build on the last reload."""
        return self.shader_status.failures

    def _on_shaders_reloaded(self) -> None:
        failures = self.shader_status.failures
        line = shader_error_line(failures)
        self.shader_label.setText(line)
        self.shader_label.setToolTip("\n\n".join(failures.values()))
        self.shader_label.setVisible(bool(line))
        if not failures:
            self.statusBar().showMessage("shaders reloaded", 3000)

    # --- view --------------------------------------------------------------------------------
    def set_render_size(self, size: tuple[int, int] | None) -> None:
        """Render at a fixed (width, height), shown scaled to fit; None: the viewport's."""
        self.state.set_render_size(size)

    def reset_layout(self) -> None:
        """The docks where the first start put them, each shown that was, and the window
        sized to the screen."""
        self.restoreState(self._initial_layout, LAYOUT_VERSION)
        for dock in self.docks:
            dock.setVisible(dock not in self._initially_hidden)
        self.resize(*initial_window_size(self.screen().availableGeometry().size().toTuple()))
        self.dock_sizes.forget()  # the first layout's proportions, once it is laid out

    def event(self, event) -> bool:
        if event.type() == QEvent.Type.StatusTip:  # a menu item's tip: in the message's place
            self.statusBar().showMessage(event.tip())
            return True
        return super().event(event)

    def show_help(self) -> None:
        if self._help is None:
            self._help = HelpDialog(self)
        self._help.show()
        self._help.raise_()
        self._help.activateWindow()  # its keys (Esc) are its own, with or without a WM

    # --- saving between runs ---------------------------------------------------------------
    def for_this_run(self, **settings) -> None:
        """Settings given for this run (the command line's flags) over the saved ones
        (persistence.py: ``WindowSettings.for_this_run``)."""
        self.settings_store.for_this_run(**settings)

    # --- settled ------------------------------------------------------------------------------
    def settled(self) -> bool:
        """Whether everything on screen shows the latest frame: it is rendered and
        published, no scene is loading, the G-buffers dock (if shown) pictured it and the
        probe (if a pixel is selected) inspected it. Asks the dock to picture it now."""
        viewport, frame = self.viewport, self.feed.frame
        if viewport.failure or frame is None or frame is not viewport.frame \
                or not frame.is_current or self.loader.busy:
            return False
        if self.gbuffers.isVisible() and self.gbuffers.pictured_version != frame.version:
            self.gbuffers.refresh()
            return False
        probe = self.probe.probe
        return self.state.selected_pixel is None or (
            probe is not None and probe.frame_version == frame.version)

    # --- closing -------------------------------------------------------------------------------
    def closeEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        if not self._closed:
            self._closed = True
            if self.persist:
                self.settings_store.save()
            self.loader.shutdown()
            self.comparing.model.shutdown()
            self.accuracy_model.shutdown()
            self.shader_watcher.stop()
            self.viewport.release_gl()  # and its subscriptions
            for dock in self.docks:
                dock.subscriptions.disconnect_all()
            for box in (self._error_box, self._help):
                if box is not None:
                    box.close()
        super().closeEvent(event)


def notes_summary(notes: list[str]) -> str:
    """The status bar's word on a scene's notes: how many, and the first."""
    more = f" (+{len(notes) - 1} more: File > Scene notes…)" if len(notes) > 1 else ""
    return f"note: {notes[0]}{more}"


def initial_window_size(available: tuple[int, int]) -> tuple[int, int]:
    """WINDOW_SIZE, or 90 % of the ``available`` screen area (width, height) if smaller."""
    return tuple(min(size, int(0.9 * room)) for size, room in zip(WINDOW_SIZE, available,
                                                                    strict=True))


def application(argv: list[str] | None = None) -> QApplication:
    """The QApplication, made once, with the attribute the docks' GL views need."""
    app = QApplication.instance()
    if app is None:
        QApplication.setAttribute(Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
        app = QApplication(argv or ["ssao-inspector"])
        app.setOrganizationName(ORGANIZATION)
        app.setApplicationName(APPLICATION)
    return app


def process_events_until(predicate: Callable[[], bool], timeout_ms: int) -> bool:
    """Run the event loop until ``predicate()`` or the timeout; returns ``predicate()``."""
    timer = QElapsedTimer()
    timer.start()
    app = QApplication.instance()
    while not predicate() and timer.elapsed() < timeout_ms:
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
    return predicate()
