"""What an AO technique declares: one object per technique (gl/techniques/<name>.py), the
unit that everything else asks.

A technique is its pass (gl/techniques/<name>/passes.py, shader shaders/<name>/<name>.glsl) and
the fetch baseline the bench times it against, its CPU twin (gl/techniques/<name>/twin.py: whole
frames, and every sample of one pixel), its parameters (gl/techniques/<name>/params.py), its
sample pattern (what its pass uploads, which ``render --npz`` writes so that an outside
implementation can recompute the pass), its converged reference, its bench grid, and what the
window's views draw for it (gl/views.py). The command line of render, bench and gui, the saved
settings, the Controls, the records, the file tags, the sweep and every view are derived from
these declarations; the ray-traced truth (gl/references.py) is shared by all.

Every twin function takes the g-buffers as ``Pipeline.read`` gives them (position, normal:
(H, W, 3) float32, eye space, top row first), the projection (clip = P @ (x, y, z, 1)),
the settings and the frame's sample pattern (``FrameState.pattern``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from ..params import Parameter, ParameterSet
from ..passes.base import Pass
from ..settings import EVERY_TECHNIQUE, SHARED, SSAOSettings
from ..views import BACKGROUND, OFF_SCREEN, Figure3D, Overlay, SampleKind

Pattern = Mapping[str, np.ndarray]


@dataclass(frozen=True)
class BenchAxis:
    """One axis of a technique's bench grid: the parameters it sets together (GTAO's
    slices and steps, written 4x8), its command-line flag and its default points. The grid
    is the product of a technique's axes."""

    flag: str
    parameters: tuple[str, ...]
    default: tuple[tuple, ...]
    help: str

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")

    def item_text(self, point: tuple) -> str:
        return "x".join(("on" if v else "off") if isinstance(v, bool) else str(v)
                        for v in point)

    def text(self, points) -> str:
        """Points as the flag takes them: "1x2,2x4"."""
        return ",".join(self.item_text(p) for p in points)

    def parse(self, parameters: ParameterSet, text: str) -> tuple[tuple, ...]:
        """Points from the flag's text (comma-separated, each value of a point joined by
        "x"), duplicates dropped; ValueError naming the flag and what it takes."""
        items = [part.strip() for part in str(text).replace("×", "x").split(",")]
        if not items or any(not item for item in items):
            raise ValueError(f"{self.flag} takes a comma-separated list, got {text!r}")
        points = []
        for item in items:
            parts = item.split("x") if len(self.parameters) > 1 else [item]
            if len(parts) != len(self.parameters):
                raise ValueError(f"{self.flag} items look like {self.item_text(self.default[0])}"
                                 f" ({' x '.join(self.parameters)}), got {item!r}")
            point = []
            for name, part in zip(self.parameters, parts, strict=True):
                p = parameters[name]
                try:
                    point.append(p.parse(part))
                except ValueError:
                    raise ValueError(f"{self.flag}: {p.label} must be {p.allowed()}, got "
                                     f"{part!r}") from None
            points.append(tuple(point))
        return tuple(dict.fromkeys(points))


@dataclass(frozen=True)
class ConvergedReference:
    """A technique's converged reference: its own algorithm at a high ``quality`` (a
    sample count: rays, slices), with its model parameters (``role == "model"``) kept.
    ``bench`` is the bench's quality, ``window`` the window's default (seconds, not tens),
    ``flag`` the bench's flag for it, ``unit`` how a quality reads ("rays")."""

    bench: int
    window: int
    low: int
    high: int
    flag: str
    unit: str

    def check(self, quality: int) -> int:
        if isinstance(quality, bool) or not isinstance(quality, (int, np.integer)) or \
                not self.low <= quality <= self.high:
            raise ValueError(f"{self.flag} must be an integer from {self.low} to "
                             f"{self.high}, got {quality!r}")
        return int(quality)


class Technique:
    """The base every technique derives from; the class attributes and methods below are
    its declarations. Methods that take ``values`` take the technique's own parameter
    values (``settings.of(self.parameters)``)."""

    name: ClassVar[str]
    title: ClassVar[str]  # the Controls' choice: what it is, whose it is
    short: ClassVar[str]  # in the status bar and legends: "GTAO"
    parameters: ClassVar[ParameterSet]
    pass_type: ClassVar[type[Pass]]  # writes "visibility"
    # the same texel fetches and no other work (the bench's fetch baseline)
    floor_type: ClassVar[type[Pass]]
    # what the pixel inspector calls its CPU side and its GPU pass (a user's shader: its
    # CPU side is the assignment's reference, not a twin of its own)
    cpu_title: ClassVar[str] = "CPU visibility"
    gpu_title: ClassVar[str] = "GPU"
    twin_of_pass: ClassVar[bool] = True  # the CPU side computes what the pass does
    # passes only its pass reads (a user shader's layouts): the pipeline makes them too
    helper_types: ClassVar[tuple[type[Pass], ...]] = ()
    # the shared parameters it reads besides the radius (gl/settings.py SHARED_PARAMETERS)
    reads: ClassVar[tuple[str, ...]] = ("cosine", "interpolate", "interleave")
    # a shared parameter's label for this technique, where it means something of its own
    labels: ClassVar[Mapping[str, str]] = {}
    # how its interleaving is smoothed: "depth-aware" (shaders/blur.glsl's same-surface
    # mean) or "box" (the plain 4x4 mean the kernel implementations ship)
    blur: ClassVar[str] = "depth-aware"
    stepped: ClassVar[str]  # the parameter that e and E step
    bench_axes: ClassVar[tuple[BenchAxis, ...]]
    converged_reference: ClassVar[ConvergedReference]
    # what its samples can find (markers, table rows, points), in the legend's order
    kinds: ClassVar[tuple[SampleKind, ...]] = (OFF_SCREEN, BACKGROUND)
    # the lines it draws on a plot: key -> (colour, legend text)
    plot_lines: ClassVar[Mapping[str, tuple[tuple[int, int, int], str]]]
    figure_label: ClassVar[str]  # the ray hemisphere dock's "at the selected pixel" box
    point_tags: ClassVar[str]  # what its points' labels on a plot count: "rays", "slices x steps"
    # a peer pass in XeGTAO's conventions (gl/peer.py, bench --peer) does its work
    peer_conventions: ClassVar[bool] = False

    def __repr__(self) -> str:
        return f"<technique {self.name}>"

    # --- parameters ---------------------------------------------------------------------
    def values(self, settings: SSAOSettings):
        return settings.of(self.parameters)

    def peer_counts(self, values) -> tuple[int, int]:
        """The (slice count, steps per side) a peer in XeGTAO's conventions draws for these
        values (``peer_conventions`` techniques)."""
        raise NotImplementedError(f"{self.name} has no peer")

    def peer_aligned(self, settings: SSAOSettings, falloff_range: float) -> SSAOSettings:
        """``settings`` with the conventions of a peer in XeGTAO's conventions where this
        technique has a choice of them (its falloff over ``falloff_range`` of the radius),
        for comparing the two on the same pixels (``peer_conventions`` techniques)."""
        raise NotImplementedError(f"{self.name} has no peer")

    def configure(self, settings: SSAOSettings, **changes) -> SSAOSettings:
        """``settings`` with this technique chosen and its parameters changed; the shared
        ones (radius, cosine, ...) may be changed too. ValueError names the flag."""
        shared = {k: changes.pop(k) for k in list(changes) if k in SHARED}
        out = settings.with_values(self.parameters, **changes)
        return replace(out, technique=self.name, **shared)

    def shared_parameters(self) -> tuple[Parameter, ...]:
        """The shared parameters it reads, those every technique reads first (the radius),
        with its own labels."""
        out = [SHARED[name] for name in EVERY_TECHNIQUE]
        for name in self.reads:
            p = SHARED[name]
            out.append(replace(p, label=self.labels[name]) if name in self.labels else p)
        return tuple(out)

    def model_values(self, settings: SSAOSettings) -> tuple:
        """What its converged reference depends on besides the g-buffer: the shared
        parameters it reads that change the estimate (radius, cosine weighting, the depth
        lookup) and its own model parameters."""
        v = self.values(settings)
        shared = tuple((name, getattr(settings, name)) for name in ("radius", "gbuffer",
                                                                   "cosine", "interpolate")
                       if name in EVERY_TECHNIQUE or name in self.reads)
        own = tuple((p.name, getattr(v, p.name)) for p in self.parameters.of_role("model"))
        return shared + own

    def step_samples(self, settings: SSAOSettings, steps: int,
                     most: float | None = None) -> SSAOSettings:
        """The e / E keys: ``stepped`` moved by ``steps``, kept in its range (and at
        ``most``, a scene's bound: the framework's MAX_RAYS)."""
        p = self.parameters[self.stepped]
        value = getattr(self.values(settings), self.stepped) + steps
        high = p.high if most is None else min(p.high, most)
        value = min(high, max(p.low, value))
        return settings.with_values(self.parameters, **{self.stepped: value})

    # --- what a setting is, in words and numbers -----------------------------------------
    def samples_per_pixel(self, values) -> int:
        """Depth samples a pixel reads: the one axis every technique shares on a plot."""
        raise NotImplementedError

    def samples_text(self, values) -> str:
        """The sample setting as a user reads it: "64 fibonacci rays", "GTAO 4x8"."""
        raise NotImplementedError

    def status_text(self, settings: SSAOSettings) -> str:
        """The technique's part of the status bar: its sample setting, then its other
        parameters that show (gl/params: ``Parameter.status``)."""
        v = self.values(settings)
        parts = [self.samples_text(v)]
        parts += [t for p in self.parameters if (t := p.status_text(v))]
        return ", ".join(parts)

    def tag(self, values) -> str:
        """Its part of a file name: rays64, gtao4x8."""
        raise NotImplementedError

    def point_tag(self, values) -> str:
        """A point's label on a plot: its samples setting, briefly."""
        return str(self.samples_per_pixel(values))

    def plot_line(self, values) -> str:
        """The plot line a setting belongs to (a key of ``plot_lines``)."""
        return self.name

    def record_fields(self, values) -> dict[str, Any]:
        """Its parameter values, as a bench record holds them."""
        return self.parameters.as_dict(values)

    def converged_text(self, quality: int) -> str:
        """Its converged reference at ``quality``, in words."""
        raise NotImplementedError

    # --- the GPU's and the CPU's computation ---------------------------------------------
    def pattern(self, settings: SSAOSettings, override: Pattern | None = None) -> dict:
        """The sample pattern its pass uploads for ``settings`` (arrays by name); a
        captured frame's ``override`` replaces the arrays it names (checked)."""
        return {}

    def visibility(self, position, normal, projection, settings, pattern, *, progress=None,
                   cancel=None) -> np.ndarray:
        """(H, W) float32: its pass computed on the CPU (before the blur)."""
        raise NotImplementedError

    def inspect(self, position, normal, projection, settings, pattern, pixel):
        """Every sample of one pixel (column, row): an inspection with ``fields`` (the
        pixel inspector's columns), ``records()``, ``visibility``, ``status``, ..."""
        raise NotImplementedError

    def converged(self, position, normal, projection, settings, quality: int | None = None,
                  *, progress=None, cancel=None) -> np.ndarray:
        """(H, W) float32: its converged reference (``quality`` None: the bench's)."""
        raise NotImplementedError

    # --- what the views draw ------------------------------------------------------------
    def kind(self, name: str) -> SampleKind:
        return next(k for k in self.kinds if k.name == name)

    def sample_kinds(self, inspection) -> np.ndarray:
        """Per sample, the name of its kind (``kinds``)."""
        raise NotImplementedError

    def near_ties(self, inspection, settings: SSAOSettings, tolerance: float) -> np.ndarray:
        """Indices of samples whose outcome is decided within float32 rounding (relative
        ``tolerance``): where the GPU, which fuses multiplies and adds, may differ."""
        return np.zeros(0, dtype=np.int64)

    def pixel_summary(self, inspection, settings: SSAOSettings) -> str:
        """The pixel inspector's line on its samples: "3 of 64 blocked"."""
        raise NotImplementedError

    def pixel_lines(self, inspection) -> list[str]:
        """Lines the pixel inspector shows above its table (one per slice, say)."""
        return []

    def export_fields(self, inspection) -> dict[str, Any]:
        """What a pixel's JSON export holds besides its samples (per-slice data, say)."""
        return {}

    def overlay(self, inspection, kinds: np.ndarray) -> Overlay:
        """Markers (and lines) over the viewport for one pixel's samples."""
        raise NotImplementedError

    def pattern_figure(self, settings: SSAOSettings, pattern: Pattern) -> Figure3D:
        """The ray hemisphere dock without a pixel: the pattern in the local frame."""
        raise NotImplementedError

    def pixel_figure(self, probe) -> Figure3D:
        """The dock with a pixel (an inspector/results/probe.py Probe): its samples."""
        raise NotImplementedError

    def pattern_key(self, settings: SSAOSettings, pattern: Pattern) -> tuple:
        """Equal keys, equal pattern figures (the dock draws again only on a change)."""
        arrays = tuple((k, np.asarray(v).tobytes()) for k, v in sorted(pattern.items()))
        return (self.name, self.values(settings), arrays)
