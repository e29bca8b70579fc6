"""What the window keeps between runs (QSettings, an .ini file): the layout, the SSAO
settings, the buffer shown, the render size, the last scene and its camera, and the output
folder.

The SSAO keys are derived from the declarations: ``ssao/technique``, ``ssao/<name>`` for each
shared parameter (gl/settings.py) and ``ssao/<technique>/<name>`` for each technique's own
(gl/techniques/<name>/params.py). SSAO itself always starts off (the `s` key's contract).
Settings given for one run (the command line's flags) are not saved over the saved ones.
"""

from __future__ import annotations

import contextlib
import logging
import os
from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings
from PySide6.QtWidgets import QMainWindow

from gl.params import Parameter
from gl.resources import default_scene_path
from gl.scene.assets import UP_AXES, SceneError
from gl.scene.loading import camera_from_toml
from gl.settings import SHARED_PARAMETERS
from gl.techniques import TECHNIQUES

from ..docks.controls import size_label

log = logging.getLogger(__name__)

ORGANIZATION = "ssao-inspector"
APPLICATION = "SSAO Inspector"
SETTINGS_ENV = "SSAO_INSPECTOR_SETTINGS"  # an .ini file to use instead of the user's
LAYOUT_VERSION = 1


def open_settings() -> QSettings:
    """The inspector's QSettings: the file named by $SSAO_INSPECTOR_SETTINGS (tests point
    it at a temporary folder) or the user's, as an .ini file."""
    path = os.environ.get(SETTINGS_ENV)
    if path:
        return QSettings(path, QSettings.Format.IniFormat)
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
                     APPLICATION)


def parameter_keys() -> list[tuple[str, str | None, Parameter]]:
    """(key, technique or None for a shared one, parameter) of every saved parameter."""
    keys = [(f"ssao/{p.name}", None, p) for p in SHARED_PARAMETERS]
    keys += [(f"ssao/{name}/{p.name}", name, p) for name, spec in TECHNIQUES.items()
             for p in spec.parameters]
    return keys


def read_value(value, p: Parameter):
    """A saved value as the parameter's type (an .ini file keeps text), None if it is not
    one the parameter allows."""
    try:
        if p.kind is bool:
            value = value if isinstance(value, bool) else str(value).lower() == "true"
        else:
            value = p.kind(value)
        return p.check(value)
    except (TypeError, ValueError):
        return None


def fits_screen(window: QMainWindow, saved) -> bool:
    """Does a window of the ``saved`` size ("WxH"; anything else: yes) fit the available
    area of the screen the window is on?"""
    try:
        w, h = (int(v) for v in str(saved).split("x"))
    except ValueError:
        return True
    screen = window.screen().availableGeometry()
    return w <= screen.width() and h <= screen.height()


class WindowSettings:
    """Saves and restores the window's settings; ``for_this_run`` applies flags for one
    run over the saved ones."""

    def __init__(self, window: QMainWindow):
        """``window``: the main window (its state, render size, output folder, loader)."""
        self.window = window
        # settings given for this run only: saved key -> (the value that was saved, the
        # value given); one still at the given value on close keeps its saved value
        self._run_only: dict[str, tuple[object, object]] = {}

    def values(self) -> dict[str, object]:
        """What is saved of the state, by key."""
        state = self.window.state
        s = state.settings
        values: dict[str, object] = {"ssao/technique": s.technique}
        for key, name, p in parameter_keys():
            values[key] = getattr(s if name is None else TECHNIQUES[name].values(s), p.name)
        values["view/buffer"] = state.buffer
        values["view/render_size"] = size_label(state.render_size)
        return values

    def for_this_run(self, *, buffer: str | None = None,
                     render_size: tuple[int, int] | None = None,
                     values: dict[str, dict[str, object]] | None = None,
                     as_assignment: bool = False, **settings) -> None:
        """Apply settings given for this run (the command line's flags) over the saved
        ones: the assignment's text (``as_assignment``) first, then the toggles, the
        technique and the shared parameters (``settings``), each technique's own
        (``values``: {technique: {name: value}}), the buffer shown and the render size. A
        setting still at the given value on close keeps its saved value."""
        window = self.window
        before = self.values()
        if as_assignment:
            window.state.follow_assignment(True)
        window.state.update_settings(**settings)
        for name, changes in (values or {}).items():
            window.state.update_values(name, **changes)
        if buffer is not None:
            window.state.set_buffer(buffer)
        if render_size is not None:
            window.set_render_size(render_size)
        for key, value in self.values().items():
            if value != before[key]:
                self._run_only[key] = (before[key], value)

    def save(self) -> None:
        window = self.window
        q = open_settings()
        q.setValue("window/geometry", window.saveGeometry())
        q.setValue("window/state", window.saveState(LAYOUT_VERSION))
        q.setValue("window/size", f"{window.width()}x{window.height()}")  # on this screen
        path = window.state.scene_path
        q.setValue("scene/path", str(path) if path else "")
        q.setValue("scene/up", window.state.scene.up)
        q.setValue("scene/camera", window.state.camera.as_toml())  # the view, with its scene
        for key, value in self.values().items():
            saved, given = self._run_only.get(key, (None, None))
            q.setValue(key, saved if key in self._run_only and value == given else value)
        q.setValue("output/folder", str(window.output_folder))
        q.sync()

    def restore(self, scene: bool = True) -> None:
        """Layout, parameters and (``scene``) the last scene, loaded in the worker, from
        QSettings; anything unreadable falls back to its default."""
        window, state = self.window, self.window.state
        q = open_settings()
        geometry, layout = q.value("window/geometry"), q.value("window/state")
        if not fits_screen(window, q.value("window/size")):
            # saved on a larger screen: Qt would shrink the window and keep the docks' old
            # sizes (bottom docks a sliver); the first layout instead
            log.info("the saved layout does not fit this screen: not restored")
            window.reset_layout()
        else:
            if isinstance(geometry, QByteArray):
                window.restoreGeometry(geometry)
            if isinstance(layout, QByteArray):
                window.restoreState(layout, LAYOUT_VERSION)
        shared, own = {}, {}
        for key, name, p in parameter_keys():
            raw = q.value(key)
            if raw is None and name is not None:
                raw = q.value(f"ssao/{p.name}")  # saved before each technique had its keys
            value = None if raw is None else read_value(raw, p)
            if value is None:
                continue
            if name is None:
                shared[p.name] = value
            else:
                own.setdefault(name, {})[p.name] = value
        technique_name = q.value("ssao/technique")
        if technique_name in TECHNIQUES:
            shared["technique"] = technique_name
        try:
            state.update_settings(**shared)
        except ValueError as exc:
            log.warning("ignoring saved SSAO settings: %s", exc)
        for name, values in own.items():
            try:
                state.update_values(name, **values)
            except ValueError as exc:
                log.warning("ignoring saved %s settings: %s", name, exc)
        buffer = q.value("view/buffer")
        if isinstance(buffer, str):
            with contextlib.suppress(ValueError):  # a buffer of another version
                state.set_buffer(buffer)
        size = q.value("view/render_size")
        if isinstance(size, str) and "×" in size:
            try:
                w, h = (int(v) for v in size.split("×"))
                window.set_render_size((w, h))
            except ValueError:
                pass
        folder = q.value("output/folder")
        if isinstance(folder, str) and folder:
            window.output_folder = Path(folder)
        path = q.value("scene/path")
        camera = None
        with contextlib.suppress(SceneError, TypeError):
            camera = camera_from_toml(str(q.value("scene/camera", "")), "saved camera")
        if scene and isinstance(path, str) and path and state.scene_path is not None \
                and Path(path) != state.scene_path and state.scene_path == default_scene_path():
            up = q.value("scene/up")
            window.camera_for(Path(path), camera)  # once that scene has come
            window.load_scene(path, up if up in UP_AXES else None, own_radius=False)
        elif isinstance(path, str) and path and state.scene_path is not None \
                and Path(path) == state.scene_path and camera is not None:
            state.set_camera(camera)  # the scene it was saved with: its view comes back
