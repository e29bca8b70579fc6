"""What one frame is made of: the state every pass reads besides its input textures
(``FrameState``), and what rendering it reports (``FrameReport``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .camera import Camera
from .capture import Capture
from .scene.model import Scene
from .settings import SSAOSettings

MAX_SIZE = 16384


# what one frame holds in memory, measured (render at 1024x1024: 402 MB of resident
# memory, at 2048x2048: 832 MB; 8192x8192 took 9.4 GB): the GL targets, the read-back
# arrays and the pictures made of them, per pixel, over the process's own
FRAME_BYTES_PER_PIXEL = 136
FRAME_BASE_BYTES = 260e6


def frame_bytes(size: tuple[int, int]) -> float:
    """About the memory a frame of ``size`` (width, height) needs, in bytes."""
    w, h = size
    return FRAME_BASE_BYTES + FRAME_BYTES_PER_PIXEL * float(w) * float(h)


def check_size(size: tuple[int, int]) -> tuple[int, int]:
    w, h = (int(v) for v in size)
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise ValueError(f"image size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {w}x{h}")
    return w, h


BLURS = ("depth-aware", "box")  # shaders/blur.glsl's two kinds


def ambient_buffer(blur: str | None) -> str:
    """The buffer the final image is multiplied by when SSAO runs: the blurred visibility
    when the frame's AO is blurred (interleaved), else the AO pass's own."""
    return "blurred_visibility" if blur else "visibility"


@dataclass(frozen=True)
class FrameState:
    """Everything a pass may read besides its input textures. ``pattern`` is the AO
    technique's sample pattern (its arrays by name: the hemisphere's rays, ...); ``blur``
    how its interleaved result is smoothed ("depth-aware" or "box"), None when it is not
    interleaved (both from gl/techniques, through the pipeline)."""

    scene: Scene
    scene_version: int
    camera: Camera
    settings: SSAOSettings
    size: tuple[int, int]
    active_outputs: frozenset[str] = frozenset()
    capture: Capture | None = None
    proxies: bool = False  # big meshes drawn by their decimated proxies (the camera moves)
    pattern: Mapping[str, np.ndarray] = field(default_factory=dict)
    blur: str | None = None

    @cached_property
    def projection(self) -> np.ndarray:
        if self.capture is not None:
            return self.capture.projection
        return self.camera.projection(self.size[0] / self.size[1])


@dataclass
class PassTime:
    name: str
    ms: float


@dataclass
class FrameReport:
    """Which passes ran (with wall times), which were reused, which were not needed.

    ``ambient_passes`` are the passes whose time is the cost of the ambient term: the AO
    pass, then its blur when interleaved (set by the pipeline)."""

    ran: list[PassTime] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)
    ambient_passes: tuple[str, ...] = ()
    notes: dict[str, str] = field(default_factory=dict)  # how a pass that ran was drawn

    @property
    def total_ms(self) -> float:
        return sum(t.ms for t in self.ran)

    def ms(self, name: str) -> float | None:
        return next((t.ms for t in self.ran if t.name == name), None)

    @property
    def ambient_ms(self) -> float | None:
        """What the ambient term cost in this frame: the AO pass plus its blur; None when
        the AO pass did not run."""
        if not self.ambient_passes or self.ms(self.ambient_passes[0]) is None:
            return None
        return sum(self.ms(name) or 0.0 for name in self.ambient_passes)

    def summary(self) -> str:
        parts = [f"{t.name} {t.ms:.2f} ms" for t in self.ran]
        parts += [f"{name} (reused)" for name in self.reused]
        text = "ran: " + (", ".join(parts) or "nothing")
        if self.notes:
            text += "; " + ", ".join(f"{k}: {v}" for k, v in self.notes.items())
        if self.skipped:
            text += "; not run: " + ", ".join(f"{k} ({v})" for k, v in self.skipped.items())
        return text
