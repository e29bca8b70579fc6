"""What accuracy costs in time, as one typed record per measured setting: the bench command
makes them, the window's sweep makes them, a bench JSON file holds them, and the plot and
the accuracy dock draw them. The Pareto front is computed here, once, for all of them.

A record's times are wall-clock milliseconds (medians of its runs); ``ssao_ms`` is what the
ambient term cost: the AO pass, plus its blur when interleaved (``FrameReport.ambient_ms``).
Its errors are against the two references (gl/references.py), over the covered pixels.
"""

from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass, field, fields
from pathlib import Path

from gl.references import ErrorStats
from gl.settings import SSAOSettings
from gl.techniques import DEFAULT_TECHNIQUE, TECHNIQUES, technique

REFERENCE_NAMES = ("converged", "raytraced")
# JSON and CSV: the fields the bench's records have always led with, in this order
RECORD_FIELDS = (
    "rays", "distribution", "radius", "cosine", "interpolate", "ssao_ms", "frame_ms",
    "rmse_converged", "rmse_raytraced", "bias_raytraced", "p99_raytraced",
)
EXTRA_FIELDS = (
    "technique", "setting", "tag", "interleave", "blur_ms", "pass_ms", "floor_ms",
    "floor_ratio", "bias_converged", "p99_converged", "max_converged", "max_raytraced",
    "pareto_converged", "pareto_raytraced", "normals",
)
# every technique's parameters, a column each (a record fills its own technique's); a
# name a record field has already (the hemisphere's distribution is its line) is not again
PARAMETER_FIELDS = tuple(dict.fromkeys(
    p.name for spec in TECHNIQUES.values() for p in spec.parameters
    if p.name not in RECORD_FIELDS + EXTRA_FIELDS))
CSV_FIELDS = RECORD_FIELDS + EXTRA_FIELDS + PARAMETER_FIELDS
RUN_FIELDS = ("ssao_ms_runs", "frame_ms_runs")
_STATS = ("rmse", "bias", "p99", "max")


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


@dataclass
class BenchRecord:
    """One setting's cost and error. Times in ms; errors None where not measured.

    ``rays`` is the depth samples a pixel reads (rays, or 2 x slices x steps for GTAO),
    so that every technique shares one axis; ``distribution`` is its line on a plot (the
    hemisphere's ray distribution, another technique's name); ``params`` its technique's
    parameter values, ``setting`` them in words ("GTAO 4x8") and ``tag`` its point's label
    on a plot ("4x8")."""

    rays: int
    distribution: str
    radius: float
    technique: str = DEFAULT_TECHNIQUE
    params: dict = field(default_factory=dict)
    setting: str = ""
    tag: str = ""
    cosine: bool = True
    interpolate: bool = False
    interleave: bool = False
    ssao_ms: float | None = None
    frame_ms: float | None = None
    blur_ms: float | None = None
    pass_ms: float | None = None  # the AO pass alone, timed beside its fetch floor
    floor_ms: float | None = None
    errors: dict[str, ErrorStats] = field(default_factory=dict)  # by reference name
    pareto: dict[str, bool] = field(default_factory=dict)  # on that reference's front
    ssao_ms_runs: list[float] = field(default_factory=list)
    frame_ms_runs: list[float] = field(default_factory=list)
    # the normals it ran on: the frame's own ("stored"), or rebuilt from its depth by a
    # reconstruction (gl/depth_normals.py: bench --normals)
    normals: str = "stored"

    def __post_init__(self) -> None:
        self.tag = self.tag or str(self.rays)

    @classmethod
    def of(cls, settings: SSAOSettings) -> BenchRecord:
        s = settings
        spec = technique(s.technique)
        v = spec.values(s)
        return cls(rays=spec.samples_per_pixel(v), distribution=spec.plot_line(v),
                   radius=s.radius, technique=s.technique, params=spec.record_fields(v),
                   setting=spec.samples_text(v), tag=spec.point_tag(v), cosine=s.cosine,
                   interpolate=s.interpolate, interleave=s.interleave)

    @property
    def label(self) -> str:
        """The record's line on a plot: its ``distribution`` (the hemisphere's ray
        distribution, another technique's name), on rebuilt normals or not, interleaved or
        not."""
        label = self.distribution if self.normals == "stored" else \
            f"{self.distribution}, {self.normals.replace('_', ' ')} normals"
        return f"{label} interleaved" if self.interleave else label

    @property
    def floor_ratio(self) -> float | None:
        if self.pass_ms is None or not self.floor_ms:
            return None
        return self.pass_ms / self.floor_ms

    def rmse(self, reference: str) -> float | None:
        stats = self.errors.get(reference)
        return None if stats is None else _finite(stats.rmse)

    def time_runs(self, reports) -> None:
        """Take the ambient and frame times of ``reports`` (FrameReport) as this record's
        runs, and their medians as its times."""
        self.ssao_ms_runs = [r.ambient_ms for r in reports]
        self.frame_ms_runs = [r.total_ms for r in reports]
        self.ssao_ms = statistics.median(self.ssao_ms_runs)
        self.frame_ms = statistics.median(self.frame_ms_runs)

    # --- files -------------------------------------------------------------------------
    def to_json(self) -> dict:
        """The record as the bench's JSON holds it (NaN as null)."""
        flat = {k: getattr(self, k) for k in ("rays", "distribution", "radius", "technique",
                                              "setting", "tag", "cosine", "interpolate",
                                              "interleave", "ssao_ms", "frame_ms", "blur_ms",
                                              "pass_ms", "floor_ms", "floor_ratio",
                                              "normals")}
        flat.update({k: self.params.get(k) for k in PARAMETER_FIELDS})
        for name in REFERENCE_NAMES:
            stats = self.errors.get(name)
            for key in _STATS:
                flat[f"{key}_{name}"] = None if stats is None else _finite(getattr(stats, key))
            flat[f"pareto_{name}"] = bool(self.pareto.get(name, False))
        flat.update(ssao_ms_runs=list(self.ssao_ms_runs), frame_ms_runs=list(self.frame_ms_runs),
                    params=dict(self.params))
        return {k: flat[k] for k in (*CSV_FIELDS, *RUN_FIELDS, "params")}

    @classmethod
    def from_json(cls, data: dict) -> BenchRecord:
        """A record from a bench JSON file (of this or an older release: fields it lacks
        are None). ValueError if it has no rays, distribution or ssao_ms."""
        missing = [k for k in ("rays", "distribution", "ssao_ms") if k not in data]
        if missing:
            raise ValueError(f"has no {', '.join(missing)}")
        known = {f.name for f in fields(cls)} - {"errors", "pareto"}
        record = cls(**{"radius": math.nan, **{k: data[k] for k in known if k in data}})
        record.interleave = bool(record.interleave)
        record.technique = record.technique or DEFAULT_TECHNIQUE  # files before GTAO: none
        if not isinstance(record.params, dict):
            record.params = {}
        if "tag" not in data and data.get("slices") is not None:
            # files before the records carried their tag: GTAO's slices x steps
            record.tag = f"{data['slices']}x{data.get('steps')}"
        for name in REFERENCE_NAMES:
            if data.get(f"rmse_{name}") is not None:
                values = {k: data.get(f"{k}_{name}") for k in _STATS}
                record.errors[name] = ErrorStats(
                    **{k: math.nan if v is None else float(v) for k, v in values.items()},
                    pixels=0)
            if f"pareto_{name}" in data:
                record.pareto[name] = bool(data[f"pareto_{name}"])
        return record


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


def mark_pareto(records: list[BenchRecord]) -> None:
    """Set every record's ``pareto`` flags: on the front of SSAO ms against its RMSE for
    each reference. Against the ray-traced truth, which every technique shares, over all
    the records together; against the converged result, within each technique, since each
    is measured against its own."""
    for name in REFERENCE_NAMES:
        groups = [records] if name == "raytraced" else \
            [[r for r in records if r.technique == t]
             for t in dict.fromkeys(r.technique for r in records)]
        for group in groups:
            points = [(r.ssao_ms if r.ssao_ms is not None else math.nan,
                       r.rmse(name) if r.rmse(name) is not None else math.nan) for r in group]
            for r, on in zip(group, pareto_front(points), strict=True):
                r.pareto[name] = on


@dataclass
class Curves:
    """Records to draw, and where they come from: a sweep in the window or a bench file."""

    source: str  # "sweep" or the file's path
    records: list[BenchRecord]
    size: tuple[int, int] | None = None
    scene: str = "?"
    truth: str = "ray-traced truth"  # what "raytraced" was measured against


def load_bench_json(path: Path | str) -> Curves:
    """The records of a file written by ``ssao-inspector bench --json``. Raises ValueError
    (one line, naming the file) on anything else."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a bench result ({exc})") from exc
    items = data.get("records") if isinstance(data, dict) else None
    if not isinstance(items, list) or not items:
        raise ValueError(f"{path}: no 'records' list (is it ssao-inspector bench --json?)")
    records = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise ValueError(f"{path}: records[{i}] is not a record")
        try:
            records.append(BenchRecord.from_json(item))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: records[{i}] {exc}") from None
    if not all(len(r.pareto) == len(REFERENCE_NAMES) for r in records):
        mark_pareto(records)
    size = data.get("size")
    scene = data.get("scene") if isinstance(data.get("scene"), dict) else {}
    refs = data.get("references") if isinstance(data.get("references"), dict) else {}
    truth = refs.get("raytraced") if isinstance(refs.get("raytraced"), dict) else {}
    # a replayed frame's bench measured against the frame's own AO pass ("source": its file)
    return Curves(source=str(path), records=records,
                  size=tuple(size) if isinstance(size, list) and len(size) == 2 else None,
                  scene=scene.get("name", "?"),
                  truth="the frame's AO pass" if "source" in truth else "ray-traced truth")


@dataclass
class BenchResult:
    """What ``ssao-inspector bench`` measured: where (machine, scene, size), against what
    (references: their ray counts and times), and one record per setting."""

    machine: dict
    scene: dict  # name, path, triangles
    size: tuple[int, int]
    config: dict
    covered_pixels: int
    references: dict | None  # None when timed only
    records: list[BenchRecord]
    without_ssao: dict  # the final image with SSAO off: forward pass against deferred
    # with --peer: each GTAO setting's pass timed against the peer's (gl/peer.py)
    peer: dict | None = None

    def to_json(self) -> dict:
        out = {
            "machine": self.machine, "scene": self.scene, "size": list(self.size),
            "config": self.config, "covered_pixels": self.covered_pixels,
            "references": self.references, "records": [r.to_json() for r in self.records],
            "without_ssao": self.without_ssao,
        }
        if self.peer is not None:
            out["peer"] = self.peer
        return out
