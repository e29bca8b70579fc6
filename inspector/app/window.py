"""The main window: the viewport in the middle, the docks around it, the menus and keys,
the status bar, opening scenes and reloading the shaders when a file in shaders/ changes.

The window makes the models (models/) and the views, and wires what is not a view's own
subscription (menus, file dialogs, messages); it owns no GL object (the viewport's pipeline
does) and no SSAO state (InspectorState does). Its parts live in modules of their own: the
menus and their actions menus.py's, opening scenes (the dialogs, drops, the loader's
results) loading.py's, what the status bar says status_fields.py's, what it saves between
runs persistence.py's, what it writes for the user saving.py's, the comparisons
comparing.py's. Every view subscribes to the models it shows and is detached when the
window closes.
"""

from __future__ import annotations

import logging
import traceback
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from PySide6.QtCore import QElapsedTimer, QEvent, QEventLoop, Qt
from PySide6.QtWidgets import QApplication, QDockWidget, QMainWindow, QMessageBox, QWidget

from gl import programs
from gl.scene.model import Scene
from gl.settings import SSAOSettings
from gl.techniques import TECHNIQUES, technique

from ..docks.accuracy import AccuracyDock
from ..docks.controls import ControlsDock
from ..docks.gbuffers import GBufferDock
from ..docks.hemisphere import HemisphereDock
from ..docks.pixel_inspector import PixelInspectorDock
from ..docks.shader_log import ShaderLogDock
from ..docks.user_shader import UserShaderDock
from ..models.accuracy import AccuracyModel
from ..models.feed import FrameFeed
from ..models.loader import SceneLoader
from ..models.probe import PixelProbe
from ..models.shader_watch import ShaderStatus, ShaderWatcher
from ..models.state import InspectorState, initial_settings
from ..models.user_diagnosis import UserDiagnosis
from ..viewport import Viewport
from .comparing import Comparing
from .dock_sizes import DockSizes
from .keys import HelpDialog
from .loading import Loading, notes_summary
from .menus import Menus
from .persistence import APPLICATION, LAYOUT_VERSION, ORGANIZATION, WindowSettings
from .saving import Saving
from .status_fields import STATUS_FIELDS as STATUS_FIELDS  # the tests read them from here
from .status_fields import STATUS_INTERVAL_MS as STATUS_INTERVAL_MS
from .status_fields import StatusFields

log = logging.getLogger(__name__)
# The first window (before any saved geometry): this size, or 90 % of the screen where that
# is smaller (a laptop's 1366x768 screen gets a window that fits on it).
WINDOW_SIZE = (1600, 1000)
BOTTOM_SHARE = 0.36  # of the window's height, the bottom docks' at the first start


class PartAttribute:
    """A window attribute that is one of its parts' (``window.<part>.<name>``, read only):
    the menus' actions and the status bar's widgets keep the names the other modules and
    the tests know them by on the window."""

    def __init__(self, part: str):
        self.part = part
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, window, owner: type | None = None):
        if window is None:
            return self
        return getattr(getattr(window, self.part), self.name)

    def __set__(self, window, value) -> None:
        raise AttributeError(f"{self.name} is read only (the window's {self.part} hold it)")


class MainWindow(QMainWindow):
    # the menus' actions (menus.py)
    open_action = PartAttribute("menus")
    open_folder_action = PartAttribute("menus")
    compare_action = PartAttribute("menus")
    reload_shaders_action = PartAttribute("menus")
    z_up_action = PartAttribute("menus")
    normal_maps_action = PartAttribute("menus")
    notes_action = PartAttribute("menus")
    copy_camera_action = PartAttribute("menus")
    reset_layout_action = PartAttribute("menus")
    key_actions = PartAttribute("menus")
    pixel_actions = PartAttribute("menus")
    # the status bar's widgets (status_fields.py)
    passes_label = PartAttribute("status_fields")
    hover_label = PartAttribute("status_fields")
    params_label = PartAttribute("status_fields")
    fps_label = PartAttribute("status_fields")
    shader_label = PartAttribute("status_fields")
    progress = PartAttribute("status_fields")
    cancel_load = PartAttribute("status_fields")
    status_timer = PartAttribute("status_fields")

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
        self.user_diagnosis = UserDiagnosis(self.state, self.feed, self.shader_status, self)
        self.loader = SceneLoader(self)
        self.loading = Loading(self)  # opening scenes: the dialogs, drops, the loader's results
        # the views, each subscribed to the models it shows
        self.viewport = Viewport(self.state, self.feed, self.probe, self.shader_status,
                                 self.accuracy_model)
        self.setCentralWidget(self.viewport)
        self.output_folder = Path.cwd() / "out"
        self.last_error: str | None = None
        self._error_box: QMessageBox | None = None
        self._help: HelpDialog | None = None
        self._closed = False
        self._user_chosen = False  # the technique is a user's shader ("Your shader" dock)
        self.successor: MainWindow | None = None  # the window File > Open your shader made

        self.controls = ControlsDock(self.state, self)
        self.hemisphere = HemisphereDock(self.feed, self.probe, self, state=self.state)
        self.gbuffers = GBufferDock(self.state, self.feed, self.accuracy_model, self)
        self.inspector = PixelInspectorDock(self.probe, self.state, self)
        self.shader_log = ShaderLogDock(self.shader_status, self)
        self.accuracy = AccuracyDock(self.accuracy_model, self)
        self.user_shader = UserShaderDock(self.user_diagnosis, self.state, self)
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
        self.tabifyDockWidget(self.accuracy, self.user_shader)
        self.hemisphere.raise_()  # in front of the accuracy dock
        self.resizeDocks([self.controls, self.hemisphere], [290, 340], Qt.Orientation.Horizontal)
        self.resizeDocks([self.gbuffers, self.inspector], [600, 600], Qt.Orientation.Horizontal)
        movable = QDockWidget.DockWidgetFeature
        for dock in self.docks:
            dock.setFeatures(movable.DockWidgetMovable | movable.DockWidgetClosable
                             | movable.DockWidgetFloatable)

        self.status_fields = StatusFields(self)
        self.menus = Menus(self)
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
        self.loading.on_scene_changed()
        self.status_fields.on_settings_changed()
        if restore and persist:
            self.settings_store.restore(restore_scene)
            self.dock_sizes.forget()
        self.shader_log.hide()  # until a reload fails (a saved layout may have it open)
        if not any(hasattr(spec, "user") for spec in TECHNIQUES.values()):
            self.user_shader.hide()  # a user's shader's (--shader FILE); in Docks all the same
        self._show_user_dock()
        # through gl.programs, whose shader_dir is where the pipeline reads (tests move it)
        self.shader_watcher = ShaderWatcher(programs.shader_dir(), parent=self)
        self.shader_watcher.changed.connect(self.reload_shaders)
        # the user's own shaders (--shader FILE), each watched in its folder: a save reruns it
        self.user_watchers = [ShaderWatcher(spec.user.path.resolve().parent, parent=self,
                                            names=(spec.user.path.name,))
                              for spec in TECHNIQUES.values() if hasattr(spec, "user")]
        for watcher in self.user_watchers:
            watcher.changed.connect(self.reload_shaders)
        if scene.notes:  # however the scene came (the command line, the last session)
            self.statusBar().showMessage(f"{scene.name}: {notes_summary(scene.notes)}", 15000)

    def _show_user_dock(self) -> None:
        """The "Your shader" dock in front when the technique becomes a user's shader (gui
        --shader FILE, or chosen in Controls), not again while it stays one."""
        chosen = hasattr(technique(self.state.settings.technique), "user")
        if chosen and not self._user_chosen:
            self.user_shader.show()
            self.user_shader.raise_()
        self._user_chosen = chosen

    @property
    def docks(self):
        return (self.controls, self.hemisphere, self.gbuffers, self.inspector, self.shader_log,
                self.accuracy, self.user_shader)

    # --- wiring ------------------------------------------------------------------------------
    def _connect(self) -> None:
        state, viewport = self.state, self.viewport
        state.settings_changed.connect(self._show_user_dock)
        status, loading = self.status_fields, self.loading
        self.feed.frame_drawn.connect(status.on_frame)
        viewport.gl_failed.connect(self.show_error)
        viewport.hovered.connect(status.on_hovered)
        self.shader_status.changed.connect(status.on_shaders_reloaded)
        state.scene_changed.connect(loading.on_scene_changed)
        state.settings_changed.connect(status.on_settings_changed)
        state.buffer_changed.connect(status.on_settings_changed)
        state.buffer_changed.connect(lambda: status.on_hovered(status.hovered_pixel))
        state.render_size_changed.connect(status.on_settings_changed)
        state.rays_changed.connect(status.on_settings_changed)
        state.selection_changed.connect(self.menus.on_selection_changed)
        self.loader.loaded.connect(loading.on_scene_loaded)
        self.loader.failed.connect(loading.on_scene_failed)
        self.loader.busy_changed.connect(loading.on_loading)
        self.loader.progress.connect(loading.on_load_progress)
        self.loader.cancelled.connect(loading.on_load_cancelled)
        self.cancel_load.clicked.connect(self.loader.cancel)
        self.inspector.export_requested.connect(self.saving.export_dialog)
        self.controls.save_viewport_requested.connect(self.saving.save_viewport_image)
        self.controls.save_visibility_requested.connect(self.saving.save_visibility_image)
        self.controls.load_rays_requested.connect(self.loading.load_rays_dialog)

    def _on_hovered(self, pixel) -> None:
        """The value under the cursor in the status bar (status_fields.py's; the frame cost
        test hovers through the window)."""
        self.status_fields.on_hovered(pixel)

    # --- scenes (loading.py) -----------------------------------------------------------------
    def open_scene_dialog(self) -> None:
        self.loading.open_scene_dialog()

    def open_folder_dialog(self) -> None:
        self.loading.open_folder_dialog()

    def load_scene(self, path: Path | str, up: str | None = None,
                   own_radius: bool = True) -> None:
        """Load in the worker thread (``Loading.load_scene``)."""
        self.loading.load_scene(path, up, own_radius)

    def camera_for(self, path: Path, camera) -> None:
        """See the scene ``path`` through ``camera`` when it comes (a saved view)."""
        self.loading.camera_for(path, camera)

    def show_scene_notes(self) -> QMessageBox:
        """File > Scene notes… (``Loading.show_scene_notes``)."""
        return self.loading.show_scene_notes()

    def dragEnterEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.loading.drag_enter(event)

    def dropEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        self.loading.drop(event)

    def take_focus_back(self) -> None:
        """After a dialog: the window active again and the viewport focused, so that the
        next key is the window's (without a window manager nobody else gives it back)."""
        self.activateWindow()
        self.raise_()
        self.viewport.setFocus(Qt.FocusReason.ActiveWindowFocusReason)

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

    # --- messages ----------------------------------------------------------------------------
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

    def remade(self, technique_name: str) -> MainWindow:
        """This window made again with ``technique_name`` (a user's shader registered since:
        the docks list the techniques they were made with) and shown in its place: the
        scene, camera, settings, the user's rays, render size, buffer, selection, geometry
        and layout carried over; this one closes (saving its settings first, as on quit;
        the new one saves on its own close). The new window."""
        state = self.state
        new = MainWindow(state.scene, replace(state.settings, technique=technique_name),
                         persist=self.persist, restore=False)
        new.restoreState(self.saveState(LAYOUT_VERSION), LAYOUT_VERSION)
        new.state.set_camera(state.camera)
        new.state.set_ray_set(state.ray_set)
        new.state.set_render_size(state.render_size)
        new.state.set_buffer(state.buffer)
        new.state.select_pixel(state.selected_pixel)
        new.output_folder = self.output_folder
        new.shader_log.hide()
        new.user_shader.show()
        self.successor = new  # held: a window nothing holds would be collected
        new.setGeometry(self.geometry())
        new.show()
        new.user_shader.raise_()  # once shown: a tab raised before is not in front
        self.close()
        return new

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
            for watcher in self.user_watchers:
                watcher.stop()
            self.viewport.release_gl()  # and its subscriptions
            for dock in self.docks:
                dock.subscriptions.disconnect_all()
            for box in (self._error_box, self._help):
                if box is not None:
                    box.close()
        super().closeEvent(event)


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
