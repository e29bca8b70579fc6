"""``ssao-inspector bench``: what accuracy costs in time.

For every (distribution, ray count) setting: the SSAO pass's wall time and the whole
frame's (medians of K runs, each pass timed between two ``ctx.finish()``: GL timer
queries are wrong on llvmpipe), the AO pass against its fetch floor, and the error
against two references computed once (gl/references.py): the converged screen-space
result (sampling error alone) and a ray-traced truth (the screen-space method's bias
added). Written as JSON, CSV and a log-log plot (inspector/results/bench_files.py).

``run_bench`` takes the GL context from its caller (one context per process) and a
``progress(stage, done, total)`` callback and ``cancel`` flag (gl.progress), so that it can
run in a worker thread; the command line shows tqdm bars on stderr.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gl.context import create_headless_context, describe
from gl.estimate import covered_pixels
from gl.floor import time_against_floor
from gl.pipeline import Pipeline
from gl.progress import Cancel, check_cancel
from gl.rays import DISTRIBUTIONS, MAX_RAYS
from gl.references import (
    TRUTH_DISTRIBUTION,
    TRUTH_RAYS,
    OcclusionTracer,
    converged_reference,
    error_stats,
    raytraced_visibility,
)
from gl.scene.loading import load_scene
from gl.settings import SSAOSettings
from gl.slices import MAX_SLICES, MAX_STEPS
from gl.techniques import technique

from ..results.bench_files import format_table, write_csv, write_json, write_plot
from ..results.records import BenchRecord, BenchResult, mark_pareto
from .args import (
    UsageError,
    add_scene_argument,
    integer_argument,
    parse_distribution,
    parse_gtao_setting,
    parse_list,
    parse_radius,
    parse_rays,
    parse_size,
    parse_technique,
)

DEFAULT_RAYS = (4, 8, 16, 32, 64, 128)
DEFAULT_TECHNIQUES = ("hemisphere", "gtao")
# slices x steps: 4 to 256 depth samples a pixel, as the default ray counts span
DEFAULT_GTAO_SETTINGS = ((1, 2), (2, 4), (4, 8), (8, 16))
DEFAULT_SIZE = (320, 240)
DEFAULT_REPEAT = 5
MAX_REFERENCE_RAYS = 1 << 16
CONVERGED_RAYS = technique(SSAOSettings().technique).converged_quality

# (stage, done, total): stage is "converged reference (<technique>)", "ray-traced truth"
# or "settings"
StageProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class BenchConfig:
    size: tuple[int, int] = DEFAULT_SIZE
    rays: tuple[int, ...] = DEFAULT_RAYS
    distributions: tuple[str, ...] = DISTRIBUTIONS
    radius: float = SSAOSettings().radius
    repeat: int = DEFAULT_REPEAT
    cosine: bool = True
    interpolate: bool = False
    interleave: tuple[bool, ...] = (False, True)
    seed: int = 0
    references: bool = True
    truth_rays: int = TRUTH_RAYS
    converged_rays: int = CONVERGED_RAYS
    techniques: tuple[str, ...] = DEFAULT_TECHNIQUES
    gtao_settings: tuple[tuple[int, int], ...] = DEFAULT_GTAO_SETTINGS  # (slices, steps)
    gtao_converged: int = technique("gtao").converged_quality  # slices = steps

    def __post_init__(self) -> None:
        if not self.techniques:
            raise ValueError("the bench needs at least one technique")
        for name in self.techniques:
            technique(name)  # ValueError naming the known ones
        for slices, steps in self.gtao_settings:
            if not (1 <= slices <= MAX_SLICES and 1 <= steps <= MAX_STEPS):
                raise ValueError(f"GTAO settings must be slices x steps within "
                                 f"{MAX_SLICES}x{MAX_STEPS}, got {slices}x{steps}")
        if "gtao" in self.techniques and not self.gtao_settings:
            raise ValueError("GTAO needs at least one slices x steps setting")
        for n in self.rays:
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_RAYS:
                raise ValueError(f"ray counts must be integers from 1 to {MAX_RAYS}, got {n!r}")
        if not self.rays or not self.distributions:
            raise ValueError("the bench needs at least one ray count and one distribution")
        if not self.interleave:
            raise ValueError("the bench needs interleaving off, on or both")
        for d in self.distributions:
            if d not in DISTRIBUTIONS:
                raise ValueError(
                    f"unknown ray distribution {d!r} (expected one of {', '.join(DISTRIBUTIONS)})"
                )
        if not (isinstance(self.repeat, int) and self.repeat >= 1):
            raise ValueError(f"--repeat must be a positive integer, got {self.repeat!r}")
        for name in ("truth_rays", "converged_rays"):
            n = getattr(self, name)
            if not (isinstance(n, int) and 1 <= n <= MAX_REFERENCE_RAYS):
                raise ValueError(f"{name} must be between 1 and {MAX_REFERENCE_RAYS}, got {n!r}")
        SSAOSettings(radius=self.radius)  # the same radius checks as everywhere else

    def settings(self) -> list[SSAOSettings]:
        return bench_settings(SSAOSettings(radius=self.radius, seed=self.seed,
                                           cosine=self.cosine, interpolate=self.interpolate),
                              self.rays, self.distributions, self.interleave,
                              self.techniques, self.gtao_settings)

    def converged_quality(self, name: str) -> int:
        """The sample count of technique ``name``'s converged reference."""
        return self.converged_rays if name == "hemisphere" else self.gtao_converged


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
                f"{r.label} {r.rays} rays: {r.ssao_ms:.2f} ms on "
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


def bench_settings(base: SSAOSettings, rays, distributions, interleave,
                   techniques=("hemisphere",), gtao_settings=()) -> list[SSAOSettings]:
    """The bench's grid of settings around ``base`` (its radius, weighting, depth lookup
    and seed), in the order the bench measures and lists them: for the hemisphere
    technique every ray count of every distribution, for GTAO every slices x steps, each
    plain and/or interleaved (GTAO's interleaving turns its slices per pixel)."""
    out = []
    for i in interleave:
        if "hemisphere" in techniques:
            out += [replace(base, enabled=True, technique="hemisphere", ray_count=n,
                            distribution=d, interleave=i) for d in distributions for n in rays]
        if "gtao" in techniques:
            out += [replace(base, enabled=True, technique="gtao", slices=sl, steps=st,
                            interleave=i) for sl, st in gtao_settings]
    return out


def run_bench(ctx, scene, config: BenchConfig, *, progress: StageProgress | None = None,
              cancel: Cancel | None = None) -> BenchResult:
    """Time and measure every setting of ``config`` on ``scene`` with the caller's context.

    Errors are over the covered pixels; records have none with ``config.references`` off.
    """
    def stage(name: str):
        return None if progress is None else (lambda done, total: progress(name, done, total))

    settings = config.settings()
    pipeline = Pipeline(ctx, scene, settings[0], config.size)
    try:
        pipeline.render(("final",), force=True)
        position, normal = pipeline.read("position"), pipeline.read("normal")
        projection = pipeline.last_frame.projection
        mask = covered_pixels(position, normal)
        references = None
        converged, raytraced = {}, None
        if config.references:
            by_technique = {}
            for name in dict.fromkeys(s.technique for s in settings):
                first = next(s for s in settings if s.technique == name)
                start = time.perf_counter()
                converged[name] = converged_reference(
                    position, normal, projection, first, config.converged_quality(name),
                    progress=stage(f"converged reference ({name})"), cancel=cancel)
                by_technique[name] = {"quality": config.converged_quality(name),
                                      "what": technique(name).quality_text(
                                          config.converged_quality(name)),
                                      "seconds": time.perf_counter() - start}
            start = time.perf_counter()
            tracer = OcclusionTracer(scene.world_triangles())
            raytraced = raytraced_visibility(
                scene, pipeline.camera, position, normal, config.radius, config.truth_rays,
                config.cosine, tracer=tracer, progress=stage("ray-traced truth"), cancel=cancel,
            )
            raytraced_s = time.perf_counter() - start
            first = next(iter(by_technique))
            references = {
                # the first technique's, as files before GTAO had it
                "converged": {"rays": config.converged_quality(first),
                              "distribution": TRUTH_DISTRIBUTION,
                              "interpolate": config.interpolate,
                              "seconds": by_technique[first]["seconds"]},
                "converged_by_technique": by_technique,
                "raytraced": {"rays": config.truth_rays, "distribution": TRUTH_DISTRIBUTION,
                              "backend": tracer.backend, "seconds": raytraced_s,
                              "rays_cast": tracer.rays_cast,
                              "rays_per_second": tracer.rays_per_second,
                              "rays_per_second_overall": tracer.rays_cast / raytraced_s},
            }
        records = []
        settings_progress = stage("settings")
        steps, done = len(settings) * (1 + config.repeat), 0
        for s in settings:  # untimed: the warm-up run, whose visibility gives the errors
            check_cancel(cancel)
            pipeline.settings = s
            pipeline.render(("final",), force=True)
            visibility = pipeline.read(pipeline.ambient_buffer())
            record = BenchRecord.of(s)
            for name, ref in (("converged", converged.get(s.technique)),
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
        without_ssao = _time_without_ssao(pipeline, settings[0], config.repeat)
    finally:
        pipeline.release()
    mark_pareto(records)
    return BenchResult(
        machine=machine_info(ctx),
        scene={"name": scene.name, "path": str(scene.path) if scene.path else None,
               "triangles": scene.triangle_count},
        size=tuple(config.size),
        config={k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(config).items()},
        covered_pixels=int(mask.sum()),
        references=references,
        records=records,
        without_ssao=without_ssao,
    )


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
    """The ``bench`` subcommand's arguments."""
    defaults = BenchConfig()
    bench = sub.add_parser("bench", help="time every setting and measure its error")
    add_scene_argument(bench)
    bench.add_argument("--size", type=parse_size, default=defaults.size, metavar="WxH",
                       help="default 320x240")
    bench.add_argument("--rays", type=parse_list(parse_rays), default=defaults.rays,
                       metavar="N,N,...", help="ray counts (default 4,8,16,32,64,128)")
    bench.add_argument("--distributions", type=parse_list(parse_distribution),
                       default=defaults.distributions, metavar="D,D,...",
                       help=f"ray distributions (default {','.join(DISTRIBUTIONS)})")
    bench.add_argument("--radius", type=parse_radius, default=defaults.radius, metavar="R",
                       help=f"hemisphere radius in scene units (default {defaults.radius})")
    bench.add_argument("--repeat", type=integer_argument("--repeat"), default=defaults.repeat,
                       metavar="K",
                       help=f"timed runs per setting; the median is kept (default "
                       f"{defaults.repeat})")
    bench.add_argument("--seed", type=int, default=defaults.seed,
                       help="seed of the uniform (random) rays")
    bench.add_argument("--no-cosine", action="store_true", help="unweighted: 1 - blocked/N")
    bench.add_argument("--interpolate", action="store_true",
                       help="read the position buffer with linear filtering in the SSAO pass")
    bench.add_argument("--interleave", choices=("off", "on", "both"), default="both",
                       help="interleaved SSAO (4x4 ray rotation and a depth-aware blur): "
                            "off, on, or both as separate records (default)")
    bench.add_argument("--techniques", type=parse_list(parse_technique),
                       default=defaults.techniques, metavar="T,T,...",
                       help=f"AO techniques (default {','.join(defaults.techniques)})")
    bench.add_argument("--gtao-settings", type=parse_list(parse_gtao_setting),
                       default=defaults.gtao_settings, metavar="SxK,...",
                       help="GTAO slices x steps (default "
                       f"{','.join(f'{a}x{b}' for a, b in defaults.gtao_settings)})")
    bench.add_argument("--json", type=Path, metavar="FILE",
                       help="write the results as JSON, and as CSV next to it")
    bench.add_argument("--csv", type=Path, metavar="FILE",
                       help="where the CSV goes (default: the JSON file with .csv)")
    bench.add_argument("--plot", type=Path, metavar="FILE.png",
                       help="error against milliseconds, log-log, one line per distribution")
    bench.add_argument("--no-reference", action="store_true",
                       help="skip both references: only time the settings")
    bench.add_argument("--truth-rays",
                       type=integer_argument("--truth-rays", 1, MAX_REFERENCE_RAYS),
                       default=defaults.truth_rays,
                       metavar="K", help=f"rays per pixel of the ray-traced truth "
                       f"(default {defaults.truth_rays})")
    bench.add_argument("--converged-rays",
                       type=integer_argument("--converged-rays", 1, MAX_REFERENCE_RAYS),
                       default=defaults.converged_rays, metavar="N",
                       help=f"rays per pixel of the converged screen-space reference "
                       f"(default {defaults.converged_rays})")
    return bench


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
    config = BenchConfig(
        size=args.size, rays=args.rays, distributions=args.distributions, radius=args.radius,
        repeat=args.repeat, cosine=not args.no_cosine, interpolate=args.interpolate,
        interleave={"off": (False,), "on": (True,), "both": (False, True)}[args.interleave],
        seed=args.seed, references=not args.no_reference, truth_rays=args.truth_rays,
        converged_rays=args.converged_rays, techniques=args.techniques,
        gtao_settings=args.gtao_settings,
    )
    if args.plot is not None and args.no_reference:
        raise UsageError("--plot draws the error, which --no-reference does not measure")
    csv_path = args.csv or (args.json.with_suffix(".csv") if args.json else None)
    _check_output(args.json, "--json")
    _check_output(csv_path, "--csv")
    _check_output(args.plot, "--plot", ".png")
    scene = load_scene(args.scene, args.up)
    ctx = create_headless_context()
    bars = _TqdmStages()
    try:
        with ctx:  # current for the run only (see run_render)
            result = run_bench(ctx, scene, config, progress=bars)
    finally:
        bars.close()
        ctx.release()
    print(f"{scene.name}: {scene.triangle_count} triangles, {config.size[0]}x{config.size[1]}, "
          f"radius {config.radius:g}, {result.machine['gl_renderer']}")
    refs = result.references
    if refs:
        rt = refs["raytraced"]
        converged = "; ".join(f"{name} converged: {c['what']} {c['seconds']:.1f} s"
                              for name, c in refs["converged_by_technique"].items())
        print(f"references: {converged}; ray-traced {rt['rays']} rays "
              f"{rt['seconds']:.1f} s ({rt['backend']}, {rt['rays_per_second'] / 1e6:.1f} M "
              f"rays/s tracing, {rt['rays_per_second_overall'] / 1e6:.1f} M rays/s overall)")
    print(format_table(result))
    w = result.without_ssao
    print(f"SSAO off, the final image alone: forward pass {w['forward_ms']:.1f} ms, g-buffer "
          f"and final passes {w['deferred_ms']:.1f} ms ({w['ratio']:.2f}x; medians of "
          f"{len(w['runs']['forward'])})")
    for line in anchor_lines(result):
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
    return 0
