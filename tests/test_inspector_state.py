"""The inspector's state model, with no window and no GL: keys' arithmetic, validation,
and which signal each change sends."""

import pytest

from gl.rays import DEFAULT_RAY_COUNT, MAX_RAYS
from gl.scene.loading import load_scene
from gl.techniques import technique
from inspector.models.state import (
    BUFFER_KEYS,
    SHOWABLE,
    InspectorState,
    initial_settings,
    step_radius,
)


@pytest.fixture(scope="module")
def scene():
    return load_scene()


@pytest.fixture
def state(scene):
    return InspectorState(scene)


def record(state):
    sent = []
    for name in ("scene_changed", "camera_changed", "settings_changed", "buffer_changed",
                 "selection_changed", "changed"):
        getattr(state, name).connect(lambda name=name: sent.append(name))
    return sent


def test_the_window_starts_with_ssao_off_and_half_the_rays():
    s = initial_settings()
    assert s.enabled is False
    assert technique(s.technique).values(s).ray_count == DEFAULT_RAY_COUNT == MAX_RAYS // 2


@pytest.mark.parametrize(("radius", "steps", "expected"), [
    (0.1, -1, 0.09), (0.1, +1, 0.11), (0.1, -5, 0.05), (0.01, -1, 0.01), (0.07, +1, 0.08),
    (0.123, +1, 0.13), (0.123, -1, 0.12),  # off the grid: the first step lands on it
    (0.005, -1, 0.005), (0.005, +1, 0.01),  # below one step: a step down changes nothing
])
def test_radius_steps_stay_on_a_grid_of_hundredths(radius, steps, expected):
    assert step_radius(radius, steps) == expected


def test_a_radius_change_sends_only_settings_signals(state):
    sent = record(state)
    state.step_radius(-1)
    assert state.settings.radius == 0.09
    assert sent == ["settings_changed", "changed"]


def test_the_ray_count_stays_between_one_and_the_maximum(state):
    state.update_settings(ray_count=1)
    state.step_samples(-1)
    assert state.values.ray_count == 1
    state.update_settings(ray_count=MAX_RAYS)
    state.step_samples(+1)
    assert state.values.ray_count == MAX_RAYS


def test_a_bad_value_raises_and_changes_nothing(state):
    sent = record(state)
    before = state.settings
    with pytest.raises(ValueError, match="--radius must be a number above 0"):
        state.update_settings(radius=-1.0)
    assert state.settings is before
    assert sent == []
    with pytest.raises(ValueError, match="unknown buffer"):
        state.set_buffer("albedo")


def test_the_buffer_keys_name_showable_buffers():
    assert set(BUFFER_KEYS) == set("0123456")
    assert set(BUFFER_KEYS.values()) <= set(SHOWABLE)
    assert BUFFER_KEYS["6"] == "visibility"
    assert BUFFER_KEYS["0"] == "final"


def test_the_selection_moves_and_stays_inside_the_image(state):
    state.move_selection(1, 0, (10, 8))  # nothing selected: nothing moves
    assert state.selected_pixel is None
    state.select_pixel((9, 0))
    state.move_selection(1, -1, (10, 8))
    assert state.selected_pixel == (9, 0)
    state.move_selection(-1, 1, (10, 8))
    assert state.selected_pixel == (8, 1)


def test_a_new_scene_resets_camera_and_selection(state, scene):
    state.select_pixel((3, 4))
    state.set_camera(state.camera.orbit(30, 0))
    sent = record(state)
    state.set_scene(scene)
    assert state.camera == scene.camera
    assert state.selected_pixel is None
    assert sent[:3] == ["scene_changed", "camera_changed", "selection_changed"]
