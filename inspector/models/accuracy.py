"""Accuracy against cost in the window: the references of the frame on screen, the error
of the current setting against them (numbers and error maps, live), and a sweep of
settings measured through the frames' renderer.

No widget and no GL here: the references are computed in a worker thread
(models/reference_worker.py); the sweep asks the frame feed to render each setting (the
viewport answers, in its context), one step per turn of the event loop, so the window
stays responsive; the docks (the accuracy dock, the G-buffers dock, the pixel inspector)
subscribe to what this model holds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal

from gl.references import ErrorStats, error_stats
from gl.settings import SSAOSettings
from gl.techniques import TECHNIQUES, technique

from ..bench.config import BenchConfig, bench_settings, converged_key
from ..results.frame import Frame, StaleFrameError
from ..results.pictures import ERROR_BUFFERS, ERROR_LIMIT, error_rgb8
from ..results.probe import PixelReferences
from ..results.records import BenchRecord, Curves, load_bench_json, mark_pareto
from ..results.references import (
    DEFAULT_TRUTH_RAYS,
    ReferenceRequest,
    References,
    truth_title,
)
from .feed import FrameFeed
from .reference_worker import ConvergedRequest, ReferenceComputer
from .state import InspectorState

REFERENCE_OF_MAP = dict(zip(ERROR_BUFFERS, ("converged", "raytraced"), strict=True))
ACCURACY_BUFFERS = ("position", "normal", "visibility", "blurred_visibility")
SWEEP_TECHNIQUES = tuple(TECHNIQUES)  # every one, as the bench
SWEEP_REPEAT = 3  # timed runs per setting (the median is kept), after one untimed run
# The next step waits for the viewport to paint the user's setting again (its frame), or
# this long when no frame comes (a hidden viewport does not paint).
STEP_FALLBACK_MS = 250


def _measured_key(frame: Frame) -> tuple:
    """What the SSAO pass's time depends on: equal keys, comparable times."""
    return (frame.size, frame.settings)


def setting_text(s: SSAOSettings) -> str:
    """A setting as the plot's marker and the numbers name it: "64 fibonacci rays",
    "GTAO 4x8"."""
    spec = technique(s.technique)
    return spec.samples_text(spec.values(s)) + (" interleaved" if s.interleave else "")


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
                 references: References) -> BenchRecord:
    """A bench record from one sweep step: its times from the frames' reports, its errors
    against the references."""
    record = BenchRecord.of(settings)
    record.time_runs(reports)
    for name in ("converged", "raytraced"):
        record.errors[name] = error_stats(visibility, getattr(references, name),
                                          references.mask)
    return record


class SweepRunner(QObject):
    """Renders a list of settings through the frame feed, one per turn of the event loop,
    and measures each against the references; ``finished(records)`` (None when
    cancelled or stopped, with ``stopped`` saying why)."""

    progress = Signal(int, int)  # done, total
    finished = Signal(object)  # list of records, or None

    def __init__(self, model: AccuracyModel):
        super().__init__(model)
        self.model = model
        self.settings: list[SSAOSettings] = []
        self.records: list[BenchRecord] = []
        self.repeat = SWEEP_REPEAT
        self.stopped: str | None = None
        self._references: References | None = None
        self._running = False
        self._cancel = False
        self._waiting: str | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._step)
        model.feed.frame_changed.connect(self._on_frame)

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
        self._waiting: SSAOSettings | None = None  # whose converged reference comes
        self._running = True
        self.progress.emit(0, len(self.settings))
        self._timer.start(0)

    def cancel(self) -> None:
        if self._running:
            self._cancel = True
            if self._waiting is not None:
                self._end(None, "cancelled")

    def _on_frame(self, frame) -> None:
        if self._running and self._timer.isActive():
            self._timer.start(0)  # the user's setting is back on screen: next step

    def references_arrived(self) -> None:
        """The model has another converged reference (or failed to)."""
        if self._running and self._waiting is not None:
            settings, self._waiting = self._waiting, None
            if self.model.references_for(settings) is None:
                self._end(None, f"stopped: no converged reference of {settings.technique} "
                          f"({self.model.message})")
                return
            self._timer.start(0)

    def _end(self, records: list[BenchRecord] | None, why: str | None = None) -> None:
        self._running = False
        self._waiting = None
        self.stopped = why
        self.finished.emit(records)

    def _step(self) -> None:
        if not self._running or self._waiting is not None:
            return
        if self._cancel:
            self._end(None, "cancelled")
            return
        frame = self.model.feed.frame
        if self.model.current_references() is not self._references:
            self._end(None, "stopped: " + (self.model.stale_reason or "the references changed"))
            return
        # every converged reference first (the truth is shared), in the worker
        for first in {converged_key(s): s for s in self.settings}.values():
            if self.model.references_for(first) is None:
                self._waiting = first
                self.model.compute_converged(first)
                return
        s = self.settings[len(self.records)]
        try:
            measured = self.model.feed.measure(s, self.repeat)
        except Exception as exc:  # a shader that fails to build, a lost context
            self._end(None, f"stopped: {type(exc).__name__}: {exc}")
            return
        visibility = measured.visibility
        if frame is not None and tuple(visibility.shape[::-1]) != tuple(frame.size):
            self._end(None, "stopped: the render size changed")
            return
        self.records.append(sweep_record(s, measured.reports, visibility,
                                         self.model.references_for(s)))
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
    error_limit_changed = Signal(float)

    def __init__(self, state: InspectorState, feed: FrameFeed, parent: QObject | None = None):
        super().__init__(parent)
        self.state = state
        self.feed = feed
        self.error_limit = ERROR_LIMIT  # the error maps' half range
        self._picture: np.ndarray | None = None
        self._picture_key: tuple | None = None
        self.computer = ReferenceComputer(self)
        self.sweep = SweepRunner(self)
        self.references: References | None = None  # the current setting's
        # the references of the g-buffer self.references belongs to, by converged_key (one
        # ray-traced truth, a converged reference per technique and model values)
        self.by_technique: dict[tuple, References] = {}
        self._auto: tuple | None = None  # (truth, technique) computed on a technique change
        self.stale_reason: str | None = None
        self.message = "No references yet."
        self.frame: Frame | None = None
        self.current: CurrentAccuracy | None = None
        self.error_maps: dict[str, np.ndarray] | None = None
        self.error_frame_version: int | None = None
        self.curves: Curves | None = None  # of a sweep or a bench file
        # each technique's converged reference quality (its sample count: rays, slices)
        self.qualities = {name: spec.converged_reference.window
                          for name, spec in TECHNIQUES.items()}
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
        feed.frame_changed.connect(self.on_frame)

    # --- references ---------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self.computer.busy or self._pending_request

    def quality_of(self, name: str) -> int:
        """The sample count of technique ``name``'s converged reference."""
        return self.qualities[name]

    def compute_references(self, qualities: dict[str, int] | None = None,
                           truth_rays: int | None = None) -> None:
        """Start computing both references of the frame on screen (or of the next one,
        if that frame cannot give its g-buffers any more): the converged reference of the
        frame's technique (at ``qualities[technique]``, its sample count) and the
        ray-traced truth."""
        for name, quality in (qualities or {}).items():
            self.qualities[name] = technique(name).converged_reference.check(quality)
        if truth_rays is not None:
            self.truth_rays = int(truth_rays)
        self.feed.want("accuracy", ACCURACY_BUFFERS)  # every frame brings them from now on
        frame = self.feed.frame
        if frame is not None and self._request_from(frame):
            return
        self._pending_request = True  # taken from the next frame

    def _request_from(self, frame: Frame) -> bool:
        name = frame.settings.technique
        try:
            request = ReferenceRequest.from_frame(frame, self.quality_of(name), self.truth_rays)
        except (StaleFrameError, KeyError):
            return False
        self._pending_request = False
        converged = technique(name).converged_text(request.converged_rays)
        self.message = (f"computing: converged {converged}, ray-traced {request.truth_rays} "
                        f"rays at {request.size[0]}×{request.size[1]} …")
        self.computer.start(request)
        self.changed.emit()
        return True

    def cancel(self) -> None:
        """Stop computing references, or the sweep."""
        self._pending_request = False
        self.computer.cancel()
        self.sweep.cancel()

    def references_for(self, settings: SSAOSettings) -> References | None:
        """The references of ``settings`` (its technique and model values) of the g-buffer
        on screen (those of the current setting are ``current_references()``), None if
        not computed (or stale)."""
        if self.current_references() is None:
            return None
        return self.by_technique.get(converged_key(settings))

    def compute_converged(self, settings: SSAOSettings) -> bool:
        """Start computing the converged reference of ``settings``' technique (with its
        model values) of the current references' g-buffer, keeping their ray-traced truth;
        False if there is none."""
        base = self.references
        if base is None:
            return False
        name = settings.technique
        quality = self.quality_of(name)
        self.message = (f"computing: converged {technique(name).converged_text(quality)} "
                        "(the ray-traced truth is kept) …")
        self.computer.start(ConvergedRequest(base, settings, quality))
        self.changed.emit()
        return True

    def clear(self) -> None:
        self.by_technique = {}
        self.references = None
        self.stale_reason = None
        self.current = None
        self.error_maps = None
        self.message = "No references yet."
        self.feed.want("accuracy", ())
        self.references_changed.emit()
        self.changed.emit()

    def current_references(self) -> References | None:
        """The references, if they describe the frame on screen."""
        return self.references if self.references is not None and self.stale_reason is None \
            else None

    def _on_references(self, references: References) -> None:
        r = references.request
        truth_of = references.extra.get("truth_of")
        if truth_of is not None:  # another converged reference of the same g-buffer
            if not any(v.raytraced is references.raytraced
                       for v in self.by_technique.values()):
                self.sweep.references_arrived()  # of references since replaced
                return
            self.by_technique[converged_key(r.settings)] = references
        else:
            self.by_technique = {converged_key(r.settings): references}
        frame_key = None if self.frame is None else converged_key(self.frame.settings)
        self.references = self.by_technique.get(frame_key, references)
        self.stale_reason = None
        self._evaluated = None
        converged = "; ".join(
            f"{v.request.technique} "
            f"{technique(v.request.technique).converged_text(v.request.converged_rays)} "
            f"({v.converged_seconds:.1f} s)" for v in self.by_technique.values())
        replay = r.scene.replay if r.scene is not None else None
        if replay is None:
            truth = (f"ray-traced {r.truth_rays} rays ({references.raytraced_seconds:.1f} s, "
                     f"{references.backend})")
        else:
            truth = ("the truth: the file's AO pass" if replay.truth is not None
                     else "no truth (the replayed frame has no AO pass)")
        self.message = (f"{r.size[0]}×{r.size[1]}, radius {r.radius:g}: converged "
                        f"{converged}; {truth}")
        if self.frame is not None:
            self._evaluate(self.frame)
        self.references_changed.emit()
        self.changed.emit()
        self.sweep.references_arrived()

    def _on_cancelled(self) -> None:
        self.message = "Cancelled: " + ("the references are kept." if self.references
                                        else "no references.")
        self.changed.emit()
        self.sweep.references_arrived()

    def _on_failed(self, message: str) -> None:
        self.message = f"The references failed: {message}"
        self.changed.emit()
        self.sweep.references_arrived()

    def _follow_technique(self, frame: Frame) -> None:
        """The frame's technique (or its model values: a falloff, a bias) is not the
        references': take its own references of the same g-buffer if there are, else
        compute its converged reference (once), keeping the truth. Until then the
        references are stale ("the technique changed")."""
        references, key = self.references, converged_key(frame.settings)
        if references is None or converged_key(references.request.settings) == key:
            return
        own = self.by_technique.get(key)
        if own is not None:
            self.references = own
            self._evaluated = None
            return
        same = replace(references, request=replace(references.request,
                                                   settings=frame.settings))
        auto = (id(references.raytraced), key)
        if same.stale_reason(frame) is None and self._auto != auto and not self.busy \
                and not self.sweep.busy:
            self._auto = auto
            self.compute_converged(frame.settings)

    # --- frames -------------------------------------------------------------------------
    def on_frame(self, frame: Frame) -> None:
        self.frame = frame
        ms = frame.report.ambient_ms
        if ms is not None:
            self._measured = (_measured_key(frame), ms, "frame")
        if self._pending_request:
            self._request_from(frame)
        if self.references is not None:
            self._evaluate(frame)

    def _evaluate(self, frame: Frame) -> None:
        self._follow_technique(frame)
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
                visibility = frame.buffer(frame.ambient_buffer)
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
            measured = self.feed.measure(frame.settings, 1)
        except Exception:  # no GL any more: the marker stays without a time
            return
        ms = measured.reports[-1].ambient_ms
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
        return PixelReferences(converged, raytraced, r.converged_rays, r.truth_rays,
                               technique(r.technique).converged_text(r.converged_rays),
                               truth_title(r.scene))

    # --- curves ------------------------------------------------------------------------
    def sweep_settings(self, techniques=SWEEP_TECHNIQUES, grids=None,
                       interleave=(False, True)) -> list[SSAOSettings]:
        """The bench's grid of settings (inspector/bench/config.py: bench_settings) around
        the user's radius, weighting and depth lookup, and each technique's other values:
        every technique's axes (``grids``: points by the axis flag's name, as ``BenchConfig``
        takes them; the bench's own where not given)."""
        s = self.state.settings
        config = BenchConfig(radius=s.radius, cosine=s.cosine, interpolate=s.interpolate,
                             interleave=tuple(interleave), techniques=tuple(techniques),
                             grids=dict(grids or {}))
        base = {name: technique(name).values(s) for name in techniques}
        out = []
        for setting in bench_settings(s, config):
            # the user's own values of what the grid does not set (a seed, a falloff)
            spec = technique(setting.technique)
            grid = {p for axis in spec.bench_axes for p in axis.parameters}
            kept = {name: getattr(base[spec.name], name) for name in
                    spec.parameters.by_name if name not in grid}
            out.append(setting.with_values(spec.parameters, **kept))
        return out

    def run_sweep(self, settings: list[SSAOSettings], repeat: int = SWEEP_REPEAT) -> None:
        self.sweep.start(settings, repeat)
        self.changed.emit()

    def _on_sweep_finished(self, records) -> None:
        if records is not None:
            frame = self.frame
            self.curves = Curves("sweep", records, tuple(frame.size) if frame else None,
                                 self.state.scene.name, self.truth_title)
        self.changed.emit()

    @property
    def truth_title(self) -> str:
        """What the current scene's truth is: "ray-traced truth", or a replayed frame's
        own AO pass (inspector/results/references.py: truth_title)."""
        return truth_title(self.state.scene)

    def load_curves(self, path: Path | str) -> None:
        """Show a bench JSON's records (raises ValueError on a file that is not one)."""
        self.curves = load_bench_json(path)
        self.changed.emit()

    def error_picture(self, name: str) -> np.ndarray | None:
        """The error map ``name`` as the G-buffers dock pictures it ((H, W, 3) uint8, top
        row first, through the diverging colour map at the current limit), or None when
        there is none (no current references, or SSAO off)."""
        if self.error_maps is None or self.references is None:
            return None
        key = (id(self.error_maps), name, self.error_limit)
        if self._picture_key != key:
            self._picture = error_rgb8(self.error_maps[name], self.references.mask,
                                       self.error_limit)
            self._picture_key = key
        return self._picture

    def error_map_note(self) -> str:
        """Why there are no error maps, in a word or two (the views' titles)."""
        if self.references is None:
            return "computing…" if self.busy else "no references"
        if self.stale_reason is not None:
            return "stale"
        if self.current is None:
            return "SSAO off"
        return ""

    def set_error_limit(self, limit: float) -> None:
        """The error maps' half range: |error| >= limit gets the colour map's end."""
        limit = float(limit)
        if limit != self.error_limit:
            self.error_limit = limit
            self.error_limit_changed.emit(limit)

    def shutdown(self) -> None:
        self.sweep.cancel()
        self.computer.shutdown()
