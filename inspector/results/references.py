"""The two references of a rendered frame (gl/references.py), computed side by side.

A request is taken from a Frame (its g-buffers, projection, camera, scene and the SSAO
parameters the references depend on); ``compute_references`` computes the converged
screen-space result and the ray-traced truth in two threads (numpy and Embree both
release the GIL, and the machine has two cores). The window runs it in a worker
(inspector/models/reference_worker.py).

References belong to one g-buffer: ``References.stale_reason(frame)`` says why they no
longer describe a frame (the camera moved, the radius changed, ...), and the inspector
shows nothing computed from stale references.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from gl.camera import Camera
from gl.estimate import covered_pixels
from gl.progress import Cancel, is_cancelled
from gl.references import OcclusionTracer, converged_reference, raytraced_visibility
from gl.scene.model import Scene
from gl.settings import SHARED, SSAOSettings
from gl.techniques import technique

from .frame import Frame, StaleFrameError

# Fewer rays than the bench's (4096 and 1024), so that references at the render size come
# in seconds rather than tens of seconds.
DEFAULT_CONVERGED_RAYS = 1024
DEFAULT_TRUTH_RAYS = 256
STAGES = ("converged", "raytraced")  # the progress's stage names
STAGE_TITLES = {"converged": "converged SSAO", "raytraced": "ray-traced truth"}
# What the truth is called: the scene's triangles ray-traced, or a replayed frame's own AO
# pass (the other renderer's: Cycles' for a Blender frame), never "ray-traced" for that.
RAYTRACED_TITLE = "ray-traced truth"
FRAME_TITLE = "the frame's AO pass"


def truth_title(scene) -> str:
    """What the truth of ``scene`` is, as the window names it."""
    replay = None if scene is None else scene.replay
    return RAYTRACED_TITLE if replay is None else FRAME_TITLE


@dataclass(frozen=True, eq=False)
class ReferenceRequest:
    """What the references are computed from: one frame's g-buffers and parameters."""

    scene: Scene
    camera: Camera
    size: tuple[int, int]
    projection: np.ndarray
    position: np.ndarray  # (H, W, 3) float32 eye space, top row first
    normal: np.ndarray
    settings: SSAOSettings  # the frame's: the references depend on its model values
    converged_rays: int  # the converged reference's quality (its technique's sample count)
    truth_rays: int
    frame_version: int

    @property
    def technique(self) -> str:
        return self.settings.technique

    @property
    def radius(self) -> float:
        return self.settings.radius

    @property
    def cosine(self) -> bool:
        return self.settings.cosine

    @property
    def interpolate(self) -> bool:
        return self.settings.interpolate

    @classmethod
    def from_frame(cls, frame: Frame, converged_rays: int = DEFAULT_CONVERGED_RAYS,
                   truth_rays: int = DEFAULT_TRUTH_RAYS) -> ReferenceRequest:
        """Read on the GUI thread (the buffers come through the viewport's context);
        raises StaleFrameError or KeyError when the frame cannot give its g-buffers."""
        s = frame.settings
        return cls(
            scene=frame.scene, camera=frame.camera, size=tuple(frame.size),
            projection=np.array(frame.projection, dtype=np.float64),
            position=np.array(frame.buffer("position"), dtype=np.float32),
            normal=np.array(frame.buffer("normal"), dtype=np.float32), settings=s,
            converged_rays=int(converged_rays), truth_rays=int(truth_rays),
            frame_version=frame.version,
        )


def model_change(before: SSAOSettings, after: SSAOSettings) -> str | None:
    """How the technique's model parameters (a falloff, a bias: what its converged
    reference keeps) differ between two settings of one technique, in words; None if not."""
    spec = technique(after.technique)
    old, new = dict(spec.model_values(before)), dict(spec.model_values(after))
    for name, value in new.items():
        if name in SHARED or old.get(name) == value:
            continue
        p = spec.parameters[name]
        return f"the {p.label} changed ({p.text(old.get(name))} → {p.text(value)})"
    return None


@dataclass(frozen=True, eq=False)
class References:
    """Both references of one request: (H, W) float32 visibility, top row first, 1 where
    no surface is covered; ``mask`` is the covered pixels the errors are taken over."""

    request: ReferenceRequest
    converged: np.ndarray
    raytraced: np.ndarray
    mask: np.ndarray
    converged_seconds: float
    raytraced_seconds: float
    backend: str
    extra: dict = field(default_factory=dict)

    def stale_reason(self, frame: Frame) -> str | None:
        """None if these references describe ``frame``'s g-buffers and parameters, else
        why not, in words. Compares the g-buffer itself when every parameter matches (a
        reloaded g-buffer shader changes it with nothing else changing)."""
        r, s = self.request, frame.settings
        if frame.scene is not r.scene:
            return "the scene changed"
        if tuple(frame.size) != r.size:
            return f"the render size changed ({r.size[0]}×{r.size[1]} → " \
                   f"{frame.size[0]}×{frame.size[1]})"
        if frame.camera != r.camera:
            return "the camera moved"
        if s.technique != r.technique:
            return f"the technique changed ({r.technique} → {s.technique})"
        if s.radius != r.radius:
            return f"the radius changed ({r.radius:g} → {s.radius:g})"
        if s.cosine != r.cosine:
            return "cosine weighting changed"
        if s.gbuffer != r.settings.gbuffer:
            return f"the g-buffer precision changed ({r.settings.gbuffer} → {s.gbuffer})"
        spec = technique(s.technique)
        if s.interpolate != r.interpolate and "interpolate" in spec.reads:
            return "the depth lookup (nearest / linear) changed"
        why = model_change(r.settings, s)
        if why is not None:
            return why
        if "position" in frame.available and frame.is_current:
            try:
                position = frame.buffer("position")
            except (StaleFrameError, KeyError, RuntimeError):  # a newer frame comes:
                return None  # judge that one
            if not np.array_equal(position, r.position):
                return "the g-buffer changed"
        return None

    def at(self, pixel: tuple[int, int]) -> tuple[float, float]:
        """(converged, ray-traced) visibility at (col, row)."""
        col, row = pixel
        return float(self.converged[row, col]), float(self.raytraced[row, col])


def compute_references(request: ReferenceRequest, *, progress=None, cancel: Cancel | None = None,
                       tracer: OcclusionTracer | None = None) -> References:
    """Both references of ``request``, the truth in a second thread. ``progress(stage,
    done, total)`` with stage "converged" or "raytraced" (covered pixels), from either
    thread; raises CancelledError when ``cancel`` is set (gl.progress)."""
    abort = threading.Event()  # the other half failed: stop this one too

    def stop() -> bool:
        return abort.is_set() or is_cancelled(cancel)

    def stage(name):
        return None if progress is None else (lambda done, total: progress(name, done, total))

    results: dict[str, object] = {}

    def truth() -> None:
        start = time.perf_counter()
        replay = request.scene.replay if request.scene is not None else None
        if replay is not None:  # another renderer's frame: its AO pass, or none (NaN)
            results["raytraced"] = replay.truth if replay.truth is not None else \
                np.full(request.position.shape[:2], np.nan, dtype=np.float32)
            results["raytraced_seconds"] = 0.0
            return
        try:
            nonlocal tracer
            if tracer is None:
                tracer = OcclusionTracer.for_scene(request.scene)
            results["raytraced"] = raytraced_visibility(
                None, request.camera, request.position, request.normal, request.radius,
                request.truth_rays, request.cosine, tracer=tracer,
                progress=stage("raytraced"), cancel=stop)
            results["raytraced_seconds"] = time.perf_counter() - start
        except BaseException as exc:  # handed to the calling thread below
            results["raytraced_error"] = exc
            abort.set()

    thread = threading.Thread(target=truth, name="ray-traced truth", daemon=True)
    thread.start()
    start = time.perf_counter()
    try:
        converged = converged_reference(
            request.position, request.normal, request.projection, request.settings,
            request.converged_rays, progress=stage("converged"), cancel=stop)
    except BaseException:
        abort.set()
        raise
    finally:
        converged_seconds = time.perf_counter() - start
        thread.join()
    error = results.get("raytraced_error")
    if error is not None:
        raise error
    return References(
        request=request, converged=converged, raytraced=results["raytraced"],
        mask=covered_pixels(request.position, request.normal),
        converged_seconds=converged_seconds,
        raytraced_seconds=float(results["raytraced_seconds"]),
        backend=tracer.backend if tracer is not None else "the file's AO pass",
        extra={"rays_per_second": tracer.rays_per_second if tracer is not None else 0.0},
    )
