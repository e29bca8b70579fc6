"""What the bench measures (``BenchConfig``): the size, the radius, the repeats, the
techniques and each one's grid (gl/techniques: ``bench_axes``), fixed values and converged
reference; the grid of settings it runs (``bench_settings``), as the window's accuracy
model runs it too; and the names of a setting's converged reference."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from gl.depth_normals import RECONSTRUCTIONS
from gl.references import TRUTH_RAYS
from gl.settings import SHARED, SSAOSettings
from gl.techniques import TECHNIQUES, Technique, scene_most, technique

DEFAULT_SIZE = (320, 240)
DEFAULT_REPEAT = 5
MAX_REFERENCE_RAYS = 1 << 16
NORMALS = ("stored", *RECONSTRUCTIONS)

def takes_rays(spec: Technique) -> bool:
    """Whether technique ``spec`` takes a set of rays (the hemisphere, a user's shader)."""
    return "ray_count" in {p.name for p in spec.parameters}


def axes_by_flag() -> dict[str, tuple[Technique, object]]:
    """Every technique's bench axes by their flag's name: (technique, axis)."""
    out: dict[str, tuple[Technique, object]] = {}
    for spec in TECHNIQUES.values():  # the first that declares it (a user's shader shares)
        for axis in spec.bench_axes:
            out.setdefault(axis.dest, (spec, axis))
    return out


def _points(axis, points) -> tuple[tuple, ...]:
    """An axis's points as tuples (a single-parameter axis may be given plain values)."""
    return tuple(p if isinstance(p, tuple) else (p,) for p in points)


@dataclass(frozen=True)
class BenchConfig:
    """What the bench measures. ``grids``: an axis's points by its flag's name ("rays",
    "gtao_settings": gl/techniques, ``bench_axes``), the technique's own default where not
    given; ``values``: fixed parameter values per technique ({"gtao": {"falloff": 0.5}});
    ``converged``: each technique's converged reference quality (its bench default where
    not given)."""

    size: tuple[int, int] = DEFAULT_SIZE
    radius: float = SHARED["radius"].default
    repeat: int = DEFAULT_REPEAT
    cosine: bool = True
    interpolate: bool = False
    interleave: tuple[bool, ...] = (False, True)
    references: bool = True
    truth_rays: int = TRUTH_RAYS
    techniques: tuple[str, ...] = tuple(TECHNIQUES)
    grids: Mapping[str, tuple] = field(default_factory=dict)
    values: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    converged: Mapping[str, int] = field(default_factory=dict)
    # the user's own rays (bench --rays-file): every technique that takes rays runs these
    # alone, in place of its ray counts and distributions; ``rays_source`` names them
    rays: tuple[tuple[float, float, float], ...] | None = None
    rays_source: str = ""
    # the normals every setting runs on: the frame's own, and each reconstruction from its
    # depth named here (gl/depth_normals.py), a record each: what rebuilding them costs
    normals: tuple[str, ...] = ("stored",)

    def __post_init__(self) -> None:
        if not self.techniques:
            raise ValueError("the bench needs at least one technique")
        for name in (*self.techniques, *self.values, *self.converged):
            technique(name)  # ValueError naming the known ones
        axes = axes_by_flag()
        for dest, points in self.grids.items():
            if dest not in axes:
                raise ValueError(f"unknown bench axis {dest!r} (expected one of "
                                 f"{', '.join(axes)})")
            spec, axis = axes[dest]
            points = _points(axis, points)
            if not points:
                raise ValueError(f"{axis.flag} needs at least one value")
            for point in points:
                spec.parameters.values(**dict(zip(axis.parameters, point, strict=True)))
        for name, values in self.values.items():
            technique(name).parameters.values(**values)
        for name, quality in self.converged.items():
            technique(name).converged_reference.check(quality)
        if not self.interleave:
            raise ValueError("the bench needs interleaving off, on or both")
        if not self.normals or self.normals[0] != "stored" \
                or any(n not in NORMALS for n in self.normals):
            raise ValueError(f"the bench's normals are the stored ones, then some of "
                             f"{', '.join(RECONSTRUCTIONS)}; got {','.join(self.normals)}")
        if self.rays is not None:
            if not self.rays or any(len(r) != 3 for r in self.rays):
                raise ValueError("the bench's own rays must be N x 3, N >= 1")
            if not any(takes_rays(technique(name)) for name in self.techniques):
                raise ValueError("--rays-file gives rays to the hemisphere pass or your own "
                                 f"shader, and --techniques {','.join(self.techniques)} has "
                                 "neither")
        if not (isinstance(self.repeat, int) and self.repeat >= 1):
            raise ValueError(f"--repeat must be a positive integer, got {self.repeat!r}")
        if not (isinstance(self.truth_rays, int) and 1 <= self.truth_rays <= MAX_REFERENCE_RAYS):
            raise ValueError(f"--truth-rays must be between 1 and {MAX_REFERENCE_RAYS}, got "
                             f"{self.truth_rays!r}")
        SSAOSettings(radius=self.radius)  # the same radius checks as everywhere else

    def grid(self, spec: Technique) -> list[dict[str, object]]:
        """Technique ``spec``'s grid points, each its parameters' values, in the order of
        its axes (the first outermost). With the user's own rays, a technique that takes
        rays has one point: their count (its distributions' axis at its first)."""
        per_axis = [_points(axis, self.grids.get(axis.dest, axis.default))
                    for axis in spec.bench_axes]
        if self.rays is not None and takes_rays(spec):
            per_axis = [((len(self.rays),),) if axis.parameters == ("ray_count",)
                        else points[:1] for axis, points in zip(spec.bench_axes, per_axis,
                                                                strict=True)]
        out = []
        for combination in itertools.product(*per_axis):
            point = {}
            for axis, values in zip(spec.bench_axes, combination, strict=True):
                point.update(zip(axis.parameters, values, strict=True))
            out.append(point)
        return out

    def settings(self) -> list[SSAOSettings]:
        return bench_settings(SSAOSettings(radius=self.radius, cosine=self.cosine,
                                           interpolate=self.interpolate), self)

    def converged_quality(self, name: str) -> int:
        """The sample count of technique ``name``'s converged reference."""
        return self.converged.get(name, technique(name).converged_reference.bench)

    def to_json(self) -> dict:
        return {
            "size": list(self.size), "radius": self.radius, "repeat": self.repeat,
            "cosine": self.cosine, "interpolate": self.interpolate,
            "interleave": list(self.interleave), "references": self.references,
            "truth_rays": self.truth_rays, "techniques": list(self.techniques),
            "grids": {axis.dest: axis.text(_points(axis, self.grids.get(axis.dest,
                                                                        axis.default)))
                      for name in self.techniques for axis in technique(name).bench_axes},
            "values": {k: dict(v) for k, v in self.values.items()},
            "converged": {name: self.converged_quality(name) for name in self.techniques},
            "normals": list(self.normals),
            "rays_file": self.rays_source if self.rays is not None else None,
            "rays": None if self.rays is None else [list(r) for r in self.rays],
        }

    @property
    def pattern(self) -> dict | None:
        """The pattern override of the user's own rays (gl/pipeline.py), or None."""
        return None if self.rays is None else {"rays": np.asarray(self.rays, np.float32)}


def converged_key(settings: SSAOSettings) -> tuple:
    """What a converged reference depends on besides the g-buffer: the technique and its
    model values (gl/techniques: ``model_values``)."""
    spec = technique(settings.technique)
    return (settings.technique, spec.model_values(settings))


def model_text(settings: SSAOSettings) -> str:
    """A converged reference's name: its technique, and its own model values that are
    not their defaults ("bitmask, thickness 0.02")."""
    spec = technique(settings.technique)
    v = spec.values(settings)
    parts = [f"{p.label} {p.text(getattr(v, p.name))}" for p in spec.parameters.of_role("model")
             if getattr(v, p.name) != p.default]
    return ", ".join([spec.name, *parts])


def model_suffix(settings: SSAOSettings) -> str:
    """What tells apart, in a file name, settings that ``file_tag`` names alike: the
    technique's model values that are not their defaults ("_thickness0_02"), as
    ``model_text`` names their converged references."""
    spec = technique(settings.technique)
    v = spec.values(settings)
    return "".join(f"_{p.name}{p.text(getattr(v, p.name))}".replace(".", "_").replace("-", "m")
                   for p in spec.parameters.of_role("model")
                   if getattr(v, p.name) != p.default)


def within_scene_most(config: BenchConfig, scene) -> tuple[BenchConfig, list[str]]:
    """``config`` without the grid points above what the scene takes at most (its [ssao]
    most: the framework's MAX_RAYS), and a note naming each left out; ValueError when none
    of an axis is left."""
    grids = dict(config.grids)
    notes = []
    for name in config.techniques:
        spec = technique(name)
        most = scene_most(scene, name)
        for axis in spec.bench_axes:
            if not set(axis.parameters) & set(most):
                continue
            points = _points(axis, grids.get(axis.dest, axis.default))
            kept = tuple(p for p in points if all(
                v <= most.get(param, v) for param, v in zip(axis.parameters, p, strict=True)))
            bounds = ", ".join(f"{spec.parameters[k].flag} {v:g}" for k, v in most.items())
            if not kept:
                raise ValueError(f"{axis.flag} {axis.text(points)}: {scene.name} takes at most "
                                 f"{bounds}")
            if kept != points:
                left = axis.text(sorted(set(points) - set(kept)))
                notes.append(f"{scene.name}: {axis.flag} {left} left out: the scene takes at "
                             f"most {bounds}")
            grids[axis.dest] = kept
    return replace(config, grids=grids), notes


def bench_settings(base: SSAOSettings, config: BenchConfig) -> list[SSAOSettings]:
    """The bench's grid of settings around ``base`` (its radius, weighting and depth
    lookup), in the order the bench measures and lists them: for each interleaving, each
    technique's grid (``BenchConfig.grid``) with its fixed values; a technique that does
    not read the interleaving only once, plain, when the plain rows are asked for."""
    out = []
    for interleave in config.interleave:
        for name in config.techniques:
            spec = technique(name)
            if interleave and "interleave" not in spec.reads and False in config.interleave:
                continue  # it does not interleave (a user's shader): its rows would repeat
            fixed = dict(config.values.get(name, {}))
            out += [replace(spec.configure(base, **fixed, **point), enabled=True,
                            interleave=interleave) for point in config.grid(spec)]
    return out
