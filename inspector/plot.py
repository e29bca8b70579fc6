"""Log-log line plots drawn with Pillow: no display, no Qt, no plotting library.

Made for the bench's error-against-time picture: a few panels, one line per series,
each point tagged (its ray count), the Pareto front ringed and joined by its staircase
(the least error reachable within a time). Drawn at twice the size and scaled down,
which smooths the lines.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from PIL import Image, ImageDraw, ImageFont

_SCALE = 2
_PALETTE = {"uniform": (214, 39, 40), "hammersley": (31, 119, 180), "fibonacci": (44, 160, 44)}
_OTHER_COLOURS = [(148, 103, 189), (255, 127, 14), (140, 86, 75), (227, 119, 194)]
_FRONT = (150, 150, 150)
_GRID = (228, 228, 228)
_AXIS = (60, 60, 60)


@dataclass
class Series:
    label: str
    x: list[float]
    y: list[float | None]
    tags: list[str] = field(default_factory=list)
    front: list[bool] = field(default_factory=list)


def _font(size: int) -> ImageFont.ImageFont:
    return ImageFont.load_default(size * _SCALE)


def _colour(label: str, index: int) -> tuple[int, int, int]:
    return _PALETTE.get(label, _OTHER_COLOURS[index % len(_OTHER_COLOURS)])


def _log_range(values: list[float]) -> tuple[float, float]:
    logs = [math.log10(v) for v in values]
    lo, hi = min(logs), max(logs)
    span = max(hi - lo, 0.3)
    mid = (lo + hi) / 2
    lo, hi = mid - span / 2, mid + span / 2
    pad = 0.06 * span
    return lo - pad, hi + pad


def _ticks(lo: float, hi: float) -> list[float]:
    span = hi - lo
    if span > 2.5:
        mantissas = (1,)
    elif span > 0.8:
        mantissas = (1, 2, 5)
    elif span > 0.45:
        mantissas = tuple(range(1, 10))
    else:
        mantissas = (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 9)
    out = []
    for e in range(math.floor(lo) - 1, math.ceil(hi) + 1):
        for m in mantissas:
            v = m * 10.0**e
            if lo <= math.log10(v) <= hi:
                out.append(v)
    return out


def _text_size(draw: ImageDraw.ImageDraw, text: str, font) -> tuple[int, int]:
    left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
    return right - left, bottom - top


def _panel(image, draw, box, title, series, xlabel, ylabel) -> None:
    s = _SCALE
    x0, y0, x1, y1 = box
    left, right, top, bottom = x0 + 78 * s, x1 - 16 * s, y0 + 34 * s, y1 - 46 * s
    small, normal = _font(11), _font(13)
    tw, _ = _text_size(draw, title, normal)
    draw.text(((left + right - tw) / 2, y0 + 8 * s), title, fill=_AXIS, font=normal)
    points = [(x, y) for sr in series for x, y in zip(sr.x, sr.y, strict=True)
              if x is not None and y is not None and x > 0 and y > 0]
    draw.rectangle((left, top, right, bottom), outline=_AXIS, width=s)
    if not points:
        draw.text((left + 10 * s, top + 10 * s), "no data", fill=_AXIS, font=normal)
        return
    xlo, xhi = _log_range([p[0] for p in points])
    ylo, yhi = _log_range([p[1] for p in points])

    def to_px(x: float, y: float) -> tuple[float, float]:
        u = (math.log10(x) - xlo) / (xhi - xlo)
        v = (math.log10(y) - ylo) / (yhi - ylo)
        return left + u * (right - left), bottom - v * (bottom - top)

    for v in _ticks(xlo, xhi):
        px, _ = to_px(v, 10**ylo)
        draw.line((px, top, px, bottom), fill=_GRID, width=s)
        draw.line((px, bottom, px, bottom + 5 * s), fill=_AXIS, width=s)
        label = f"{v:g}"
        w, _ = _text_size(draw, label, small)
        draw.text((px - w / 2, bottom + 8 * s), label, fill=_AXIS, font=small)
    for v in _ticks(ylo, yhi):
        _, py = to_px(10**xlo, v)
        draw.line((left, py, right, py), fill=_GRID, width=s)
        draw.line((left - 5 * s, py, left, py), fill=_AXIS, width=s)
        label = f"{v:g}"
        w, h = _text_size(draw, label, small)
        draw.text((left - 8 * s - w, py - h / 2 - 2 * s), label, fill=_AXIS, font=small)
    draw.rectangle((left, top, right, bottom), outline=_AXIS, width=s)
    w, _ = _text_size(draw, xlabel, normal)
    draw.text(((left + right - w) / 2, bottom + 26 * s), xlabel, fill=_AXIS, font=normal)
    label_img = Image.new("RGBA", _text_size(draw, ylabel, normal), (255, 255, 255, 0))
    ImageDraw.Draw(label_img).text((0, -2 * s), ylabel, fill=_AXIS, font=normal)
    label_img = label_img.rotate(90, expand=True)
    image.paste(label_img, (int(x0 + 6 * s), int((top + bottom - label_img.height) / 2)),
                      label_img)

    front = sorted((x, y) for sr in series
                   for x, y, on in zip(sr.x, sr.y, sr.front or [False] * len(sr.x), strict=True)
                   if on and x is not None and y is not None and x > 0 and y > 0)
    # the staircase: the least error reachable within a time
    for (xa, ya), (xb, yb) in itertools.pairwise(front):
        pa, pc, pb = to_px(xa, ya), to_px(xb, ya), to_px(xb, yb)
        draw.line((*pa, *pc), fill=_FRONT, width=5 * s)
        draw.line((*pc, *pb), fill=_FRONT, width=5 * s)
    for i, sr in enumerate(series):
        colour = _colour(sr.label, i)
        pts = [(to_px(x, y), k) for k, (x, y) in enumerate(zip(sr.x, sr.y, strict=True))
               if x is not None and y is not None and x > 0 and y > 0]
        if len(pts) > 1:
            draw.line([p for p, _ in pts], fill=colour, width=2 * s, joint="curve")
        for (px, py), k in pts:
            r = 3.5 * s
            draw.ellipse((px - r, py - r, px + r, py + r), fill=colour)
            if sr.front and sr.front[k]:
                r = 8 * s
                draw.ellipse((px - r, py - r, px + r, py + r), outline=(0, 0, 0), width=s)
            if sr.tags:
                draw.text((px + 6 * s, py - 15 * s), sr.tags[k], fill=colour, font=small)


def loglog_panels(panels: list[tuple[str, list[Series]]], xlabel: str, ylabel: str,
                  caption: str = "", panel_size: tuple[int, int] = (560, 430)) -> Image.Image:
    """An RGB image with one log-log panel per (title, series) side by side, a legend of
    the series labels and the front, and a caption line under it."""
    s = _SCALE
    pw, ph = panel_size[0] * s, panel_size[1] * s
    font = _font(13)
    labels = list(dict.fromkeys(sr.label for _, series in panels for sr in series))
    front_label = "Pareto front (over all settings)"
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    widths = [(44 + _text_size(probe, t, font)[0] / s) * s for t in [*labels, front_label]]
    # lay the legend out in rows that fit the image's width
    rows, row, used = [], [], 80 * s
    for item, w in zip([*labels, front_label], widths, strict=True):
        if row and used + w > pw * len(panels) - 16 * s:
            rows.append(row)
            row, used = [], 80 * s
        row.append((item, w))
        used += w
    rows.append(row)
    legend_h, caption_h = (6 + 24 * len(rows)) * s, 26 * s if caption else 0
    image = Image.new("RGB", (pw * len(panels), ph + legend_h + caption_h), "white")
    draw = ImageDraw.Draw(image)
    for i, (title, series) in enumerate(panels):
        _panel(image, draw, (i * pw, 0, (i + 1) * pw, ph), title, series, xlabel, ylabel)
    for r, items in enumerate(rows):
        x, y = 80 * s, ph + (6 + 24 * r) * s
        for label, w in items:
            if label == front_label:
                draw.line((x, y + 9 * s, x + 26 * s, y + 9 * s), fill=_FRONT, width=5 * s)
                rad = 8 * s
                draw.ellipse((x + 13 * s - rad, y + 9 * s - rad, x + 13 * s + rad,
                              y + 9 * s + rad), outline=(0, 0, 0), width=s)
            else:
                colour = _colour(label, labels.index(label))
                draw.line((x, y + 9 * s, x + 26 * s, y + 9 * s), fill=colour, width=2 * s)
                draw.ellipse((x + 9 * s, y + 5.5 * s, x + 16 * s, y + 12.5 * s), fill=colour)
            draw.text((x + 32 * s, y), label, fill=_AXIS, font=font)
            x += w
    if caption:
        draw.text((16 * s, ph + legend_h + 2 * s), caption, fill=_AXIS, font=_font(12))
    return image.resize((image.width // s, image.height // s), Image.LANCZOS)
