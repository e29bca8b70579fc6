"""The pictures of the buffers (inspector.results.pictures): the error maps' diverging
colour map, and the colour tables against the pyqtgraph maps they were taken from."""

import numpy as np
import pyqtgraph as pg
import pytest

from inspector.results.pictures import BACKGROUND_RGB, ERROR_COLORMAP, error_rgb8


def map_colors(*positions):
    """The colour map's own colours at positions in [0, 1]."""
    return pg.colormap.get(ERROR_COLORMAP).map(np.array(positions), mode="byte")[:, :3]


def test_zero_is_the_middle_colour_and_the_signs_are_opposite_ends():
    limit = 0.25
    diff = np.array([[0.0, limit, -limit, 0.5 * limit]])
    rgb = error_rgb8(diff, np.ones(diff.shape, dtype=bool), limit)
    low, middle, high, three_quarters = map_colors(0.0, 0.5, 1.0, 0.75)
    np.testing.assert_array_equal(rgb[0, 0], middle)
    np.testing.assert_array_equal(rgb[0, 1], high)
    np.testing.assert_array_equal(rgb[0, 2], low)
    np.testing.assert_array_equal(rgb[0, 3], three_quarters)
    # CET-D1: blue below, near white at 0, red above (SSAO brighter than the reference)
    assert min(middle) > 200
    assert high[0] > 150 > high[2]
    assert low[2] > 150 > low[0]


def test_beyond_the_limit_is_the_end_colour_and_the_range_is_symmetric():
    diff = np.array([[3.0, -3.0, 0.1, -0.1]])
    rgb = error_rgb8(diff, np.ones(diff.shape, dtype=bool), limit=0.5)
    low, high, at_point_six, at_point_four = map_colors(0.0, 1.0, 0.6, 0.4)
    np.testing.assert_array_equal(rgb[0, 0], high)
    np.testing.assert_array_equal(rgb[0, 1], low)
    np.testing.assert_array_equal(rgb[0, 2], at_point_six)  # 0.5 + 0.5 * 0.1 / 0.5
    np.testing.assert_array_equal(rgb[0, 3], at_point_four)


def test_uncovered_and_nan_pixels_get_the_background():
    diff = np.array([[0.1, np.nan, 0.0]])
    foreground = np.array([[False, True, True]])
    rgb = error_rgb8(diff, foreground)
    np.testing.assert_array_equal(rgb[0, 0], BACKGROUND_RGB)
    np.testing.assert_array_equal(rgb[0, 1], BACKGROUND_RGB)
    np.testing.assert_array_equal(rgb[0, 2], map_colors(0.5)[0])
    assert rgb.dtype == np.uint8 and rgb.shape == (1, 3, 3)


@pytest.mark.parametrize("limit", [0.0, -1.0, float("nan")])
def test_a_limit_that_is_not_positive_is_refused(limit):
    with pytest.raises(ValueError, match="limit"):
        error_rgb8(np.zeros((2, 2)), np.ones((2, 2), dtype=bool), limit)


@pytest.mark.parametrize("name", ["viridis", "CET-C6s", "CET-D1"])
def test_the_colour_tables_give_exactly_pyqtgraphs_colours(name):
    """The maps are plain tables now (the headless side loads no pyqtgraph); every colour a
    picture or the viewport gets is the one pyqtgraph's map gave, byte for byte."""
    import pyqtgraph as pg

    from inspector.results import colormaps

    values = np.concatenate([np.random.default_rng(7).uniform(-0.3, 1.3, 20000),
                             np.linspace(0.0, 1.0, 1001)])
    expected = pg.colormap.get(name).map(values, mode="byte")[:, :3]
    np.testing.assert_array_equal(colormaps.to_bytes(name, values), expected)
    table = pg.colormap.get(name).getLookupTable(0.0, 1.0, 256, alpha=False, mode="float")
    np.testing.assert_array_equal(colormaps.lookup_table(name, 256),
                                  np.asarray(table[:, :3], dtype=np.float32))
    with pytest.raises(KeyError, match="no colour map 'jet'"):
        colormaps.stops("jet")
