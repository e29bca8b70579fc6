"""The bench's run: what accuracy costs in time, on one GL context.

For every setting of ``BenchConfig``'s grid (inspector/bench/config.py): the AO pass's wall
time and the whole frame's (medians of K runs, each pass timed between two
``ctx.finish()``: GL timer queries are wrong on llvmpipe), the AO pass against its fetch
floor, and the error against two references computed once (gl/references.py): each
technique's converged result (sampling error alone) and a ray-traced truth (the
screen-space method's bias added), or a replayed frame's own AO pass.

``run_bench`` takes the GL context from its caller (one context per process), a
``progress(stage, done, total)`` callback and a ``cancel`` flag (gl.progress), so that it
runs in the window's worker thread as well as under the command line's tqdm bars. Its
jobs are functions of their own: the references (``converged_references``,
``reference_truth``), the warm-up that measures the errors (``measure_errors``), the timed
runs (``time_settings``), the SSAO-off paths (``time_without_ssao``) and the peer
(``time_peer``).
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from gl.capture import Capture
from gl.context import describe
from gl.depth_normals import rebuilt_normals
from gl.estimate import covered_pixels
from gl.floor import time_against_floor
from gl.peer import Peer, peer_agreement, time_against_peer
from gl.pipeline import Pipeline
from gl.progress import Cancel, check_cancel
from gl.references import (
    TRUTH_DISTRIBUTION,
    OcclusionTracer,
    converged_reference,
    error_stats,
    raytraced_visibility,
)
from gl.settings import SSAOSettings
from gl.techniques import technique

from ..results.records import BenchRecord, BenchResult, mark_pareto
from .config import BenchConfig, converged_key, model_text, takes_rays

# (stage, done, total): stage is "converged reference (<technique>)", "ray-traced truth"
# or "settings"
StageProgress = Callable[[str, int, int], None]


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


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
        "cpu": cpu_name(),
        "cpu_count": os.cpu_count(),
        "lp_num_threads": os.environ.get("LP_NUM_THREADS"),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "embreex": embree,
    }


@dataclass(frozen=True)
class GBuffer:
    """What the references and the errors are computed on: the frame's eye-space position
    and normal, its projection and its covered pixels (``gl.estimate.covered_pixels``)."""

    position: np.ndarray
    normal: np.ndarray
    projection: np.ndarray
    mask: np.ndarray


def read_gbuffer(pipeline: Pipeline) -> GBuffer:
    pipeline.render(("final",), force=True)
    position, normal = pipeline.read("position"), pipeline.read("normal")
    return GBuffer(position, normal, pipeline.last_frame.projection,
                   covered_pixels(position, normal))


class _Stages:
    """``progress`` as one callback per stage; the settings' stage counted in steps (each
    setting's warm-up and each of its timed runs)."""

    def __init__(self, progress: StageProgress | None, steps: int):
        self.progress, self.steps, self.done = progress, steps, 0

    def stage(self, name: str):
        progress = self.progress
        return None if progress is None else (lambda done, total: progress(name, done, total))

    def step(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress("settings", self.done, self.steps)


def converged_references(g: GBuffer, settings: list[SSAOSettings], config: BenchConfig,
                         stages: _Stages, cancel: Cancel | None) -> tuple[dict, dict]:
    """One converged reference per technique and model values (a bias, a thickness: what
    its limit depends on), shared by the settings that have them: the references by
    ``converged_key``, and what each is (its technique, quality, text, seconds) by its
    name (``model_text``)."""
    converged, by_technique = {}, {}
    firsts: dict[tuple, SSAOSettings] = {}
    for s in settings:
        firsts.setdefault(converged_key(s), s)
    for key, first in firsts.items():
        name = first.technique
        start = time.perf_counter()
        quality = config.converged_quality(name)
        converged[key] = converged_reference(
            g.position, g.normal, g.projection, first, quality,
            progress=stages.stage(f"converged reference ({model_text(first)})"),
            cancel=cancel)
        by_technique[model_text(first)] = {
            "technique": name, "quality": quality,
            "what": technique(name).converged_text(quality),
            "seconds": time.perf_counter() - start}
    return converged, by_technique


def reference_truth(pipeline: Pipeline, scene, g: GBuffer, config: BenchConfig,
                    stages: _Stages, cancel: Cancel | None) -> tuple[np.ndarray | None, dict]:
    """The truth the settings are measured against, and what it is: the ray-traced
    visibility of the scene's triangles, or a replayed frame's own AO pass (the other
    renderer's; None where the file has none)."""
    frame = scene.replay
    if frame is not None:
        return frame.truth, {"source": str(frame.path), "radius": frame.truth_radius,
                             "present": frame.truth is not None}
    start = time.perf_counter()
    tracer = OcclusionTracer.for_scene(scene)
    raytraced = raytraced_visibility(
        scene, pipeline.camera, g.position, g.normal, config.radius,
        config.truth_rays, config.cosine, tracer=tracer,
        progress=stages.stage("ray-traced truth"), cancel=cancel)
    truth = {"rays": config.truth_rays, "distribution": TRUTH_DISTRIBUTION,
             "backend": tracer.backend,
             "seconds": time.perf_counter() - start,
             "rays_cast": tracer.rays_cast,
             "rays_per_second": tracer.rays_per_second}
    truth["rays_per_second_overall"] = tracer.rays_cast / truth["seconds"]
    return raytraced, truth


def measure_errors(pipeline: Pipeline, settings: list[SSAOSettings], converged: dict,
                   raytraced: np.ndarray | None, mask: np.ndarray, stages: _Stages,
                   cancel: Cancel | None, on_visibility) -> list[BenchRecord]:
    """Each setting's untimed warm-up run, whose visibility (as the final image is
    multiplied by it) gives its errors against the references: a record each."""
    records = []
    for s in settings:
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
        stages.step()
    return records


def name_own_rays(record: BenchRecord, spec, source: str) -> None:
    """A record of the user's own rays (bench --rays-file) says so: its line is the
    technique's with the file's name, its distribution the file (no seed draws them)."""
    if takes_rays(spec):
        record.distribution = f"{spec.short}: {source}"
        record.params = {**record.params, "distribution": source, "seed": None}


def time_settings(pipeline: Pipeline, settings: list[SSAOSettings],
                  records: list[BenchRecord], repeat: int, stages: _Stages,
                  cancel: Cancel | None) -> None:
    """The timed runs, into the records: the frame's passes, the blur, and the AO pass
    against its fetch floor back to back. They go round the settings K times rather than
    K times per setting: a slow spell of a shared machine then spreads over all settings
    instead of making one of them look slow; the median of each setting's K runs is kept."""
    reports: list[list] = [[] for _ in settings]
    blur, floor = [[] for _ in settings], [([], []) for _ in settings]
    for _ in range(repeat):
        for i, s in enumerate(settings):
            check_cancel(cancel)
            pipeline.settings = s
            report = pipeline.render(("final",), force=True)
            reports[i].append(report)
            blur[i].append(report.ms("blur") or 0.0)
            times = time_against_floor(pipeline, 1)
            floor[i][0].extend(times["pass"])
            floor[i][1].extend(times["floor"])
            stages.step()
    for i, record in enumerate(records):
        record.time_runs(reports[i])
        record.blur_ms = statistics.median(blur[i])
        record.pass_ms = statistics.median(floor[i][0])
        record.floor_ms = statistics.median(floor[i][1])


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
    final image is multiplied by it) beside the truth (None without references) and the
    covered pixels. ``peer``: a GTAO peer's file (gl/peer.py), timed against each plain
    GTAO setting, alternating, ``config.repeat`` times.
    """
    settings = config.settings()
    stages = _Stages(progress, len(settings) * (1 + config.repeat) * len(config.normals))
    pipeline = Pipeline(ctx, scene, settings[0], config.size)  # a frame: replayed
    pipeline.pattern_override = config.pattern  # the user's own rays, or None
    frame = scene.replay
    peer_pass = None
    try:
        if peer is not None:  # a peer that does not build: said before anything is timed
            peer_pass = Peer(pipeline, peer)
            peer_pass.check()
        g = read_gbuffer(pipeline)
        references, converged, raytraced = None, {}, None
        if config.references:
            converged, by_technique = converged_references(g, settings, config, stages,
                                                           cancel)
            raytraced, truth = reference_truth(pipeline, scene, g, config, stages, cancel)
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
        records = measure_errors(pipeline, settings, converged, raytraced, g.mask, stages,
                                 cancel, on_visibility)
        if config.rays is not None:
            for s, record in zip(settings, records, strict=True):
                name_own_rays(record, technique(s.technique), config.rays_source)
        time_settings(pipeline, settings, records, config.repeat, stages, cancel)
        for method in (n for n in config.normals if n != "stored"):
            # the same frame with its normals rebuilt from its depth: what that costs
            pipeline.replay(Capture(g.position[..., :3], rebuilt_normals(g.position, method),
                                    np.asarray(g.projection, np.float64)))
            rebuilt = measure_errors(pipeline, settings, converged, raytraced, g.mask, stages,
                                     cancel, on_visibility)
            time_settings(pipeline, settings, rebuilt, config.repeat, stages, cancel)
            for record in rebuilt:
                record.normals = method
            records += rebuilt
        if config.normals != ("stored",):
            pipeline.replay(None if frame is None else frame.capture)
        without_ssao = {} if frame is not None else \
            time_without_ssao(pipeline, settings[0], config.repeat)
        peer_runs = None if peer_pass is None else time_peer(
            pipeline, peer_pass, settings, config.repeat,
            lambda s: {"converged": converged.get(converged_key(s)), "truth": raytraced})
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
        covered_pixels=int(g.mask.sum()),
        references=references,
        records=records,
        without_ssao=without_ssao,
        peer=peer_runs,
    )


def time_peer(pipeline, peer: Peer, settings: list[SSAOSettings], repeat: int,
              references=None) -> dict:
    """Each plain GTAO setting's pass against the peer at its slice and step counts, on
    the same frame, alternating; the medians, their ratio, and how the two agree, and how
    the peer and the pass each agree with ``references(setting)`` ({name: visibility or
    None}: the converged reference, the truth)."""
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
        agreement = peer_agreement(pipeline, peer, slices, steps,
                                   references=None if references is None else references(s))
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
                     "checks": {k: a.as_json() for k, a in agreement["checks"].items()},
                     "runs": times})
    return {"file": str(peer.path), "repeat": repeat, "rows": rows,
            "unset_uniforms": list(peer.unset_uniforms())}


def time_without_ssao(pipeline, settings: SSAOSettings, repeat: int) -> dict:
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
