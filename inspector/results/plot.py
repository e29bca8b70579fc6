"""The bench's error against time with matplotlib's Agg canvas (no pyplot, no Qt): log-log
panels, a line per series with its points tagged (ray counts) where no tag overlaps
another or a marker, the Pareto front ringed and joined by its staircase (the least error
reachable within a time). Sizes are display pixels unless they say points (1/72 inch)."""

from __future__ import annotations

import itertools
import math
import textwrap
from dataclasses import dataclass, field

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

from gl.techniques import TECHNIQUES

DPI = 100
SIZE = (1120, 520)  # pixels at DPI: two panels of 560
FRONT_LABEL = "Pareto front (converged: per technique)"
# each technique's lines in the colours it declares (gl/techniques: ``plot_lines``)
_PALETTE = {key: color for spec in TECHNIQUES.values()
            for key, (color, _) in spec.plot_lines.items()}
_OTHER_COLOURS = [(227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
_FRONT = (150 / 255,) * 3
_DOT, _RING, _TAG = 5.0, 11.0, 8.0  # points: a point's marker, a front point's ring, tag text
# log tick mantissas, coarse to fine: the first giving three ticks in view is used, so that a
# range within one decade still gets several labelled ticks (the views span >= 0.3 decades)
_MANTISSAS = [(1,), (1, 2, 5), (1, 1.5, 2, 3, 5, 7), (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 9)]


@dataclass
class Series:
    """One line: x in milliseconds, y an RMSE; points whose x or y is None, NaN or <= 0 are
    skipped. ``tags`` label the points (ray counts), ``front`` marks those on the front;
    series of one ``group`` share one front (one staircase)."""

    label: str
    x: list[float]
    y: list[float | None]
    tags: list[str] = field(default_factory=list)
    front: list[bool] = field(default_factory=list)
    group: str = ""


def _points(s: Series) -> list[tuple[float, float, str, bool]]:
    n = len(s.x)
    return [p for p in zip(s.x, s.y, s.tags or [""] * n, s.front or [False] * n, strict=True)
            if all(v is not None and math.isfinite(v) and v > 0 for v in p[:2])]


def _colours(labels: list[str]) -> dict[str, tuple[float, float, float]]:
    """Each line in its technique's colour (an interleaved line as its plain one, dashed);
    other labels take the others in order."""
    def key(label: str) -> str:
        return label.removesuffix(" interleaved")

    others = list(dict.fromkeys(key(label) for label in labels if key(label) not in _PALETTE))
    return {label: tuple(c / 255 for c in _PALETTE.get(key(label)) or _OTHER_COLOURS[
        others.index(key(label)) % len(_OTHER_COLOURS)]) for label in labels}


def _line(colour, label: str = "", **style) -> dict:
    dashed = label.endswith(" interleaved")
    return {"color": colour, "linestyle": "--" if dashed else "-", "linewidth": 1.6,
            "marker": "o", "markersize": _DOT, **style}


def _log_axis(axis, set_limits, values: list[float]) -> None:
    """Limits: at least 0.3 decades, 8 % of the span beyond the data; plain-number ticks."""
    lo, hi = math.log10(min(values)), math.log10(max(values))
    half = 0.58 * max(hi - lo, 0.3)
    lo, hi = 10 ** ((lo + hi) / 2 - half), 10 ** ((lo + hi) / 2 + half)
    set_limits(lo, hi)
    decades = range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    for mantissas in _MANTISSAS:  # through the text, so that 1.2e-1 is exactly 0.12
        ticks = [v for e in decades for m in mantissas if lo <= (v := float(f"{m}e{e}")) <= hi]
        if len(ticks) >= 3:
            break
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(NullLocator())


def _panel(ax, title, series, colours, xlabel, ylabel):
    """Draw one panel; return its tags (x, y, marker radius in points, text, colour) and
    its markers (x, y, radius in points)."""
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel, fontsize=9.5)
    ax.set_ylabel(ylabel, fontsize=9.5)
    every = [p for s in series for p in _points(s)]
    if not every:
        ax.set(xticks=[], yticks=[])
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
        return [], []
    ax.set(xscale="log", yscale="log")
    _log_axis(ax.xaxis, ax.set_xlim, [p[0] for p in every])
    _log_axis(ax.yaxis, ax.set_ylim, [p[1] for p in every])
    ax.tick_params(labelsize=8.5)
    ax.grid(True, color="0.9", linewidth=0.7)
    ax.set_axisbelow(True)
    front = sorted((x, y) for x, y, _, on in every if on)
    for group in dict.fromkeys(s.group for s in series):
        steps = sorted((x, y) for s in series if s.group == group
                       for x, y, _, on in _points(s) if on)
        if len(steps) > 1:  # each front point holds its error until the next one's time
            stairs = [steps[0]] + [c for (_, ya), (xb, yb) in itertools.pairwise(steps)
                                   for c in ((xb, ya), (xb, yb))]
            ax.plot(*zip(*stairs, strict=True), color=_FRONT, linewidth=4, zorder=1.5,
                    solid_joinstyle="miter", gid="pareto-staircase")
    for s in series:
        if points := _points(s):
            ax.plot([p[0] for p in points], [p[1] for p in points],
                    **_line(colours[s.label], s.label, zorder=2))
    if front:
        ax.plot(*zip(*front, strict=True), linestyle="none", marker="o", markersize=_RING,
                markerfacecolor="none", markeredgecolor="black", markeredgewidth=1, zorder=3,
                gid="pareto-rings")
    markers = [(x, y, (_RING if on else _DOT) / 2, t, colours[s.label])
               for s in series for x, y, t, on in _points(s)]
    return [m for m in markers if m[3]], [m[:3] for m in markers]


def _candidates(gap: float):
    """(dx, dy, leader) pixel offsets: the eight neighbours just outside the marker, then
    rings further out at 16 angles, reached by a leader line."""
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
        yield dx * gap, dy * gap, False
    for step, k in itertools.product(range(1, 16), range(16)):
        r, a = gap + 7 * step, math.pi * k / 8
        yield r * math.cos(a), r * math.sin(a), True


def _nearest(box, x: float, y: float) -> tuple[float, float]:
    return min(max(x, box.x0), box.x1), min(max(y, box.y0), box.y1)


def _place_tags(ax, tags, markers, renderer) -> None:
    """Each tag at the first candidate offset whose box (as the renderer measures it) stays
    inside the axes and clears the tags placed so far and every marker; among the first 40,
    one that crosses no line is preferred (a tag on the staircase is hard to read)."""
    px = ax.figure.dpi / 72
    frame = ax.get_window_extent(renderer).padded(-2)
    circles = [(*ax.transData.transform((x, y)), r * px + 1) for x, y, r in markers]
    lines = [ln.get_transform().transform_path(ln.get_path()) for ln in ax.get_lines()
             if ln.get_linestyle() != "None"]
    placed = []
    for x, y, radius, text, colour in tags:
        (cx, cy), own = ax.transData.transform((x, y)), radius * px + 1
        tag = ax.annotate(text, (x, y), (0, 0), textcoords="offset points", fontsize=_TAG,
                          color=colour, zorder=4, gid="tag")

        def put(dx, dy, tag=tag):  # the tag's box, on the side the offset points to
            d = math.hypot(dx, dy)
            tag.set(ha="left" if dx > 0.35 * d else "right" if dx < -0.35 * d else "center",
                    va="bottom" if dy > 0.35 * d else "top" if dy < -0.35 * d else "center")
            tag.xyann = (dx / px, dy / px)
            return tag.get_window_extent(renderer)

        chosen = None
        for i, (dx, dy, leader) in enumerate(_candidates(own + 1)):
            if chosen and i >= 40:
                break
            box = put(dx, dy)
            if frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1) \
                    and not any(box.padded(1).overlaps(b) for b in placed) \
                    and all(math.dist(_nearest(box, u, v), (u, v)) >= r for u, v, r in circles):
                chosen = chosen or (dx, dy, leader)
                if not any(path.intersects_bbox(box, filled=False) for path in lines):
                    chosen = (dx, dy, leader)
                    break
        dx, dy, leader = chosen or (own + 1, 0, False)
        placed.append(box := put(dx, dy))
        if leader:  # from the marker's edge to the nearest point of the tag's box
            end = _nearest(box, cx, cy)
            t = own / math.dist(end, (cx, cy))
            ends = ax.transData.inverted().transform([(cx + (end[0] - cx) * t,
                                                       cy + (end[1] - cy) * t), end])
            (line,) = ax.plot(*ends.T, color=colour, linewidth=0.6, zorder=3.5, gid="leader")
            lines.append(line.get_transform().transform_path(line.get_path()))


def loglog_panels(panels: list[tuple[str, list[Series]]], xlabel: str, ylabel: str,
                  caption: str = "") -> Figure:
    """A figure (SIZE pixels at DPI, Agg canvas): one log-log panel per (title, series), one
    legend under them (the series labels and the front), the caption under the legend."""
    figure = Figure(figsize=(SIZE[0] / DPI, SIZE[1] / DPI), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    caption = textwrap.fill(caption, 190)
    strip = (caption.count("\n") + 1) * 13 + 6 if caption else 1
    # the panels and their legend, laid out, above; the caption in a strip of its own below
    plots, below = figure.subfigures(2, 1, height_ratios=(SIZE[1] - strip, strip))
    below.text(0.5, 0.5, caption, ha="center", va="center", fontsize=8)
    axes = plots.subplots(1, max(len(panels), 1), squeeze=False)[0]
    labels = list(dict.fromkeys(s.label for _, series in panels for s in series))
    colours = _colours(labels)
    drawn = [_panel(ax, title, series, colours, xlabel, ylabel)
             for ax, (title, series) in zip(axes, panels, strict=False)]
    handles = [Line2D([], [], **_line(colours[label], label)) for label in labels]
    handles.append(Line2D([], [], **_line(_FRONT, linewidth=4, markersize=_RING,
                                          markerfacecolor="none", markeredgecolor="black")))
    names, renderer = [*labels, FRONT_LABEL], figure.canvas.get_renderer()
    for rows in range(1, len(names) + 1):  # as few rows as fit the width
        ncols = math.ceil(len(names) / rows)
        order = [i for c in range(ncols) for i in range(c, len(names), ncols)]  # row by row
        legend = plots.legend([handles[i] for i in order], [names[i] for i in order],
                              loc="outside lower center", ncols=ncols, frameon=False,
                              fontsize=9, handlelength=2.4, columnspacing=1.4)
        if legend.get_window_extent(renderer).width <= SIZE[0] - 16 or ncols == 1:
            break
        legend.remove()
    figure.canvas.draw()  # the layout, final before the tags are measured; then frozen
    figure.set_layout_engine("none")
    for ax, (tags, markers) in zip(axes, drawn, strict=False):
        _place_tags(ax, tags, markers, renderer)
    return figure


def save_png(figure: Figure, target) -> None:
    """Write the figure as PNG (Agg, at the figure's dpi) to a path or a binary file object."""
    FigureCanvasAgg(figure).print_png(target)
