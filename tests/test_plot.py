"""The bench's log-log plot (inspector/results/plot.py): content, colours, tag layout
measured with the Agg renderer, PNG output, and that it loads neither Qt nor pyplot."""

from __future__ import annotations

import io
import itertools
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from inspector.results.plot import FRONT_LABEL, Series, loglog_panels, save_png

ROOT = Path(__file__).resolve().parents[1]
TITLES = ("sampling error: RMSE vs its technique's converged result",
          "total error: RMSE vs the ray-traced truth")
XLABEL, YLABEL = "SSAO [ms]: the pass, plus its blur when interleaved", "RMSE of visibility"
RAYS = ["4", "8", "16", "32", "64", "128"]

# a bench table, as an earlier run measured it: (label, ms, RMSE vs converged, RMSE vs
# ray-traced, ray counts)
TABLE = [
    ("fibonacci", [5.0, 7.5, 10.8, 18.8, 32.8, 63.6], [0.064, 0.035, 0.021, 0.012, 0.0071, 0.0043],
     [0.129, 0.119, 0.117, 0.117, 0.117, 0.117], RAYS),
    ("hammersley", [19.2], [0.014], [0.118], ["32"]),
    ("uniform", [20.5, 66.4], [0.028, 0.016], [0.118, 0.120], ["32", "128"]),
    ("hammersley interleaved", [16.9], [0.020], [0.118], ["4"]),
    ("fibonacci interleaved", [18.4], [0.016], [0.118], ["8"]),
]
# a full bench (every set, 4 to 128 rays, plain and interleaved): crowded, as in
# docs/pages/images/results/hemisphere_default_640.png
CROWDED = [
    ("uniform", [7.0, 10.0, 14.0, 20.0, 34.0, 66.0], [0.095, 0.078, 0.036, 0.028, 0.028, 0.016],
     [0.16, 0.14, 0.125, 0.119, 0.121, 0.120], RAYS),
    ("hammersley", [5.3, 7.6, 11.3, 19.2, 33.5, 64.5],
     [0.064, 0.036, 0.022, 0.014, 0.0078, 0.0046], [0.13, 0.122, 0.118, 0.117, 0.117, 0.117],
     RAYS),
    ("fibonacci", *TABLE[0][1:]),
    ("uniform interleaved", [18.5, 19.8, 23.0, 31.0, 47.0, 72.0],
     [0.040, 0.022, 0.022, 0.020, 0.0145, 0.0155], [0.125, 0.119, 0.119, 0.118, 0.118, 0.118],
     RAYS),
    ("hammersley interleaved", [16.9, 18.8, 24.0, 31.0, 46.0, 70.0],
     [0.020, 0.0165, 0.015, 0.0145, 0.0138, 0.0135], [0.118] * 6, RAYS),
    ("fibonacci interleaved", [17.5, 18.4, 26.0, 32.0, 47.0, 75.0],
     [0.020, 0.016, 0.0145, 0.014, 0.0136, 0.0135], [0.118] * 6, RAYS),
]


def _pareto(points: list[tuple[float, float]]) -> list[bool]:
    """On the front: no other point is at least as fast and as accurate, and better in one."""
    return [not any(a <= x and b <= y and (a, b) != (x, y) for a, b in points)
            for x, y in points]


def _panels(table) -> list[tuple[str, list[Series]]]:
    panels = []
    for column, title in zip((2, 3), TITLES, strict=True):
        front = iter(_pareto([p for row in table for p in zip(row[1], row[column], strict=True)]))
        panels.append((title, [Series(row[0], row[1], row[column], row[4],
                                      [next(front) for _ in row[1]]) for row in table]))
    return panels


def _draw(panels, caption="default, 640x480, radius 0.1; labels: ray count; ringed: front"):
    figure = loglog_panels(panels, XLABEL, YLABEL, caption)
    figure.canvas.draw()
    return figure, figure.canvas.get_renderer()


def _legend(figure):
    """The one legend, wherever in the figure (or its subfigures) it is."""
    (legend,) = [lg for f in (figure, *figure.subfigs) for lg in f.legends]
    return legend


def _by_gid(ax, gid: str):
    return [line for line in ax.get_lines() if line.get_gid() == gid]


def _tags(ax):
    return [t for t in ax.texts if t.get_gid() == "tag"]


def _markers(ax):
    """(x, y, radius) in display pixels of every marker drawn in the axes."""
    out = []
    for line in ax.get_lines():
        if line.get_marker() == "o":
            radius = line.get_markersize() / 2 * ax.figure.dpi / 72
            out += [(*xy, radius) for xy in ax.transData.transform(line.get_xydata())]
    return out


def _check_layout(figure, renderer) -> None:
    legend = _legend(figure).get_window_extent(renderer)
    for ax in figure.axes:
        frame = ax.get_window_extent(renderer)
        boxes = [t.get_window_extent(renderer) for t in _tags(ax)]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b), (a, b)
        for box in boxes:
            assert frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1), box
            for x, y, r in _markers(ax):
                nearest = (min(max(x, box.x0), box.x1), min(max(y, box.y0), box.y1))
                assert math.dist(nearest, (x, y)) >= r, (box, x, y, r)
        for label in (ax.xaxis.label, *ax.get_xticklabels()):
            assert not label.get_window_extent(renderer).overlaps(legend), label
        for label in (ax.yaxis.label, *ax.get_yticklabels(), ax.title):
            box = label.get_window_extent(renderer)
            assert figure.bbox.contains(box.x0, box.y0) and figure.bbox.contains(box.x1, box.y1)
            assert not any(box.overlaps(other.get_window_extent(renderer))
                           for other in figure.axes if other is not ax), label
        assert not any(box.overlaps(legend) for box in boxes)


def test_readme_data_layout_and_content():
    panels = _panels(TABLE)
    figure, renderer = _draw(panels)
    assert (figure.bbox.width, figure.bbox.height) == (1120, 520)
    assert len(figure.axes) == 2
    _check_layout(figure, renderer)
    # the fronts: all of Fibonacci and both interleaved sets vs converged, 4-16 vs ray-traced
    fronts = [[(x, y) for s in series for x, y, on in zip(s.x, s.y, s.front, strict=True) if on]
              for _, series in panels]
    assert len(fronts[0]) == 8 and sorted(fronts[1]) == [(5.0, 0.129), (7.5, 0.119),
                                                         (10.8, 0.117)]
    for ax, (title, series), front in zip(figure.axes, panels, fronts, strict=True):
        assert ax.get_title() == title and ax.get_xlabel() == XLABEL
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        front = sorted(front)
        stairs = [front[0]]
        for (_, ya), (xb, yb) in itertools.pairwise(front):
            stairs += [(xb, ya), (xb, yb)]
        (staircase,) = _by_gid(ax, "pareto-staircase")
        assert staircase.get_xydata() == pytest.approx(np.array(stairs))
        # beneath the series
        assert all(staircase.get_zorder() < line.get_zorder() for line in ax.get_lines()
                   if line.get_gid() is None)
        (rings,) = _by_gid(ax, "pareto-rings")
        assert np.array(sorted(map(tuple, rings.get_xydata()))) == pytest.approx(np.array(front))
        assert rings.get_markerfacecolor() == "none" and rings.get_markeredgecolor() == "black"
        tags = _tags(ax)
        assert [t.get_text() for t in tags] == [tag for s in series for tag in s.tags]
        colours = [line.get_color() for line in ax.get_lines() if line.get_gid() is None]
        assert [t.get_color() for t in tags] == [c for s, c in zip(series, colours, strict=True)
                                                 for _ in s.tags]
    legend = _legend(figure)
    assert [t.get_text() for t in legend.get_texts()] == [*(row[0] for row in TABLE),
                                                          FRONT_LABEL]
    caption = [t for f in (figure, *figure.subfigs) for t in f.texts
               if t.get_text().startswith("default")]
    assert caption and caption[0].get_window_extent(renderer).y1 <= \
        legend.get_window_extent(renderer).y0 + 1


def test_plain_number_ticks():
    figure, _ = _draw(_panels(TABLE))
    sampling, total = figure.axes
    labels = [t.get_text() for t in sampling.get_xticklabels()]
    assert labels == ["5", "10", "20", "50"]
    assert [t.get_text() for t in sampling.get_yticklabels()] == ["0.005", "0.01", "0.02",
                                                                  "0.05"]
    # 0.117-0.129: within one decade, still several labelled ticks, none outside the view
    for ax in figure.axes:
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            values = [t for t in axis.get_majorticklocs() if lo <= t <= hi]
            texts = [t.get_text() for t in axis.get_majorticklabels()]
            assert len(values) >= 2 and all(float(t) == pytest.approx(v)
                                            for t, v in zip(texts, values, strict=True))
            assert not any("10^" in t or "$" in t or "e" in t for t in texts)
            assert axis.get_minorticklocs().size == 0
    assert "0.12" in [t.get_text() for t in total.get_yticklabels()]


def test_crowded_bench_layout():
    figure, renderer = _draw(_panels(CROWDED))
    _check_layout(figure, renderer)
    # too wide for one row: the legend reads row by row, left to right
    legend = _legend(figure)
    texts = sorted(legend.get_texts(), key=lambda t: (-round(t.get_window_extent(renderer).y0),
                                                      t.get_window_extent(renderer).x0))
    assert [t.get_text() for t in texts] == [*(row[0] for row in CROWDED), FRONT_LABEL]
    assert len({round(t.get_window_extent(renderer).y0) for t in texts}) == 2
    for ax in figure.axes:
        assert len(_tags(ax)) == 36
        for leader in _by_gid(ax, "leader"):
            # a leader starts at the edge of a marker and ends on its tag's box
            (start, end) = ax.transData.transform(leader.get_xydata())
            assert any(math.isclose(math.dist(start, (x, y)), r + 1, abs_tol=0.5)
                       for x, y, r in _markers(ax))
            assert any(box.padded(0.5).contains(*end) for box in
                       (t.get_window_extent(renderer) for t in _tags(ax)))


def test_colours_follow_the_label():
    labels = ["fibonacci interleaved", "uniform", "a", "hammersley", "b", "c", "fibonacci",
              "d", "e interleaved"]
    series = [Series(label, [1.0 + i, 2.0 + i], [0.1, 0.05]) for i, label in enumerate(labels)]
    figure, _ = _draw([("first", series[:5]), ("second", series[5:] + series[:1])])
    # a technique's line in its own colour, interleaved or not (dashed); other labels the
    # other colours in order
    expected = {"uniform": (214, 39, 40), "hammersley": (31, 119, 180),
                "fibonacci": (44, 160, 44), "fibonacci interleaved": (44, 160, 44),
                "a": (227, 119, 194), "b": (127, 127, 127), "c": (188, 189, 34),
                "d": (23, 190, 207), "e interleaved": (227, 119, 194)}
    lines = [line for ax in figure.axes for line in ax.get_lines() if line.get_gid() is None]
    for line, s in zip(lines, series[:5] + series[5:] + series[:1], strict=True):
        assert to_rgb(line.get_color()) == pytest.approx([c / 255 for c in expected[s.label]])
        assert line.get_linestyle() == ("--" if s.label.endswith(" interleaved") else "-")
    legend = _legend(figure)
    handles = dict(zip((t.get_text() for t in legend.get_texts()), legend.legend_handles,
                       strict=True))
    assert sorted(handles) == sorted([*labels, FRONT_LABEL])
    for label in labels:
        assert to_rgb(handles[label].get_color()) == pytest.approx(
            [c / 255 for c in expected[label]])
    assert to_rgb(handles[FRONT_LABEL].get_color()) == pytest.approx([150 / 255] * 3)


def test_headless_no_qt_no_pyplot():
    code = textwrap.dedent("""
        import io, sys
        from inspector.results.plot import Series, loglog_panels, save_png
        figure = loglog_panels([("t", [Series("fibonacci", [5.0, 10.0], [0.1, 0.05], ["4", "8"],
                                              [True, True])])], "ms", "rmse", "caption")
        save_png(figure, io.BytesIO())
        bad = sorted(m for m in sys.modules
                     if m.split(".")[0] in ("PySide6", "shiboken6", "PyQt5", "PyQt6", "pyqtgraph"))
        assert not bad, bad
        assert "matplotlib.pyplot" not in sys.modules
        print("headless ok")
    """)
    # a Qt backend asked for by the environment must not be loaded either
    env = {**os.environ, "MPLBACKEND": "QtAgg", "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert "headless ok" in done.stdout


def _check_png(image: Image.Image) -> None:
    assert image.format == "PNG"
    assert abs(image.width - 1120) <= 10 and abs(image.height - 520) <= 10
    grey = image.convert("L")
    dark = sum(grey.histogram()[:128])
    assert dark > 0.005 * image.width * image.height  # lines and text, not a blank page
    assert grey.getpixel((2, 2)) == 255  # a white page


def test_save_png_to_path_and_file_object(tmp_path):
    figure, _ = _draw(_panels(TABLE))
    path = tmp_path / "plot.png"
    save_png(figure, path)
    with Image.open(path) as image:
        _check_png(image)
    buffer = io.BytesIO()
    save_png(figure, buffer)
    assert buffer.getvalue().startswith(b"\x89PNG")
    buffer.seek(0)
    with Image.open(buffer) as image:
        _check_png(image)


def test_no_data_and_single_point():
    panels = [
        ("empty", [Series("uniform", [1.0, 2.0, 3.0], [None, -1.0, math.nan], ["4", "8", "16"]),
                   Series("fibonacci", [], [])]),
        ("one", [Series("fibonacci", [10.0, 0.0], [0.02, 0.01], ["32", "64"], [True, False])]),
    ]
    figure, renderer = _draw(panels)
    empty, one = figure.axes
    assert [t.get_text() for t in empty.texts] == ["no data"] and not empty.get_lines()
    assert one.get_xscale() == "log" and [t.get_text() for t in _tags(one)] == ["32"]
    assert not _by_gid(one, "pareto-staircase")
    (rings,) = _by_gid(one, "pareto-rings")
    assert rings.get_xydata().tolist() == [[10.0, 0.02]]
    lo, hi = one.get_xlim()
    assert lo < 10.0 < hi and len([t for t in one.get_xticks() if lo <= t <= hi]) >= 2
    _check_layout(figure, renderer)
    save_png(figure, io.BytesIO())


def test_nan_and_non_positive_points_are_skipped():
    series = Series("hammersley", [1.0, 2.0, math.nan, 4.0, 8.0], [0.1, None, 0.05, 0.0, 0.02],
                    ["a", "b", "c", "d", "e"])
    figure, _ = _draw([("t", [series])])
    (line,) = figure.axes[0].get_lines()
    assert line.get_xydata().tolist() == [[1.0, 0.1], [8.0, 0.02]]
    assert [t.get_text() for t in _tags(figure.axes[0])] == ["a", "e"]


def test_tags_stay_inside_the_axes():
    # long tags at the corners of the data: the first choice (right of the point) would leave
    # the axes for the right-hand points
    series = [Series("uniform", [1.0, 100.0], [1.0, 0.01], ["tag of the first point",
                                                             "tag of the last point"]),
              Series("fibonacci", [1.0, 100.0], [0.01, 1.0], ["lower left corner",
                                                               "upper right corner"])]
    # three panels, narrower, with wide tick labels (0.0015): no y label may reach into the
    # panel on its left
    small = [Series("hammersley", [1.0, 2.0], [0.0011, 0.0019], ["4", "8"])]
    figure, renderer = _draw([("corners", series), ("small", small), ("again", small)])
    assert [len(_tags(ax)) for ax in figure.axes] == [4, 2, 2]
    assert "0.0015" in [t.get_text() for t in figure.axes[1].get_yticklabels()]
    _check_layout(figure, renderer)
