"""A bench result as files (JSON, CSV, a plot) and as the table the command prints."""

from __future__ import annotations

import csv
import datetime
import json
import math
import subprocess
from pathlib import Path

from gl.techniques import technique

from .files import write_atomic, write_text
from .plot import Series, loglog_panels, save_png
from .records import CSV_FIELDS, REFERENCE_NAMES, BenchResult

PANEL_TITLES = {"converged": "sampling error: RMSE vs its technique's converged result",
                "raytraced": "total error: RMSE vs the ray-traced truth"}


def _json_safe(value):
    """NaN and infinities as null (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip()


def run_stamp() -> dict:
    """What a bench file is stamped with besides its ``machine`` (docs/results.py prints both
    under its tables): the commit of the checkout this code runs from ("+changes" when its
    tree differs from it, "unknown" outside a checkout) and the date."""
    root = Path(__file__).resolve().parents[2]
    commit = None
    if _git(root, "rev-parse", "--show-toplevel") == str(root):
        commit = _git(root, "rev-parse", "--short", "HEAD")
        if commit and _git(root, "status", "--porcelain"):
            commit += "+changes"
    return {"commit": commit or "unknown",
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}


def write_json(result: BenchResult, path: Path) -> None:
    """The result as JSON (``BenchResult.to_json``), with a ``run`` stamp (``run_stamp``)."""
    data = {**result.to_json(), "run": run_stamp()}
    text = json.dumps(_json_safe(data), indent=2, allow_nan=False) + "\n"
    write_text(path, text)


def write_csv(result: BenchResult, path: Path) -> None:
    def write(tmp: str) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
            writer.writeheader()
            for r in result.records:
                row = _json_safe(r.to_json())
                writer.writerow({k: "" if row[k] is None else row[k] for k in CSV_FIELDS})

    write_atomic(path, write)


def plot_panels(records) -> list[tuple[str, list[Series]]]:
    """One panel per reference: a series per line (distribution or GTAO, interleaved or
    not), its points in order of samples, tagged with their setting."""
    panels = []
    for name in REFERENCE_NAMES:
        series = []
        for label in dict.fromkeys(r.label for r in records):
            rows = sorted((r for r in records if r.label == label), key=lambda r: r.rays)
            # against the converged result each technique has its own front
            group = rows[0].technique if name == "converged" else ""
            series.append(Series(label=label, x=[r.ssao_ms for r in rows],
                                 y=[r.rmse(name) for r in rows],
                                 tags=[r.tag for r in rows],
                                 front=[r.pareto.get(name, False) for r in rows], group=group))
        panels.append((PANEL_TITLES[name], series))
    return panels


def point_tags(records) -> str:
    """What the points' labels count, for each technique on the plot: "rays (hemisphere),
    slices x steps (gtao, bitmask)"."""
    names = list(dict.fromkeys(r.technique for r in records))
    meanings: dict[str, list[str]] = {}
    for name in names:
        meanings.setdefault(technique(name).point_tags, []).append(name)
    return ", ".join(f"{m} ({', '.join(n)})" for m, n in meanings.items())


def write_plot(result: BenchResult, path: Path) -> None:
    w, h = result.size
    caption = (f"{result.scene['name']}, {w}x{h}, radius {result.records[0].radius:g}; "
               f"SSAO pass ms (median of {result.config['repeat']}) on "
               f"{result.machine['gl_renderer']}; labels: {point_tags(result.records)}; "
               "ringed: Pareto front")
    figure = loglog_panels(plot_panels(result.records),
                           "SSAO [ms]: the pass, plus its blur when interleaved",
                           "RMSE of visibility", caption)
    write_atomic(path, lambda tmp: save_png(figure, tmp))


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_table(result: BenchResult) -> str:
    def line(record) -> str:  # its line's name; the interleaving has a column of its own
        return record.label.removesuffix(" interleaved")

    width = max([12, *(len(line(r)) for r in result.records)])
    head = (f"{'distribution':<{width}} {'il':>2} {'setting':>7} {'samples':>7} {'ssao ms':>8} "
            f"{'frame ms':>9} "
            f"{'/floor':>6} {'rmse conv':>9} {'rmse rt':>8} {'bias rt':>8} {'p99 rt':>7}  front")
    lines = [head]
    for record in result.records:
        r = _json_safe(record.to_json())
        front = "".join(flag for flag, key in (("c", "pareto_converged"),
                                               ("r", "pareto_raytraced")) if r[key])
        lines.append(
            f"{line(record):<{width}} {'y' if r['interleave'] else 'n':>2} {record.tag:>7} "
            f"{r['rays']:>7} "
            f"{r['ssao_ms']:>8.2f} {r['frame_ms']:>9.2f} {r['floor_ratio']:>6.2f} "
            f"{_fmt(r['rmse_converged'], '9.4f')} {_fmt(r['rmse_raytraced'], '8.4f')} "
            f"{_fmt(r['bias_raytraced'], '+8.4f')} {_fmt(r['p99_raytraced'], '7.4f')}  {front}"
        )
    return "\n".join(lines)
