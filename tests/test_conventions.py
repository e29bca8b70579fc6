"""The conventions engines write frames in (gl/conventions.py), each against a closed form
written here independently of the decoder (OpenGL's projection matrix, three.js' log depth
formula, Unity's and the CS5625 framework's normal encoders), and the default scene's own
frame written in each and replayed (gl/replay.py) back to the native g-buffer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gl.camera import perspective
from gl.conventions import (
    decode_normals,
    encode_depth,
    encode_normals,
    eye_points_at,
    view_distance,
)
from gl.replay import load_frame
from gl.scene.assets import SceneError
from gl.user.shader import encode_normals as framework_encoding

from .frames import native_frame, write_exr

N, F = 0.05, 50.0


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return native_frame(tmp_path_factory.mktemp("conventions"))
W = np.geomspace(0.051, 49.0, 400)  # distances along the view axis, near to far


def _gl_window_depth(w, near=N, far=F):
    """OpenGL's window depth of eye z = -w through its perspective matrix."""
    p = perspective(60.0, 1.0, near, far)
    clip = p @ np.stack([np.zeros_like(w), np.zeros_like(w), -w, np.ones_like(w)])
    return 0.5 * clip[2] / clip[3] + 0.5


@pytest.mark.parametrize(("kind", "infinite", "closed_form"), [
    ("ndc", False, lambda w: _gl_window_depth(w)),
    ("ndc", True, lambda w: 1.0 - N / w),  # the limit far -> infinity
    ("reversed_z", False, lambda w: 1.0 - _gl_window_depth(w)),
    ("reversed_z", True, lambda w: N / w),  # Unreal's and Godot 4's infinite reversed-Z
    ("linear01", False, lambda w: w / F),  # Unity's Linear01Depth
    # three.js (r150+): gl_FragDepth = log2(vFragDepth) * logDepthBufFC * 0.5, with
    # vFragDepth = 1 + gl_Position.w and logDepthBufFC = 2 / (log(far + 1) / LN2)
    ("log", False, lambda w: np.log2(1.0 + w) * (2.0 / (math.log(F + 1.0) / math.log(2.0)))
     * 0.5),
])
def test_each_depth_kind_is_its_closed_form(kind, infinite, closed_form):
    d = closed_form(W)
    np.testing.assert_allclose(encode_depth(W, kind, N, F, infinite_far=infinite), d,
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(view_distance(d, kind, N, F, infinite_far=infinite), W,
                               rtol=1e-6)


def test_the_hardware_kinds_clear_value_is_background():
    assert np.isnan(view_distance(np.array([1.0]), "ndc", N, F)).all()
    assert np.isnan(view_distance(np.array([0.0]), "reversed_z", N, F)).all()
    assert np.isnan(view_distance(np.array([0.0]), "reversed_z", N, F, infinite_far=True)).all()
    assert np.isnan(view_distance(np.array([1.0]), "linear01", N, F)).all()
    assert np.isnan(view_distance(np.array([1.0]), "log", N, F)).all()


def test_ndc_through_the_frames_own_matrix():
    # an off-centre, jittered projection: its z row decodes the depth as the camera's does
    p = perspective(50.0, 4 / 3, N, F)
    p[0, 2], p[1, 2] = 0.31, -0.0023
    d = _gl_window_depth(W)
    np.testing.assert_allclose(view_distance(d, "ndc", N, F, projection=p), W, rtol=1e-6)


def _unit(count, seed, min_z=-1.0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(count, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v[v[:, 2] > min_z]


def _unity_encode_view_normal_stereo(n):
    """UnityCG.cginc's EncodeViewNormalStereo, as written there."""
    k_scale = 1.7777
    enc = n[:, :2] / (n[:, 2:3] + 1.0)
    enc /= k_scale
    return enc * 0.5 + 0.5


@pytest.mark.parametrize("encoding", ["signed", "unsigned", "octahedral", "octahedral01",
                                      "spheremap", "stereographic"])
def test_each_normal_encoding_round_trips(encoding):
    n = _unit(4000, 2, min_z=-0.9 if encoding in ("spheremap", "stereographic") else -1.0)
    got = decode_normals(encode_normals(n, encoding), encoding)
    got /= np.linalg.norm(got, axis=1, keepdims=True)
    assert np.abs(got - n).max() < 1e-6


def test_the_framework_and_unity_encoders_decode_to_their_normals():
    n = _unit(4000, 3, min_z=-0.9)
    framework = decode_normals(framework_encoding(n), "spheremap")  # float32 as written
    assert np.abs(framework - n).max() < 1e-3
    unity = decode_normals(_unity_encode_view_normal_stereo(n), "stereographic")
    assert np.abs(unity - n).max() < 1e-6


def test_eye_points_land_on_their_pixels_through_any_perspective_matrix():
    size = (64, 48)
    p = perspective(70.0, 64 / 48, N, F)
    p[0, 2], p[1, 2] = 0.2, -0.35  # off-centre and jittered
    w = np.full((48, 64), 3.0)
    points = eye_points_at(p, size, w)
    clip = np.concatenate([points, np.ones((48, 64, 1))], axis=-1) @ p.T
    ndc = clip[..., :2] / clip[..., 3:]
    col = (ndc[..., 0] + 1) / 2 * 64 - 0.5
    row = (1 - ndc[..., 1]) / 2 * 48 - 0.5
    np.testing.assert_allclose(col, np.arange(64)[None, :].repeat(48, 0), atol=1e-9)
    np.testing.assert_allclose(row, np.arange(48)[:, None].repeat(64, 1), atol=1e-9)
    np.testing.assert_allclose(points[..., 2], -3.0)


# --- whole frames: the native one written in each convention ---------------------------
def _write_frame(native, name, *, depth, normal, frame_keys="", camera_keys=None,
                 normal_channels="XYZ", flip=False):
    folder = native["folder"]
    channels = {"D.Z": depth}
    for i, c in enumerate(normal_channels):
        channels[f"N.{c}"] = normal[..., i]
    if flip:
        channels = {k: v[::-1] for k, v in channels.items()}
    write_exr(folder / f"{name}.exr", channels)
    camera = camera_keys if camera_keys is not None else native["scene"].camera.as_toml()
    (folder / f"{name}.toml").write_text(
        f'[frame]\nfile = "{name}.exr"\ndepth = "D.Z"\nnormal = "N"\n{frame_keys}\n{camera}')
    return folder / f"{name}.toml"


def _same_gbuffer(native, path, position_tol=2e-4):
    frame = load_frame(path)
    position, normal = native["position"], native["normal"]
    covered = position[..., 2] != 0
    got = frame.capture.position
    np.testing.assert_array_equal(got[..., 2] != 0, covered)
    scale = np.abs(position[covered]).max()
    assert np.abs(got[covered] - position[covered]).max() < position_tol * scale
    assert np.abs(frame.capture.normal[covered] - normal[covered]).max() < 1e-4
    assert frame.check.problem is None  # the frame check is silent on a right declaration
    return frame


def _view_distance(native):
    position = native["position"].astype(np.float64)
    covered = position[..., 2] != 0
    return np.where(covered, -position[..., 2], 1.0), covered


@pytest.mark.parametrize(("kind", "infinite", "clear"), [
    ("reversed_z", False, 0.0), ("reversed_z", True, 0.0), ("ndc", True, 1.0),
    ("linear01", False, 1.0), ("log", False, 1.0)])
def test_a_frame_in_each_depth_kind_replays_to_the_native_gbuffer(native, kind, infinite,
                                                                   clear):
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    depth = np.where(covered, encode_depth(w, kind, camera.near, camera.far,
                                           infinite_far=infinite), clear)
    keys = f'depth_kind = "{kind}"\nnormal_space = "view"\n' + \
        ("infinite_far = true\n" if infinite else "")
    path = _write_frame(native, f"d_{kind}_{infinite}", depth=depth, normal=native["normal"],
                        frame_keys=keys)
    # the hardware depths are float32 in the file: near the far plane w resolves to ~1e-4
    _same_gbuffer(native, path, position_tol=2e-3 if kind in ("ndc", "reversed_z") else 2e-4)


def test_a_frame_stored_bottom_row_first(native):
    w, covered = _view_distance(native)
    path = _write_frame(native, "bottom", depth=np.where(covered, w, 1e10),
                        normal=native["normal"], flip=True,
                        frame_keys='origin = "bottom-left"\nnormal_space = "view"\n')
    _same_gbuffer(native, path)


@pytest.mark.parametrize("encoding", ["spheremap", "stereographic", "octahedral01"])
def test_a_frame_in_each_view_normal_encoding(native, encoding):
    w, covered = _view_distance(native)
    encoded = encode_normals(native["normal"], encoding)
    path = _write_frame(native, f"n_{encoding}", depth=np.where(covered, w, 1e10),
                        normal=encoded, normal_channels="XY",
                        frame_keys=f'normal_encoding = "{encoding}"\nnormal_space = "view"\n')
    _same_gbuffer(native, path)


def test_a_left_handed_view_space_and_a_horizontal_field_of_view(native):
    """Unity's camera and Unreal's look down +z: the eye's z is the distance, view normals'
    z flips, world_to_camera maps to that space; fov_axis = "horizontal" gives the field
    of view over the width."""
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    h_px, w_px = covered.shape
    fov_x = math.degrees(2 * math.atan(math.tan(math.radians(camera.fov) / 2) * w_px / h_px))
    left = np.diag([1.0, 1.0, -1.0, 1.0]) @ camera.view()
    rows = ", ".join("[" + ", ".join(f"{v:.17g}" for v in row) + "]" for row in left)
    keys = (f"[camera]\nview_forward = \"+z\"\nfov_axis = \"horizontal\"\nfov = {fov_x!r}\n"
            f"near = {camera.near}\nfar = {camera.far}\nworld_to_camera = [{rows}]\n")
    normal = native["normal"] * np.array([1.0, 1.0, -1.0])
    path = _write_frame(native, "left", depth=np.where(covered, w, -1e10), normal=normal,
                        frame_keys='depth_kind = "eye_z"\nnormal_space = "view"\n',
                        camera_keys=keys)
    frame = _same_gbuffer(native, path)
    np.testing.assert_allclose(frame.camera.view(), camera.view(), atol=1e-9)


def test_a_projection_matrix_key_is_the_frames_projection(native):
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    h_px, w_px = covered.shape
    p = perspective(camera.fov, w_px / h_px, camera.near, camera.far)
    rows = ", ".join("[" + ", ".join(f"{v:.17g}" for v in row) + "]" for row in p)
    toml = camera.as_toml()
    keys = "\n".join(line for line in toml.splitlines() if not line.startswith("fov"))
    path = _write_frame(native, "matrix", depth=np.where(covered, w, 1e10),
                        normal=native["normal"], frame_keys='normal_space = "view"\n',
                        camera_keys=f"{keys}\nprojection = [{rows}]\n")
    frame = _same_gbuffer(native, path)
    np.testing.assert_allclose(frame.capture.projection, p)


@pytest.mark.parametrize(("camera_extra", "message"), [
    ("projection = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0]]", "singular"),
    ("projection = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -0.1], [0.5, 0, -1, 0]]",
     "not a projection"),
    ("projection = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -0.1, 0], [0, 0, 0, 1]]",
     "orthographic"),
    ("projection = [[1, 0], [0, 1]]", "4 rows of 4 numbers"),
    ('view_forward = "+y"', "view_forward"),
])
def test_a_bad_camera_key_is_one_line(native, camera_extra, message):
    camera = native["scene"].camera
    toml = "\n".join(line for line in camera.as_toml().splitlines()
                     if not (line.startswith("fov") and "projection" in camera_extra))
    w, covered = _view_distance(native)
    path = _write_frame(native, "bad", depth=np.where(covered, w, 1e10),
                        normal=native["normal"], camera_keys=f"{toml}\n{camera_extra}\n")
    with pytest.raises(SceneError, match=message) as caught:
        load_frame(path)
    assert "\n" not in str(caught.value)


def test_an_npz_of_the_users_own_arrays_named_by_the_toml(native):
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    folder = native["folder"]
    np.savez(folder / "mine.npz", my_depth=np.where(covered, w, 0.0).astype(np.float32),
             my_normal=native["normal"].astype(np.float32))
    (folder / "mine.toml").write_text(
        '[frame]\nfile = "mine.npz"\ndepth = "my_depth"\nnormal = "my_normal"\n'
        f'normal_space = "view"\n{camera.as_toml()}')
    _same_gbuffer(native, folder / "mine.toml")
    (folder / "wrong.toml").write_text(
        '[frame]\nfile = "mine.npz"\ndepth = "my_depth"\nnormal = "normals"\n'
        f'{camera.as_toml()}')
    with pytest.raises(SceneError, match="my_depth, my_normal"):
        load_frame(folder / "wrong.toml")


def test_a_16_bit_png_depth_with_its_scale_and_a_png_of_normals(native):
    from PIL import Image

    camera = native["scene"].camera
    w, covered = _view_distance(native)
    folder = native["folder"]
    millimetres = np.where(covered, np.round(w * 1000.0), 0).astype(np.uint16)
    Image.fromarray(millimetres).save(folder / "depth16.png")
    rgb = np.round((native["normal"] * 0.5 + 0.5) * 255).astype(np.uint8)
    Image.fromarray(rgb).save(folder / "normal8.png")
    (folder / "png.toml").write_text(
        '[frame]\ndepth_file = "depth16.png"\ndepth_scale = 0.001\nnormal_file = "normal8.png"\n'
        f'normal_space = "view"\n{camera.as_toml()}')
    frame = load_frame(folder / "png.toml")
    position = native["position"]
    got = frame.capture.position
    np.testing.assert_array_equal(got[..., 2] != 0, covered)
    assert np.abs(got[covered] - position[covered]).max() < 1e-3  # a millimetre's step
    cosine = np.sum(frame.capture.normal[covered] * native["normal"][covered], axis=-1)
    assert np.degrees(np.arccos(np.clip(cosine, -1, 1))).max() < 0.5  # 8 bits a channel


@pytest.fixture(scope="module")
def convention_frames(native):
    """The native frame written in every convention, each declared as written."""
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    n, f = camera.near, camera.far
    normal = native["normal"]
    frames = {}
    for kind, infinite, clear in (("reversed_z", False, 0.0), ("reversed_z", True, 0.0),
                                  ("ndc", False, 1.0), ("ndc", True, 1.0),
                                  ("linear01", False, 1.0), ("log", False, 1.0)):
        depth = np.where(covered, encode_depth(w, kind, n, f, infinite_far=infinite), clear)
        frames[f"{kind}{' infinite' if infinite else ''}"] = _write_frame(
            native, f"all_{kind}_{infinite}", depth=depth, normal=normal,
            frame_keys=f'depth_kind = "{kind}"\nnormal_space = "view"\n'
            + ("infinite_far = true\n" if infinite else ""))
    frames["bottom-left"] = _write_frame(
        native, "all_bottom", depth=np.where(covered, w, 1e10), normal=normal, flip=True,
        frame_keys='origin = "bottom-left"\nnormal_space = "view"\n')
    for encoding in ("spheremap", "stereographic", "octahedral01"):
        frames[encoding] = _write_frame(
            native, f"all_{encoding}", depth=np.where(covered, w, 1e10),
            normal=encode_normals(normal, encoding), normal_channels="XY",
            frame_keys=f'normal_encoding = "{encoding}"\nnormal_space = "view"\n')
    return frames


@pytest.mark.gl
@pytest.mark.parametrize("technique_name", ["hemisphere", "kernel", "gtao", "bitmask"])
def test_every_convention_replays_to_the_native_visibility(native, convention_frames,
                                                           make_pipeline, technique_name):
    """The goal: each convention's frame gives the native frame's visibility on >= 99 % of
    covered pixels within 0.02, for every technique."""
    from gl.capture import Capture
    from gl.settings import SSAOSettings
    from gl.techniques import technique

    from .conftest import render_buffers

    settings = technique(technique_name).configure(SSAOSettings(technique=technique_name))
    pipeline = make_pipeline(native["scene"], settings)
    position, normal = native["position"], native["normal"]
    covered = position[..., 2] != 0
    h, w = covered.shape
    camera = native["scene"].camera
    pipeline.replay(Capture(position, normal, perspective(camera.fov, w / h, camera.near,
                                                          camera.far)))
    want = render_buffers(pipeline, ("visibility",))["visibility"]
    shares = {}
    for name, path in convention_frames.items():
        pipeline.replay(load_frame(path).capture)
        got = render_buffers(pipeline, ("visibility",))["visibility"]
        shares[name] = float(np.mean(np.abs(got - want)[covered] <= 0.02))
    assert min(shares.values()) >= 0.99, shares


def test_a_frame_in_centimetres(native):
    """units = "cm" (Unreal's): the depth, the camera's lengths and the AO radius in
    centimetres, read as metres."""
    camera = native["scene"].camera
    w, covered = _view_distance(native)

    def cm(v):
        return "[" + ", ".join(f"{100 * x:.9g}" for x in v) + "]"

    keys = (f"[camera]\neye = {cm(camera.eye)}\ntarget = {cm(camera.target)}\n"
            f"up = [{', '.join(map(str, camera.up))}]\nfov = {camera.fov}\n"
            f"near = {100 * camera.near}\nfar = {100 * camera.far}\n")
    path = _write_frame(native, "centimetres", depth=np.where(covered, 100 * w, 1e12),
                        normal=native["normal"], camera_keys=keys,
                        frame_keys='units = "cm"\nnormal_space = "view"\nao_radius = 10.0\n')
    frame = _same_gbuffer(native, path)
    assert frame.truth_radius == pytest.approx(0.1)
    np.testing.assert_allclose(frame.camera.eye, camera.eye, rtol=1e-6)
    assert frame.camera.far == pytest.approx(camera.far)


@pytest.mark.parametrize(("preset", "kind", "encoding", "flip"), [
    ("threejs", "ndc", "unsigned", True),
    ("godot4", "reversed_z", "unsigned", False),
    ("unity-builtin", "reversed_z", "stereographic", False),
])
def test_an_engines_preset_reads_its_frame(native, preset, kind, encoding, flip):
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    clear = 0.0 if kind == "reversed_z" else 1.0
    depth = np.where(covered, encode_depth(w, kind, camera.near, camera.far), clear)
    raw = encode_normals(native["normal"], encoding)
    path = _write_frame(native, f"preset_{preset}", depth=depth, normal=raw,
                        normal_channels="XYZ"[:raw.shape[-1]], flip=flip,
                        frame_keys=f'preset = "{preset}"\n')
    _same_gbuffer(native, path, position_tol=2e-3)


def test_a_preset_guessed_wrong_is_named_by_the_check(native):
    """three.js with logarithmicDepthBuffer writes log depth: its preset's forward depth
    does not fit, and the check says which does."""
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    depth = np.where(covered, encode_depth(w, "log", camera.near, camera.far), 1.0)
    path = _write_frame(native, "preset_log", depth=depth,
                        normal=encode_normals(native["normal"], "unsigned"), flip=True,
                        frame_keys='preset = "threejs"\n')
    check = load_frame(path).check
    assert check.better == 'depth_kind = "log"', check.problem


def test_an_unknown_preset_is_one_line(native):
    w, covered = _view_distance(native)
    path = _write_frame(native, "preset_bad", depth=np.where(covered, w, 1e10),
                        normal=native["normal"], frame_keys='preset = "cryengine"\n')
    with pytest.raises(SceneError, match=r"frame\.preset.*blender, unity-builtin"):
        load_frame(path)


def test_world_normals_of_a_left_handed_world_through_its_world_to_camera(native):
    """Unity's world is left-handed: Camera.worldToCameraMatrix (OpenGL's view space) holds
    a reflection that no eye/target/up can; the world normals go through the matrix."""
    camera = native["scene"].camera
    w, covered = _view_distance(native)
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])  # a left-handed world: x the other way
    world = native["normal"] @ np.linalg.inv(camera.view())[:3, :3].T
    rows = ", ".join("[" + ", ".join(f"{v:.17g}" for v in row) + "]"
                     for row in camera.view() @ mirror)
    keys = (f"[camera]\nworld_to_camera = [{rows}]\nfov = {camera.fov}\n"
            f"near = {camera.near}\nfar = {camera.far}\n")
    path = _write_frame(native, "left_world", depth=np.where(covered, w, 1e10),
                        normal=world * [-1.0, 1.0, 1.0], camera_keys=keys)
    _same_gbuffer(native, path)


def _typed_frame(native, name, depth, dtype, keys, camera):
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {"D.Z": np.ascontiguousarray(depth, dtype)}
    for i, c in enumerate("XYZ"):
        channels[f"N.{c}"] = np.ascontiguousarray(native["normal"][..., i], np.float32)
    folder = native["folder"]
    with OpenEXR.File(header, channels) as exr:
        exr.write(str(folder / f"{name}.exr"))
    (folder / f"{name}.toml").write_text(
        f'[frame]\nfile = "{name}.exr"\ndepth = "D.Z"\nnormal = "N"\nnormal_space = "view"\n'
        f"{keys}\n{camera.as_toml()}")
    notes = load_frame(folder / f"{name}.toml").notes
    return [n for n in notes if "tells apart" in n]


def test_the_depths_precision_is_computed_and_said_when_it_runs_out(native):
    """A depth's step (the next value its format holds, through its decoding) against the
    AO radius: half-float view z, and float32 NDC with a near plane of 1e-4, are said with
    their figures and the fix; float32 view z and float32 reversed-Z are silent."""
    from dataclasses import replace

    camera = native["scene"].camera
    w, covered = _view_distance(native)
    assert _typed_frame(native, "p32", np.where(covered, w, 1e10), np.float32, "", camera) == []
    half = _typed_frame(native, "p16", np.where(covered, w, 6e4), np.float16, "", camera)
    assert len(half) == 1 and "float16" in half[0] and "store it as 32-bit floats" in half[0]
    close = replace(camera, near=1e-4)
    ndc_depth = np.where(covered, encode_depth(w, "ndc", 1e-4, close.far), 1.0)
    ndc = _typed_frame(native, "pndc", ndc_depth,
                       np.float32, 'depth_kind = "ndc"', close)
    assert len(ndc) == 1 and 'depth_kind = "reversed_z" in floats' in ndc[0]
    reversed_depth = np.where(covered, encode_depth(w, "reversed_z", 1e-4, close.far), 0.0)
    assert _typed_frame(native, "prev", reversed_depth, np.float32, 'depth_kind = "reversed_z"',
                        close) == []
