"""An example image against the inspector's picture of the same view: reading the example
(a window capture of the framework, or a plain picture of its canvas) and the statistics
``ssao-inspector compare`` and the window's Compare with image report. Pure numpy; the
pictures themselves come from the command (inspector/commands/compare.py).

The example is one draw of random rays; two of the inspector's own random ray sets at the
same settings differ from each other as much. The noise floor is that difference: the
median RMSE over the pairs of several sets (a single pair's spans a factor of two to three
at 50 rays), and a comparison is judged by its ratio to it. A final picture with SSAO off
draws no rays: its floor is what two renderers of the same picture differ by when they
round it to 8 bits apart, 1 / (255 sqrt 6).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

PICTURES = ("visibility", "final")
# what the assignment's example names hold: "initialpos-radius0_1-rays50",
# "initialpos-ssao-on"
VISIBILITY_NAME = re.compile(r"radius(?P<radius>\d+(?:[_.]\d+)?)[-_]rays(?P<rays>\d+)",
                             re.IGNORECASE)
FINAL_NAME = re.compile(r"ssao[-_](?P<state>on|off)\b", re.IGNORECASE)
# A window capture's frame: rows (and columns) at the image's edges whose pixels are mostly
# coloured (a title bar, a border), at most FRAME_MOST of them; the canvas is the rest.
CHROMA = 12  # max - min of a pixel's channels above which it is coloured, 8-bit steps
FRAME_SHARE = 0.5
FRAME_MOST = 64
SIDE_MOST = 16
GREY_SHARE = 0.999  # a grey picture: all but this share of its pixels have R = G = B (+-2)
SMALLEST_CANVAS = 32
# the share of an example's drawn pixels (not its background) that must fall on the
# surfaces the inspector draws for the same view, and the correlation the two pictures
# must have over the compared pixels: below either, the image is another view (measured:
# the framework's examples of its scene 0.77 (5 rays) to 1.00 (a lit picture); pictures of
# other views -0.10 to -0.04)
REGISTERED_SHARE = 0.9
ALIGNED = 0.3
QUANTIZATION_FLOOR = 1.0 / (255.0 * math.sqrt(6.0))


class ExampleError(ValueError):
    """An image that is not a capture of a visibility or final picture: the message says
    what was expected."""


@dataclass(frozen=True)
class Example:
    """An example image: ``canvas`` (H, W, 3) float64 in [0, 1], top row first, what is
    left once the window's frame is cut (``cut``: rows from the top and bottom, columns
    from the left and right); ``picture`` "visibility" (the SSAO buffer alone) or "final"
    (the lit picture, ``ssao`` on or off); the radius and ray count its name gives."""

    path: Path
    canvas: np.ndarray
    picture: str
    ssao: bool
    cut: tuple[int, int, int, int] = (0, 0, 0, 0)
    radius: float | None = None
    ray_count: int | None = None

    @property
    def size(self) -> tuple[int, int]:
        return int(self.canvas.shape[1]), int(self.canvas.shape[0])

    def where(self) -> str:
        """The canvas in words: "1280x962 under a 22-row title bar"."""
        w, h = self.size
        top, bottom, left, right = self.cut
        if not any(self.cut):
            return f"{w}x{h}, the whole image"
        parts = [f"under a {top}-row title bar" if top else "",
                 f"over {bottom} rows of frame" if bottom else "",
                 f"between {left + right} columns of frame" if left + right else ""]
        return f"{w}x{h} " + ", ".join(p for p in parts if p)


def _frame_run(coloured: np.ndarray, most: int) -> int:
    """How many leading lines (``coloured``: each line's share of coloured pixels) are a
    window's frame: the mostly coloured ones from the edge on, at most ``most``."""
    run = 0
    while run < min(most, len(coloured)) and coloured[run] > FRAME_SHARE:
        run += 1
    return run


def canvas_cut(rgb: np.ndarray) -> tuple[int, int, int, int]:
    """(top, bottom, left, right): the lines of a window's frame at each edge of an
    (H, W, 3) uint8 capture, where its pixels are mostly coloured (a title bar, a border);
    a plain picture has none."""
    chroma = rgb.max(axis=2).astype(np.int16) - rgb.min(axis=2).astype(np.int16) > CHROMA
    rows, cols = chroma.mean(axis=1), chroma.mean(axis=0)
    top = _frame_run(rows, FRAME_MOST)
    bottom = _frame_run(rows[::-1], SIDE_MOST)
    left = _frame_run(cols, SIDE_MOST)
    right = _frame_run(cols[::-1], SIDE_MOST)
    h, w = chroma.shape
    if h - top - bottom < h / 2 or w - left - right < w / 2:
        return 0, 0, 0, 0  # a frame is thin: a picture coloured at its edges is a picture
    return top, bottom, left, right


def read_example(path: Path | str) -> Example:
    """An example image (see ``Example``); ExampleError (one line) if it is not a picture,
    has no canvas, or is not the picture its name says (colour where grey is expected)."""
    path = Path(path)
    if not path.is_file():
        raise ExampleError(f"{path}: no such image")
    try:
        with Image.open(path) as image:
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise ExampleError(f"{path}: not an image ({type(exc).__name__}: {exc}); expected "
                           "a PNG capture of the framework's window or of its canvas") from None
    top, bottom, left, right = cut = canvas_cut(rgb)
    h, w = rgb.shape[:2]
    canvas = rgb[top:h - bottom, left:w - right]
    if min(canvas.shape[:2]) < SMALLEST_CANVAS:
        raise ExampleError(f"{path}: no canvas found ({w}x{h}, {canvas.shape[1]}x"
                           f"{canvas.shape[0]} once its frame is cut): expected a capture "
                           "of the framework's window (a title bar over its canvas) or a "
                           "picture of the canvas")
    spread = canvas.max(axis=2).astype(np.int16) - canvas.min(axis=2).astype(np.int16)
    grey = float(np.mean(spread <= 2)) >= GREY_SHARE
    name = path.stem
    visibility = VISIBILITY_NAME.search(name)
    final = FINAL_NAME.search(name)
    radius = float(visibility["radius"].replace("_", ".")) if visibility else None
    rays = int(visibility["rays"]) if visibility else None
    if final is not None:
        picture, ssao = "final", final["state"].lower() == "on"
    elif visibility is not None or grey:
        picture, ssao = "visibility", True
    else:
        picture, ssao = "final", True
    if picture == "visibility" and not grey:
        share = float(np.mean(spread > 2))
        raise ExampleError(
            f"{path}: colour where grey is expected: its name says a visibility picture "
            f"(the SSAO buffer alone, key 6) but {share:.0%} of its {canvas.shape[1]}x"
            f"{canvas.shape[0]} canvas is coloured; a final picture is named -ssao-on or "
            "-ssao-off")
    return Example(path, canvas.astype(np.float64) / 255.0, picture, ssao, cut, radius, rays)


def eight_bit(picture: np.ndarray) -> np.ndarray:
    """A picture in [0, 1] as the window shows it: rounded to 8 bits (float64)."""
    return np.round(np.clip(np.asarray(picture, dtype=np.float64), 0.0, 1.0) * 255.0) / 255.0


def drawn_pixels(example: Example, background: tuple[float, float, float]) -> np.ndarray:
    """(H, W) bool: the example's pixels that are not its background (white for a
    visibility picture; the scene's background colour, in 8 bits, for a final one)."""
    ref = np.ones(3) if example.picture == "visibility" else eight_bit(np.asarray(background))
    return np.abs(example.canvas - ref).max(axis=2) > 1.5 / 255.0


def _grey(picture: np.ndarray) -> np.ndarray:
    picture = np.asarray(picture, dtype=np.float64)
    return picture.mean(axis=2) if picture.ndim == 3 else picture


def alignment(example: Example, picture: np.ndarray, mask: np.ndarray,
              rows: int = 0) -> float:
    """The correlation of the example's and the inspector's pictures (their grey levels)
    over ``mask``, the example moved down by ``rows``; 1 where either is flat."""
    a = np.roll(_grey(example.canvas), rows, axis=0)[mask]
    b = _grey(picture)[mask]
    a, b = a - a.mean(), b - b.mean()
    norm = float(np.sqrt((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / norm) if norm > 0 else 1.0


def best_row_shift(example: Example, picture: np.ndarray, mask: np.ndarray,
                   most: int = FRAME_MOST) -> tuple[int, float]:
    """The vertical move of the example (up to ``most`` rows either way) that aligns it
    best with the inspector's picture, and the correlation there: a title bar left on, or
    cut twice, shows as a move of its height."""
    best = max((alignment(example, picture, mask, r), r) for r in range(-most, most + 1, 1))
    return best[1], best[0]


def registered_share(example: Example, covered: np.ndarray,
                     background: tuple[float, float, float]) -> float:
    """The share of the example's drawn pixels that fall on the surfaces the inspector
    draws (``covered``); 1 when it draws none."""
    drawn = drawn_pixels(example, background)
    return float(covered[drawn].mean()) if drawn.any() else 1.0


@dataclass(frozen=True)
class Errors:
    """An inspector picture against the example over the compared pixels: RMSE, bias
    (inspector - example) and the 99th percentile of |error|, in [0, 1] units (an 8-bit
    step is 0.0039), over the channels of a colour picture."""

    rmse: float
    bias: float
    p99: float
    mean_inspector: float
    mean_example: float

    @classmethod
    def of(cls, inspector: np.ndarray, example: np.ndarray, mask: np.ndarray) -> Errors:
        a = np.asarray(inspector, dtype=np.float64)[mask]
        b = np.asarray(example, dtype=np.float64)[mask]
        e = a - b  # (N,) for a visibility picture, (N, 3) for a colour one
        return cls(float(np.sqrt(np.mean(e ** 2))), float(np.mean(e)),
                   float(np.percentile(np.abs(e), 99)), float(np.mean(a)), float(np.mean(b)))


def noise_floor(pictures: list[np.ndarray], mask: np.ndarray) -> float:
    """The median RMSE between the pairs of ``pictures`` (the inspector's at several random
    ray sets) over ``mask``, and at least the 8-bit floor (QUANTIZATION_FLOOR)."""
    pairs = [Errors.of(a, b, mask).rmse for a, b in combinations(pictures, 2)]
    return max(float(np.median(pairs)) if pairs else 0.0, QUANTIZATION_FLOOR)


@dataclass
class Comparison:
    """What ``compare`` reports. ``errors`` is the inspector's picture at the settings
    against the example; ``set_errors`` those of each random ray set (the first is the
    settings' own where its rays are random); ``rmse`` the one the ratio is taken of: the
    median over the sets where the example's rays and the inspector's are both random
    draws, else the settings' own; ``materials``: per material of the inspector's
    g-buffer, by name, its pixel count, errors and floor."""

    example: Example
    settings: dict
    errors: Errors
    set_errors: list[Errors]
    rmse: float
    noise_floor: float
    pixels: int
    registered: float
    aligned: float
    materials: dict[str, dict] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def ratio(self) -> float:
        return self.rmse / self.noise_floor

    def to_dict(self) -> dict:
        e = self.errors
        return {
            "image": str(self.example.path), "picture": self.example.picture,
            "ssao": self.example.ssao, "canvas": list(self.example.size),
            "cut": dict(zip(("top", "bottom", "left", "right"), self.example.cut,
                            strict=True)),
            "settings": self.settings, "pixels": self.pixels, "registered": self.registered,
            "aligned": self.aligned,
            "mean_example": e.mean_example, "mean_inspector": e.mean_inspector,
            "rmse": self.rmse, "rmse_this_set": e.rmse, "bias": e.bias, "p99": e.p99,
            "rmse_sets": [s.rmse for s in self.set_errors],
            "noise_floor": self.noise_floor, "ratio": self.ratio,
            "materials": self.materials, "seconds": self.seconds,
        }


def compare(example: Example, picture: np.ndarray, sets: list[np.ndarray], covered: np.ndarray,
            material: np.ndarray, material_names: dict[int, str],
            background: tuple[float, float, float], settings: dict,
            random_rays: bool) -> Comparison:
    """The inspector's ``picture`` at the settings (visibility (H, W) or final (H, W, 3),
    [0, 1]) against ``example``, with the pictures of random ray sets ``sets`` (the noise
    floor; one, or none with SSAO off), over the pixels the inspector covers or the
    example draws. ``random_rays``: the settings' own rays are a random draw (then
    ``rmse`` is the median over the sets)."""
    drawn = drawn_pixels(example, background)
    mask = covered | drawn
    reference = example.canvas.mean(axis=2) if example.picture == "visibility" else \
        example.canvas
    own = eight_bit(picture)
    sets = [eight_bit(s) for s in sets]
    errors = Errors.of(own, reference, mask)
    set_errors = [Errors.of(s, reference, mask) for s in sets]
    floor = noise_floor(sets, mask) if len(sets) > 1 else QUANTIZATION_FLOOR
    rmse = float(np.median([s.rmse for s in set_errors])) if random_rays and set_errors \
        else errors.rmse
    materials = {}
    for mid in np.unique(material[mask]):
        part = mask & (material == mid)
        name = material_names.get(int(mid), "background" if mid == 0 else f"material {mid}")
        e = Errors.of(own, reference, part)
        floor_of = noise_floor(sets, part) if len(sets) > 1 else QUANTIZATION_FLOOR
        rmse_of = float(np.median([Errors.of(x, reference, part).rmse for x in sets])) \
            if random_rays and sets else e.rmse
        materials[name] = {"id": int(mid), "pixels": int(part.sum()), "rmse": rmse_of,
                           "rmse_this_set": e.rmse, "bias": e.bias, "p99": e.p99,
                           "noise_floor": floor_of, "ratio": rmse_of / floor_of}
    return Comparison(example, settings, errors, set_errors, rmse, floor, int(mask.sum()),
                      registered_share(example, covered, background),
                      alignment(example, own, mask), materials)


def error_picture(comparison: Comparison, picture: np.ndarray) -> np.ndarray:
    """(H, W) float64: inspector minus example (over a colour picture's channels, their
    mean), NaN where the comparison does not look."""
    example = comparison.example
    reference = example.canvas.mean(axis=2) if example.picture == "visibility" else \
        example.canvas
    diff = eight_bit(picture) - reference
    return diff.mean(axis=2) if diff.ndim == 3 else diff
