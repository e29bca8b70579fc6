"""The pipeline: owns every GL object, decides which passes a frame needs, runs them.

A frame is asked for a set of outputs (``{"normal"}``, ``{"final"}``, ...). Only the passes
those outputs need run: among those that the scene's effects call for and the current
toggles allow (SSAO off, or a scene without "ssao", never runs an AO pass), and only
when something they depend on changed since they last ran (a radius change re-runs the AO
pass and final, not the g-buffer). The ``visibility`` buffer comes from the AO technique
the settings name (gl/techniques.py). Textures of passes that do not run are not
allocated, and a pass that becomes inactive gives its textures back. Where the g-buffer
and final passes are all a frame needs, for the final image alone, and the g-buffer would
have to be drawn, the forward pass stands in for both (``_take_shortcuts``).

Each pass is timed by wall clock between two ``ctx.finish()`` calls: GL timer queries are
off by more than 100x on llvmpipe.
"""

from __future__ import annotations

import time

import moderngl
import numpy as np

from .buffers import NEUTRAL_VALUES
from .capture import Capture
from .frame import FrameReport, FrameState, PassTime, ambient_buffer, check_size
from .passes.base import COVERAGE, SHADER_DEFINES, BufferSpec, Pass, PassResources
from .passes.blur import BlurPass
from .passes.final import FinalPass
from .passes.forward import ForwardPass
from .passes.gbuffer import GBufferPass
from .passes.geometry import SceneGeometry
from .passes.silhouette import SilhouettePass
from .present import Presenter, fit_rect
from .programs import ProgramCache
from .scene.model import Scene
from .settings import SSAOSettings
from .techniques import TECHNIQUES, technique

# The deferred graph in the order its passes run; the AO technique's pass runs after the
# g-buffer (every technique's pass is made, the settings pick one).
BEFORE_AO: tuple[type[Pass], ...] = (GBufferPass,)
AFTER_AO: tuple[type[Pass], ...] = (BlurPass, SilhouettePass, FinalPass)
# Passes that stand for a chain of the graph's (``replaces``) where that chain is all a
# frame needs; they produce no buffer of their own in the graph.
SHORTCUT_TYPES: tuple[type[Pass], ...] = (ForwardPass,)


class Pipeline:
    """Owns the passes, their textures and framebuffers, every program (one cache), the
    scene's vertex buffers and the presenter; ``release()`` frees them all."""

    def __init__(
        self,
        ctx: moderngl.Context,
        scene: Scene,
        settings: SSAOSettings | None = None,
        size: tuple[int, int] = (640, 480),
    ):
        self.ctx = ctx
        self.programs = ProgramCache(ctx, SHADER_DEFINES)
        self.geometry = SceneGeometry(ctx)
        self.programs.on_release.append(self.geometry.forget)
        self.resources = PassResources(ctx, self.programs, self.geometry)
        self.passes: dict[str, Pass] = {}
        self.textures: dict[str, moderngl.Texture] = {}
        self._instruments: dict[type[Pass], Pass] = {}  # passes outside the graph (bench)
        self._scratch_targets: dict[tuple, tuple] = {}  # (texture, framebuffer) by format
        self._presenter: Presenter | None = None  # made on the first present()
        ao_types = tuple(dict.fromkeys(h for t in TECHNIQUES.values()
                                       for h in (*t.helper_types, t.pass_type)))
        try:
            for pass_type in BEFORE_AO + ao_types + AFTER_AO + SHORTCUT_TYPES:
                self.passes[pass_type.name] = pass_type(self.resources)
        except Exception:  # a shader that does not build: free what was made so far
            self.release()
            raise
        self.shortcuts = [self.passes[t.name] for t in SHORTCUT_TYPES]
        self._ao_passes = {name: self.passes[t.pass_type.name] for name, t in TECHNIQUES.items()}
        self._graph_outputs = {out: p.outputs[out] for p in self.passes.values()
                               if p not in self.shortcuts for out in p.outputs}
        self._scene = scene
        self._scene_version = 0
        self.camera = scene.camera
        self.settings = settings or SSAOSettings()
        self._size = check_size(size)
        self.last_frame: FrameState | None = None
        self._capture: Capture | None = None
        self._pattern: dict = {}
        self._pattern_key: tuple | None = None
        # arrays that replace the technique's own sample pattern on a scene (the user's ray
        # file: {"rays": (N, 3)}); a replayed capture's own pattern comes first
        self.pattern_override: dict | None = None
        # draw big meshes by their proxies (the window while the camera moves); the
        # frames say so (FrameState.proxies) and only where the scene has proxies
        self.proxies = False
        if scene.replay is not None:  # another renderer's frame: its g-buffer, its size
            self.replay(scene.replay.capture)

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
        if scene.replay is not None:
            self.replay(scene.replay.capture)

    @property
    def capture(self) -> Capture | None:
        return self._capture

    def replay(self, capture: Capture | None) -> None:
        """Run the next frames on a captured g-buffer (its size, projection and, if it has
        them, rays) instead of rasterising the scene; None goes back to the scene."""
        self._capture = capture
        self._pattern_key = None
        self._scene_version += 1
        if capture is not None:
            self.resize(capture.size)

    @property
    def size(self) -> tuple[int, int]:
        return self._size

    def resize(self, size: tuple[int, int]) -> None:
        """Render at ``size`` from now on (a replayed capture keeps its own size)."""
        size = check_size(size if self._capture is None else self._capture.size)
        if size != self._size:
            self._release_targets()  # free the old attachments before making new ones
            self._size = size

    def frame_state(self, active_outputs: frozenset[str] = frozenset()) -> FrameState:
        spec = technique(self.settings.technique)
        override = self.pattern_override
        if self._capture is not None and self._capture.pattern is not None:
            override = self._capture.pattern
        key = (self.settings, id(self._capture), id(override))
        if self._pattern_key != key:  # the technique's sample pattern, made once per setting
            self._pattern = spec.pattern(self.settings, override)
            self._pattern_key = key
        interleaved = self.settings.interleave and "interleave" in spec.reads
        return FrameState(
            self._scene, self._scene_version, self.camera, self.settings, self._size,
            active_outputs, self._capture,
            proxies=self.proxies and self._capture is None and self._scene.has_proxies,
            pattern=self._pattern, blur=spec.blur if interleaved else None,
        )

    # --- the graph -----------------------------------------------------------------
    @property
    def ambient_pass(self) -> Pass:
        """The pass of the settings' AO technique: it writes ``visibility``."""
        return self._ao_passes[technique(self.settings.technique).name]

    def producer(self, buffer: str) -> Pass:
        """The pass that writes ``buffer`` in this frame's graph."""
        if buffer in self.ambient_pass.outputs:
            return self.ambient_pass
        for p in self.passes.values():
            if p not in self.shortcuts and p not in self._ao_passes.values() \
                    and buffer in p.outputs:
                return p
        raise KeyError(f"unknown buffer {buffer!r}")

    def _graph(self) -> list[Pass]:
        """This frame's graph in running order: the AO passes of other techniques out."""
        ambient = self.ambient_pass
        return [p for p in self.passes.values() if p not in self.shortcuts
                and (p not in self._ao_passes.values() or p is ambient)]

    def plan(self, outputs) -> tuple[list[Pass], dict[str, str]]:
        """The passes the requested outputs need, in pipeline order, and why the others
        do not run."""
        frame = self.frame_state()
        unknown = set(outputs) - set(self._graph_outputs)
        if unknown:
            raise KeyError(f"unknown buffer(s): {', '.join(sorted(unknown))}")
        graph = self._graph()
        inactive = {p.name: r for p in graph if (r := p.inactive_reason(frame))}
        needed: set[str] = set()

        def need(buffer: str, optional: bool) -> None:
            producer = self.producer(buffer)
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
        order = [p for p in graph if p.name in needed]
        skipped = {p.name: inactive.get(p.name, "not needed for this frame")
                   for p in graph + self.shortcuts if p.name not in needed}
        return order, skipped

    # --- running -------------------------------------------------------------------
    def _texture(self, name: str, spec: BufferSpec) -> moderngl.Texture:
        texture = self.textures.get(name)
        if texture is None:
            if spec.depth:
                texture = self.ctx.depth_texture(self._size)
            else:
                texture = self.ctx.texture(self._size, spec.components, dtype=spec.dtype)
            # every pass reads texels exactly (texelFetch); filtering, where wanted, is
            # written out in the shader so that it matches the CPU twin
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

    def run_pass(self, p: Pass, frame: FrameState, active) -> float:
        """Run one pass on ``frame`` with its inputs bound (those in ``active``); returns
        its wall time in ms, between two ``ctx.finish()``."""
        coverage = self.textures.get(COVERAGE) if p.covered_only else None
        if p.framebuffer is not None and coverage is not p.coverage:
            p.release_framebuffer()  # the g-buffer's depth was made anew
        if p.framebuffer is None:
            targets = {name: self._texture(name, spec) for name, spec in p.outputs.items()}
            p.bind_framebuffer({**targets, COVERAGE: coverage} if coverage else targets)
        p.prepare(frame)
        p.bind_inputs(self.textures, active)
        self.ctx.viewport = (0, 0, *self._size)
        self.ctx.finish()
        start = time.perf_counter()
        p.run(frame, self.textures)
        self.ctx.finish()
        self.programs.mark_drawn(p.shader, p.variant_defines)
        return (time.perf_counter() - start) * 1e3

    def render(self, outputs=("final",), force: bool = False) -> FrameReport:
        """Bring the requested buffers up to date; ``force`` re-runs every needed pass."""
        order, skipped = self.plan(outputs)
        order = self._take_shortcuts(order, skipped, outputs, force)
        state = self.frame_state()
        for p in self.passes.values():
            if p not in order and (p.inactive_reason(state) is not None
                                   or p not in self._graph() + self.shortcuts):
                self._release_pass_targets(p)
        active = frozenset(out for p in order for out in p.outputs)
        frame = self.frame_state(active)
        report = FrameReport(skipped=skipped, ambient_passes=self.ambient_passes())
        ran: set[str] = set()
        for p in order:
            stale = self._stale(p, frame, force)
            if not (stale or any(self.producer(i).name in ran
                                 for i in p.inputs + p.optional_inputs if i in active)):
                report.reused.append(p.name)
                continue
            report.ran.append(PassTime(p.name, self.run_pass(p, frame, active)))
            if p.note:
                report.notes[p.name] = p.note
            p.last_key = self._key(p, frame)
            ran.add(p.name)
            for q in self.passes.values():  # another writer of the same texture: now stale
                if q is not p and set(q.outputs) & set(p.outputs):
                    q.last_key = None
                    if q in self.shortcuts:
                        self._release_pass_targets(q)  # its depth buffer; not the shared ones
        self.last_frame = frame
        return report

    def ambient_passes(self) -> tuple[str, ...]:
        """The passes whose time is the ambient term's cost: the AO pass, and its blur
        when interleaved."""
        names = (self.ambient_pass.name,)
        if ambient_buffer(self.frame_state().blur) == "blurred_visibility":
            names += (self.passes[BlurPass.name].name,)
        return names

    def build_ahead(self) -> bool:
        """Build one program variant that the next frames may need, and draw it once (into
        a texel of its own), so that it draws at full speed when a frame needs it: for the
        idle moments of a window. False when there is none left to build."""
        frame = self.frame_state()
        for p in self._graph():
            if p.inactive_reason(frame) is not None or not hasattr(p, "draw_once") \
                    or not all(name in self.textures for name in p.inputs):
                continue
            for defines in p.variants_ahead(frame):
                if self.programs.drawn(p.shader, defines):
                    p.variant(defines)  # kept among the most recent
                    continue
                spec = next(iter(p.outputs.values()))
                p.draw_once(frame, defines, self.textures,
                            self._scratch(spec, p.covered_only))
                return True
        return False

    def _scratch(self, spec: BufferSpec, covered: bool = False) -> moderngl.Framebuffer:
        """A one-texel target of ``spec``'s format (for ``build_ahead``); ``covered``: with
        a depth like the g-buffer's (a surface on it), so that a ``covered_only`` pass draws
        it with the state of its frames (llvmpipe compiles a shader per depth state)."""
        key = (spec.components, spec.dtype, covered)
        if key not in self._scratch_targets:
            texture = self.ctx.texture((1, 1), spec.components, dtype=spec.dtype)
            depth = self.ctx.depth_texture((1, 1)) if covered else None
            framebuffer = self.ctx.framebuffer([texture], depth)
            if depth is not None:
                framebuffer.clear(depth=0.0)
            self._scratch_targets[key] = (texture, depth, framebuffer)
        return self._scratch_targets[key][2]

    def instrument(self, pass_type: type[Pass]) -> Pass:
        """A pass outside the frame graph (the bench's fetch floor), made on first use from
        this pipeline's resources, its targets allocated and released by this pipeline."""
        if pass_type not in self._instruments:
            self._instruments[pass_type] = pass_type(self.resources)
        return self._instruments[pass_type]

    # --- reading back ----------------------------------------------------------------
    def ambient_buffer(self) -> str:
        """The buffer the final image is multiplied by: the blurred one when interleaved."""
        if not self.is_active("visibility"):
            return "visibility"
        return ambient_buffer(self.frame_state().blur)

    def is_active(self, buffer: str) -> bool:
        return self.producer(buffer).inactive_reason(self.frame_state()) is None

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
        spec = self._graph_outputs[name]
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
        if buffer not in self._graph_outputs:
            raise KeyError(f"unknown buffer {buffer!r}")
        rect = viewport or fit_rect(self._size, framebuffer.size)
        constant = None
        if buffer in NEUTRAL_VALUES and not self.is_active(buffer):
            constant = NEUTRAL_VALUES[buffer]
        elif buffer not in self.textures:
            raise RuntimeError(f"buffer {buffer!r} has not been rendered")
        if self._presenter is None:
            self._presenter = Presenter(self.ctx, self.programs)
        self._presenter.draw(framebuffer, buffer, self.textures, self._size, rect,
                             constant=constant, **mapping)
        return rect

    def present_picture(self, framebuffer: moderngl.Framebuffer, rgb: np.ndarray,
                        viewport: tuple[int, int, int, int] | None = None,
                        ) -> tuple[int, int, int, int]:
        """Draw an (H, W, 3) uint8 picture made on the CPU (an error map), top row first,
        into ``framebuffer`` as ``present`` draws a buffer; returns the rectangle."""
        rect = viewport or fit_rect(rgb.shape[1::-1], framebuffer.size)
        if self._presenter is None:
            self._presenter = Presenter(self.ctx, self.programs)
        self._presenter.draw_picture(framebuffer, rgb, rect)
        return rect

    # --- shaders ---------------------------------------------------------------------
    def reload_shaders(self) -> dict[str, str]:
        """Rebuild every program from shaders/ on disk (after an edit). A pass whose
        shader no longer builds keeps its last good program; returns {pass: compiler log}
        for those (``present`` for the presenter), empty when all built. The next render
        re-runs every pass."""
        failed = self.programs.reload()
        users = [*self.passes.values(), *self._instruments.values()]
        out = {p.name: failed[p.shader] for p in users if p.shader in failed}
        for p in users:  # a user's own shader (gl/user/passes.py): its file, read again
            log = p.reload() if hasattr(p, "reload") else None
            if log is not None:
                out[p.name] = log
        if self._presenter is not None and self._presenter.shader in failed:
            out["present"] = failed[self._presenter.shader]
        for p in users:
            p.last_key = None
        return out

    # --- releasing -------------------------------------------------------------------
    def _release_pass_targets(self, p: Pass, keep_shared: bool = True) -> None:
        """Free ``p``'s framebuffer and the textures it writes, except (``keep_shared``)
        those another pass of this frame's graph writes too (the final image, which the
        forward pass shares; the visibility, which the other technique's pass wrote)."""
        p.release_framebuffer()
        shared = set()
        if keep_shared:
            live = [*self._graph(), *self.shortcuts, *self._instruments.values()]
            shared = {n for q in live if q is not p for n in q.outputs}
        for name in p.outputs:
            if name in shared:
                continue
            texture = self.textures.pop(name, None)
            if texture is not None:
                texture.release()

    def _release_targets(self) -> None:
        for p in [*self.passes.values(), *self._instruments.values()]:
            self._release_pass_targets(p, keep_shared=False)

    def release(self) -> None:
        """Free every GL object this pipeline made (call with its context current)."""
        self._release_targets()
        for p in [*self.passes.values(), *self._instruments.values()]:
            p.release()
        self.passes.clear()
        self._instruments.clear()
        if self._presenter is not None:
            self._presenter.release()
            self._presenter = None
        if self._scratch_targets:  # moderngl re-binds the last framebuffer used: not these
            self.ctx.detect_framebuffer(0).use()
        for texture, depth, framebuffer in self._scratch_targets.values():
            framebuffer.release()
            texture.release()
            if depth is not None:
                depth.release()
        self._scratch_targets.clear()
        self.programs.release()
        self.geometry.release()

