"""A rendered frame as the docks see it: numbers, never GL objects.

The viewport makes one per paint and hands it out after the paint; a dock reads the
buffers it needs through ``Frame.buffer`` (top row first, as ``Pipeline.read`` gives them).
Reading goes through the viewport, which makes its context current: a dock never touches
GL. A frame that a newer one replaced refuses to read (its textures hold the new frame).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gl.camera import Camera
from gl.pipeline import FrameReport
from gl.scene import Scene
from gl.settings import SSAOSettings


class StaleFrameError(RuntimeError):
    """The frame was replaced by a newer one before its buffers were read."""


@dataclass
class Frame:
    version: int  # goes up whenever a pass ran: equal versions hold equal buffers
    size: tuple[int, int]  # (width, height) of the render buffers
    scene: Scene
    camera: Camera
    settings: SSAOSettings
    projection: np.ndarray  # clip = projection @ (x, y, z, 1), eye space
    rays: np.ndarray  # (ray_count, 3) float32, the rays the SSAO pass used
    report: FrameReport
    frame_ms: float  # wall time of the whole paint (render, present, finish)
    available: frozenset[str]  # buffers up to date in this frame
    ssao_active: bool  # the SSAO pass is on for this frame (else visibility reads 1)
    _read: Callable[[str], np.ndarray] = field(repr=False, default=None)
    _is_current: Callable[[], bool] = field(repr=False, default=lambda: True)
    _cache: dict[str, np.ndarray] = field(repr=False, default_factory=dict)

    @property
    def is_current(self) -> bool:
        return self._is_current()

    def buffer(self, name: str) -> np.ndarray:
        """The named buffer of this frame, read back once and then cached."""
        if name not in self._cache:
            if name not in self.available:
                raise KeyError(f"buffer {name!r} was not rendered in this frame")
            if not self._is_current():
                raise StaleFrameError(f"frame {self.version} was replaced before {name} was read")
            self._cache[name] = self._read(name)
        return self._cache[name]

    @property
    def foreground(self) -> np.ndarray:
        """(H, W) bool: pixels a surface covers."""
        return self.buffer("position")[..., 2] != 0
