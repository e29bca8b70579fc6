"""A rendered frame as the docks see it: numbers, never GL objects.

The viewport makes one per paint and publishes it after the paint (models/feed.py); a
dock reads the buffers it needs through ``Frame.buffer`` (top row first, as
``Pipeline.read`` gives them). Reading goes through the viewport, which makes its context
current: a dock never touches GL. A frame that a newer one replaced refuses to read (its
textures hold the new frame).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from gl.camera import Camera
from gl.frame import FrameReport, ambient_buffer
from gl.scene.model import Scene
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
    pattern: Mapping[str, np.ndarray]  # the AO technique's sample pattern (its rays, ...)
    report: FrameReport
    frame_ms: float  # wall time of the whole paint (render, present, finish)
    available: frozenset[str]  # buffers up to date in this frame
    ssao_active: bool  # the SSAO pass is on for this frame (else visibility reads 1)
    proxy: bool = False  # drawn by big meshes' proxies (the camera moving): not for models
    blur: str | None = None  # how its AO was blurred (interleaved), None: not (FrameState)
    # how its buffers are read (through the viewport's context), whether it is still the
    # latest frame, and the buffers read so far (shared by frames of one version)
    reader: Callable[[str], np.ndarray] | None = field(repr=False, default=None)
    still_current: Callable[[], bool] = field(repr=False, default=lambda: True)
    read_buffers: dict[str, np.ndarray] = field(repr=False, default_factory=dict)

    @property
    def is_current(self) -> bool:
        return self.still_current()

    @property
    def ambient_buffer(self) -> str:
        """The buffer the final image was multiplied by (visibility, or the blurred one
        when interleaved)."""
        return ambient_buffer(self.blur) if self.ssao_active else "visibility"

    def buffer(self, name: str) -> np.ndarray:
        """The named buffer of this frame, read back once and then cached."""
        if name not in self.read_buffers:
            if name not in self.available:
                raise KeyError(f"buffer {name!r} was not rendered in this frame")
            if not self.still_current():
                raise StaleFrameError(f"frame {self.version} was replaced before {name} was read")
            self.read_buffers[name] = self.reader(name)
        return self.read_buffers[name]

    @property
    def foreground(self) -> np.ndarray:
        """(H, W) bool: pixels a surface covers."""
        return self.buffer("position")[..., 2] != 0
