"""Buffers mapped for the eye: what the PNG files, the buffer views and the viewport show.

Pure numpy (the colour maps are tables: inspector/results/colormaps.py); the GPU values
themselves are never changed, only their picture. A buffer is pictured by its declaration's
display mapping (gl/buffers.py), the one the viewport's presenter uses.
"""

from __future__ import annotations

import numpy as np

from gl.buffers import DISPLAY_OF, PICTURED, VIEW_OF

from . import colormaps

# what ``render`` writes as PNG and the G-buffers dock pictures, in the window's order
BUFFERS = PICTURED
BACKGROUND_RGB = np.array([24, 24, 28], dtype=np.uint8)
DEPTH_COLORMAP = "viridis"  # near is bright
MATERIAL_COLORMAP = "CET-C6s"  # cyclic: golden-ratio hues never run off its end


def _colormap(name: str, values: np.ndarray) -> np.ndarray:
    return colormaps.to_bytes(name, np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0))


def _unit(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Map foreground values to [0, 1] by their own range."""
    if not mask.any():
        return np.zeros_like(values)
    lo, hi = np.nanmin(values[mask]), np.nanmax(values[mask])
    return (values - lo) / (hi - lo) if hi > lo else np.full_like(values, 0.5)


def linear_depth(depth: np.ndarray, near: float, far: float) -> np.ndarray:
    """Window depth in [0, 1] to eye-space distance along -z."""
    ndc = depth.astype(np.float64) * 2.0 - 1.0
    return 2.0 * near * far / (far + near - ndc * (far - near))


def material_colors(ids: np.ndarray) -> np.ndarray:
    """False colour per material id (golden-ratio hues; 0, the background, dark)."""
    hue = (ids.astype(np.float64) * 0.6180339887) % 1.0
    rgb = _colormap(MATERIAL_COLORMAP, hue)
    rgb[ids == 0] = BACKGROUND_RGB
    return rgb


def to_rgb8(name: str, data: np.ndarray, foreground: np.ndarray, near: float = 0.05,
            far: float = 100.0) -> np.ndarray:
    """(H, W, 3) uint8 picture of a buffer, by its display mapping (gl/buffers.py);
    ``foreground`` is the mask of covered pixels."""
    display = DISPLAY_OF.get(name)
    if display is None:
        raise KeyError(f"no picture for buffer {name!r}")
    if display == "color":
        return np.round(np.clip(data, 0, 1) * 255).astype(np.uint8)
    if display == "gray":
        gray = np.round(np.clip(np.nan_to_num(data, nan=0.0), 0, 1) * 255).astype(np.uint8)
        return np.repeat(gray[..., None], 3, axis=2)
    if display == "material":
        return material_colors(data)
    if display == "normal":
        rgb = np.round(np.clip(data * 0.5 + 0.5, 0, 1) * 255).astype(np.uint8)
    elif display == "position":
        channels = [_unit(data[..., i], foreground) for i in range(3)]
        rgb = np.round(np.clip(np.stack(channels, axis=-1), 0, 1) * 255).astype(np.uint8)
    else:  # depth
        # window depth is affine in 1 / distance: stretched over the foreground's range it
        # spreads the near objects that a linear distance would crowd into one colour
        rgb = _colormap(DEPTH_COLORMAP, 1.0 - _unit(data.astype(np.float64), foreground))
    rgb[~foreground] = BACKGROUND_RGB
    return rgb


# --- tables and ranges for the GPU presenter (gl/present.py), so that the viewport shows
# exactly the colours of the pictures above ------------------------------------------------
def depth_lut(points: int = 256) -> np.ndarray:
    """(points, 3) float32 RGB in [0, 1]: the depth colour map as a table."""
    return colormaps.lookup_table(DEPTH_COLORMAP, points)


def material_palette(count: int) -> np.ndarray:
    """(count, 3) uint8: the false colour of material ids 0 .. count - 1."""
    return material_colors(np.arange(count))


def value_range(name: str, data: np.ndarray, foreground: np.ndarray):
    """The range ``to_rgb8`` stretches a buffer by: ((lo_x, lo_y, lo_z), (hi_x, hi_y, hi_z))
    for a position mapping, (lo, hi) window depth for a depth one, None for the others."""
    display = DISPLAY_OF.get(name)
    if display in ("position", "depth"):
        if not foreground.any():
            return ((0.0,) * 3, (0.0,) * 3) if display == "position" else (0.0, 0.0)
        values = data[foreground].astype(np.float64)
        lo, hi = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
        if display == "depth":
            return float(lo), float(hi)
        return tuple(lo.tolist()), tuple(hi.tolist())
    return None


def depth_range_text(depth: np.ndarray, foreground: np.ndarray, near: float,
                     far: float) -> str:
    """What the depth picture spans, in eye distance, short: "1/d, 2.11–11.5"."""
    if not foreground.any():
        return "no surface"
    distance = linear_depth(depth[foreground], near, far)
    return f"1/d, {np.nanmin(distance):.3g}–{np.nanmax(distance):.3g}"


# --- error maps: an estimate minus a reference, through a diverging colour map ----------
# the error maps the accuracy model makes: visibility - each reference
ERROR_BUFFERS = ("error_converged", "error_raytraced")
# how the window names them (the files and the state keep the names above); {truth}: what
# the truth is (inspector/results/references.py: truth_title)
ERROR_TITLES = {"error_converged": "SSAO − converged (error map)",
                "error_raytraced": "SSAO − {truth} (error map)"}


def buffer_title(name: str, truth: str = "ray-traced truth") -> str:
    """A buffer's name as the window shows it (``truth``: what the truth is)."""
    return ERROR_TITLES[name].format(truth=truth) if name in ERROR_TITLES else name


def buffer_about(name: str, truth: str = "ray-traced truth") -> str:
    """What a buffer (or error map) holds, a line for a tooltip."""
    if name in ERROR_TITLES:
        return (f"{buffer_title(name, truth)}: blue where SSAO is darker, red where it is "
                "lighter")
    return VIEW_OF[name].about
ERROR_COLORMAP = "CET-D1"  # blue (negative) - near white (0) - red (positive)
ERROR_LIMIT = 0.25  # default half range: |error| >= this gets the map's end colour


def error_rgb8(diff: np.ndarray, foreground: np.ndarray, limit: float = ERROR_LIMIT) -> np.ndarray:
    """(H, W, 3) uint8 picture of a signed error (estimate - reference), symmetric about
    0: 0 is the map's middle colour, +limit and above its red end, -limit and below its
    blue end. Pixels outside ``foreground`` (and NaN ones) get the background colour."""
    if not (np.isfinite(limit) and limit > 0):
        raise ValueError(f"the error map's limit must be positive, got {limit!r}")
    diff = np.asarray(diff, dtype=np.float64)
    rgb = _colormap(ERROR_COLORMAP, 0.5 + 0.5 * diff / limit)
    rgb[~np.asarray(foreground, dtype=bool) | np.isnan(diff)] = BACKGROUND_RGB
    return rgb
