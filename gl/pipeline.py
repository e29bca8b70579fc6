"""The pipeline: owns every GL object, decides which passes a frame needs, runs them.

A frame is asked for a set of outputs (``{"normal"}``, ``{"final"}``, ...). Only the passes
those outputs need run: among those that the scene's effects call for and the current
toggles allow (SSAO off, or a scene without "ssao", never runs the SSAO pass), and only
when something they depend on changed since they last ran (a radius change re-runs SSAO
and final, not the g-buffer). Textures of passes that do not run are not allocated, and a
pass that becomes inactive gives its textures back. Where the g-buffer and final passes
are all a frame needs, for the final image alone, and the g-buffer would have to be drawn,
the forward pass stands in for both (``_take_shortcuts``).

Each pass is timed by wall clock between two ``ctx.finish()`` calls: GL timer queries are
off by more than 100x on llvmpipe.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property

import moderngl
import numpy as np

from .camera import Camera
from .capture import Capture
from .passes import PASS_TYPES, SHORTCUT_TYPES, FetchFloorPass, Pass
from .present import Presenter, fit_rect
from .programs import ShaderError
from .rays import sample_rays
from .scene import Scene
from .settings import SSAOSettings

# What a buffer reads as when the pass that writes it is not active.
NEUTRAL_VALUES = {"visibility": 1.0, "blurred_visibility": 1.0, "silhouette": 0.0}
MAX_SIZE = 16384


@dataclass(frozen=True)
class FrameState:
    """Everything a pass may read besides its input textures."""

    scene: Scene
    scene_version: int
    camera: Camera
    settings: SSAOSettings
    size: tuple[int, int]
    active_outputs: frozenset[str] = frozenset()
    capture: Capture | None = None

    @cached_property
    def projection(self) -> np.ndarray:
        if self.capture is not None:
            return self.capture.projection
        return self.camera.projection(self.size[0] / self.size[1])

    @cached_property
    def rays(self) -> np.ndarray:
        if self.capture is not None and self.capture.rays is not None:
            return np.asarray(self.capture.rays, dtype=np.float32)
        s = self.settings
        return sample_rays(s.ray_count, s.distribution, s.seed)


@dataclass
class PassTime:
    name: str
    ms: float


@dataclass
class FrameReport:
    """Which passes ran (with wall times), which were reused, which were not needed."""

    ran: list[PassTime] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)

    @property
    def total_ms(self) -> float:
        return sum(t.ms for t in self.ran)

    def ms(self, name: str) -> float | None:
        return next((t.ms for t in self.ran if t.name == name), None)

    def summary(self) -> str:
        parts = [f"{t.name} {t.ms:.2f} ms" for t in self.ran]
        parts += [f"{name} (reused)" for name in self.reused]
        text = "ran: " + (", ".join(parts) or "nothing")
        if self.skipped:
            text += "; not run: " + ", ".join(f"{k} ({v})" for k, v in self.skipped.items())
        return text


def check_size(size: tuple[int, int]) -> tuple[int, int]:
    w, h = (int(v) for v in size)
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise ValueError(f"image size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {w}x{h}")
    return w, h


class Pipeline:
    """Owns the passes, their textures and framebuffers; ``release()`` frees them all."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        settings: SSAOSettings | None = None,
        size: tuple[int, int] = (640, 480),
    ):
        self.ctx = ctx
        self.passes: dict[str, Pass] = {}
        self.textures: dict[str, moderngl.Texture] = {}
        self._floor: FetchFloorPass | None = None  # made by the first time_fetch_floor()
        self._presenter: Presenter | None = None  # made on the first present()
        try:
            for pass_type in PASS_TYPES + SHORTCUT_TYPES:
                self.passes[pass_type.name] = pass_type(ctx)
        except Exception:  # a shader that does not build: free the passes made so far
            self.release()
            raise
        self.shortcuts = [self.passes[t.name] for t in SHORTCUT_TYPES]
        self.producers = {out: p for p in self.passes.values() if p not in self.shortcuts
                          for out in p.outputs}
        self._scene = scene
        self._scene_version = 0
        self.camera = scene.camera
        self.settings = settings or SSAOSettings()
        self._size = check_size(size)
        self.last_frame: FrameState | None = None
        self._capture: Capture | None = None

    # --- state ---------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        return self._scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        self._scene = scene
        self._scene_version += 1
        self.camera = scene.camera
        self._capture = None

    @property
    def capture(self) -> Capture | None:
        return self._capture

    def replay(self, capture: Capture | None) -> None:
        """Run the next frames on a captured g-buffer (its size, projection and, if it has
        them, rays) instead of rasterising the scene; None goes back to the scene."""
        self._capture = capture
        self._scene_version += 1
        if capture is not None:
            self.resize(capture.size)

    @property
    def size(self) -> tuple[int, int]:
        return self._size

    def resize(self, size: tuple[int, int]) -> None:
        size = check_size(size)
        if size != self._size:
            self._release_targets()  # free the old attachments before making new ones
            self._size = size

    def frame_state(self, active_outputs: frozenset[str] = frozenset()) -> FrameState:
        return FrameState(
            self._scene, self._scene_version, self.camera, self.settings, self._size,
            active_outputs, self._capture,
        )

    # --- planning ------------------------------------------------------------------
    def plan(self, outputs) -> tuple[list[Pass], dict[str, str]]:
        """The passes the requested outputs need, in pipeline order, and why the others
        do not run."""
        frame = self.frame_state()
        unknown = set(outputs) - set(self.producers)
        if unknown:
            raise KeyError(f"unknown buffer(s): {', '.join(sorted(unknown))}")
        inactive = {n: r for n, p in self.passes.items() if (r := p.inactive_reason(frame))}
        needed: set[str] = set()

        def need(buffer: str, optional: bool) -> None:
            producer = self.producers[buffer]
            if producer.name in inactive:
                if not optional and buffer not in NEUTRAL_VALUES:
                    raise RuntimeError(f"{buffer} needs {producer.name}: {inactive[producer.name]}")
                return
            if producer.name in needed:
                return
            needed.add(producer.name)
            for name in producer.inputs:
                need(name, False)
            for name in producer.optional_inputs:
                need(name, True)

        for buffer in outputs:
            need(buffer, True)
        order = [p for p in self.passes.values() if p.name in needed]
        skipped = {n: inactive.get(n, "not needed for this frame")
                   for n in self.passes if n not in needed}
        return order, skipped

    # --- running -------------------------------------------------------------------
    def _texture(self, name: str) -> moderngl.Texture:
        texture = self.textures.get(name)
        if texture is None:
            spec = self.producers[name].outputs[name]
            if spec.depth:
                texture = self.ctx.depth_texture(self._size)
            else:
                texture = self.ctx.texture(self._size, spec.components, dtype=spec.dtype)
            # every pass reads texels exactly (texelFetch); filtering, where wanted, is
            # written out in the shader so that it matches the CPU reference
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            texture.repeat_x = texture.repeat_y = False
            self.textures[name] = texture
        return texture

    def _key(self, p: Pass, frame: FrameState) -> tuple:
        """What ``p``'s output depends on, besides its inputs' contents."""
        active = frame.active_outputs
        return (p.state_key(frame), tuple(sorted(i for i in p.optional_inputs if i in active)))

    def _stale(self, p: Pass, frame: FrameState, force: bool) -> bool:
        return force or p.last_key != self._key(p, frame) or p.framebuffer is None

    def _take_shortcuts(self, order: list[Pass], skipped: dict[str, str], outputs,
                        force: bool) -> list[Pass]:
        """Put a shortcut pass (the forward pass) in place of the passes it replaces when
        they are exactly the frame's passes, only its outputs are asked for, and the first
        of them would have to run (else the others run or are reused on its buffers).
        Notes why in ``skipped``."""
        names = [p.name for p in order]
        asked = {o for o in outputs if not (o in NEUTRAL_VALUES and not self.is_active(o))}
        for shortcut in self.shortcuts:
            frame = self.frame_state()
            reason = shortcut.inactive_reason(frame)
            if reason is None and not names:
                reason = "no image was asked for"
            elif reason is None and (names != list(shortcut.replaces)
                                     or not asked <= set(shortcut.outputs)):
                others = sorted(asked - set(shortcut.outputs)) or \
                    [n for n in names if n not in shortcut.replaces]
                reason = f"the frame needs the g-buffers ({', '.join(others)})"
            if reason is None:
                # the chain's first pass (the g-buffer) is what the shortcut saves; when it
                # is up to date, the rest of the chain alone is cheaper than the shortcut
                deferred = self.frame_state(frozenset(o for p in order for o in p.outputs))
                if not self._stale(order[0], deferred, force):
                    reason = f"{names[0]} is up to date"
            if reason is not None:
                skipped[shortcut.name] = reason
                continue
            skipped.pop(shortcut.name, None)
            for name in names:
                skipped[name] = (f"the {shortcut.name} pass drew {', '.join(shortcut.outputs)}"
                                 " directly: nothing else asked for needs this pass")
            order = [shortcut]
            names = [shortcut.name]
        return order

    def render(self, outputs=("final",), force: bool = False) -> FrameReport:
        """Bring the requested buffers up to date; ``force`` re-runs every needed pass."""
        order, skipped = self.plan(outputs)
        order = self._take_shortcuts(order, skipped, outputs, force)
        state = self.frame_state()
        for p in self.passes.values():
            if p not in order and p.inactive_reason(state) is not None:
                self._release_pass_targets(p)
        active = frozenset(out for p in order for out in p.outputs)
        frame = self.frame_state(active)
        report = FrameReport(skipped=skipped)
        ran: set[str] = set()
        for p in order:
            stale = self._stale(p, frame, force)
            if not (stale or any(self.producers[i].name in ran
                                 for i in p.inputs + p.optional_inputs if i in active)):
                report.reused.append(p.name)
                continue
            if p.framebuffer is None:
                p.bind_framebuffer({name: self._texture(name) for name in p.outputs})
            p.prepare(frame)
            p.bind_inputs(self.textures, active)
            self.ctx.viewport = (0, 0, *self._size)
            self.ctx.finish()
            start = time.perf_counter()
            p.run(frame, self.textures)
            self.ctx.finish()
            report.ran.append(PassTime(p.name, (time.perf_counter() - start) * 1e3))
            p.last_key = self._key(p, frame)
            ran.add(p.name)
            for q in self.passes.values():  # another writer of the same texture: now stale
                if q is not p and set(q.outputs) & set(p.outputs):
                    q.last_key = None
                    if q in self.shortcuts:
                        self._release_pass_targets(q)  # its depth buffer; not the shared ones
        self.last_frame = frame
        return report

    # --- reading back ----------------------------------------------------------------
    def ambient_buffer(self) -> str:
        """The buffer the final image is multiplied by: the blurred one when interleaved."""
        return "blurred_visibility" if self.is_active("blurred_visibility") else "visibility"

    def is_active(self, buffer: str) -> bool:
        return self.producers[buffer].inactive_reason(self.frame_state()) is None

    def read(self, name: str) -> np.ndarray:
        """A buffer as numpy, top row first (row r is window y = H - 1 - r).

        (H, W, C) for diffuse (float32 in [0, 1], RGB), position, normal (xyz) and final
        (RGB); (H, W) for visibility, silhouette, depth (window depth in [0, 1]) and
        material (int32). An inactive visibility or silhouette reads as its neutral value.
        """
        w, h = self._size
        if name in NEUTRAL_VALUES and not self.is_active(name):
            return np.full((h, w), NEUTRAL_VALUES[name], dtype=np.float32)
        texture = self.textures.get(name)
        if texture is None:
            raise RuntimeError(f"buffer {name!r} has not been rendered")
        spec = self.producers[name].outputs[name]
        dtype = {"f1": np.uint8, "f4": np.float32, "i4": np.int32}[spec.dtype]
        data = np.frombuffer(texture.read(), dtype=dtype).reshape(h, w, spec.components)
        data = data[::-1]
        if dtype == np.uint8:
            data = data.astype(np.float32) / 255.0
        if spec.components == 1:
            return np.ascontiguousarray(data[..., 0])
        return np.ascontiguousarray(data[..., :3])

    # --- presenting ------------------------------------------------------------------
    def present(
        self,
        framebuffer: moderngl.Framebuffer,
        buffer: str = "final",
        viewport: tuple[int, int, int, int] | None = None,
        **mapping,
    ) -> tuple[int, int, int, int]:
        """Draw a rendered buffer into ``framebuffer`` (e.g. a Qt widget's), mapped for the
        eye (see gl/present.py; ``mapping``: lut, palette, value_range, background, clear).

        ``viewport`` is (x, y, w, h) in framebuffer pixels from the bottom-left; by default
        the largest rectangle of this pipeline's aspect ratio, centred. Returns it.
        """
        if buffer not in self.producers:
            raise KeyError(f"unknown buffer {buffer!r}")
        rect = viewport or fit_rect(self._size, framebuffer.size)
        constant = None
        if buffer in NEUTRAL_VALUES and not self.is_active(buffer):
            constant = NEUTRAL_VALUES[buffer]
        elif buffer not in self.textures:
            raise RuntimeError(f"buffer {buffer!r} has not been rendered")
        if self._presenter is None:
            self._presenter = Presenter(self.ctx)
        self._presenter.draw(
            framebuffer, buffer, self.textures, self._size, rect,
            near=self.camera.near, far=self.camera.far, constant=constant, **mapping,
        )
        return rect

    # --- shaders ---------------------------------------------------------------------
    def reload_shaders(self) -> dict[str, str]:
        """Rebuild every pass's program from shaders/ on disk (after an edit). A pass whose
        shader no longer builds keeps its last good program; returns {pass: compiler log}
        for those, empty when all built. The next render re-runs every pass."""
        failed = {}
        for p in self.passes.values():
            try:
                p.reload()
            except ShaderError as exc:
                failed[p.name] = exc.log
        if self._presenter is not None:
            try:
                self._presenter.reload()
            except ShaderError as exc:
                failed["present"] = exc.log
        return failed

    # --- benchmarking ----------------------------------------------------------------
    def time_fetch_floor(self, repeat: int = 5) -> dict[str, list[float]]:
        """Wall times (ms) of the SSAO pass and of its fetch floor (the same texel fetches
        with no other work), interleaved on the current frame so both see the same
        machine state. The first run of each is a warm-up and is not returned."""
        self.render(("visibility",))
        if not self.is_active("visibility"):
            raise RuntimeError("the fetch floor is measured against an active SSAO pass")
        if self._floor is None:
            self._floor = FetchFloorPass(self.ctx)
        floor, ssao = self._floor, self.passes["ssao"]
        if floor.framebuffer is None:
            self.textures["fetch_floor"] = self.ctx.texture(self._size, 1, dtype="f4")
            floor.bind_framebuffer(self.textures)
        z = self.read("position")[..., 2]
        floor.typical_depth = float(np.median(-z[z != 0])) if (z != 0).any() else 1.0
        times: dict[str, list[float]] = {ssao.name: [], floor.name: []}
        for i in range(repeat + 1):
            for p in (ssao, floor):
                p.prepare(self.last_frame)
                p.bind_inputs(self.textures, set(self.textures))
                self.ctx.viewport = (0, 0, *self._size)
                self.ctx.finish()
                start = time.perf_counter()
                p.run(self.last_frame, self.textures)
                self.ctx.finish()
                if i > 0:
                    times[p.name].append((time.perf_counter() - start) * 1e3)
        return times

    # --- releasing -------------------------------------------------------------------
    def _release_pass_targets(self, p: Pass, keep_shared: bool = True) -> None:
        """Free ``p``'s framebuffer and the textures it writes, except (``keep_shared``)
        those another pass writes too (the final image, which the forward pass shares)."""
        if p.framebuffer is not None:
            # moderngl re-binds the last used framebuffer when it makes a new one; if that
            # were this (deleted) one, GL would raise INVALID_OPERATION. Bind 0 first.
            self.ctx.detect_framebuffer(0).use()
        p.release_framebuffer()
        shared = {n for q in self.passes.values() if q is not p for n in q.outputs} \
            if keep_shared else set()
        for name in p.outputs:
            if name in shared:
                continue
            texture = self.textures.pop(name, None)
            if texture is not None:
                texture.release()

    def _release_targets(self) -> None:
        for p in self.passes.values():
            self._release_pass_targets(p, keep_shared=False)
        if self._floor is not None:
            if self._floor.framebuffer is not None:
                self.ctx.detect_framebuffer(0).use()
            self._floor.release_framebuffer()
            texture = self.textures.pop("fetch_floor", None)
            if texture is not None:
                texture.release()

    def release(self) -> None:
        """Free every GL object this pipeline made (call with its context current)."""
        self._release_targets()
        for p in self.passes.values():
            p.release()
        self.passes.clear()
        if self._floor is not None:
            self._floor.release()
            self._floor = None
        if self._presenter is not None:
            self._presenter.release()
            self._presenter = None
