"""The pixel inspector's table as CSV or JSON (no Qt: plain files from a probe), written
atomically like every other output."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from .files import write_atomic, write_text
from .probe import Probe

# Pixel coordinates are (x, y) = (column, row) from the image's top-left corner, as
# everywhere in the window. A record's list values (vectors, positions) are split into one
# column per component, named by these suffixes; the columns are the records' own keys,
# whatever the technique (gl/twin/*: ``records()``).
COMPONENT_SUFFIXES = "xyzw"


def flat_record(record: dict) -> dict:
    """``record`` with each list or tuple value split into columns key_x, key_y, ..."""
    row = {}
    for key, value in record.items():
        if isinstance(value, (list, tuple)):
            names = COMPONENT_SUFFIXES if len(value) <= len(COMPONENT_SUFFIXES) else None
            for k, component in enumerate(value):
                row[f"{key}_{names[k] if names else k}"] = component
        else:
            row[key] = value
    return row


def reference_fields(probe: Probe) -> dict:
    """The pixel's visibility as the CPU, the GPU and both references give it (None where
    there is none: SSAO off, no current references)."""
    refs = probe.references
    return {
        "visibility_cpu": probe.cpu_visibility,
        "visibility_gpu": probe.gpu_visibility,
        "visibility_converged": None if refs is None else refs.converged,
        "visibility_raytraced": None if refs is None else refs.raytraced,
    }


def probe_summary(probe: Probe, scene_name: str = "") -> dict:
    i = probe.inspection
    refs = probe.references
    spec = probe.spec
    values = spec.values(probe.settings)
    settings = probe.settings.to_dict()
    settings["params"] = spec.parameters.as_dict(values)  # the technique's, every one
    summary = {
        "scene": scene_name,
        "technique": probe.settings.technique,
        "sample_setting": spec.samples_text(values),  # "64 fibonacci rays", "GTAO 4x8"
        "pixel": list(probe.pixel),
        "status": i.status,
        "position": i.position.tolist(),
        "normal": i.normal.tolist(),
        "settings": settings,
        "visibility_cpu": probe.cpu_visibility,
        "visibility_gpu": probe.gpu_visibility,
        "agree": probe.agree,
        "visibility_converged": None if refs is None else refs.converged,
        "visibility_raytraced": None if refs is None else refs.raytraced,
        "reference_rays": None if refs is None else {"converged": refs.converged_rays,
                                                     "raytraced": refs.truth_rays},
    }
    summary.update(spec.export_fields(i))  # per-slice data, say
    return summary


def table_rows(probe: Probe) -> list[dict]:
    """One flat dict per sample: its record's keys (vectors split into columns), plus the
    sample's kind, the pixel, the settings and the pixel's visibilities."""
    rows = []
    # the same on every row: the pixel's and the settings', not the sample's (a CSV read
    # alone still says which pixel of which setting it is)
    pixel = {"pixel_x": int(probe.pixel[0]), "pixel_y": int(probe.pixel[1]),
             "technique": probe.settings.technique,
             "setting": probe.spec.status_text(probe.settings),
             "radius": probe.settings.radius, "cosine": probe.settings.cosine,
             "interpolate": probe.settings.interpolate, **reference_fields(probe)}
    for record, kind in zip(probe.inspection.records(), probe.kinds, strict=True):
        row = flat_record(record)
        row["kind"] = str(kind)
        row.update(pixel)
        rows.append(row)
    return rows


def write_csv(path: Path | str, probe: Probe) -> Path:
    rows = table_rows(probe)

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)

    return write_atomic(path, write)


def write_json(path: Path | str, probe: Probe, scene_name: str = "") -> Path:
    data = probe_summary(probe, scene_name)
    data["samples"] = [dict(r, kind=str(k))
                       for r, k in zip(probe.inspection.records(), probe.kinds, strict=True)]
    return write_text(path, json.dumps(data, indent=1, allow_nan=True) + "\n")
