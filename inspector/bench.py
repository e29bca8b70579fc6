"""``ssao-inspector bench``: what accuracy costs in time.

For every (distribution, ray count) setting: the SSAO pass's wall time and the whole
frame's (medians of K runs, each pass timed between two ``ctx.finish()``: GL timer
queries are wrong on llvmpipe), and the error against two references computed once
(gl/truth.py): the converged screen-space result (sampling error alone) and a ray-traced
truth (the screen-space method's bias added). Written as JSON, CSV and a log-log plot.

``run_bench`` takes the GL context from its caller (one context per process) and a
``progress(stage, done, total)`` callback and ``cancel`` flag (gl.progress), so the
inspector can run it in a worker thread; the command line shows tqdm bars on stderr.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from gl.progress import Cancel, check_cancel
from gl.rays import DISTRIBUTIONS, MAX_RAYS
from gl.settings import SSAOSettings
from gl.truth import (
    CONVERGED_RAYS,
    REFERENCE_DISTRIBUTION,
    TRUTH_RAYS,
    OcclusionTracer,
    converged_visibility,
    error_stats,
    raytraced_visibility,
)

from .cli import UsageError, integer_argument, parse_radius, parse_rays, parse_size

DEFAULT_RAYS = (4, 8, 16, 32, 64, 128)
DEFAULT_SIZE = (320, 240)
DEFAULT_REPEAT = 5
MAX_REFERENCE_RAYS = 1 << 16

# (stage, done, total): stage is "converged reference", "ray-traced truth" or "settings"
StageProgress = Callable[[str, int, int], None]

# The fields the issue asks every record for, in this order; the rest follow.
RECORD_FIELDS = (
    "rays", "distribution", "radius", "cosine", "interpolate", "ssao_ms", "frame_ms",
    "rmse_converged", "rmse_raytraced", "bias_raytraced", "p99_raytraced",
)
EXTRA_FIELDS = (
    "interleave", "blur_ms", "pass_ms", "floor_ms", "floor_ratio", "seed", "bias_converged",
    "p99_converged", "max_converged", "max_raytraced",
    "pareto_converged", "pareto_raytraced",
)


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

    def __post_init__(self) -> None:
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
        return [
            SSAOSettings(radius=self.radius, ray_count=n, distribution=d, seed=self.seed,
                         cosine=self.cosine, interpolate=self.interpolate, interleave=i)
            for i in self.interleave for d in self.distributions for n in self.rays
        ]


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


def anchor_lines(result: dict) -> list[str]:
    """The published anchors at this run's size, each beside this run's SSAO pass."""
    size = tuple(result["size"])
    lines = []
    for anchor in (a for a in ANCHORS if a["size"] == size):
        for r in result["records"]:
            lines.append(
                f"{r['distribution']} {r['rays']} rays{' interleaved' if r['interleave'] else ''}"
                f": {r['ssao_ms']:.2f} ms on {result['machine']['gl_renderer']}; "
                f"{anchor['name']}: {anchor['ms']} ms on {anchor['device']}")
    return lines


def machine_info(ctx) -> dict:
    """What the timings were taken on: the GL renderer and the CPU."""
    from gl.context import describe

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


def pareto_front(points: list[tuple[float, float]]) -> list[bool]:
    """True for each (time, error) point that no other point beats on both (<= both,
    < one). NaN points are never on the front."""
    out = []
    for i, (t, e) in enumerate(points):
        if not (math.isfinite(t) and math.isfinite(e)):
            out.append(False)
            continue
        dominated = any(
            (t2 <= t and e2 <= e) and (t2 < t or e2 < e)
            for j, (t2, e2) in enumerate(points)
            if j != i and math.isfinite(t2) and math.isfinite(e2)
        )
        out.append(not dominated)
    return out


def _nan_to_none(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value


def run_bench(ctx, scene, config: BenchConfig, *, progress: StageProgress | None = None,
              cancel: Cancel | None = None) -> dict:
    """Time and measure every setting of ``config`` on ``scene`` with the caller's context.

    Returns the JSON-ready result: machine, scene, size, references, records (one per
    setting, RECORD_FIELDS first). Errors are over the covered pixels; they are None with
    ``config.references`` off.
    """
    from gl.pipeline import Pipeline
    from gl.reference import covered_pixels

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
        converged = raytraced = None
        if config.references:
            start = time.perf_counter()
            converged = converged_visibility(
                position, normal, projection, config.radius, config.cosine,
                config.interpolate, config.converged_rays, progress=stage("converged reference"),
                cancel=cancel,
            )
            converged_s = time.perf_counter() - start
            start = time.perf_counter()
            tracer = OcclusionTracer(scene.world_triangles())
            raytraced = raytraced_visibility(
                scene, pipeline.camera, position, normal, config.radius, config.truth_rays,
                config.cosine, tracer=tracer, progress=stage("ray-traced truth"), cancel=cancel,
            )
            raytraced_s = time.perf_counter() - start
            references = {
                "converged": {"rays": config.converged_rays,
                              "distribution": REFERENCE_DISTRIBUTION,
                              "interpolate": config.interpolate, "seconds": converged_s},
                "raytraced": {"rays": config.truth_rays, "distribution": REFERENCE_DISTRIBUTION,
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
            # what the final image is multiplied by: blurred when interleaved
            visibility = pipeline.read(pipeline.ambient_buffer())
            record = {
                "rays": s.ray_count, "distribution": s.distribution, "radius": s.radius,
                "cosine": s.cosine, "interpolate": s.interpolate, "interleave": s.interleave,
                "seed": s.seed, "ssao_ms_runs": [], "frame_ms_runs": [], "blur_ms_runs": [],
                "pass_runs": [], "floor_runs": [],
            }
            for name, ref in (("converged", converged), ("raytraced", raytraced)):
                if ref is None:
                    record.update({f"{k}_{name}": None for k in ("rmse", "bias", "p99", "max")})
                else:
                    record.update(error_stats(visibility, ref, mask).as_dict(f"_{name}"))
            records.append(record)
            done += 1
            if settings_progress is not None:
                settings_progress(done, steps)
        # Timed runs go round the settings K times rather than K times per setting: a
        # slow spell of a shared machine then spreads over all settings instead of
        # making one of them look slow; the median of each setting's K runs is kept.
        for _ in range(config.repeat):
            for s, record in zip(settings, records, strict=True):
                check_cancel(cancel)
                pipeline.settings = s
                report = pipeline.render(("final",), force=True)
                # the cost of the ambient term: the SSAO pass, plus its blur when interleaved
                blur = report.ms("blur") or 0.0
                record["ssao_ms_runs"].append(report.ms("ssao") + blur)
                record["blur_ms_runs"].append(blur)
                record["frame_ms_runs"].append(report.total_ms)
                # the SSAO pass against its fetch floor, back to back in the same run
                floor = pipeline.time_fetch_floor(1)
                record["pass_runs"] += floor["ssao"]
                record["floor_runs"] += floor["fetch_floor"]
                done += 1
                if settings_progress is not None:
                    settings_progress(done, steps)
        for record in records:
            record["ssao_ms"] = statistics.median(record["ssao_ms_runs"])
            record["frame_ms"] = statistics.median(record["frame_ms_runs"])
            record["blur_ms"] = statistics.median(record.pop("blur_ms_runs"))
            record["pass_ms"] = statistics.median(record.pop("pass_runs"))
            record["floor_ms"] = statistics.median(record.pop("floor_runs"))
            record["floor_ratio"] = record["pass_ms"] / record["floor_ms"]
        without_ssao = _time_without_ssao(pipeline, settings[0], config.repeat)
    finally:
        pipeline.release()
    for name in ("converged", "raytraced"):
        points = [(r["ssao_ms"], r[f"rmse_{name}"] if r[f"rmse_{name}"] is not None
                   else math.nan) for r in records]
        for r, on in zip(records, pareto_front(points), strict=True):
            r[f"pareto_{name}"] = on
    order = RECORD_FIELDS + EXTRA_FIELDS + ("ssao_ms_runs", "frame_ms_runs")
    records = [{k: _nan_to_none(r[k]) for k in order} for r in records]
    return {
        "machine": machine_info(ctx),
        "scene": {"name": scene.name, "path": str(scene.path) if scene.path else None,
                  "triangles": scene.triangle_count},
        "size": list(config.size),
        "config": {k: (list(v) if isinstance(v, tuple) else v)
                   for k, v in asdict(config).items()},
        "covered_pixels": int(mask.sum()),
        "references": references,
        "records": records,
        "without_ssao": without_ssao,
    }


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


# --- output ----------------------------------------------------------------------------

CSV_FIELDS = RECORD_FIELDS + EXTRA_FIELDS


def _json_safe(value):
    """NaN and infinities as null (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return _nan_to_none(value)


def write_json(result: dict, path: Path) -> None:
    from .cli import _write_atomic

    text = json.dumps(_json_safe(result), indent=2, allow_nan=False) + "\n"
    _write_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_csv(result: dict, path: Path) -> None:
    from .cli import _write_atomic

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
            writer.writeheader()
            for r in result["records"]:
                writer.writerow({k: "" if r[k] is None else r[k] for k in CSV_FIELDS})

    _write_atomic(path, write)


def write_plot(result: dict, path: Path) -> None:
    from .cli import _write_atomic
    from .plot import Series, loglog_panels

    panels = []
    for name, title in (("converged", "sampling error: RMSE vs the converged SSAO"),
                        ("raytraced", "total error: RMSE vs the ray-traced truth")):
        series = []
        lines = dict.fromkeys((r["distribution"], r["interleave"]) for r in result["records"])
        for d, interleaved in lines:
            rows = sorted((r for r in result["records"]
                           if (r["distribution"], r["interleave"]) == (d, interleaved)),
                          key=lambda r: r["rays"])
            series.append(Series(
                label=f"{d} interleaved" if interleaved else d,
                x=[r["ssao_ms"] for r in rows],
                y=[r[f"rmse_{name}"] for r in rows],
                tags=[str(r["rays"]) for r in rows],
                front=[r[f"pareto_{name}"] for r in rows],
            ))
        panels.append((title, series))
    w, h = result["size"]
    m = result["machine"]
    caption = (f"{result['scene']['name']}, {w}x{h}, radius {result['records'][0]['radius']:g}; "
               f"SSAO pass ms (median of {result['config']['repeat']}) on {m['gl_renderer']}; "
               "labels: ray count; ringed: Pareto front")
    image = loglog_panels(panels, "SSAO [ms]: the pass, plus its blur when interleaved",
                          "RMSE of visibility", caption)
    _write_atomic(path, lambda tmp: image.save(tmp, format="PNG"))


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_table(result: dict) -> str:
    head = (f"{'distribution':<12} {'il':>2} {'rays':>4} {'ssao ms':>8} {'frame ms':>9} "
            f"{'/floor':>6} {'rmse conv':>9} {'rmse rt':>8} {'bias rt':>8} {'p99 rt':>7}  front")
    lines = [head]
    for r in result["records"]:
        front = "".join(flag for flag, key in (("c", "pareto_converged"),
                                               ("r", "pareto_raytraced")) if r[key])
        lines.append(
            f"{r['distribution']:<12} {'y' if r['interleave'] else 'n':>2} {r['rays']:>4} "
            f"{r['ssao_ms']:>8.2f} {r['frame_ms']:>9.2f} {r['floor_ratio']:>6.2f} "
            f"{_fmt(r['rmse_converged'], '9.4f')} {_fmt(r['rmse_raytraced'], '8.4f')} "
            f"{_fmt(r['bias_raytraced'], '+8.4f')} {_fmt(r['p99_raytraced'], '7.4f')}  {front}"
        )
    return "\n".join(lines)


# --- command line ------------------------------------------------------------------------

def _parse_list(item):
    def parse(text: str) -> tuple:
        parts = [p.strip() for p in text.split(",")]
        if not parts or any(not p for p in parts):
            raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
        return tuple(dict.fromkeys(item(p) for p in parts))

    return parse


def _parse_distribution(text: str) -> str:
    if text not in DISTRIBUTIONS:
        raise argparse.ArgumentTypeError(
            f"unknown ray distribution {text!r} (expected one of {', '.join(DISTRIBUTIONS)})"
        )
    return text


def add_bench_parser(sub) -> argparse.ArgumentParser:
    """The ``bench`` subcommand's arguments (called from cli.build_parser)."""
    defaults = BenchConfig()
    bench = sub.add_parser("bench", help="time every setting and measure its error")
    bench.add_argument("scene", nargs="?", help="a scene file (.toml) or a mesh file; "
                       "default: the built-in default scene")
    bench.add_argument("--size", type=parse_size, default=defaults.size, metavar="WxH",
                       help="default 320x240")
    bench.add_argument("--rays", type=_parse_list(parse_rays), default=defaults.rays,
                       metavar="N,N,...", help="ray counts (default 4,8,16,32,64,128)")
    bench.add_argument("--distributions", type=_parse_list(_parse_distribution),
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
        from tqdm import tqdm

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


def run_bench_command(args: argparse.Namespace) -> int:
    from gl.context import create_headless_context
    from gl.scene import load_scene

    config = BenchConfig(
        size=args.size, rays=args.rays, distributions=args.distributions, radius=args.radius,
        repeat=args.repeat, cosine=not args.no_cosine, interpolate=args.interpolate,
        interleave={"off": (False,), "on": (True,), "both": (False, True)}[args.interleave],
        seed=args.seed, references=not args.no_reference, truth_rays=args.truth_rays,
        converged_rays=args.converged_rays,
    )
    if args.plot is not None and args.no_reference:
        raise UsageError("--plot draws the error, which --no-reference does not measure")
    csv_path = args.csv or (args.json.with_suffix(".csv") if args.json else None)
    _check_output(args.json, "--json")
    _check_output(csv_path, "--csv")
    _check_output(args.plot, "--plot", ".png")
    scene = load_scene(args.scene)
    ctx = create_headless_context()
    bars = _TqdmStages()
    try:
        with ctx:  # current for the run only (see run_render)
            result = run_bench(ctx, scene, config, progress=bars)
    finally:
        bars.close()
        ctx.release()
    print(f"{scene.name}: {scene.triangle_count} triangles, {config.size[0]}x{config.size[1]}, "
          f"radius {config.radius:g}, {result['machine']['gl_renderer']}")
    refs = result["references"]
    if refs:
        rt = refs["raytraced"]
        print(f"references: converged {refs['converged']['rays']} rays "
              f"{refs['converged']['seconds']:.1f} s; ray-traced {rt['rays']} rays "
              f"{rt['seconds']:.1f} s ({rt['backend']}, {rt['rays_per_second'] / 1e6:.1f} M "
              f"rays/s tracing, {rt['rays_per_second_overall'] / 1e6:.1f} M rays/s overall)")
    print(format_table(result))
    w = result["without_ssao"]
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
