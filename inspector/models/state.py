"""The inspector's state: what the user chose, with no widget and no GL in it.

Widgets change it (keys, controls, the mouse); the viewport turns it into frames; docks
listen to it. Each kind of change has its own signal, so that a radius change does not
make the G-buffer dock re-read its buffers, and ``changed`` is sent after any of them.
Pixel coordinates are (column, row) of the render buffers, row 0 at the top.
"""

from __future__ import annotations

import math
from pathlib import Path

from PySide6.QtCore import QObject, Signal

from gl.buffers import KEYS, SHOWN
from gl.camera import Camera
from gl.scene.model import Scene
from gl.settings import SSAOSettings
from gl.techniques import (
    as_assignment,
    changed,
    check_most,
    inspector_rules,
    scene_most,
    technique,
    with_scene,
)

from ..results.pictures import ERROR_BUFFERS

# What the viewport can show: every buffer declared with a display mapping (gl/buffers.py),
# and the error maps (SSAO minus each reference, once there are any).
SHOWABLE = (*SHOWN, *ERROR_BUFFERS)
# The assignment's keys (the declarations'): 1-5 the g-buffers, 6 the SSAO buffer alone, 0
# the final image.
BUFFER_KEYS = KEYS
RADIUS_STEP = 0.01  # r / R; radii are kept on this grid, so tags stay short (radius0_05)
SAMPLE_STEP = 1  # e / E: the technique's stepped count (rays, GTAO's steps per side)


def initial_settings() -> SSAOSettings:
    """What the window starts with: SSAO off (the `s` key turns it on), every parameter at
    its default."""
    return SSAOSettings(enabled=False)


def step_radius(radius: float, steps: int) -> float:
    """``radius`` moved by ``steps`` grid steps of RADIUS_STEP, never below one step (a
    smaller radius, typed in, is not decreased further by a step)."""
    requested = steps
    on_grid = round(radius / RADIUS_STEP)
    if not math.isclose(on_grid * RADIUS_STEP, radius, rel_tol=1e-9, abs_tol=1e-12):
        # off the grid (typed in or from a file): the first step lands on it
        on_grid = math.floor(radius / RADIUS_STEP) if steps < 0 else math.ceil(radius / RADIUS_STEP)
        steps -= int(math.copysign(1, steps)) if steps else 0
    stepped = round(max(1, on_grid + steps) * RADIUS_STEP, 10)
    return radius if requested < 0 and stepped > radius else stepped


class InspectorState(QObject):
    """Scene, camera, SSAO settings, the buffer shown, the render size and the selected
    pixel."""

    scene_changed = Signal()
    camera_changed = Signal()
    settings_changed = Signal()
    buffer_changed = Signal()
    render_size_changed = Signal()
    selection_changed = Signal()
    rays_changed = Signal()
    changed = Signal()

    def __init__(self, scene: Scene, settings: SSAOSettings | None = None,
                 parent: QObject | None = None):
        super().__init__(parent)
        self._scene = scene
        self._camera = scene.camera
        self._settings = settings or initial_settings()
        self._buffer = "final"
        self._render_size: tuple[int, int] | None = None
        self._selected: tuple[int, int] | None = None
        self._ray_set = None  # a user's rays (gl/ray_file.py: RaySet), for the ray passes

    # --- scene and camera ----------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        return self._scene

    @property
    def scene_path(self) -> Path | None:
        return self._scene.path

    def set_scene(self, scene: Scene) -> None:
        """A new scene, seen through its own camera; the selection is cleared; a value
        above what the scene takes at most (its [ssao] most) is brought down to it."""
        self._scene = scene
        self._camera = scene.camera
        self._selected = None
        bounded = with_scene(self._settings, scene, lambda *_: True, clamp=True)
        if bounded != self._settings:
            self._settings = bounded
            self.settings_changed.emit()
        self.scene_changed.emit()
        self.camera_changed.emit()
        self.selection_changed.emit()
        self.changed.emit()

    @property
    def camera(self) -> Camera:
        return self._camera

    def set_camera(self, camera: Camera) -> None:
        if camera != self._camera:
            self._camera = camera
            self.camera_changed.emit()
            self.changed.emit()

    def reset_camera(self) -> None:
        self.set_camera(self._scene.camera)

    # --- the user's rays -----------------------------------------------------------------
    @property
    def ray_set(self):
        """The user's own rays (Controls: Load rays…), or None: the settings' rays."""
        return self._ray_set

    @property
    def pattern_override(self) -> dict | None:
        """What replaces the technique's own pattern (the pipeline's pattern_override)."""
        return None if self._ray_set is None else self._ray_set.pattern

    def set_ray_set(self, ray_set) -> None:
        """Use ``ray_set`` (None: the settings' own rays again)."""
        if ray_set is not self._ray_set:
            self._ray_set = ray_set
            self.rays_changed.emit()
            self.changed.emit()

    # --- SSAO settings --------------------------------------------------------------------
    @property
    def settings(self) -> SSAOSettings:
        return self._settings

    def update_settings(self, **changes) -> SSAOSettings:
        """Change the toggles, the technique, the shared parameters (radius, cosine, ...)
        and the (new) technique's own parameters, by name; raises ValueError (and changes
        nothing) on a bad value or a name neither has."""
        return self._set(changed(self._settings, **changes))

    def update_values(self, technique_name: str | None = None, **changes) -> SSAOSettings:
        """Change a technique's own parameters (the current technique's by default);
        raises ValueError naming the flag (and changes nothing) on a bad value."""
        spec = technique(technique_name or self._settings.technique)
        return self._set(self._settings.with_values(spec.parameters, **changes))

    def _set(self, settings: SSAOSettings) -> SSAOSettings:
        spec = technique(settings.technique)  # a registered one, within the scene's most
        check_most(self._scene, spec.name, spec.parameters.as_dict(spec.values(settings)))
        if settings != self._settings:
            self._settings = settings
            self.settings_changed.emit()
            self.changed.emit()
        return settings

    @property
    def values(self):
        """The current technique's own parameter values."""
        return technique(self._settings.technique).values(self._settings)

    def toggle_ssao(self) -> None:
        self.update_settings(enabled=not self._settings.enabled)

    def step_radius(self, steps: int) -> None:
        self.update_settings(radius=step_radius(self._settings.radius, steps))

    def follow_assignment(self, on: bool) -> None:
        """The assignment's text alone (gl.techniques.as_assignment: its technique and
        rules), or (off) the inspector's own way of each of its departures."""
        self._set(as_assignment(self._settings) if on else inspector_rules(self._settings))

    def take_scene_values(self) -> None:
        """The scene's own starting values over the settings: its AO radius and its
        [ssao] tables' values (gl.techniques.with_scene), a value above the scene's most
        brought down to it."""
        self._set(with_scene(self._settings, self._scene, clamp=True))

    def step_samples(self, steps: int) -> None:
        """The `e` / `E` keys: the technique's stepped count (``Technique.stepped``: the
        hemisphere's rays, GTAO's steps per side) by SAMPLE_STEP, kept in its range."""
        spec = technique(self._settings.technique)
        most = scene_most(self._scene, spec.name).get(spec.stepped)
        self._set(spec.step_samples(self._settings, steps * SAMPLE_STEP, most))

    # --- what is shown and selected ---------------------------------------------------------
    @property
    def buffer(self) -> str:
        return self._buffer

    def set_buffer(self, name: str) -> None:
        if name not in SHOWABLE:
            raise ValueError(f"unknown buffer {name!r} (expected one of {', '.join(SHOWABLE)})")
        if name != self._buffer:
            self._buffer = name
            self.buffer_changed.emit()
            self.changed.emit()

    @property
    def render_size(self) -> tuple[int, int] | None:
        """(width, height) the frames are rendered at, shown scaled to fit; None: the
        viewport's own size."""
        return self._render_size

    def set_render_size(self, size: tuple[int, int] | None) -> None:
        """A new render size; the selection is cleared (its pixel is another one now)."""
        size = None if size is None else (int(size[0]), int(size[1]))
        if size != self._render_size:
            self._render_size = size
            self.render_size_changed.emit()
            self.changed.emit()
        self.select_pixel(None)

    @property
    def selected_pixel(self) -> tuple[int, int] | None:
        """(column, row) of the render buffers, top row first, or None."""
        return self._selected

    def select_pixel(self, pixel: tuple[int, int] | None) -> None:
        pixel = None if pixel is None else (int(pixel[0]), int(pixel[1]))
        if pixel != self._selected:
            self._selected = pixel
            self.selection_changed.emit()
            self.changed.emit()

    def move_selection(self, dx: int, dy: int, size: tuple[int, int]) -> None:
        """Move the selected pixel by (dx, dy), staying inside a (width, height) image."""
        if self._selected is None:
            return
        col = min(size[0] - 1, max(0, self._selected[0] + dx))
        row = min(size[1] - 1, max(0, self._selected[1] + dy))
        self.select_pixel((col, row))
