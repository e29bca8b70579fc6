"""``ssao-inspector bench``: what accuracy costs in time, from the command line.

The command parses its flags into a ``BenchConfig`` (inspector/bench/config.py), runs the
bench engine (inspector/bench/run.py: ``run_bench``) under tqdm bars on stderr, prints
what it measured (inspector/bench/report.py, the table of inspector/results/bench_files.py)
and writes the JSON, CSV, plot and error maps asked for.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gl.context import create_headless_context
from gl.depth_normals import RECONSTRUCTIONS
from gl.peer import SET_UNIFORMS, unset_uniforms
from gl.ray_file import RAY_FILE_HELP, RayFileError, check_rays, read_rays
from gl.rays import MAX_RAYS
from gl.settings import SHARED, SSAOSettings
from gl.techniques import TECHNIQUES, file_tag, technique

from ..bench.config import (
    MAX_REFERENCE_RAYS,
    BenchConfig,
    axes_by_flag,
    model_suffix,
    takes_rays,
    within_scene_most,
)
from ..bench.report import anchor_lines, peer_lines, references_line, without_ssao_line
from ..bench.run import run_bench
from ..results.bench_files import format_table, write_csv, write_json, write_plot
from ..results.files import write_png
from ..results.pictures import error_rgb8, to_rgb8
from .args import (
    UsageError,
    add_frame_limit_argument,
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
    user_technique_from,
)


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
    flags = set()  # a user's shader takes the hemisphere's axes: each flag once
    for spec in TECHNIQUES.values():
        for axis in spec.bench_axes:
            if axis.flag in flags:
                continue
            flags.add(axis.flag)
            bench.add_argument(axis.flag, dest=axis.dest, default=None, metavar="A,B,...",
                               help=f"{axis.help} (default {axis.text(axis.default)})")
        c = spec.converged_reference
        if c.flag in flags:
            continue
        flags.add(c.flag)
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
    bench.add_argument("--shader", type=Path, metavar="FILE",
                       help="your own SSAO fragment shader: measured as a technique of its "
                       "own (named after the file) at the hemisphere's ray counts, beside "
                       "--techniques")
    bench.add_argument("--normals", type=parse_list(parse_reconstruction), default=(),
                       metavar="R,R,...",
                       help="also run every setting on normals rebuilt from the depth by "
                       f"these reconstructions ({', '.join(RECONSTRUCTIONS)}): a record "
                       "each, against the same references (what a frame with no normal "
                       "buffer costs)")
    bench.add_argument("--rays-file", type=Path, metavar="FILE",
                       help=f"{RAY_FILE_HELP}: the hemisphere pass and your shader run these "
                       "alone, in place of --rays and --distributions, against the same "
                       "references")
    add_frame_limit_argument(bench)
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
    user = user_technique_from(args)  # --shader FILE: its technique beside the chosen
    if user is not None and user not in chosen:
        chosen.append(user)
    grids = {}
    for dest, (spec, axis) in axes_by_flag().items():
        text = getattr(args, dest)
        if text is None:
            continue
        if spec.name not in chosen:
            raise UsageError(f"{axis.flag} is {spec.name}'s, which --techniques leaves out")
        try:
            grids[dest] = axis.parse(spec.parameters, text)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    rays, source = _rays_file(args, chosen, grids)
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
        values={k: v for k, v in values.items() if k in chosen}, converged=converged,
        rays=rays, rays_source=source,
        normals=("stored", *dict.fromkeys(args.normals)))


def parse_reconstruction(text: str) -> str:
    if text not in RECONSTRUCTIONS:
        raise argparse.ArgumentTypeError(f"unknown normal reconstruction {text!r} (expected "
                                         f"one of {', '.join(RECONSTRUCTIONS)})")
    return text


def _rays_file(args: argparse.Namespace, chosen: list[str], grids: dict):
    """The rays of --rays-file FILE as a tuple of (x, y, z) and the file's name, checked
    (their findings on stderr, one line each); (None, "") without it. UsageError for a
    file that is not N x 3 finite numbers, more rays than a chosen pass holds, --rays or
    --distributions beside it, or no chosen technique that takes rays."""
    if args.rays_file is None:
        return None, ""
    specs = [technique(name) for name in chosen if takes_rays(technique(name))]
    if not specs:
        raise UsageError(f"--rays-file gives rays to the hemisphere pass or your own shader, "
                         f"and --techniques {','.join(chosen)} has neither")
    for dest in ("rays", "distributions"):
        if dest in grids:
            raise UsageError(f"--{dest} with --rays-file: the file gives the rays")
    try:
        rays = read_rays(args.rays_file)
    except RayFileError as exc:
        raise UsageError(str(exc)) from None
    most = min(spec.user.max_rays if getattr(spec, "user", None) is not None
               and spec.user.max_rays else MAX_RAYS for spec in specs)
    check = check_rays(rays, most)
    if not check.within_count:
        raise UsageError(f"{args.rays_file}: {check.count} rays; the pass holds at most {most}")
    for finding in check.findings:
        print(f"note: {args.rays_file.name}: {finding}", file=sys.stderr)
    return tuple(tuple(float(v) for v in ray) for ray in rays), args.rays_file.name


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
        try:  # named before anything is timed: what the peer declares and the bench leaves
            unset = unset_uniforms(args.peer.read_text())
        except (OSError, UnicodeDecodeError) as exc:
            raise UsageError(f"--peer {args.peer}: cannot read it ({exc})") from None
        if unset:
            print(f"note: --peer {args.peer.name} declares {', '.join(unset)}, "
                  f"which the bench does not set: {'it stays' if len(unset) == 1 else 'they stay'}"
                  f" zero (it sets {', '.join(SET_UNIFORMS)})", file=sys.stderr)
    scene, frame = input_from(args)
    config = replace(config, radius=scene_settings(args, SSAOSettings(radius=config.radius),
                                                   scene).radius)
    config, notes = within_scene_most(config, scene)
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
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
    if result.references:
        print(references_line(result))
    print(format_table(result))
    if result.without_ssao:
        print(without_ssao_line(result))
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
