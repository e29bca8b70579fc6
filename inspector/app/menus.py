"""The window's menu bar (File, SSAO, Camera, Docks, Help), its actions and shortcuts, and
the selected pixel's keys (window-wide actions in no menu)."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow

from .keys import KEY_BINDINGS, PIXEL_KEYS


class Menus:
    """The window's menus and actions (``window``: its state, feed, docks, the ``loading``,
    ``saving`` and ``comparing`` it made, and its own commands: reload the shaders, copy
    the camera, reset the layout, the help, close)."""

    def __init__(self, window: QMainWindow):
        self.window = window
        self._file_menu()
        self._ssao_menu()
        self._camera_menu()
        self._docks_menu()
        self._help_menu()

    def _file_menu(self) -> None:
        window, loading = self.window, self.window.loading
        file_menu = window.menuBar().addMenu("&File")
        self.open_action = QAction("&Open scene or mesh…", window)
        self.open_action.setShortcut(QKeySequence.StandardKey.Open)
        self.open_action.triggered.connect(window.open_scene_dialog)
        file_menu.addAction(self.open_action)
        self.open_folder_action = QAction("Open &folder…", window)
        self.open_folder_action.setToolTip("a folder the project's scenes read: the CS5625 "
                                           "PA4 framework's source folder opens its scene")
        self.open_folder_action.triggered.connect(lambda _=False: loading.open_folder_dialog())
        file_menu.addAction(self.open_folder_action)
        self.open_shader_action = QAction("Open your &shader…", window)
        self.open_shader_action.setToolTip("your own SSAO fragment shader (the assignment's "
                                           "ssao.fp, or an engine's pass) as a technique, "
                                           "set against the assignment's reference")
        self.open_shader_action.triggered.connect(lambda _=False: loading.open_shader_dialog())
        file_menu.addAction(self.open_shader_action)
        self.compare_action = QAction("&Compare with image…", window)
        self.compare_action.setToolTip("an example image (a capture of the framework's window) "
                                       "against the scene's own view, side by side")
        self.compare_action.triggered.connect(lambda _=False: window.comparing.ask())
        file_menu.addAction(self.compare_action)
        self.reload_shaders_action = QAction("&Reload shaders", window)
        self.reload_shaders_action.setShortcut(QKeySequence(Qt.Key.Key_F5))
        self.reload_shaders_action.triggered.connect(lambda _=False: window.reload_shaders())
        file_menu.addAction(self.reload_shaders_action)
        self.z_up_action = QAction("&Z is up (mesh files)", window)
        self.z_up_action.setCheckable(True)
        self.z_up_action.setToolTip("read mesh files as Z-up (CAD, STL exports) and open the "
                                    "current one again")
        self.z_up_action.toggled.connect(lambda on: loading.set_up_axis("z" if on else "y"))
        file_menu.addAction(self.z_up_action)
        self.normal_maps_action = QAction("&Normal maps", window)
        self.normal_maps_action.setCheckable(True)
        self.normal_maps_action.setChecked(loading.normal_maps)
        self.normal_maps_action.setToolTip("bend the normals by the files' normal maps (the "
                                           "g-buffer, the techniques and the truth use the "
                                           "bent normal) and open the current scene again")
        self.normal_maps_action.toggled.connect(loading.set_normal_maps)
        file_menu.addAction(self.normal_maps_action)
        self.notes_action = QAction("Scene &notes…", window)
        self.notes_action.setToolTip("what loading the scene changed or left out")
        self.notes_action.triggered.connect(lambda _=False: loading.show_scene_notes())
        file_menu.addAction(self.notes_action)
        for text, slot in (("Save &viewport image…", window.saving.save_viewport_image),
                           ("Save &SSAO buffer…", window.saving.save_visibility_image)):
            action = QAction(text, window)
            action.triggered.connect(lambda _=False, slot=slot: slot())
            file_menu.addAction(action)
        file_menu.addSeparator()
        quit_action = QAction("&Quit", window)
        quit_action.setShortcut(QKeySequence.StandardKey.Quit)
        quit_action.triggered.connect(window.close)
        file_menu.addAction(quit_action)

    def _ssao_menu(self) -> None:
        window = self.window
        view_menu = window.menuBar().addMenu("&SSAO")
        self.key_actions: dict[str, QAction] = {}
        for binding in KEY_BINDINGS:
            action = QAction(binding.help, window)
            action.setShortcut(QKeySequence(binding.shortcut))
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            action.triggered.connect(lambda _=False, b=binding: b.run(window.state))
            view_menu.addAction(action)
            self.key_actions[binding.shortcut] = action
        self.pixel_actions: list[QAction] = []
        for shortcut, move in PIXEL_KEYS:
            action = QAction(f"selected pixel: {shortcut}", window)
            action.setShortcut(QKeySequence(shortcut))
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            action.setEnabled(False)  # while a pixel is selected
            action.triggered.connect(lambda _=False, move=move: self._move_selection(move))
            window.addAction(action)  # window-wide, not in a menu
            self.pixel_actions.append(action)

    def _camera_menu(self) -> None:
        window = self.window
        camera_menu = window.menuBar().addMenu("&Camera")
        self.copy_camera_action = QAction("&Copy camera as TOML", window)
        self.copy_camera_action.setShortcut(QKeySequence("Ctrl+Shift+C"))
        self.copy_camera_action.setToolTip("the current camera as a scene file's [camera] "
                                           "table (and the render/bench flags), to the "
                                           "clipboard")
        self.copy_camera_action.triggered.connect(lambda _=False: window.copy_camera())
        camera_menu.addAction(self.copy_camera_action)
        reset = QAction("&Reset camera (Home)", window)
        reset.triggered.connect(lambda _=False: window.state.reset_camera())
        camera_menu.addAction(reset)

    def _docks_menu(self) -> None:
        window = self.window
        docks_menu = window.menuBar().addMenu("&Docks")
        for dock in window.docks:
            docks_menu.addAction(dock.toggleViewAction())
        docks_menu.addSeparator()
        self.reset_layout_action = QAction("&Reset layout", window)
        self.reset_layout_action.setToolTip("the docks as at the first start, the window sized "
                                            "to the screen")
        self.reset_layout_action.triggered.connect(lambda _=False: window.reset_layout())
        docks_menu.addAction(self.reset_layout_action)

    def _help_menu(self) -> None:
        window = self.window
        help_menu = window.menuBar().addMenu("&Help")
        help_action = QAction("&Keys…", window)
        help_action.setShortcut(QKeySequence.StandardKey.HelpContents)
        help_action.triggered.connect(window.show_help)
        help_menu.addAction(help_action)

    # --- the selected pixel's keys ------------------------------------------------------------
    def _move_selection(self, move: tuple[int, int] | None) -> None:
        state, frame = self.window.state, self.window.feed.frame
        if move is None:
            state.select_pixel(None)
        elif frame is not None:
            state.move_selection(*move, frame.size)

    def on_selection_changed(self) -> None:
        """The selected pixel's keys work while a pixel is selected."""
        for action in self.pixel_actions:
            action.setEnabled(self.window.state.selected_pixel is not None)
