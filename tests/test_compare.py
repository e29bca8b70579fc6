"""``ssao-inspector compare``: the canvas of a window capture, the example's kind and
settings from its name, the statistics and their noise floor, bad images refused with one
line and nothing written; and, where the CS5625 framework's files are at hand, the
framework's own examples against the inspector's scene of them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from inspector.main import main
from inspector.results.compare import (
    QUANTIZATION_FLOOR,
    Errors,
    ExampleError,
    canvas_cut,
    noise_floor,
    read_example,
)

from .pa4_files import EXAMPLES, FRAMEWORK, needs_pa4

TITLE_ROWS = 22


def _capture(canvas: np.ndarray) -> np.ndarray:
    """A canvas (H, W) grey or (H, W, 3) under a window's title bar: bluish rows with a
    darker border row, as the framework's captures have."""
    rgb = canvas if canvas.ndim == 3 else np.repeat(canvas[..., None], 3, axis=2)
    bar = np.zeros((TITLE_ROWS, rgb.shape[1], 3), np.uint8)
    bar[:] = (183, 210, 236)
    bar[-1] = (90, 103, 115)
    bar[5:15, 10:40] = (20, 20, 20)  # the title's text
    return np.concatenate([bar, rgb], axis=0)


def test_the_canvas_is_found_under_a_title_bar_and_a_plain_picture_is_whole(tmp_path):
    canvas = np.full((48, 64), 255, np.uint8)
    canvas[20:30, 20:40] = 120
    assert canvas_cut(_capture(canvas)) == (TITLE_ROWS, 0, 0, 0)
    assert canvas_cut(np.repeat(canvas[..., None], 3, axis=2)) == (0, 0, 0, 0)
    path = tmp_path / "initialpos-radius0_05-rays30.png"
    Image.fromarray(_capture(canvas)).save(path)
    example = read_example(path)
    assert example.size == (64, 48) and example.picture == "visibility" and example.ssao
    assert (example.radius, example.ray_count) == (0.05, 30)
    np.testing.assert_array_equal(example.canvas[..., 0], canvas / 255.0)
    assert example.where() == "64x48 under a 22-row title bar"


def test_a_final_pictures_name_says_ssao_on_or_off(tmp_path):
    lit = np.zeros((40, 60, 3), np.uint8)
    lit[:] = (76, 76, 76)
    lit[10:30, 10:50] = (140, 90, 60)
    for state in ("on", "off"):
        path = tmp_path / f"view-ssao-{state}.png"
        Image.fromarray(_capture(lit)).save(path)
        example = read_example(path)
        assert example.picture == "final" and example.ssao == (state == "on")


@pytest.mark.parametrize(("name", "content", "message"), [
    ("initialpos-radius0_1-rays50.png", "colour", "colour where grey is expected: its name says "
     "a visibility picture"),
    ("tiny-radius0_1-rays50.png", "tiny", "no canvas found"),
    ("text-radius0_1-rays50.png", "text", "not an image"),
])
def test_an_image_that_is_not_an_example_is_named_for_what_was_expected(tmp_path, name,
                                                                        content, message):
    path = tmp_path / name
    if content == "colour":
        rgb = np.zeros((48, 64, 3), np.uint8)
        rgb[..., 0] = np.linspace(0, 255, 64).astype(np.uint8)
        rgb[..., 1] = 80
        Image.fromarray(rgb).save(path)
    elif content == "tiny":
        Image.fromarray(np.full((20, 20, 3), 255, np.uint8)).save(path)
    else:
        path.write_text("not a picture")
    with pytest.raises(ExampleError, match=message):
        read_example(path)


def test_errors_and_the_noise_floor():
    rng = np.random.default_rng(0)
    example = np.full((30, 40), 0.5)
    mask = np.ones_like(example, dtype=bool)
    sets = [example + rng.normal(0, 0.02, example.shape) for _ in range(6)]
    e = Errors.of(sets[0], example, mask)
    assert e.rmse == pytest.approx(0.02, rel=0.1) and abs(e.bias) < 0.005
    # pairs of independent draws differ by sqrt(2) times each one's spread
    assert noise_floor(sets, mask) == pytest.approx(0.02 * np.sqrt(2), rel=0.1)
    assert noise_floor([example, example], mask) == QUANTIZATION_FLOOR
    shifted = Errors.of(example + 0.1, example, mask)
    assert shifted.bias == pytest.approx(0.1) and shifted.p99 == pytest.approx(0.1)


def _render_capture(tmp_path, seed: int) -> tuple:
    """The default scene's visibility at 160x120 with 50 random rays of ``seed``, as a
    window capture named as the assignment names its examples."""
    out = tmp_path / f"render{seed}"
    assert main(["render", "--size", "160x120", "--rays", "50", "--distribution", "uniform",
                 "--seed", str(seed), "--radius", "0.2", "--out", str(out)]) == 0
    picture = np.asarray(Image.open(out / "visibility_radius0_2_rays50.png"))
    path = tmp_path / "default-radius0_2-rays50.png"
    Image.fromarray(_capture(picture)).save(path)
    return path, picture


def test_the_inspector_against_its_own_other_draw_sits_at_the_floor(tmp_path, capsys):
    path, _ = _render_capture(tmp_path, seed=77)
    capsys.readouterr()
    out = tmp_path / "compare"
    figures = tmp_path / "figures.json"
    assert main(["compare", str(path), "--distribution", "uniform", "--out", str(out),
                 "--json", str(figures)]) == 0
    data = json.loads(figures.read_text())
    for key in ("mean_example", "mean_inspector", "rmse", "bias", "p99", "noise_floor",
                "ratio", "settings", "materials"):
        assert key in data
    assert data["canvas"] == [160, 120] and data["cut"]["top"] == TITLE_ROWS
    assert data["settings"]["radius"] == 0.2 and data["settings"]["ray_count"] == 50
    # another random draw of the same rays: as far from it as the sets are from each other
    assert 0.6 < data["ratio"] < 1.6
    assert abs(data["bias"]) < 0.01 and data["registered"] > 0.99
    assert len(data["rmse_sets"]) == 8
    assert (out / "error_default-radius0_2-rays50.png").is_file()
    side = Image.open(out / "side_default-radius0_2-rays50.png")
    assert side.size == (3 * 160, 120)
    # the same seed is the same picture: its own RMSE is the 8-bit rounding alone
    same, _ = _render_capture(tmp_path, seed=0)
    assert main(["compare", str(same), "--distribution", "uniform", "--out", str(out),
                 "--json", str(figures)]) == 0
    assert json.loads(figures.read_text())["rmse_this_set"] < 0.002


def test_an_image_of_another_view_is_refused_and_nothing_is_written(tmp_path, capsys):
    path, picture = _render_capture(tmp_path, seed=3)
    Image.fromarray(_capture(picture[:, ::-1].copy())).save(path)  # a mirrored view
    capsys.readouterr()
    out = tmp_path / "nothing"
    assert main(["compare", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not show default's view" in err[0]
    assert not out.exists()


# --- the framework's own examples --------------------------------------------------------
def _compare(tmp_path, name, *flags) -> dict:
    figures = tmp_path / f"{name}.json"
    run = subprocess.run([sys.executable, "-m", "inspector", "compare", str(EXAMPLES / name),
                          str(FRAMEWORK), *flags, "--out", str(tmp_path), "--json",
                          str(figures)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return json.loads(figures.read_text())


@needs_pa4
def test_the_examples_visibility_sits_at_the_noise_floor_as_the_assignment(tmp_path):
    data = _compare(tmp_path, "initialpos-radius0_1-rays50.png", "--as-assignment")
    assert data["settings"]["radius"] == 0.1 and data["settings"]["ray_count"] == 50
    assert data["settings"]["as_assignment"]
    assert data["mean_example"] == pytest.approx(0.9638, abs=5e-4)
    assert abs(data["mean_inspector"] - data["mean_example"]) < 0.003
    # measured 0.99 (rmse 0.0237 against a floor of 0.0240): the goal is 1.25
    assert data["ratio"] <= 1.25
    assert data["registered"] > 0.999


@needs_pa4
def test_the_lit_examples(tmp_path):
    on = _compare(tmp_path, "initialpos-ssao-on.png", "--as-assignment")
    assert on["picture"] == "final" and on["ssao"] and on["ratio"] <= 1.25  # measured 1.12
    off = _compare(tmp_path, "initialpos-ssao-off.png", "--as-assignment")
    assert not off["ssao"] and off["noise_floor"] == pytest.approx(QUANTIZATION_FLOOR)
    # measured 0.0027: 99.99 % of the pixels within 2/255; 42 pixels where the framework's
    # sponge shows the cracks between its cubes (docs/pages/assignment.md)
    assert off["rmse"] < 0.0035 and abs(off["bias"]) < 0.001
