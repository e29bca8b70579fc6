"""Frames from another renderer replayed: a Blender-style multilayer EXR (written here from
the project's own buffers, as Blender lays it out: distance along the view axis with the
background at 1e10, world-space normals, the AO pass, the first row at the top) and a frame
TOML give back the g-buffer the project rendered, every technique runs on it as on the
native frame, and the file's AO is the truth. (tests/replay_check.py does the same with a
frame Blender itself rendered, which needs bpy.)"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gl.estimate import covered_pixels
from gl.references import error_stats
from gl.replay import eye_normals, eye_points, load_frame
from gl.scene.assets import SceneError
from gl.settings import SSAOSettings
from inspector.main import main

from .conftest import render_buffers
from .frames import SIZE, OpenEXR, camera_toml, native_frame, write_exr


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return native_frame(tmp_path_factory.mktemp("frame"))


def test_a_blender_exr_gives_back_the_gbuffer(native):
    frame = load_frame(native["folder"] / "shot.toml")
    assert frame.size == SIZE
    covered = native["position"][..., 2] != 0
    np.testing.assert_array_equal(frame.capture.position[..., 2] != 0, covered)
    scale = np.abs(native["position"][covered]).max()
    assert np.abs(frame.capture.position[covered] - native["position"][covered]).max() \
        < 2e-6 * scale  # x and y at the pixel centres, from the depth and the camera
    assert np.abs(frame.capture.normal[covered] - native["normal"][covered]).max() < 1e-5
    np.testing.assert_allclose(frame.truth, native["truth"], atol=1e-7)
    assert frame.truth_radius == 0.1
    np.testing.assert_allclose(frame.capture.projection,
                               native["scene"].camera.projection(SIZE[0] / SIZE[1]),
                               rtol=1e-12)


@pytest.mark.gl
def test_every_technique_runs_on_the_replayed_frame_as_on_the_native(native, make_pipeline):
    from gl.techniques import technique

    frame = load_frame(native["folder"] / "shot.toml")
    pipeline = make_pipeline(native["scene"], SSAOSettings(), SIZE)
    pipeline.replay(frame.capture)
    hemisphere = render_buffers(pipeline, ("visibility",))["visibility"]
    pipeline.settings = technique("gtao").configure(SSAOSettings(technique="gtao"))
    gtao = render_buffers(pipeline, ("visibility",))["visibility"]
    mask = covered_pixels(native["position"], native["normal"])
    for got, want in ((hemisphere, native["visibility"]), (gtao, native["gtao"])):
        assert np.mean(np.abs(got - want)[mask] <= 1e-3) >= 0.995


def test_every_depth_kind_and_normal_encoding_reads_back_the_same(native):
    camera = native["scene"].camera
    position, normal = native["position"].astype(np.float64), native["normal"]
    covered = position[..., 2] != 0
    n, f = camera.near, camera.far
    z = np.where(covered, position[..., 2], -1.0)
    kinds = {"view_z": np.where(covered, -z, 1e10), "eye_z": np.where(covered, z, -1e10),
             "distance": np.where(covered, np.linalg.norm(position, axis=-1), 1e10),
             "ndc": np.where(covered, ((f + n) / (f - n) + 2 * f * n / ((f - n) * z)) / 2
                             + 0.5, 1.0)}
    for kind, depth in kinds.items():
        points, on = eye_points(depth, kind, camera)
        np.testing.assert_array_equal(on, covered, err_msg=kind)
        assert np.abs(points[covered] - position[covered]).max() < 1e-4, kind
    to_world = np.linalg.inv(camera.view())[:3, :3]
    world = normal @ to_world.T
    x, y, zz = normal[..., 0], normal[..., 1], normal[..., 2]
    l1 = np.abs(x) + np.abs(y) + np.abs(zz)
    ox, oy = x / np.where(l1 > 0, l1, 1), y / np.where(l1 > 0, l1, 1)
    fold = zz < 0
    ox, oy = (np.where(fold, (1 - np.abs(oy)) * np.sign(ox), ox),
              np.where(fold, (1 - np.abs(ox)) * np.sign(oy), oy))
    encoded = {("signed", "world"): world, ("unsigned", "world"): world * 0.5 + 0.5,
               ("signed", "view"): normal, ("octahedral", "view"): np.stack([ox, oy], -1)}
    for (encoding, space), raw in encoded.items():
        got = eye_normals(raw, encoding, space, camera, covered)
        assert np.abs(got[covered] - normal[covered]).max() < 1e-5, (encoding, space)


def test_a_world_to_camera_matrix_is_the_same_camera(native):
    folder, camera = native["folder"], native["scene"].camera
    rows = ",\n".join("  [" + ", ".join(f"{v:.17g}" for v in row) + "]"
                      for row in camera.view())
    (folder / "matrix.toml").write_text(
        f'[frame]\nfile = "shot.exr"\nao_radius = 0.1\n[camera]\nworld_to_camera = [\n{rows}\n]\n'
        f"fov = {camera.fov}\nnear = {camera.near}\nfar = {camera.far}\n")
    a, b = load_frame(folder / "shot.toml"), load_frame(folder / "matrix.toml")
    np.testing.assert_allclose(b.camera.view(), camera.view(), atol=1e-12)
    np.testing.assert_allclose(a.capture.position, b.capture.position, atol=1e-6)


def test_bad_frames_are_one_line_naming_the_key_or_the_channel(native, tmp_path):
    folder = native["folder"]
    cases = {
        "unknown.toml": ('[frame]\nfile = "shot.exr"\nao_radius = 0.1\ndepht = "Z"\n'
                         '[camera]\neye = [0, 0, 1]\n', r"frame: unknown key 'depht'"),
        "channel.toml": ('[frame]\nfile = "shot.exr"\nao_radius = 0.1\n'
                         'depth = "Render.Depth.Z"\n[camera]\neye = [0, 0, 1]\n',
                         r"no channel 'Render.Depth.Z' for the depth \(has: .*ViewLayer"),
        "radius.toml": ('[frame]\nfile = "shot.exr"\n[camera]\neye = [0, 0, 1]\n',
                        r"has an AO pass .* \(ao_radius\)"),
        "kind.toml": ('[frame]\nfile = "shot.exr"\nao_radius = 0.1\ndepth_kind = "w"\n'
                      '[camera]\neye = [0, 0, 1]\n', r"depth_kind: 'w' is not one of"),
        "nocamera.toml": ('[frame]\nfile = "shot.exr"\nao_radius = 0.1\n',
                          r"a frame needs a \[camera\] table"),
    }
    for name, (text, message) in cases.items():
        (folder / name).write_text(text)
        with pytest.raises(SceneError, match=message):
            load_frame(folder / name)
    # an EXR alone: the frame TOML of the same name beside it, else a line saying so
    assert load_frame(folder / "shot.exr").path == folder / "shot.toml"
    (tmp_path / "alone.exr").write_bytes((folder / "shot.exr").read_bytes())
    with pytest.raises(SceneError, match=r"an EXR holds no camera .* no frame TOML beside "
                                         r"it \(alone\.toml\)"):
        load_frame(tmp_path / "alone.exr")
    out = tmp_path / "out"
    assert main(["render", str(folder / "unknown.toml"), "--out", str(out)]) == 2
    assert main(["render", str(folder / "shot.toml"), "--eye", "1,1,1", "--out",
                 str(out)]) == 2
    assert not out.exists()


@pytest.mark.gl
def test_render_and_bench_replay_a_frame_with_its_ao_as_the_truth(native, tmp_path, capsys):
    folder = native["folder"]
    text = (folder / "shot.toml").read_text().replace("ao_radius = 0.1", "ao_radius = 0.07")
    (folder / "r07.toml").write_text(text)
    out = tmp_path / "render"
    assert main(["render", str(folder / "r07.toml"), "--rays", "16", "--out", str(out),
                 "--npz"]) == 0
    printed = capsys.readouterr()
    assert "radius 0.07" in printed.out  # the AO pass's distance is the radius
    assert "truth: the file's AO pass (radius 0.07)" in printed.out
    assert "note: r07: replayed frame" in printed.err
    arrays = np.load(next(out.glob("*.npz")))
    assert float(arrays["radius"]) == pytest.approx(0.07)
    np.testing.assert_allclose(arrays["truth"], native["truth"], atol=1e-7)
    # bench: the truth is the file's AO, and each record's error is against it
    json_path = tmp_path / "b.json"
    assert main(["bench", str(folder / "shot.toml"), "--techniques", "hemisphere",
                 "--rays", "8,32", "--distributions", "fibonacci", "--interleave", "off",
                 "--repeat", "1", "--json", str(json_path)]) == 0
    result = json.loads(json_path.read_text())
    assert result["references"]["raytraced"]["source"].endswith("shot.toml")
    assert result["size"] == list(SIZE) and result["scene"]["replayed"]
    frame = load_frame(folder / "shot.toml")
    mask = covered_pixels(frame.capture.position, frame.capture.normal)
    record = result["records"][-1]
    assert record["rays"] == 32 and not math.isnan(record["rmse_raytraced"])
    assert 0.05 < record["rmse_raytraced"] < 0.2
    assert error_stats(native["visibility"], frame.truth, mask).rmse == pytest.approx(
        0.11, abs=0.04)  # the native 64 rays against the same truth: the same scale


@pytest.mark.gl
def test_a_frame_without_an_ao_pass_has_no_truth_and_says_so(native, tmp_path, capsys):
    folder = native["folder"]
    exr = folder / "noao.exr"
    channels = {k: v for k, v in _read(folder / "shot.exr").items() if ".AO." not in k}
    write_exr(exr, channels)
    (folder / "noao.toml").write_text('[frame]\nfile = "noao.exr"\n\n'
                                      + camera_toml(native["scene"].camera))
    frame = load_frame(folder / "noao.toml")
    assert frame.truth is None and any("the truth is absent" in n for n in frame.notes)
    json_path = tmp_path / "b.json"
    assert main(["bench", str(folder / "noao.toml"), "--techniques", "gtao",
                 "--gtao-settings", "1x2", "--interleave", "off", "--repeat", "1",
                 "--json", str(json_path)]) == 0
    assert "no truth (the file has no AO pass)" in capsys.readouterr().out
    record = json.loads(json_path.read_text())["records"][0]
    assert record["rmse_raytraced"] is None or math.isnan(record["rmse_raytraced"])
    assert record["rmse_converged"] > 0


def _read(path) -> dict[str, np.ndarray]:
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        return {k: np.array(c.pixels) for k, c in exr.parts[0].channels.items()}
