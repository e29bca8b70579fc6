"""The user's visibility against the assignment's reference (gl/user/diagnosis.py): RMSE
and bias on the covered pixels, the difference map, and the worst pixels, spaced so that a
blotch is listed once."""

import numpy as np

from gl.user.diagnosis import SPACING, diagnose


def test_figures_and_the_worst_places():
    rng = np.random.default_rng(3)
    reference = rng.uniform(0.2, 0.8, (60, 80)).astype(np.float32)
    yours = reference + 0.01
    yours[10:20, 10:20] += 0.3  # a blotch: one place in the list, not ten of its pixels
    yours[40, 70] -= 0.5  # a single pixel, the worst
    foreground = np.ones((60, 80), bool)
    foreground[:, :5] = False  # the background is not compared
    yours[:, :5] = 9.0
    d = diagnose(yours, reference, foreground, "mine.fp", worst=5)
    diff = (yours.astype(np.float64) - reference)[foreground]
    assert d.covered == foreground.sum()
    assert np.isclose(d.rmse, np.sqrt(np.mean(diff ** 2)))
    assert np.isclose(d.bias, np.mean(diff))
    assert np.isnan(d.difference[:, :5]).all()
    np.testing.assert_allclose(d.difference[:, 5:], (yours - reference)[:, 5:], atol=1e-6)
    places = [(w.column, w.row) for w in d.worst]
    assert places[0] == (70, 40) and np.isclose(d.worst[0].difference, -0.49, atol=1e-6)
    assert sum(10 <= c < 20 and 10 <= r < 20 for c, r in places) <= 4  # 10x10 at 8 apart
    for i, (c, r) in enumerate(places):
        for c2, r2 in places[:i]:
            assert max(abs(c - c2), abs(r - r2)) >= SPACING
    sizes = [abs(w.difference) for w in d.worst]
    assert sizes == sorted(sizes, reverse=True)
    assert "RMSE" in d.lines()[0] and d.judgement() is None  # no floor given


def test_nothing_covered_is_no_diagnosis():
    a = np.ones((4, 4), np.float32)
    assert diagnose(a, a, np.zeros((4, 4), bool), "mine.fp") is None


def test_the_floors_gbuffer_is_the_frame_at_most_320x240():
    from gl.user.diagnosis import FLOOR_PIXELS, floor_capture

    position = np.arange(962 * 1280 * 4, dtype=np.float32).reshape(962, 1280, 4)
    small = floor_capture(position, position, np.eye(4))
    w, h = small.size
    assert w * h <= FLOOR_PIXELS and (w, h) == (256, 192)  # every 5th, from the 3rd
    np.testing.assert_array_equal(small.position[1, 1], position[7, 7, :3])
    whole = floor_capture(position[:240, :320], position[:240, :320], np.eye(4))
    assert whole.size == (320, 240)
    np.testing.assert_array_equal(whole.position, position[:240, :320, :3])
