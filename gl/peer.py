"""A peer's AO pass on the pipeline's g-buffer: a GLSL file from outside the project (Intel's
XeGTAO main pass ported to GLSL, say) drawn on the same frame as the project's pass and
timed back to back with it, as the fetch floor is (gl/floor.py), so that both see the same
machine state; and its output read back on the same pixels.

A peer follows XeGTAO's conventions (the port's README): one file with a VERTEX_SHADER and
a FRAGMENT_SHADER part, the counts as the float defines SLICE_COUNT and STEPS_PER_SLICE
(steps per side), BG_EARLY_OUT and RAW_VISIBILITY as optional defines; its inputs are an
R32F view depth (``sourceViewspaceDepth``, positive, the background at ``backgroundDepth``)
and an RGB32F normal (``viewspaceNormalTex``, x right, y up, z forward), both uploaded top
row first, and GTAOConstants' uniforms by their own names. The project's eye space has z
towards the viewer: depth = -z, normal (nx, ny, -nz).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from .pipeline import Pipeline
from .techniques import technique
from .user.shader import declared_uniforms

# XeGTAO's default constants (XeGTAO.h): its sampling reaches EffectRadius times this
RADIUS_MULTIPLIER = 1.457
FALLOFF_RANGE = 0.615
FINAL_VALUE_POWER = 2.2
BACKGROUND_DEPTH = 1.0e15  # a background texel: far beyond any radius (its squares stay finite)
# the peer's radius for its open run, times its own: no step reaches it (every step is at
# least a texel away), so every horizon stays at its lowest
OPEN_RADIUS_SCALE = 1.0e-6


# the uniforms the bench sets (prepare()): a peer's others stay zero, and are named
SET_UNIFORMS = ("ViewportSize", "ViewportPixelSize", "NDCToViewMul", "NDCToViewAdd",
                "NDCToViewMul_x_PixelSize", "EffectRadius", "EffectFalloffRange",
                "FinalValuePower", "localNoise", "backgroundDepth", "sourceViewspaceDepth",
                "viewspaceNormalTex")
# agreement: the share of covered pixels within the tolerance, and the RMSE over the
# spread of what it is compared with: a constant gives 1 or more however many pixels it
# matches (most are open), a peer that computes the same quantity far less
AGREES_WITHIN = 0.9  # of the covered pixels
AGREES_SKILL = 0.5  # RMSE / the standard deviation of what it is compared with


def unset_uniforms(source: str) -> tuple[str, ...]:
    """The uniforms a peer's text declares that the bench does not set (they stay zero)."""
    return tuple(dict.fromkeys(u.name for u in declared_uniforms(source)
                               if u.name not in SET_UNIFORMS))


class PeerError(ValueError):
    """A peer file that cannot be read or built (one line)."""


@dataclass
class PeerInputs:
    """What the peer reads, made once from the pipeline's frame."""

    depth: moderngl.Texture
    normal: moderngl.Texture
    uniforms: dict[str, object]
    covered: np.ndarray  # (H, W) bool, top row first: the pixels a surface covers


class Peer:
    """The peer file ``path`` compiled for a slice and step count, with and without the
    background early-out, on ``pipeline``'s current frame."""

    def __init__(self, pipeline: Pipeline, path: Path | str):
        self.pipeline = pipeline
        self.ctx = pipeline.ctx
        self.path = Path(path)
        try:
            self.source = self.path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise PeerError(f"--peer {self.path}: cannot read it ({exc})") from exc
        if "FRAGMENT_SHADER" not in self.source or "VERTEX_SHADER" not in self.source:
            raise PeerError(f"--peer {self.path}: not a peer pass (a GLSL file with "
                            "VERTEX_SHADER and FRAGMENT_SHADER parts, as XeGTAO's port)")
        self.programs: dict[tuple, moderngl.Program] = {}
        self.vaos: dict[tuple, moderngl.VertexArray] = {}  # one per program, no buffers
        self.inputs: PeerInputs | None = None
        self.target = None
        self.framebuffer = None

    def unset_uniforms(self) -> tuple[str, ...]:
        """The uniforms the peer declares that the bench does not set (they stay zero)."""
        return unset_uniforms(self.source)

    # --- building -------------------------------------------------------------------------
    def check(self) -> None:
        """Build the peer once (1 slice, 1 step): PeerError if it does not build."""
        self._program(1, 1, ())

    def _program(self, slices: int, steps: int, defines: tuple[str, ...]) -> moderngl.Program:
        key = (slices, steps, defines)
        if key not in self.programs:
            head = (f"#version 330 core\n#define SLICE_COUNT {float(slices):.1f}\n"
                    f"#define STEPS_PER_SLICE {float(steps):.1f}\n"
                    + "".join(f"#define {d}\n" for d in defines))
            try:
                self.programs[key] = self.ctx.program(
                    vertex_shader=head + "#define VERTEX_SHADER\n" + self.source,
                    fragment_shader=head + "#define FRAGMENT_SHADER\n" + self.source)
            except moderngl.Error as exc:
                lines = [t.strip() for t in str(exc).strip().splitlines() if t.strip()]
                said = next((t for t in lines if "error" in t.lower() and "failed" not in
                             t.lower()), lines[0] if lines else "no log")
                raise PeerError(f"--peer {self.path}: does not build ({said})") from exc
            self.vaos[key] = self.ctx.vertex_array(self.programs[key], [])
        return self.programs[key]

    def prepare(self) -> PeerInputs:
        """The peer's inputs from the pipeline's frame (its settings' radius), uploaded."""
        pipeline, ctx = self.pipeline, self.ctx
        position = pipeline.read("position")[..., :3].astype(np.float64)
        normal = pipeline.read("normal")[..., :3].astype(np.float64)
        projection = pipeline.last_frame.projection
        w, h = pipeline.size
        z = position[..., 2]
        covered = z < 0
        depth = np.where(covered, -z, BACKGROUND_DEPTH).astype(np.float32)
        view_normal = np.stack([normal[..., 0], normal[..., 1], -normal[..., 2]], axis=-1)
        view_normal[~covered] = (0.0, 0.0, -1.0)
        self.release_inputs()
        depth_tex = ctx.texture((w, h), 1, np.ascontiguousarray(depth).tobytes(), dtype="f4")
        normal_tex = ctx.texture((w, h), 3, np.ascontiguousarray(
            view_normal.astype(np.float32)).tobytes(), dtype="f4")
        for tex in (depth_tex, normal_tex):  # XeGTAO's point-clamp sampler
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            tex.repeat_x = tex.repeat_y = False
        tan_x, tan_y = 1.0 / projection[0, 0], 1.0 / projection[1, 1]
        mul = (2.0 * tan_x, -2.0 * tan_y)
        uniforms = {
            "ViewportSize": (w, h), "ViewportPixelSize": (1.0 / w, 1.0 / h),
            "NDCToViewMul": mul, "NDCToViewAdd": (-tan_x, tan_y),
            "NDCToViewMul_x_PixelSize": (mul[0] / w, mul[1] / h),
            # the same screen footprint as the project's radius
            "EffectRadius": pipeline.settings.radius / RADIUS_MULTIPLIER,
            "EffectFalloffRange": FALLOFF_RANGE, "FinalValuePower": FINAL_VALUE_POWER,
            "localNoise": (0.5, 0.5), "backgroundDepth": BACKGROUND_DEPTH,
            "sourceViewspaceDepth": 0, "viewspaceNormalTex": 1,
        }
        assert set(uniforms) == set(SET_UNIFORMS)  # what unset_uniforms() counts on
        self.inputs = PeerInputs(depth_tex, normal_tex, uniforms, covered)
        if self.target is None or self.target.size != (w, h):
            self.release_target()
            self.target = ctx.texture((w, h), 1, dtype="f4")
            self.framebuffer = ctx.framebuffer(color_attachments=[self.target])
        return self.inputs

    # --- running --------------------------------------------------------------------------
    def run(self, slices: int, steps: int, defines: tuple[str, ...] = ()) -> float:
        """Draw the peer once; its wall time in ms between two ``ctx.finish()``."""
        if self.inputs is None:
            self.prepare()
        program = self._program(slices, steps, defines)
        for name, value in self.inputs.uniforms.items():
            if name in program:
                program[name].value = value
        vao = self.vaos[(slices, steps, defines)]
        self.inputs.depth.use(0)
        self.inputs.normal.use(1)
        self.framebuffer.use()
        self.ctx.viewport = (0, 0, *self.pipeline.size)
        self.ctx.finish()
        start = time.perf_counter()
        vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.finish()
        return (time.perf_counter() - start) * 1e3

    def visibility(self) -> np.ndarray:
        """(H, W) float32, top row first: what the last draw wrote."""
        w, h = self.pipeline.size
        data = np.frombuffer(self.target.read(), dtype=np.float32).reshape(h, w)
        return data[::-1].copy()

    # --- lifetime -------------------------------------------------------------------------
    def release_inputs(self) -> None:
        if self.inputs is not None:
            self.inputs.depth.release()
            self.inputs.normal.release()
            self.inputs = None

    def release_target(self) -> None:
        if self.framebuffer is not None:
            self.framebuffer.release()
            self.target.release()
            self.framebuffer = self.target = None

    def release(self) -> None:
        self.release_inputs()
        self.release_target()
        for vao in self.vaos.values():
            vao.release()
        for program in self.programs.values():
            program.release()
        self.programs, self.vaos = {}, {}


def time_against_peer(pipeline: Pipeline, peer: Peer, slices: int, steps: int,
                      repeat: int = 5) -> dict[str, list[float]]:
    """Wall times (ms), alternating after one warm-up run of each: the settings' AO pass
    (``"pass"``), the peer as it ships (``"peer"``) and with the project's background
    early-out (``"peer_early_out"``)."""
    pipeline.render(("visibility",))
    if not pipeline.is_active("visibility"):
        raise RuntimeError("the peer is timed against an active AO pass")
    ao = pipeline.ambient_pass
    frame = pipeline.last_frame
    textures = set(pipeline.textures)
    peer.prepare()
    runs = {"pass": lambda: pipeline.run_pass(ao, frame, textures),
            "peer": lambda: peer.run(slices, steps),
            "peer_early_out": lambda: peer.run(slices, steps, ("BG_EARLY_OUT",))}
    times: dict[str, list[float]] = {key: [] for key in runs}
    for i in range(repeat + 1):
        for key, run in runs.items():
            ms = run()
            if i > 0:
                times[key].append(ms)
    return times


def _slice_sums(raw: np.ndarray, slices: int, depth: np.ndarray, effect_radius: float,
                pixel_size_x: float) -> np.ndarray:
    """The sum of a peer's slice integrals from its raw visibility: XeGTAO adds
    clamp((10 - r) / 100, 0, 1) / 2 for a screen radius r under 10 pixels, then divides by
    the slice count."""
    screen_radius = effect_radius * RADIUS_MULTIPLIER / (depth * 0.99999 * pixel_size_x)
    fade = np.clip((10.0 - screen_radius) / 100.0, 0.0, 1.0) * 0.5
    return raw * slices - fade


@dataclass(frozen=True)
class Agreement:
    """How one visibility matches another on the covered pixels."""

    within: float  # the share within the tolerance
    bias: float  # the mean difference
    rmse: float
    skill: float  # rmse over the standard deviation of the one compared with (inf: flat)

    @property
    def agrees(self) -> bool:
        return self.within >= AGREES_WITHIN and self.skill < AGREES_SKILL

    def as_json(self) -> dict:
        return {"within": self.within, "bias": self.bias, "rmse": self.rmse,
                "skill": self.skill if np.isfinite(self.skill) else None,
                "agrees": self.agrees}


def agreement(theirs: np.ndarray, mine: np.ndarray, tolerance: float = 0.05) -> Agreement:
    diff = np.asarray(theirs, np.float64) - np.asarray(mine, np.float64)
    rmse = float(np.sqrt(np.mean(diff ** 2)))
    spread = float(np.std(mine))
    return Agreement(float(np.mean(np.abs(diff) <= tolerance)), float(np.mean(diff)), rmse,
                     rmse / spread if spread > 0 else float("inf"))


def peer_agreement(pipeline: Pipeline, peer: Peer, slices: int, steps: int,
                   tolerance: float = 0.05, references: dict | None = None
                   ) -> dict[str, tuple[float, float]]:
    """How the peer's visibility and the project's agree on the covered pixels: for each
    comparison, the share within ``tolerance`` and the mean difference (peer - project).

    ``"raw"``: the peer's raw visibility (its slices' average, before its final power)
    against the settings' pass. ``"aligned"``: the two with the conventions that differ
    made the same: the peer's slice integrals summed over those of its open slices (the
    same frame drawn with a radius no step reaches, which leaves every horizon at its
    lowest: the project's ratio of visible to open integrals, an open plane 1 at any slice
    count, where XeGTAO averages slices whose open value is cos n + n sin n), against the
    project's pass at the peer's falloff (technique's ``peer_aligned``).

    ``"checks"``: the aligned peer as Agreement against the aligned pass (``"pass"``) and
    against each of ``references`` ({name: (H, W) visibility, top row first}: the
    converged reference, the truth), with the project's pass against the same beside it
    (``"<name> (the pass)"``): a share within the tolerance alone cannot tell a working
    peer from a constant, the RMSE over the spread can."""
    covered = peer.prepare().covered
    if not covered.any():
        return {"raw": (1.0, 0.0), "aligned": (1.0, 0.0), "checks": {}}
    uniforms = peer.inputs.uniforms
    radius = float(uniforms["EffectRadius"])
    pixel_size_x = float(uniforms["NDCToViewMul_x_PixelSize"][0])
    defines = ("BG_EARLY_OUT", "RAW_VISIBILITY")
    peer.run(slices, steps, defines)
    raw = peer.visibility()[covered].astype(np.float64)
    try:
        uniforms["EffectRadius"] = radius * OPEN_RADIUS_SCALE
        peer.run(slices, steps, defines)
        open_raw = peer.visibility()[covered].astype(np.float64)
    finally:
        uniforms["EffectRadius"] = radius
    depth = -pipeline.read("position")[..., 2][covered].astype(np.float64)
    aligned = (_slice_sums(raw, slices, depth, radius, pixel_size_x)
               / _slice_sums(open_raw, slices, depth, radius * OPEN_RADIUS_SCALE,
                             pixel_size_x))
    settings = pipeline.settings
    ours = pipeline.read("visibility")[covered]
    try:
        pipeline.settings = technique(settings.technique).peer_aligned(settings, FALLOFF_RANGE)
        pipeline.render(("visibility",))
        ours_aligned = pipeline.read("visibility")[covered]
    finally:
        pipeline.settings = settings
        pipeline.render(("visibility",))

    def share_bias(theirs, mine) -> tuple[float, float]:
        a = agreement(theirs, mine, tolerance)
        return a.within, a.bias

    checks = {"pass": agreement(aligned, ours_aligned, tolerance)}
    for name, reference in (references or {}).items():
        if reference is not None:
            ref = np.asarray(reference)[covered]
            checks[name] = agreement(aligned, ref, tolerance)
            checks[f"{name} (the pass)"] = agreement(ours, ref, tolerance)
    return {"raw": share_bias(raw, ours), "aligned": share_bias(aligned, ours_aligned),
            "checks": checks}
