"""``ssao-inspector bench``: what accuracy costs in time.

For every setting of every technique's grid (gl/techniques: ``bench_axes``; the hemisphere
technique's ray counts and distributions, GTAO's slices x steps, ...): the AO pass's wall
time and the whole frame's (medians of K runs, each pass timed between two
``ctx.finish()``: GL timer queries are wrong on llvmpipe), the AO pass against its fetch
floor, and the error against two references computed once (gl/references.py): each
technique's converged result (sampling error alone) and a ray-traced truth (the
screen-space method's bias added). Written as JSON, CSV and a log-log plot
(inspector/results/bench_files.py).

``run_bench`` takes the GL context from its caller (one context per process) and a
``progress(stage, done, total)`` callback and ``cancel`` flag (gl.progress), so that it can
run in a worker thread; the command line shows tqdm bars on stderr.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gl.context import create_headless_context, describe
from gl.estimate import covered_pixels
from gl.floor import time_against_floor
from gl.peer import FALLOFF_RANGE, Peer, peer_agreement, time_against_peer
from gl.pipeline import Pipeline
from gl.progress import Cancel, check_cancel
from gl.references import (
    TRUTH_DISTRIBUTION,
    TRUTH_RAYS,
    OcclusionTracer,
    converged_reference,
    error_stats,
    raytraced_visibility,
)
from gl.settings import SHARED, SSAOSettings
from gl.techniques import TECHNIQUES, Technique, file_tag, scene_most, technique

from ..results.bench_files import format_table, write_csv, write_json, write_plot
from ..results.files import write_png
from ..results.pictures import error_rgb8, to_rgb8
from ..results.records import BenchRecord, BenchResult, mark_pareto
from .args import (
    UsageError,
    add_scene_argument,
    add_technique_arguments,
    check_applies,
    input_from,
    integer_argument,
    parse_list,
    parse_size,
    parse_technique,
    scene_settings,
    technique_changes,
)

DEFAULT_SIZE = (320, 240)
DEFAULT_REPEAT = 5
MAX_REFERENCE_RAYS = 1 << 16

# (stage, done, total): stage is "converged reference (<technique>)", "ray-traced truth"
# or "settings"
StageProgress = Callable[[str, int, int], None]


def _axes() -> dict[str, tuple[Technique, object]]:
    """Every technique's bench axes by their flag's name: (technique, axis)."""
    return {axis.dest: (spec, axis) for spec in TECHNIQUES.values() for axis in spec.bench_axes}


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

    def __post_init__(self) -> None:
        if not self.techniques:
            raise ValueError("the bench needs at least one technique")
        for name in (*self.techniques, *self.values, *self.converged):
            technique(name)  # ValueError naming the known ones
        axes = _axes()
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
        if not (isinstance(self.repeat, int) and self.repeat >= 1):
            raise ValueError(f"--repeat must be a positive integer, got {self.repeat!r}")
        if not (isinstance(self.truth_rays, int) and 1 <= self.truth_rays <= MAX_REFERENCE_RAYS):
            raise ValueError(f"--truth-rays must be between 1 and {MAX_REFERENCE_RAYS}, got "
                             f"{self.truth_rays!r}")
        SSAOSettings(radius=self.radius)  # the same radius checks as everywhere else

    def grid(self, spec: Technique) -> list[dict[str, object]]:
        """Technique ``spec``'s grid points, each its parameters' values, in the order of
        its axes (the first outermost)."""
        per_axis = [_points(axis, self.grids.get(axis.dest, axis.default))
                    for axis in spec.bench_axes]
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
        }


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


# Published timings of a production SSAO to set a GPU figure beside (XeGTAO's README);
# no anchor publishes error against time.
ANCHORS = (
    {"name": "XeGTAO High (18 samples per pixel)", "size": (1920, 1080), "ms": 0.56,
     "device": "NVIDIA RTX 2060"},
    {"name": "XeGTAO High (18 samples per pixel)", "size": (3840, 2160), "ms": 1.4,
     "device": "NVIDIA RTX 3070"},
    {"name": "XeGTAO High (18 samples per pixel)", "size": (1920, 1080), "ms": 2.39,
     "device": "Intel Iris Xe (i7-1195G7)"},
)


def anchor_lines(result: BenchResult) -> list[str]:
    """The published anchors at this run's size, each beside this run's SSAO pass."""
    lines = []
    for anchor in (a for a in ANCHORS if a["size"] == tuple(result.size)):
        for r in result.records:
            lines.append(
                f"{r.label} {r.tag} ({r.rays} samples a pixel): {r.ssao_ms:.2f} ms on "
                f"{result.machine['gl_renderer']}; "
                f"{anchor['name']}: {anchor['ms']} ms on {anchor['device']}")
    return lines


def machine_info(ctx) -> dict:
    """What the timings were taken on: the GL renderer and the CPU."""
    gl = describe(ctx)
    try:
        from importlib.metadata import version

        embree = version("embreex")
    except Exception:  # not installed
        embree = None
    return {
        "gl_renderer": gl["renderer"],
        "gl_version": gl["version"],
        "gl_vendor": gl["vendor"],
        "cpu": _cpu_name(),
        "cpu_count": os.cpu_count(),
        "lp_num_threads": os.environ.get("LP_NUM_THREADS"),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "embreex": embree,
    }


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


def within_scene_most(config: BenchConfig, scene) -> BenchConfig:
    """``config`` without the grid points above what the scene takes at most (its [ssao]
    most: the framework's MAX_RAYS), each left out named on stderr; UsageError when none
    of an axis is left."""
    grids = dict(config.grids)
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
                raise UsageError(f"{axis.flag} {axis.text(points)}: {scene.name} takes at most "
                                 f"{bounds}")
            if kept != points:
                left = axis.text(sorted(set(points) - set(kept)))
                print(f"note: {scene.name}: {axis.flag} {left} left out: the scene takes at "
                      f"most {bounds}", file=sys.stderr)
            grids[axis.dest] = kept
    return replace(config, grids=grids)


def bench_settings(base: SSAOSettings, config: BenchConfig) -> list[SSAOSettings]:
    """The bench's grid of settings around ``base`` (its radius, weighting and depth
    lookup), in the order the bench measures and lists them: for each interleaving, each
    technique's grid (``BenchConfig.grid``) with its fixed values."""
    out = []
    for interleave in config.interleave:
        for name in config.techniques:
            spec = technique(name)
            fixed = dict(config.values.get(name, {}))
            out += [replace(spec.configure(base, **fixed, **point), enabled=True,
                            interleave=interleave) for point in config.grid(spec)]
    return out


def run_bench(ctx, scene, config: BenchConfig, *, progress: StageProgress | None = None,
              cancel: Cancel | None = None,
              on_visibility: Callable[..., None] | None = None,
              peer: Path | None = None) -> BenchResult:
    """Time and measure every setting of ``config`` on ``scene`` with the caller's context.
    A scene that replays a frame (``Scene.replay``, gl/replay.py) runs every setting on the
    frame's g-buffer (at its size) and its AO pass is the truth (none when the file has
    none); the SSAO-off comparison of the forward and deferred paths needs triangles and is
    left out.

    Errors are over the covered pixels; records have none with ``config.references`` off.
    ``on_visibility(settings, visibility, truth, covered)`` hears each setting's AO (as the
    final image is multiplied by it) beside the ray-traced truth (None without references)
    and the covered pixels. ``peer``: a GTAO peer's file (gl/peer.py), timed against each
    plain GTAO setting, alternating, ``config.repeat`` times.
    """
    def stage(name: str):
        return None if progress is None else (lambda done, total: progress(name, done, total))

    settings = config.settings()
    pipeline = Pipeline(ctx, scene, settings[0], config.size)  # a frame: replayed
    frame = scene.replay
    peer_pass = None
    try:
        if peer is not None:  # a peer that does not build: said before anything is timed
            peer_pass = Peer(pipeline, peer)
            peer_pass.check()
        pipeline.render(("final",), force=True)
        position, normal = pipeline.read("position"), pipeline.read("normal")
        projection = pipeline.last_frame.projection
        mask = covered_pixels(position, normal)
        references = None
        converged, raytraced = {}, None
        if config.references:
            by_technique = {}
            # one converged reference per technique and model values (a bias, a thickness:
            # what its limit depends on), shared by the settings that have them
            firsts: dict[tuple, SSAOSettings] = {}
            for s in settings:
                firsts.setdefault(converged_key(s), s)
            for key, first in firsts.items():
                name = first.technique
                start = time.perf_counter()
                quality = config.converged_quality(name)
                converged[key] = converged_reference(
                    position, normal, projection, first, quality,
                    progress=stage(f"converged reference ({model_text(first)})"),
                    cancel=cancel)
                by_technique[model_text(first)] = {
                    "technique": name, "quality": quality,
                    "what": technique(name).converged_text(quality),
                    "seconds": time.perf_counter() - start}
            start = time.perf_counter()
            if frame is None:
                tracer = OcclusionTracer.for_scene(scene)
                raytraced = raytraced_visibility(
                    scene, pipeline.camera, position, normal, config.radius,
                    config.truth_rays, config.cosine, tracer=tracer,
                    progress=stage("ray-traced truth"), cancel=cancel)
                truth = {"rays": config.truth_rays, "distribution": TRUTH_DISTRIBUTION,
                         "backend": tracer.backend,
                         "seconds": time.perf_counter() - start,
                         "rays_cast": tracer.rays_cast,
                         "rays_per_second": tracer.rays_per_second}
                truth["rays_per_second_overall"] = tracer.rays_cast / truth["seconds"]
            else:  # the other renderer's AO pass, or none
                raytraced = frame.truth
                truth = {"source": str(frame.path), "radius": frame.truth_radius,
                         "present": frame.truth is not None}
            first = next(iter(by_technique.values()))
            references = {
                # the first technique's, as files before GTAO had it
                "converged": {"rays": config.converged_quality(first["technique"]),
                              "distribution": TRUTH_DISTRIBUTION,
                              "interpolate": config.interpolate,
                              "seconds": first["seconds"]},
                "converged_by_technique": by_technique,
                "raytraced": truth,
            }
        records = []
        settings_progress = stage("settings")
        steps, done = len(settings) * (1 + config.repeat), 0
        for s in settings:  # untimed: the warm-up run, whose visibility gives the errors
            check_cancel(cancel)
            pipeline.settings = s
            pipeline.render(("final",), force=True)
            visibility = pipeline.read(pipeline.ambient_buffer())
            if on_visibility is not None:
                on_visibility(s, visibility, raytraced, mask)
            record = BenchRecord.of(s)
            for name, ref in (("converged", converged.get(converged_key(s))),
                              ("raytraced", raytraced)):
                if ref is not None:
                    record.errors[name] = error_stats(visibility, ref, mask)
            records.append(record)
            done += 1
            if settings_progress is not None:
                settings_progress(done, steps)
        # Timed runs go round the settings K times rather than K times per setting: a
        # slow spell of a shared machine then spreads over all settings instead of
        # making one of them look slow; the median of each setting's K runs is kept.
        reports: list[list] = [[] for _ in settings]
        blur, floor = [[] for _ in settings], [([], []) for _ in settings]
        for _ in range(config.repeat):
            for i, s in enumerate(settings):
                check_cancel(cancel)
                pipeline.settings = s
                report = pipeline.render(("final",), force=True)
                reports[i].append(report)
                blur[i].append(report.ms("blur") or 0.0)
                # the AO pass against its fetch floor, back to back in the same run
                times = time_against_floor(pipeline, 1)
                floor[i][0].extend(times["pass"])
                floor[i][1].extend(times["floor"])
                done += 1
                if settings_progress is not None:
                    settings_progress(done, steps)
        for i, record in enumerate(records):
            record.time_runs(reports[i])
            record.blur_ms = statistics.median(blur[i])
            record.pass_ms = statistics.median(floor[i][0])
            record.floor_ms = statistics.median(floor[i][1])
        without_ssao = {} if frame is not None else \
            _time_without_ssao(pipeline, settings[0], config.repeat)
        peer_runs = None if peer_pass is None else _time_peer(pipeline, peer_pass, settings,
                                                              config.repeat)
    finally:
        if peer_pass is not None:
            peer_pass.release()
        pipeline.release()
    mark_pareto(records)
    return BenchResult(
        machine=machine_info(ctx),
        scene={"name": scene.name, "path": str(scene.path) if scene.path else None,
               "triangles": scene.triangle_count, "replayed": frame is not None},
        size=tuple(config.size),
        config=config.to_json(),
        covered_pixels=int(mask.sum()),
        references=references,
        records=records,
        without_ssao=without_ssao,
        peer=peer_runs,
    )


def _time_peer(pipeline, peer: Peer, settings: list[SSAOSettings], repeat: int) -> dict:
    """Each plain GTAO setting's pass against the peer at its slice and step counts, on
    the same frame, alternating; the medians, their ratio, and how the two agree."""
    rows = []
    for s in settings:
        spec = technique(s.technique)
        if not spec.peer_conventions or s.interleave:
            continue
        pipeline.settings = s
        pipeline.render(("final",), force=True)
        values = spec.values(s)
        slices, steps = spec.peer_counts(values)
        times = time_against_peer(pipeline, peer, slices, steps, repeat)
        agreement = peer_agreement(pipeline, peer, slices, steps)
        (share, bias), (aligned_share, aligned_bias) = agreement["raw"], agreement["aligned"]
        medians = {key: statistics.median(v) for key, v in times.items()}
        rows.append({"setting": s.to_dict(), "tag": spec.tag(values),
                     "technique": spec.short, "slices": slices, "steps": steps,
                     "pass_ms": medians["pass"], "peer_ms": medians["peer"],
                     "peer_early_out_ms": medians["peer_early_out"],
                     "ratio": medians["pass"] / medians["peer_early_out"],
                     "agree_within_0.05": share, "mean_difference": bias,
                     "aligned_within_0.05": aligned_share,
                     "aligned_mean_difference": aligned_bias,
                     "runs": times})
    return {"file": str(peer.path), "repeat": repeat, "rows": rows}


def peer_lines(result: BenchResult) -> list[str]:
    """The peer's table: each GTAO setting's pass against it."""
    peer = result.peer
    if not peer:
        return []
    lines = [f"peer {peer['file']} (medians of {peer['repeat']}, alternating on the same "
             "frame; ratio: the project's pass over the peer with the background early-out)"]
    for row in peer["rows"]:
        lines.append(f"  {row['technique']} {row['slices']}x{row['steps']}: pass "
                     f"{row['pass_ms']:.1f} ms, "
                     f"peer {row['peer_ms']:.1f} ms, with the early-out "
                     f"{row['peer_early_out_ms']:.1f} ms: {row['ratio']:.2f}x; raw "
                     f"visibilities within 0.05 at {row['agree_within_0.05']:.0%} of the "
                     f"covered pixels (peer - pass {row['mean_difference']:+.3f}), with "
                     f"the conventions aligned at {row['aligned_within_0.05']:.0%} "
                     f"({row['aligned_mean_difference']:+.3f})")
    if peer["rows"]:
        lines.append("  (aligned: the peer's slice integrals over those of its open slices, "
                     f"the pass at the peer's falloff {FALLOFF_RANGE})")
    if not peer["rows"]:
        lines.append("  no plain setting of its technique in the grid to time it against")
    return lines


def _time_without_ssao(pipeline, settings: SSAOSettings, repeat: int) -> dict:
    """The final image with SSAO off, both ways, interleaved: the forward pass (what a frame
    asking for the final image alone runs) and the g-buffer and final passes (what it runs
    when a g-buffer is asked for too). Medians of ``repeat`` forced runs, after a warm-up."""
    pipeline.settings = replace(settings, enabled=False)
    runs: dict[str, list[float]] = {"forward": [], "deferred": []}
    for i in range(repeat + 1):
        forward = pipeline.render(("final",), force=True)
        deferred = pipeline.render(("final", "normal"), force=True)
        if [t.name for t in forward.ran] != ["forward"] or \
                [t.name for t in deferred.ran] != ["gbuffer", "final"]:
            raise RuntimeError("the SSAO-off frames did not take the passes they should")
        if i > 0:
            runs["forward"].append(forward.total_ms)
            runs["deferred"].append(deferred.total_ms)
    forward_ms, deferred_ms = (statistics.median(runs[k]) for k in ("forward", "deferred"))
    return {"forward_ms": forward_ms, "deferred_ms": deferred_ms,
            "ratio": deferred_ms / forward_ms, "runs": runs}


# --- command line ------------------------------------------------------------------------

def add_parser(sub) -> argparse.ArgumentParser:
    """The ``bench`` subcommand's arguments: the shared ones, then each technique's grid
    axes (lists), its other parameters (one value each, for every point of its grid) and
    its converged reference's quality, from the registry."""
    defaults = BenchConfig()
    bench = sub.add_parser("bench", help="time every setting and measure its error")
    add_scene_argument(bench)
    bench.add_argument("--size", type=parse_size, default=defaults.size, metavar="WxH",
                       help="default 320x240")
    radius = SHARED["radius"]
    bench.add_argument("--radius", type=radius.argument_type(), default=defaults.radius,
                       metavar="R", help=f"{radius.help} (default {defaults.radius})")
    bench.add_argument("--repeat", type=integer_argument("--repeat"), default=defaults.repeat,
                       metavar="K",
                       help=f"timed runs per setting; the median is kept (default "
                       f"{defaults.repeat})")
    bench.add_argument("--no-cosine", action="store_true", help="unweighted: 1 - blocked/N")
    bench.add_argument("--interpolate", action="store_true",
                       help="read the stored depth with linear filtering in the AO pass")
    bench.add_argument("--interleave", choices=("off", "on", "both"), default="both",
                       help="interleaved AO (4x4 per-pixel rotations and a blur; the kernel "
                            "SSAO's noise): off, on, or both as separate records (default)")
    bench.add_argument("--techniques", type=parse_list(parse_technique),
                       default=defaults.techniques, metavar="T,T,...",
                       help=f"AO techniques (default {','.join(defaults.techniques)})")
    for spec in TECHNIQUES.values():
        for axis in spec.bench_axes:
            bench.add_argument(axis.flag, dest=axis.dest, default=None, metavar="A,B,...",
                               help=f"{axis.help} (default {axis.text(axis.default)})")
        c = spec.converged_reference
        bench.add_argument(c.flag, dest=c.flag.lstrip("-").replace("-", "_"),
                           type=integer_argument(c.flag, c.low, c.high), default=None,
                           metavar="N", help=f"{spec.name}'s converged reference: "
                           f"{spec.converged_text(c.bench)} by default ({c.unit})")
    add_technique_arguments(bench, defaults=True, skip=_grid_parameters(), choose=False)
    bench.add_argument("--json", type=Path, metavar="FILE",
                       help="write the results as JSON, and as CSV next to it")
    bench.add_argument("--csv", type=Path, metavar="FILE",
                       help="where the CSV goes (default: the JSON file with .csv)")
    bench.add_argument("--plot", type=Path, metavar="FILE.png",
                       help="error against milliseconds, log-log, one line per distribution")
    bench.add_argument("--maps", type=Path, metavar="DIR",
                       help="write each setting's error map against the ray-traced truth "
                       "(error_<tag>.png: blue darker, red lighter, ±0.25 at the ends) and "
                       "the truth itself (truth_visibility.png) into DIR")
    bench.add_argument("--peer", type=Path, metavar="FILE.glsl",
                       help="a GTAO peer in XeGTAO's conventions (../shared/peers/xegtao/"
                       "xegtao_main.glsl): timed against each GTAO setting on the same "
                       "frame, alternating, and compared on the same pixels")
    bench.add_argument("--no-reference", action="store_true",
                       help="skip both references: only time the settings")
    bench.add_argument("--truth-rays",
                       type=integer_argument("--truth-rays", 1, MAX_REFERENCE_RAYS),
                       default=defaults.truth_rays,
                       metavar="K", help=f"rays per pixel of the ray-traced truth "
                       f"(default {defaults.truth_rays})")
    return bench


def _grid_parameters() -> set[str]:
    """"technique.parameter" of every parameter a grid axis sets (its flag is the axis's)."""
    return {f"{spec.name}.{p}" for spec in TECHNIQUES.values() for axis in spec.bench_axes
            for p in axis.parameters}


def config_from(args: argparse.Namespace) -> BenchConfig:
    """The bench configuration the arguments describe; UsageError (one line, naming the
    flag) on a bad value or on a flag of a technique that --techniques leaves out."""
    chosen = list(args.techniques)
    grids = {}
    for dest, (spec, axis) in _axes().items():
        text = getattr(args, dest)
        if text is None:
            continue
        if spec.name not in chosen:
            raise UsageError(f"{axis.flag} is {spec.name}'s, which --techniques leaves out")
        try:
            grids[dest] = axis.parse(spec.parameters, text)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    values = technique_changes(args, skip=_grid_parameters())
    check_applies(chosen, values)
    converged = {}
    for spec in TECHNIQUES.values():
        quality = getattr(args, spec.converged_reference.flag.lstrip("-").replace("-", "_"))
        if quality is not None:
            if spec.name not in chosen:
                raise UsageError(f"{spec.converged_reference.flag} is {spec.name}'s, which "
                                 "--techniques leaves out")
            converged[spec.name] = quality
    return BenchConfig(
        size=args.size, radius=args.radius, repeat=args.repeat, cosine=not args.no_cosine,
        interpolate=args.interpolate,
        interleave={"off": (False,), "on": (True,), "both": (False, True)}[args.interleave],
        references=not args.no_reference, truth_rays=args.truth_rays,
        techniques=tuple(chosen), grids=grids,
        values={k: v for k, v in values.items() if k in chosen}, converged=converged)


def _check_output(path: Path | None, flag: str, suffix: str | None = None) -> None:
    if path is None:
        return
    if suffix and path.suffix.lower() != suffix:
        raise UsageError(f"{flag} {path}: expected a {suffix} file name")
    if path.is_dir():
        raise UsageError(f"{flag} {path}: is a folder")
    if not path.parent.is_dir():
        raise UsageError(f"{flag} {path}: the folder {path.parent} does not exist")


class _TqdmStages:
    """A tqdm bar on stderr per stage of ``run_bench``."""

    def __init__(self):
        self.stage, self.bar = None, None

    def __call__(self, stage: str, done: int, total: int) -> None:
        if stage != self.stage:
            self.close()
            unit = "run" if stage == "settings" else "px"
            self.stage, self.bar = stage, tqdm(total=total, desc=stage, unit=unit,
                                               file=sys.stderr, leave=True)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def run(args: argparse.Namespace) -> int:
    config = config_from(args)
    if args.plot is not None and args.no_reference:
        raise UsageError("--plot draws the error, which --no-reference does not measure")
    csv_path = args.csv or (args.json.with_suffix(".csv") if args.json else None)
    _check_output(args.json, "--json")
    _check_output(csv_path, "--csv")
    _check_output(args.plot, "--plot", ".png")
    if args.maps is not None:
        if args.no_reference:
            raise UsageError("--maps draws the error, which --no-reference does not measure")
        if args.maps.exists() and not args.maps.is_dir():
            raise UsageError(f"--maps {args.maps}: exists and is not a folder")
    if args.peer is not None:
        peers = [name for name, spec in TECHNIQUES.items() if spec.peer_conventions]
        if not set(peers) & set(config.techniques):
            raise UsageError(f"--peer times a peer in XeGTAO's conventions against "
                             f"{', '.join(peers)}: add it to --techniques")
        if not args.peer.is_file():
            raise UsageError(f"--peer {args.peer}: no such file")
    scene, frame = input_from(args)
    config = replace(config, radius=scene_settings(args, SSAOSettings(radius=config.radius),
                                                   scene).radius)
    config = within_scene_most(config, scene)
    if frame is not None:
        config = replace(config, size=frame.size)
    ctx = create_headless_context()
    bars = _TqdmStages()
    maps: list[Path] = []

    def write_maps(settings: SSAOSettings, visibility: np.ndarray, truth, covered) -> None:
        if args.maps is None or truth is None:
            return
        args.maps.mkdir(parents=True, exist_ok=True)
        if not maps:
            maps.append(write_png(args.maps / "truth_visibility.png",
                                  to_rgb8("visibility", truth, covered, 0.0, 1.0)))
        name = (f"error_{file_tag(settings)}{model_suffix(settings)}"
                f"{'_interleaved' if settings.interleave else ''}.png")
        maps.append(write_png(args.maps / name, error_rgb8(visibility - truth, covered)))

    try:
        with ctx:  # current for the run only (see run_render)
            result = run_bench(ctx, scene, config, progress=bars, on_visibility=write_maps,
                               peer=args.peer)
    finally:
        bars.close()
        ctx.release()
    what = "a replayed frame" if frame is not None else f"{scene.triangle_count} triangles"
    print(f"{scene.name}: {what}, {config.size[0]}x{config.size[1]}, "
          f"radius {config.radius:g}, {result.machine['gl_renderer']}")
    refs = result.references
    if refs:
        rt = refs["raytraced"]
        converged = "; ".join(f"{name} converged: {c['what']} {c['seconds']:.1f} s"
                              for name, c in refs["converged_by_technique"].items())
        if "source" in rt:
            truth = (f"the truth: the file's AO pass (radius {rt['radius']:g})"
                     if rt["present"] else "no truth (the file has no AO pass)")
        else:
            truth = (f"ray-traced {rt['rays']} rays {rt['seconds']:.1f} s ({rt['backend']}, "
                     f"{rt['rays_per_second'] / 1e6:.1f} M rays/s tracing, "
                     f"{rt['rays_per_second_overall'] / 1e6:.1f} M rays/s overall)")
        print(f"references: {converged}; {truth}")
    print(format_table(result))
    w = result.without_ssao
    if w:
        print(f"SSAO off, the final image alone: forward pass {w['forward_ms']:.1f} ms, "
              f"g-buffer and final passes {w['deferred_ms']:.1f} ms ({w['ratio']:.2f}x; "
              f"medians of {len(w['runs']['forward'])})")
    for line in anchor_lines(result):
        print(line)
    for line in peer_lines(result):
        print(line)
    written = []
    if args.json:
        write_json(result, args.json)
        write_csv(result, csv_path)
        written += [args.json, csv_path]
    elif args.csv:
        write_csv(result, csv_path)
        written.append(csv_path)
    if args.plot:
        write_plot(result, args.plot)
        written.append(args.plot)
    for path in written:
        print(f"wrote {path}")
    if maps:
        print(f"wrote {len(maps)} maps to {args.maps}")
    return 0
