"""A wrong convention is caught, not measured (gl/frame_check.py): the default scene's own
frame written in one convention and declared in another is named, with the declaration
that fits, in one line; exit 2 from the command line unless --accept-frame; a banner over
the window's viewport; silent on right declarations. And normals rebuilt from the depth
(gl/depth_normals.py) for frames with none."""

from __future__ import annotations

import numpy as np
import pytest

from gl.conventions import encode_depth
from gl.depth_normals import angles, rebuilt_normals
from gl.replay import frame_scene, load_frame
from inspector.main import main

from .frames import native_frame, write_exr


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return native_frame(tmp_path_factory.mktemp("check"))


def _frame(native, name, depth, normal, keys):
    """A frame TOML of ``keys`` ([frame] keys, and "[camera] key = value" lines for the
    camera table)."""
    folder = native["folder"]
    channels = {"D.Z": depth, **{f"N.{c}": normal[..., i] for i, c in enumerate("XYZ")}}
    write_exr(folder / f"{name}.exr", channels)
    lines = keys.splitlines()
    frame_keys = "\n".join(k for k in lines if not k.startswith("[camera] "))
    camera_keys = "\n".join(k.removeprefix("[camera] ") for k in lines
                            if k.startswith("[camera] "))
    (folder / f"{name}.toml").write_text(
        f'[frame]\nfile = "{name}.exr"\ndepth = "D.Z"\nnormal = "N"\n{frame_keys}\n'
        + native["scene"].camera.as_toml() + "\n" + camera_keys + "\n")
    return folder / f"{name}.toml"


def _inputs(native):
    camera = native["scene"].camera
    position, normal = native["position"].astype(np.float64), native["normal"]
    covered = position[..., 2] != 0
    w = np.where(covered, -position[..., 2], 1.0)
    world = normal @ np.linalg.inv(camera.view())[:3, :3].T
    return camera, covered, w, normal, world


WRONG = {  # written as: (depth, normals, flip) -> declared as: keys; the check's answer
    "reversed read as forward": ("reversed", "view", False,
                                 'depth_kind = "ndc"\nnormal_space = "view"',
                                 'depth_kind = "reversed_z"'),
    "bottom-left read as top-left": ("w", "view", True, 'normal_space = "view"',
                                     'origin = "bottom-left"'),
    "view normals read as world": ("w", "view", False, "", 'normal_space = "view"'),
    "world normals read as view": ("w", "world", False, 'normal_space = "view"',
                                   'normal_space = "world"'),
    "signed read as unsigned": ("w", "view", False,
                                'normal_space = "view"\nnormal_encoding = "unsigned"',
                                'normal_encoding = "signed"'),
    "left-handed read as right-handed": ("w", "left", False, 'normal_space = "view"',
                                         '[camera] view_forward = "+z"'),
}


@pytest.mark.parametrize("case", list(WRONG))
def test_each_wrong_declaration_is_named_with_the_one_that_fits(native, case):
    written_depth, written_normal, flip, keys, answer = WRONG[case]
    camera, covered, w, normal, world = _inputs(native)
    depth = np.where(covered, w, 1e10) if written_depth == "w" else \
        np.where(covered, encode_depth(w, "reversed_z", camera.near, camera.far), 0.0)
    normals = {"view": normal, "world": world, "left": normal * [1.0, 1.0, -1.0]}[written_normal]
    if flip:
        depth, normals = depth[::-1], normals[::-1]
    frame = load_frame(_frame(native, case.replace(" ", "_"), depth, normals, keys))
    check = frame.check
    assert check.problem is not None and "\n" not in check.problem
    assert check.better == answer, check.problem
    assert f"with {answer} the rebuilt normals agree with the stored ones to 0.0°" in \
        check.problem
    # and declared as it should be, silent
    fixed = keys.replace('depth_kind = "ndc"', "").replace(
        'normal_encoding = "unsigned"', "") + "\n" + answer
    if case == "world normals read as view":
        fixed = answer
    assert load_frame(_frame(native, case.replace(" ", "_") + "_fixed", depth, normals,
                             fixed)).check.problem is None


def test_reversed_z_read_as_forward_says_where_the_depth_piled(native):
    camera, covered, w, normal, _ = _inputs(native)
    depth = np.where(covered, encode_depth(w, "reversed_z", camera.near, camera.far), 0.0)
    frame = load_frame(_frame(native, "piled", depth, normal,
                              'depth_kind = "ndc"\nnormal_space = "view"'))
    assert "% of covered pixels within 5 % of the near plane" in frame.check.problem
    assert frame.check.figures.near > 0.9


def test_the_command_line_refuses_a_wrong_frame_unless_accepted(native, tmp_path, capsys):
    _camera, covered, w, normal, _ = _inputs(native)
    path = _frame(native, "cli", np.where(covered, w, 1e10), normal, "")  # view as world
    assert main(["render", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and 'normal_space = "view"' in err and "--accept-frame" in err
    assert not (tmp_path / "o").exists()
    assert main(["render", str(path), "--accept-frame", "--out", str(tmp_path / "o")]) == 0
    assert "frame check: the frame as declared looks wrong" in capsys.readouterr().err


@pytest.mark.gui
def test_gui_opens_a_wrong_frame_and_says_so(native, capsys, qtbot, gui, settings_file):
    """The window's command line opens such a frame (the window shows what is wrong): the
    line on stderr, no refusal."""
    from inspector.app.launch import open_window

    from .test_gui_new_user import gui_args

    _, covered, w, normal, _ = _inputs(native)
    path = _frame(native, "gui", np.where(covered, w, 1e10), normal, "")
    window = open_window(gui_args(str(path)))
    qtbot.addWidget(window)
    try:
        assert window.state.scene.replay is not None
        assert "frame check: the frame as declared looks wrong" in capsys.readouterr().err
    finally:
        window.close()


@pytest.mark.gui
def test_the_window_shows_a_wrong_frame_with_a_banner(native, qtbot, make_window):
    from .gui_fixtures import wait_for_frame

    _camera, covered, w, normal, _ = _inputs(native)
    path = _frame(native, "window", np.where(covered, w, 1e10), normal, "")
    window = make_window(scene=frame_scene(load_frame(path)), render_size=None)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: window.viewport.overlay.hint.startswith(
        "Frame check: the frame as declared looks wrong"))
    assert 'normal_space = "view"' in window.viewport.overlay.hint


def test_normals_rebuilt_from_depth(native):
    position, normal = native["position"], native["normal"]
    covered = position[..., 2] != 0
    spread = {}
    for method in ("three_tap", "best_of_neighbours"):
        rebuilt = rebuilt_normals(position, method)
        usable = covered & (np.linalg.norm(rebuilt, axis=-1) > 0)
        assert usable.sum() > 0.97 * covered.sum()
        a = angles(rebuilt, normal, usable)
        spread[method] = (float(np.median(a)), float(np.mean(a)), float(np.mean(a < 5.0)))
        assert spread[method][0] < 0.5  # on the faces' insides they are the same
    # the best-of-neighbours choice keeps to the pixel's own surface at edges
    assert spread["best_of_neighbours"][1] < 0.7 * spread["three_tap"][1]
    assert spread["best_of_neighbours"][2] > spread["three_tap"][2]


def test_a_frame_with_no_normal_buffer_rebuilds_them(native):
    camera, covered, w, _normal, _ = _inputs(native)
    folder = native["folder"]
    write_exr(folder / "depthonly.exr", {"D.Z": np.where(covered, w, 1e10)})
    (folder / "depthonly.toml").write_text(
        '[frame]\nfile = "depthonly.exr"\ndepth = "D.Z"\nnormal = "from_depth"\n'
        'normal_reconstruction = "three_tap"\n' + camera.as_toml())
    frame = load_frame(folder / "depthonly.toml")
    np.testing.assert_allclose(frame.capture.normal, rebuilt_normals(
        frame.capture.position, "three_tap"), atol=1e-5)
    assert any("rebuilt from the depth (three_tap)" in n for n in frame.notes)
    assert frame.check.problem is None
