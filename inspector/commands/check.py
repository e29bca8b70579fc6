"""``ssao-inspector check FILE|DIR ... [--rays-file F] [--json OUT] [--csv OUT]``: the user's
SSAO shader (a student's ``ssao.fp``, an engine's pass) through the probes of
gl/user/probes.py, each printed PASS or FAIL with its pixel, the expected and the obtained
value. Exit status 0 when every probe of every shader passes, 1 when any fails, 2 on bad
input (a file that is not a fragment shader of either contract, a bad ray file).

Each shader runs in a process of its own, as many at once as there are cores, so that one
that never finishes (llvmpipe has no watchdog) is stopped after ``--timeout`` seconds and
named, and the others still run. Several shaders (or a folder of them: a class's
submissions) give one table, a row per shader and a column per probe."""

from __future__ import annotations

import argparse
import csv
import io
import json
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np

from gl.ray_file import RAY_FILE_HELP, RayFileError, check_rays, read_rays
from gl.rays import hemisphere_rays
from gl.user.probes import ABOUT, PROBE_IDS
from gl.user.shader import UserShaderError, read_user_shader

from ..results.files import write_text
from .args import UsageError

SUFFIXES = (".fp", ".frag", ".glsl", ".fs")  # what a folder's shaders are called
DEFAULT_RAYS = 50  # the framework's start: half of its MAX_RAYS, random unit rays
DEFAULT_RADIUS = 0.1
DEFAULT_TIMEOUT = 60.0


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("check", help="probe your own SSAO shader: PASS or FAIL per probe",
                       description=__doc__.splitlines()[0])
    p.add_argument("shaders", nargs="+", type=Path, metavar="FILE|DIR",
                   help="fragment shaders (the assignment's ssao.fp, or an engine's pass, "
                        "#version 330+), or folders of them (*.fp, *.frag, *.glsl, *.fs)")
    p.add_argument("--rays-file", type=Path, metavar="FILE", help=RAY_FILE_HELP)
    p.add_argument("--radius", type=float, default=DEFAULT_RADIUS,
                   help="the sample radius of the whole-frame probes, scene units "
                        f"(default {DEFAULT_RADIUS})")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the results as JSON")
    p.add_argument("--csv", type=Path, metavar="OUT",
                   help="write a table: a row per shader, a column per probe")
    p.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                   help="stop a shader that takes longer than this in all (default "
                        f"{DEFAULT_TIMEOUT:g} s)")
    return p


def shader_files(paths: list[Path]) -> list[Path]:
    """The files named, and each folder's shaders, its subfolders' included (sorted);
    UsageError for a path that does not exist or a folder with none."""
    out = []
    for path in paths:
        if path.is_dir():
            # its subfolders' too: a class's submissions are a folder per student
            found = sorted(p for p in path.rglob("*") if p.suffix.lower() in SUFFIXES
                           and p.is_file())
            if not found:
                raise UsageError(f"{path}: a folder with no shaders in it "
                                 f"({', '.join('*' + s for s in SUFFIXES)})")
            out += found
        elif path.exists():
            out.append(path)
        else:
            raise UsageError(f"{path}: no such file or folder")
    return out


def _check_one(path: str, rays: np.ndarray, radius: float, queue) -> None:
    """In a process of its own: the shader's record, or its one-line error, on ``queue``."""
    try:
        from gl.context import create_headless_context
        from gl.user.probes import check_shader

        shader = read_user_shader(path)
        ctx = create_headless_context()
        results = check_shader(ctx, shader, rays, radius)
        queue.put({"shader": path, "contract": shader.contract, "notes": shader.notes(),
                   "max_rays": shader.max_rays,
                   "probes": [r.as_json() for r in results],
                   "lines": [r.line() for r in results]})
    except UserShaderError as exc:
        queue.put({"shader": path, "error": str(exc)})
    except Exception as exc:  # an engine failure: named, not a traceback
        queue.put({"shader": path, "error": f"{path}: {type(exc).__name__}: {exc}"})


def run_checks(files: list[Path], rays: np.ndarray, radius: float, timeout: float,
               workers: int | None = None) -> list[dict]:
    """One record per file, in their order: each checked in a process of its own, at most
    ``workers`` at once; one that takes longer than ``timeout`` seconds is stopped."""
    ctx = multiprocessing.get_context("spawn")
    workers = workers or max(1, min(len(files), os.cpu_count() or 1))
    pending = list(enumerate(files))
    running: dict[int, tuple] = {}
    records: dict[int, dict] = {}
    while pending or running:
        while pending and len(running) < workers:
            i, path = pending.pop(0)
            queue = ctx.Queue()
            process = ctx.Process(target=_check_one, args=(str(path), rays, radius, queue),
                                  daemon=True)
            process.start()
            running[i] = (process, queue, time.monotonic(), path)
        for i, (process, queue, started, path) in list(running.items()):
            if not queue.empty():
                records[i] = queue.get()
                process.join(5)
            elif not process.is_alive():
                records[i] = {"shader": str(path),
                              "error": f"{path}: the check stopped (exit status "
                                       f"{process.exitcode}) before it finished"}
            elif time.monotonic() - started > timeout:
                process.kill()
                process.join(5)
                records[i] = {"shader": str(path), "timed_out": True,
                              "error": f"{path}: did not finish within {timeout:g} s (a loop "
                                       "that never ends?): stopped"}
            else:
                continue
            del running[i]
        time.sleep(0.02)
    return [records[i] for i in range(len(files))]


def rays_record(rays: np.ndarray, max_rays: int | None, source: str) -> dict:
    check = check_rays(rays, max_rays)
    out = check.as_json()
    out["source"] = source
    return out


def table_csv(records: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["shader", "contract", "passed", *PROBE_IDS])
    for record in records:
        if "error" in record:
            writer.writerow([record["shader"], "", "error", *[""] * len(PROBE_IDS)])
            continue
        verdict = {p["id"]: "PASS" if p["passed"] else "FAIL" for p in record["probes"]}
        writer.writerow([record["shader"], record["contract"],
                         sum(v == "PASS" for v in verdict.values()),
                         *[verdict.get(pid, "") for pid in PROBE_IDS]])
    return buffer.getvalue()


def run(args: argparse.Namespace) -> int:
    files = shader_files(args.shaders)
    if not args.radius > 0:
        raise UsageError(f"--radius must be above 0, got {args.radius}")
    # the shaders are read here first: a file that is not a shader of either contract is
    # bad input (exit 2) when it is the only one, a row of the table among several
    readable = {}
    for path in files:
        try:
            readable[path] = read_user_shader(path)
        except UserShaderError as exc:
            if len(files) == 1:
                raise UsageError(str(exc)) from None
    if args.rays_file is not None:
        try:
            rays = read_rays(args.rays_file)
        except RayFileError as exc:
            raise UsageError(str(exc)) from None
        source = str(args.rays_file)
    else:
        rays = hemisphere_rays(DEFAULT_RAYS, "uniform", seed=0)
        source = f"{DEFAULT_RAYS} uniform random unit rays (seed 0)"
    records = run_checks(files, rays, args.radius, args.timeout)
    failed = False
    for record in records:
        print(f"== {record['shader']}" + (f" ({record['contract']} contract)"
                                          if "contract" in record else ""))
        if "error" in record:
            print(f"error: {record['error'].splitlines()[0]}")
            for line in record["error"].splitlines()[1:]:
                print(f"error: {line}")
            failed = True
            continue
        shader = readable[Path(record["shader"])]
        probes, max_rays = record.pop("probes"), record.pop("max_rays")
        record["rays"] = rays_record(rays, shader.max_rays, source)
        record["max_rays"] = max_rays
        record["probes"] = probes  # after the rays, as the documentation shows it
        for note in record.pop("notes"):
            print(f"note: {note}")
        for finding in record["rays"]["findings"]:
            print(f"rays: {finding}")
        for line in record.pop("lines"):
            print(line)
        passed = sum(p["passed"] for p in record["probes"])
        print(f"{passed} of {len(record['probes'])} probes pass")
        failed |= passed < len(record["probes"])
    if len(records) > 1:
        print(table_csv(records).rstrip())
    if args.json is not None:
        document = records[0] if len(records) == 1 else records
        write_text(args.json, json.dumps(document, indent=2) + "\n")
        print(f"wrote {args.json}")
    if args.csv is not None:
        write_text(args.csv, table_csv(records))
        print(f"wrote {args.csv}")
    if all("error" in r and len(files) == 1 for r in records) and \
            any(r.get("timed_out") for r in records):
        return 2  # the one shader never finished: bad input
    return 1 if failed else 0


__all__ = ["ABOUT", "add_parser", "run", "run_checks", "shader_files"]
