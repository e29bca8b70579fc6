"""Accuracy against cost in the window: the references of the frame on screen, the error
of the current setting against them (numbers and error maps, live), and a sweep of
settings measured through the viewport.

No widget and no GL here: the references are computed in a worker thread
(inspector/references.py); the sweep asks the viewport to render each setting (the GL
context is the viewport's), one step per turn of the event loop, so the window stays
responsive; the docks (docks/accuracy.py, the G-buffers dock, the pixel inspector) show
what this model holds.
"""

from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal

from gl.settings import SSAOSettings
from gl.truth import ErrorStats, error_stats

from .bench import BenchConfig, pareto_front
from .display import ERROR_BUFFERS
from .frame import Frame, StaleFrameError
from .probe import PixelReferences
from .references import (
    DEFAULT_CONVERGED_RAYS,
    DEFAULT_TRUTH_RAYS,
    ReferenceComputer,
    ReferenceRequest,
    References,
    ambient_buffer_of,
)
from .state import InspectorState

REFERENCE_OF_MAP = dict(zip(ERROR_BUFFERS, ("converged", "raytraced"), strict=True))
ACCURACY_BUFFERS = ("position", "normal", "visibility", "blurred_visibility")
SWEEP_RAYS = (4, 8, 16, 32, 64, 128)  # the bench's
SWEEP_REPEAT = 3  # timed runs per setting (the median is kept), after one untimed run
# The next step waits for the viewport to paint the user's setting again (its frame), or
# this long when no frame comes (a hidden viewport does not paint).
STEP_FALLBACK_MS = 250


def ssao_ms(report) -> float | None:
    """The cost of the ambient term in a frame: the SSAO pass plus its blur when
    interleaved (as the bench counts it); None if the SSAO pass did not run."""
    ssao = report.ms("ssao")
    if ssao is None:
        return None
    return ssao + (report.ms("blur") or 0.0)


def _measured_key(frame: Frame) -> tuple:
    """What the SSAO pass's time depends on: equal keys, comparable times."""
    s = frame.settings
    return (frame.size, s.ray_count, s.distribution, s.seed, s.cosine, s.interpolate,
            s.interleave, s.radius)


@dataclass(frozen=True)
class CurrentAccuracy:
    """The frame on screen against the references."""

    frame_version: int
    settings: SSAOSettings
    ssao_ms: float | None  # None until the SSAO pass's time with these settings is known
    converged: ErrorStats
    raytraced: ErrorStats
    # "frame": from the report of the frame that ran the SSAO pass; "measured": that frame
    # was never announced (the viewport announces only the latest of two quick paints), so
    # the model timed the setting itself through the viewport, as a sweep step does
    ms_source: str | None = None

    def rmse(self, reference: str) -> float:
        return getattr(self, reference).rmse


def sweep_record(settings: SSAOSettings, reports, visibility: np.ndarray,
                 references: References) -> dict:
    """A bench record (inspector.bench's field names) from one sweep step."""
    times = [ssao_ms(r) for r in reports]
    record = {
        "rays": settings.ray_count, "distribution": settings.distribution,
        "radius": settings.radius, "cosine": settings.cosine,
        "interpolate": settings.interpolate, "interleave": settings.interleave,
        "seed": settings.seed, "ssao_ms": statistics.median(times), "ssao_ms_runs": times,
        "frame_ms": statistics.median(r.total_ms for r in reports),
    }
    for name in ("converged", "raytraced"):
        stats = error_stats(visibility, getattr(references, name), references.mask)
        record.update(stats.as_dict(f"_{name}"))
    return record


def mark_pareto(records: list[dict]) -> None:
    """Set pareto_converged and pareto_raytraced on every record (bench.pareto_front)."""
    for name in ("converged", "raytraced"):
        points = [(r["ssao_ms"], r.get(f"rmse_{name}") if r.get(f"rmse_{name}") is not None
                   else math.nan) for r in records]
        for r, on in zip(records, pareto_front(points), strict=True):
            r[f"pareto_{name}"] = on


def load_bench_json(path: Path | str) -> dict:
    """A result written by ``ssao-inspector bench --json``: at least its records, each
    with rays, distribution, interleave, ssao_ms and the rmse fields. Raises ValueError
    (one line, naming the file) on anything else."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a bench result ({exc})") from exc
    records = data.get("records") if isinstance(data, dict) else None
    if not isinstance(records, list) or not records:
        raise ValueError(f"{path}: no 'records' list (is it ssao-inspector bench --json?)")
    for i, r in enumerate(records):
        missing = [k for k in ("rays", "distribution", "ssao_ms") if not isinstance(r, dict)
                   or k not in r]
        if missing:
            raise ValueError(f"{path}: records[{i}] has no {', '.join(missing)}")
        r.setdefault("interleave", False)
    if not all("pareto_converged" in r for r in records):
        mark_pareto(records)
    return data


class SweepRunner(QObject):
    """Renders a list of settings through the viewport, one per turn of the event loop,
    and measures each against the references; ``finished(records)`` (None when
    cancelled or stopped, with ``stopped`` saying why)."""

    progress = Signal(int, int)  # done, total
    finished = Signal(object)  # list of records, or None

    def __init__(self, model: AccuracyModel):
        super().__init__(model)
        self.model = model
        self.settings: list[SSAOSettings] = []
        self.records: list[dict] = []
        self.repeat = SWEEP_REPEAT
        self.stopped: str | None = None
        self._references: References | None = None
        self._running = False
        self._cancel = False
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._step)
        model.viewport.frame_rendered.connect(self._on_frame)

    @property
    def busy(self) -> bool:
        return self._running

    def start(self, settings: list[SSAOSettings], repeat: int = SWEEP_REPEAT) -> None:
        references = self.model.current_references()
        if references is None:
            raise RuntimeError("the sweep needs current references: compute them first")
        if "ssao" not in self.model.state.scene.effects:
            raise RuntimeError("the scene does not call for SSAO (its effects)")
        self.settings, self.records, self.repeat = list(settings), [], int(repeat)
        self._references, self._cancel, self.stopped = references, False, None
        self._running = True
        self.progress.emit(0, len(self.settings))
        self._timer.start(0)

    def cancel(self) -> None:
        if self._running:
            self._cancel = True

    def _on_frame(self, frame) -> None:
        if self._running and self._timer.isActive():
            self._timer.start(0)  # the user's setting is back on screen: next step

    def _end(self, records: list[dict] | None, why: str | None = None) -> None:
        self._running = False
        self.stopped = why
        self.finished.emit(records)

    def _step(self) -> None:
        if not self._running:
            return
        if self._cancel:
            self._end(None, "cancelled")
            return
        frame = self.model.viewport.frame
        if self.model.current_references() is not self._references:
            self._end(None, "stopped: " + (self.model.stale_reason or "the references changed"))
            return
        s = self.settings[len(self.records)]
        try:
            reports, visibility = self.model.viewport.render_setting(s, self.repeat)
        except Exception as exc:  # a shader that fails to build, a lost context
            self._end(None, f"stopped: {type(exc).__name__}: {exc}")
            return
        if frame is not None and tuple(visibility.shape[::-1]) != tuple(frame.size):
            self._end(None, "stopped: the render size changed")
            return
        self.records.append(sweep_record(s, reports, visibility, self._references))
        self.progress.emit(len(self.records), len(self.settings))
        if len(self.records) == len(self.settings):
            records = self.records
            mark_pareto(records)
            self._end(records)
        else:
            self._timer.start(STEP_FALLBACK_MS)  # sooner: on the viewport's next frame


class AccuracyModel(QObject):
    """References of the frame on screen and the current setting's error against them.

    ``changed`` is sent when the references, their staleness, the current error or the
    curves change; the error maps are (H, W) float32 visibility - reference, top row
    first, over the covered pixels (0 elsewhere)."""

    changed = Signal()
    references_changed = Signal()  # computed, cleared, stale or current again
    progress = Signal(str, int, int)  # stage, done, total (references)
    sweep_progress = Signal(int, int)

    def __init__(self, state: InspectorState, viewport, parent: QObject | None = None):
        super().__init__(parent)
        self.state = state
        self.viewport = viewport
        self.computer = ReferenceComputer(self)
        self.sweep = SweepRunner(self)
        self.references: References | None = None
        self.stale_reason: str | None = None
        self.message = "No references yet."
        self.frame: Frame | None = None
        self.current: CurrentAccuracy | None = None
        self.error_maps: dict[str, np.ndarray] | None = None
        self.error_frame_version: int | None = None
        self.curves: dict | None = None  # {"source", "records", ...}: a sweep or a bench file
        self.converged_rays = DEFAULT_CONVERGED_RAYS
        self.truth_rays = DEFAULT_TRUTH_RAYS
        self._pending_request = False
        # (_measured_key, SSAO ms, "frame" or "measured")
        self._measured: tuple[tuple, float, str] | None = None
        self._measure_tried: tuple | None = None
        self._evaluated: tuple | None = None
        self.computer.progress.connect(self.progress)
        self.computer.finished.connect(self._on_references)
        self.computer.cancelled.connect(self._on_cancelled)
        self.computer.failed.connect(self._on_failed)
        self.sweep.progress.connect(self.sweep_progress)
        self.sweep.finished.connect(self._on_sweep_finished)
        viewport.frame_rendered.connect(self.on_frame)

    # --- references ---------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self.computer.busy or self._pending_request

    def compute_references(self, converged_rays: int | None = None,
                           truth_rays: int | None = None) -> None:
        """Start computing both references of the frame on screen (or of the next one,
        if that frame cannot give its g-buffers any more)."""
        if converged_rays is not None:
            self.converged_rays = int(converged_rays)
        if truth_rays is not None:
            self.truth_rays = int(truth_rays)
        self.viewport.want("accuracy", ACCURACY_BUFFERS)
        frame = self.viewport.frame
        if frame is not None and self._request_from(frame):
            return
        self._pending_request = True  # taken from the next frame
        self.viewport.update()

    def _request_from(self, frame: Frame) -> bool:
        try:
            request = ReferenceRequest.from_frame(frame, self.converged_rays, self.truth_rays)
        except (StaleFrameError, KeyError):
            return False
        self._pending_request = False
        self.message = (f"computing: converged {request.converged_rays} rays, ray-traced "
                        f"{request.truth_rays} rays at {request.size[0]}×{request.size[1]} …")
        self.computer.start(request)
        self.changed.emit()
        return True

    def cancel(self) -> None:
        """Stop computing references, or the sweep."""
        self._pending_request = False
        self.computer.cancel()
        self.sweep.cancel()

    def clear(self) -> None:
        self.references = None
        self.stale_reason = None
        self.current = None
        self.error_maps = None
        self.message = "No references yet."
        self.viewport.want("accuracy", ())
        self.references_changed.emit()
        self.changed.emit()

    def current_references(self) -> References | None:
        """The references, if they describe the frame on screen."""
        return self.references if self.references is not None and self.stale_reason is None \
            else None

    def _on_references(self, references: References) -> None:
        self.references = references
        self.stale_reason = None
        self._evaluated = None
        r = references.request
        self.message = (f"{r.size[0]}×{r.size[1]}, radius {r.radius:g}: converged "
                        f"{r.converged_rays} rays ({references.converged_seconds:.1f} s), "
                        f"ray-traced {r.truth_rays} rays ({references.raytraced_seconds:.1f} s,"
                        f" {references.backend})")
        if self.frame is not None:
            self._evaluate(self.frame)
        self.references_changed.emit()
        self.changed.emit()

    def _on_cancelled(self) -> None:
        self.message = "Cancelled: " + ("the references are kept" if self.references
                                        else "no references")
        self.changed.emit()

    def _on_failed(self, message: str) -> None:
        self.message = f"The references failed: {message}"
        self.changed.emit()

    # --- frames -------------------------------------------------------------------------
    def on_frame(self, frame: Frame) -> None:
        self.frame = frame
        ms = ssao_ms(frame.report)
        if ms is not None:
            self._measured = (_measured_key(frame), ms, "frame")
        if self._pending_request:
            self._request_from(frame)
        if self.references is not None:
            self._evaluate(frame)

    def _evaluate(self, frame: Frame) -> None:
        references = self.references
        was_stale = self.stale_reason
        self.stale_reason = references.stale_reason(frame)
        if self.stale_reason is not None:
            self._evaluated = None
            if self.stale_reason != was_stale or self.current is not None \
                    or self.error_maps is not None:
                self.current, self.error_maps, self.error_frame_version = None, None, None
                self.references_changed.emit()
                self.changed.emit()
            return
        key = (frame.version, frame.settings, id(references), self._measured)
        if key == self._evaluated:
            return
        if not frame.ssao_active:
            self._evaluated = key
            self.current, self.error_maps, self.error_frame_version = None, None, None
        else:
            try:
                visibility = frame.buffer(ambient_buffer_of(frame))
            except (StaleFrameError, KeyError):
                return  # the next frame brings it (the viewport was asked to)
            self._evaluated = key
            mask = references.mask
            self.error_maps = {}
            for name, ref in REFERENCE_OF_MAP.items():
                diff = np.where(mask, visibility - getattr(references, ref), 0.0)
                self.error_maps[name] = diff.astype(np.float32)
            self.error_frame_version = frame.version
            measured = self._measured
            if measured is not None and measured[0] == _measured_key(frame):
                ms, source = measured[1], measured[2]
            else:
                ms, source = None, None
                if self._measure_tried != _measured_key(frame):
                    QTimer.singleShot(0, self._measure)
            self.current = CurrentAccuracy(
                frame_version=frame.version, settings=frame.settings, ssao_ms=ms,
                converged=error_stats(visibility, references.converged, mask),
                raytraced=error_stats(visibility, references.raytraced, mask),
                ms_source=source,
            )
        if was_stale is not None:
            self.references_changed.emit()
        self.changed.emit()

    def _measure(self) -> None:
        """Time the SSAO pass of the frame on screen when no announced frame ran it."""
        frame = self.frame
        if frame is None or not frame.is_current or not frame.ssao_active \
                or frame.settings != self.state.settings or self.sweep.busy \
                or self.current_references() is None:
            return
        key = _measured_key(frame)
        if self._measured is not None and self._measured[0] == key:
            return
        self._measure_tried = key  # once per setting, whatever comes of it
        try:
            reports, _ = self.viewport.render_setting(frame.settings, 1)
        except Exception:  # no GL any more: the marker stays without a time
            return
        ms = ssao_ms(reports[-1])
        if ms is not None:
            self._measured = (key, ms, "measured")  # the viewport paints again: evaluated

    def pixel_references(self, frame: Frame, pixel: tuple[int, int]) -> PixelReferences | None:
        """The references' visibility at ``pixel`` (col, row) if they describe ``frame``,
        else None (the pixel probe's reference_lookup)."""
        references = self.references
        if references is None or references.stale_reason(frame) is not None:
            return None
        converged, raytraced = references.at(pixel)
        r = references.request
        return PixelReferences(converged, raytraced, r.converged_rays, r.truth_rays)

    # --- curves ------------------------------------------------------------------------
    def sweep_settings(self, rays=SWEEP_RAYS, distributions=None,
                       interleave=(False, True)) -> list[SSAOSettings]:
        """The bench's settings (BenchConfig.settings) around the user's radius, weighting,
        depth lookup and seed."""
        s = self.state.settings
        config = BenchConfig(size=self.frame.size if self.frame else (1, 1),
                             rays=tuple(rays),
                             distributions=tuple(distributions or BenchConfig().distributions),
                             radius=s.radius, cosine=s.cosine, interpolate=s.interpolate,
                             interleave=tuple(interleave), seed=s.seed)
        return [replace(x, silhouette=s.silhouette) for x in config.settings()]

    def run_sweep(self, settings: list[SSAOSettings], repeat: int = SWEEP_REPEAT) -> None:
        self.sweep.start(settings, repeat)
        self.changed.emit()

    def _on_sweep_finished(self, records) -> None:
        if records is not None:
            frame = self.frame
            size = list(frame.size) if frame else None
            self.curves = {"source": "sweep", "records": records, "size": size,
                           "scene": self.state.scene.name}
        self.changed.emit()

    def load_curves(self, path: Path | str) -> None:
        """Show a bench JSON's records (raises ValueError on a file that is not one)."""
        data = load_bench_json(path)
        self.curves = {"source": str(path), "records": data["records"],
                       "size": data.get("size"),
                       "scene": (data.get("scene") or {}).get("name", "?")}
        self.changed.emit()

    def shutdown(self) -> None:
        self.sweep.cancel()
        self.computer.shutdown()
