"""Log-log line plots with matplotlib's Agg canvas: no pyplot, no GUI backend, no Qt.

Made for the bench's error-against-time picture: a few panels side by side, x in
milliseconds and y an error (RMSE), both on log axes; one line per series, each point
tagged (its ray count), the Pareto front ringed and joined by its staircase (the least
error reachable within a time). Tags are placed so that they overlap no other tag and no
marker and stay inside their axes (`_place_tags`). Sizes are in display pixels at the
figure's dpi unless they say points (1/72 inch).
"""

from __future__ import annotations

import itertools
import math
import textwrap
from dataclasses import dataclass, field

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

DPI = 100
SIZE = (1120, 520)  # pixels at DPI: two panels of 560
FRONT_LABEL = "Pareto front (over all settings)"
_PALETTE = {"uniform": (214, 39, 40), "hammersley": (31, 119, 180), "fibonacci": (44, 160, 44)}
_OTHER_COLOURS = [(148, 103, 189), (255, 127, 14), (140, 86, 75), (227, 119, 194)]
_FRONT = (150 / 255, 150 / 255, 150 / 255)
_DOT, _RING, _TAG = 5.0, 11.0, 8.0  # points: a point's marker, a front point's ring, tag text
# once a free candidate is known, how many are tried for one that crosses no line: the
# eight neighbours and the two nearest rings, so that a leader stays short
_PREFER = 40
# log tick mantissas, coarse to fine: the first set giving three ticks in view is used, so
# a range within one decade still gets several labelled ticks
_MANTISSAS = [(1,), (1, 2, 5), (1, 1.5, 2, 3, 5, 7), (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 9),
              tuple(round(1 + 0.1 * i, 1) for i in range(90))]


@dataclass
class Series:
    """One line: x in milliseconds, y an RMSE. Points whose x or y is None, NaN or <= 0 are
    skipped. `tags` (optional) labels each point (the ray count); `front` (optional) says
    which points are on the panel's Pareto front."""

    label: str
    x: list[float]
    y: list[float | None]
    tags: list[str] = field(default_factory=list)
    front: list[bool] = field(default_factory=list)


def _points(series: Series) -> list[tuple[float, float, str, bool]]:
    n = len(series.x)
    return [(x, y, t, f) for x, y, t, f in zip(series.x, series.y, series.tags or [""] * n,
                                               series.front or [False] * n, strict=True)
            if all(v is not None and math.isfinite(v) and v > 0 for v in (x, y))]


def _colours(labels: list[str]) -> dict[str, tuple[float, float, float]]:
    """RGB (0..1) per label: the three distributions keep theirs, any other label takes the
    other colours in order of first appearance, cycling."""
    out: dict[str, tuple[float, float, float]] = {}
    others = [label for label in dict.fromkeys(labels) if label not in _PALETTE]
    for label in dict.fromkeys(labels):
        rgb = _PALETTE.get(label) or _OTHER_COLOURS[others.index(label) % len(_OTHER_COLOURS)]
        out[label] = (rgb[0] / 255, rgb[1] / 255, rgb[2] / 255)
    return out


def _limits(values: list[float]) -> tuple[float, float]:
    """At least 0.3 decades around the values, plus 8 % of the span each side (log space)."""
    lo, hi = math.log10(min(values)), math.log10(max(values))
    span = max(hi - lo, 0.3)
    half = span / 2 + 0.08 * span
    return 10 ** ((lo + hi) / 2 - half), 10 ** ((lo + hi) / 2 + half)


def _ticks(lo: float, hi: float) -> list[float]:
    ticks: list[float] = []
    for mantissas in _MANTISSAS:
        # through the decimal text, so that 1.2 * 10**-1 is exactly 0.12
        values = (float(f"{m}e{e}") for e in range(math.floor(math.log10(lo)),
                                                    math.ceil(math.log10(hi)) + 1)
                  for m in mantissas)
        ticks = [v for v in values if lo <= v <= hi]
        if len(ticks) >= 3:
            break
    return ticks


def _panel(ax, title: str, series: list[Series], colours, xlabel: str, ylabel: str):
    """Draw one panel; return its tags to place and its markers, both as tuples that start
    (x, y, radius of the point's marker in points)."""
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel, fontsize=9.5)
    ax.set_ylabel(ylabel, fontsize=9.5)
    every = [p for sr in series for p in _points(sr)]
    if not every:
        ax.set(xticks=[], yticks=[])
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
        return [], []
    ax.set(xscale="log", yscale="log")
    for axis, values, set_lim in ((ax.xaxis, [p[0] for p in every], ax.set_xlim),
                                  (ax.yaxis, [p[1] for p in every], ax.set_ylim)):
        lo, hi = _limits(values)
        set_lim(lo, hi)
        axis.set_major_locator(FixedLocator(_ticks(lo, hi)))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_locator(NullLocator())
    ax.tick_params(labelsize=8.5)
    ax.grid(True, color="0.9", linewidth=0.7)
    ax.set_axisbelow(True)
    front = sorted((x, y) for x, y, _, on in every if on)
    if len(front) > 1:
        stairs = [front[0]] + [c for (_, ya), (xb, yb) in itertools.pairwise(front)
                               for c in ((xb, ya), (xb, yb))]
        ax.plot(*zip(*stairs, strict=True), color=_FRONT, linewidth=4, zorder=1.5,
                solid_joinstyle="miter", gid="pareto-staircase")
    tags = []
    for sr in series:
        points, colour = _points(sr), colours[sr.label]
        if points:
            ax.plot([p[0] for p in points], [p[1] for p in points], color=colour,
                    linestyle="--" if sr.label.endswith(" interleaved") else "-",
                    linewidth=1.6, marker="o", markersize=_DOT, zorder=2)
            tags += [(x, y, (_RING if on else _DOT) / 2, t, colour)
                     for x, y, t, on in points if t]
    if front:
        ax.plot(*zip(*front, strict=True), linestyle="none", marker="o", markersize=_RING,
                markerfacecolor="none", markeredgecolor="black", markeredgewidth=1, zorder=3,
                gid="pareto-rings")
    return tags, [(x, y, (_RING if on else _DOT) / 2) for x, y, _, on in every]


def _candidates(gap: float):
    """(dx, dy, leader) offsets in pixels from a point: its eight neighbours just outside the
    marker, then rings further out at 16 angles, which need a leader line."""
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
        yield dx * gap, dy * gap, False
    for step in range(1, 16):
        for k in range(16):
            a = math.pi * k / 8
            yield (gap + 7 * step) * math.cos(a), (gap + 7 * step) * math.sin(a), True


def _nearest(box, x: float, y: float) -> tuple[float, float]:
    return min(max(x, box.x0), box.x1), min(max(y, box.y0), box.y1)


def _put(tag, dx: float, dy: float, px_per_pt: float, renderer):
    """Move the tag to (dx, dy) pixels from its point, its box on that side; its new box."""
    d = math.hypot(dx, dy)
    tag.set_horizontalalignment("left" if dx > 0.35 * d else "right" if dx < -0.35 * d
                                else "center")
    tag.set_verticalalignment("bottom" if dy > 0.35 * d else "top" if dy < -0.35 * d
                              else "center")
    tag.xyann = (dx / px_per_pt, dy / px_per_pt)
    return tag.get_window_extent(renderer)


def _place_tags(ax, tags, markers, renderer) -> None:
    """Put each tag at the first candidate offset (`_candidates`) whose box, as the renderer
    measures it, stays inside the axes and clears the tags placed so far and every marker.
    Among the nearer candidates, one that crosses no line is preferred (a tag on a line, the
    thick staircase above all, is hard to read). Nothing free: the first candidate. Needs
    the final limits and layout."""
    px_per_pt = ax.figure.dpi / 72
    frame = ax.get_window_extent(renderer).padded(-2)
    circles = [(*ax.transData.transform((x, y)), r * px_per_pt + 1) for x, y, r in markers]
    lines = [ln.get_transform().transform_path(ln.get_path()) for ln in ax.get_lines()
             if ln.get_linestyle() != "None"]
    placed = []
    for x, y, radius, text, colour in tags:
        px, py = ax.transData.transform((x, y))
        own = radius * px_per_pt + 1
        tag = ax.annotate(text, (x, y), (0, 0), textcoords="offset points", fontsize=_TAG,
                          color=colour, zorder=4, gid="tag")
        chosen = None
        for i, candidate in enumerate(_candidates(own + 1)):
            if chosen and i >= _PREFER:
                break
            box = _put(tag, *candidate[:2], px_per_pt, renderer)
            if not (frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1)) or any(
                    box.padded(1).overlaps(b) for b in placed) or any(
                    math.dist(_nearest(box, cx, cy), (cx, cy)) < r for cx, cy, r in circles):
                continue
            chosen = chosen or candidate
            if not any(path.intersects_bbox(box, filled=False) for path in lines):
                chosen = candidate
                break
        dx, dy, leader = chosen or (own + 1, 0, False)
        box = _put(tag, dx, dy, px_per_pt, renderer)
        placed.append(box)
        if leader:
            # from the marker's edge to the nearest point of the tag's box
            end = _nearest(box, px, py)
            t = own / math.dist(end, (px, py))
            start = (px + (end[0] - px) * t, py + (end[1] - py) * t)
            (sx, sy), (ex, ey) = ax.transData.inverted().transform([start, end])
            (line,) = ax.plot([sx, ex], [sy, ey], color=colour, linewidth=0.6, zorder=3.5,
                              gid="leader")
            lines.append(line.get_transform().transform_path(line.get_path()))


def loglog_panels(panels: list[tuple[str, list[Series]]], xlabel: str, ylabel: str,
                  caption: str = "") -> Figure:
    """A figure (SIZE pixels at DPI, Agg canvas) with one log-log panel per (title, series)
    side by side, one legend under them (the series labels and the front) and the caption
    as a line of small text under the legend."""
    figure = Figure(figsize=(SIZE[0] / DPI, SIZE[1] / DPI), dpi=DPI)
    FigureCanvasAgg(figure)
    axes = figure.subplots(1, max(len(panels), 1), squeeze=False)[0]
    figure.subplots_adjust(top=0.93)
    labels = list(dict.fromkeys(sr.label for _, series in panels for sr in series))
    colours = _colours(labels)
    drawn = [_panel(ax, title, series, colours, xlabel, ylabel)
             for ax, (title, series) in zip(axes, panels, strict=False)]

    renderer = figure.canvas.get_renderer()
    width, height = figure.bbox.width, figure.bbox.height
    floor = 2.0
    if caption:
        note = figure.text(0.5, 2 / height, caption, ha="center", va="bottom", fontsize=8)
        wide = note.get_window_extent(renderer).width
        if wide > width - 16:
            note.set_text(textwrap.fill(caption, int(len(caption) * (width - 16) / wide)))
        floor = note.get_window_extent(renderer).y1 + 2
    handles = [Line2D([], [], color=colours[label], marker="o", markersize=_DOT, linewidth=1.6,
                      linestyle="--" if label.endswith(" interleaved") else "-")
               for label in labels]
    handles.append(Line2D([], [], color=_FRONT, linewidth=4, marker="o", markersize=_RING,
                          markerfacecolor="none", markeredgecolor="black"))
    names = [*labels, FRONT_LABEL]
    for rows in range(1, len(names) + 1):
        ncols = math.ceil(len(names) / rows)
        # matplotlib fills a legend column by column: this order reads row by row
        order = [i for c in range(ncols) for i in range(c, len(names), ncols)]
        legend = figure.legend([handles[i] for i in order], [names[i] for i in order],
                               loc="lower center", bbox_to_anchor=(0.5, floor / height),
                               ncols=ncols, frameon=False, fontsize=9, handlelength=2.4,
                               columnspacing=1.4)
        if legend.get_window_extent(renderer).width <= width - 16 or ncols == 1:
            break
        legend.remove()
    # room left of each axes for its y label and tick labels, below for its x label and tick
    # labels, above the legend
    boxes = [(ax.get_window_extent(renderer), ax.get_tightbbox(renderer)) for ax in axes]
    side = max(frame.x0 - tight.x0 for frame, tight in boxes) + 8
    depth = max(frame.y0 - tight.y0 for frame, tight in boxes) + 8
    inner = (width - side - 10 - (len(axes) - 1) * side) / len(axes)
    figure.subplots_adjust(left=side / width, right=1 - 10 / width, wspace=side / inner,
                           bottom=(legend.get_window_extent(renderer).y1 + depth) / height)
    figure.canvas.draw()
    for ax, (tags, markers) in zip(axes, drawn, strict=False):
        _place_tags(ax, tags, markers, renderer)
    return figure


def save_png(figure: Figure, target) -> None:
    """Write the figure as PNG (Agg, at the figure's dpi) to a path or a binary file object."""
    FigureCanvasAgg(figure).print_png(target)
