"""Your own rays (gl.ray_file): reading a ray file, refusing what is not N x 3 finite
numbers, and the checks a set gets before the hemisphere pass takes it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gl.ray_file import RAY_FILE_HELP, RayCheck, RayFileError, check_rays, read_rays
from gl.rays import hemisphere_rays


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def refused(path) -> str:
    with pytest.raises(RayFileError) as info:
        read_rays(path)
    message = str(info.value)
    assert str(path) in message
    assert "\n" not in message
    return message


# --- reading ---------------------------------------------------------------------------


def test_text_with_commas_spaces_and_comments_parses_exactly(tmp_path):
    path = write(
        tmp_path, "rays.txt",
        "# my rays\n"
        "\n"
        "0 0 1\n"
        "  0.6, 0.0, 0.8  \n"
        "\t# indented comment\n"
        "-0.6,0,0.8\n"
        "0.0\t0.6 ,0.8\n"
        "1e-1 -2.5E-1 +3\n",
    )
    rays = read_rays(path)
    assert rays.dtype == np.float64
    np.testing.assert_array_equal(
        rays,
        [[0, 0, 1], [0.6, 0, 0.8], [-0.6, 0, 0.8], [0, 0.6, 0.8], [0.1, -0.25, 3.0]],
    )


def test_text_with_a_byte_order_mark_and_crlf_lines(tmp_path):
    path = tmp_path / "rays.csv"
    path.write_bytes(b"\xef\xbb\xbf0,0,1\r\n0.6,0,0.8\r\n")
    np.testing.assert_array_equal(read_rays(path), [[0, 0, 1], [0.6, 0, 0.8]])


@pytest.mark.parametrize("dtype", [np.float32, np.float64, np.int64])
def test_npy_round_trip(tmp_path, dtype):
    rays = (hemisphere_rays(20, "fibonacci") * (100 if dtype is np.int64 else 1)).astype(dtype)
    path = tmp_path / "rays.NPY"
    with path.open("wb") as file:
        np.save(file, rays)
    loaded = read_rays(path)
    assert loaded.dtype == np.float64 and loaded.shape == (20, 3)
    np.testing.assert_array_equal(loaded, rays.astype(np.float64))


@pytest.mark.parametrize(
    ("text", "line", "shown"),
    [
        ("0 0 1\n0 0 abc\n", 2, "abc"),
        ("# header\n0 0 1\n0.1 0.2\n", 3, "0.1 0.2"),
        ("0 0 1\n\n0.1 0.2 0.3 0.4\n", 3, "0.1 0.2 0.3 0.4"),
        ("0 0 1\n0 nan 1\n", 2, "nan"),
        ("0 0 inf\n", 1, "inf"),
        ("0 0 1\n0, -inf, 1\n", 2, "-inf"),
        ("0,,1\n", 1, "0,,1"),
        ("x y z\n0 0 1\n", 1, "x y z"),
    ],
)
def test_bad_text_is_refused_naming_the_file_and_line(tmp_path, text, line, shown):
    message = refused(write(tmp_path, "rays.txt", text))
    assert f"line {line}:" in message
    assert shown in message


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n\n# another\n"])
def test_empty_text_is_refused(tmp_path, text):
    assert "no rays" in refused(write(tmp_path, "rays.txt", text))


def test_missing_file_and_a_folder_are_refused(tmp_path):
    assert "cannot read" in refused(tmp_path / "nowhere.txt")
    assert "cannot read" in refused(tmp_path / "nowhere.npy")
    assert "cannot read" in refused(tmp_path)


def test_binary_file_given_as_text_is_refused(tmp_path):
    path = tmp_path / "rays.txt"
    with path.open("wb") as file:
        np.save(file, hemisphere_rays(8))  # a .npy under a text name
    assert "not a UTF-8 text file" in refused(path)
    nul = tmp_path / "nul.txt"
    nul.write_bytes(b"0 0 1\n\x00\x00\x00\n")
    assert "not a text file" in refused(nul)


@pytest.mark.parametrize(
    ("array", "said"),
    [
        (np.zeros((5, 2)), "shape 5x2"),
        (np.zeros((5, 4)), "shape 5x4"),
        (np.zeros(3), "shape 3"),
        (np.zeros((2, 5, 3)), "shape 2x5x3"),
        (np.array(1.0), "shape scalar"),
        (np.array([["a", "b", "c"]]), "not real numbers"),
        (np.ones((4, 3), dtype=bool), "not real numbers"),
        (np.ones((4, 3), dtype=complex), "not real numbers"),
    ],
)
def test_npy_of_another_shape_or_dtype_is_refused(tmp_path, array, said):
    path = tmp_path / "rays.npy"
    np.save(path, array)
    assert said in refused(path)


def test_npy_with_no_rows_or_a_non_finite_value_is_refused(tmp_path):
    path = tmp_path / "rays.npy"
    np.save(path, np.zeros((0, 3)))
    assert "no rays" in refused(path)
    rays = hemisphere_rays(10).astype(np.float64)
    rays[7, 1] = np.nan
    rays[9, 0] = np.inf
    np.save(path, rays)
    message = refused(path)
    assert "row 7" in message and "not finite" in message and "2 such" in message


def test_npy_that_is_not_an_array_file_is_refused(tmp_path):
    text = write(tmp_path, "rays.npy", "0 0 1\n")
    assert "not a .npy array file" in refused(text)
    pickled = tmp_path / "objects.npy"
    np.save(pickled, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    assert "not a .npy array file" in refused(pickled)
    truncated = tmp_path / "short.npy"
    np.save(truncated, hemisphere_rays(10))
    truncated.write_bytes(truncated.read_bytes()[:60])
    assert "not a .npy array file" in refused(truncated)


# --- checking --------------------------------------------------------------------------


def sphere_rays(n: int, seed: int) -> np.ndarray:
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_a_uniform_hemisphere_set_passes_every_check():
    check = check_rays(hemisphere_rays(50, "uniform", seed=1), max_rays=128)
    assert isinstance(check, RayCheck)
    assert (check.count, check.max_rays) == (50, 128)
    assert check.within_count and check.unit and check.hemisphere and check.uniform
    assert check.below == 0 and check.findings == ()
    index, length = check.worst_unit
    assert 0 <= index < 50 and length == pytest.approx(1.0, abs=1e-6)


def test_a_full_sphere_set_fails_hemisphere_with_the_count_below():
    rays = sphere_rays(50, seed=4)
    below = int(np.count_nonzero(rays[:, 2] < 0))
    assert 10 < below < 40
    check = check_rays(rays)
    assert not check.hemisphere and check.below == below
    assert check.unit
    (line,) = [f for f in check.findings if "below the surface" in f]
    assert line.startswith(f"{below} of 50 rays point below the surface (z < 0)")
    assert "full-sphere" in line


def test_one_ray_below_is_named_without_the_sphere_guess():
    rays = hemisphere_rays(50, "fibonacci").astype(np.float64)
    rays[3, 2] = -rays[3, 2]
    check = check_rays(rays)
    assert not check.hemisphere and check.below == 1
    assert check.findings == ("1 of 50 rays point below the surface (z < 0)",)


def test_a_set_scaled_by_half_fails_unit_naming_a_ray_and_its_length():
    check = check_rays(0.5 * hemisphere_rays(50, "uniform", seed=1))
    assert not check.unit and check.hemisphere and check.uniform  # directions are unchanged
    index, length = check.worst_unit
    assert length == pytest.approx(0.5, abs=1e-6)
    (line,) = check.findings
    assert line.startswith(f"ray {index} has length 0.5:") and "50 of 50" in line


def test_unit_tolerance_is_relative_one_in_a_thousand():
    rays = hemisphere_rays(50, "fibonacci").astype(np.float64)
    rays[10] *= 1.0009
    assert check_rays(rays).unit
    rays[17] *= 0.73
    check = check_rays(rays)
    assert not check.unit
    assert check.worst_unit == (17, pytest.approx(0.73))
    assert check.findings[0].startswith("ray 17 has length 0.73:")
    assert "1 of 50" in check.findings[0]


def test_rays_bunched_near_the_normal_fail_uniform():
    rng = np.random.default_rng(2)
    z = rng.uniform(0.9, 1.0, 50)
    phi = rng.uniform(0, 2 * np.pi, 50)
    r = np.sqrt(1 - z * z)
    rays = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    check = check_rays(rays)
    assert check.unit and check.hemisphere
    assert not check.uniform
    (line,) = check.findings
    assert line.startswith("not uniform over the hemisphere: mean z 0.9")


def test_rays_in_one_azimuth_sector_fail_uniform_by_chi_square():
    # z uniform (mean z 1/2 passes), every ray's azimuth within one small wedge
    rng = np.random.default_rng(5)
    z = rng.uniform(0.0, 1.0, 64)
    phi = rng.uniform(0.0, 0.3, 64)
    r = np.sqrt(1 - z * z)
    check = check_rays(np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1))
    assert not check.uniform
    (line,) = check.findings
    assert "chi-square" in line and "mean z" not in line


@pytest.mark.parametrize("distribution", ["fibonacci", "hammersley"])
def test_low_discrepancy_sets_pass_uniform(distribution):
    check = check_rays(hemisphere_rays(64, distribution), max_rays=64)
    assert check.uniform and check.unit and check.hemisphere and check.within_count
    assert check.findings == ()


def test_uniformity_uses_the_upper_rays_of_a_full_sphere_set():
    # the upper half of a uniform sphere set is uniform over the hemisphere
    check = check_rays(sphere_rays(400, seed=7))
    assert check.uniform and not check.hemisphere


def test_too_many_rays_fail_within_count():
    check = check_rays(hemisphere_rays(120, "uniform", seed=3), max_rays=100)
    assert not check.within_count and check.count == 120
    assert check.findings == ("120 rays, more than the 100 the pass takes",)
    assert check_rays(hemisphere_rays(100, "uniform", seed=3), max_rays=100).within_count
    assert check_rays(hemisphere_rays(120, "uniform", seed=3)).within_count


@pytest.mark.parametrize("n", [0, 1])
def test_fewer_than_two_rays_are_not_judged_for_uniformity(n):
    check = check_rays(np.array([[0.0, 0.0, 1.0]] * n).reshape(-1, 3))
    assert not check.uniform
    assert check.findings == (f"uniformity not judged: {n} usable ray(s), needs 2",)
    assert check.worst_unit == (None if n == 0 else (0, 1.0))


def test_check_refuses_a_malformed_array():
    with pytest.raises(ValueError, match="shape"):
        check_rays(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="finite"):
        check_rays(np.array([[0.0, np.nan, 1.0]]))


def test_as_json_is_plain_json():
    check = check_rays(0.5 * hemisphere_rays(120, "uniform", seed=1), max_rays=100)
    data = check.as_json()
    assert json.loads(json.dumps(data)) == data
    assert set(data) == {"count", "within_count", "unit", "hemisphere", "uniform", "findings"}
    assert data["count"] == 120
    assert data["within_count"] is False and data["unit"] is False
    assert data["hemisphere"] is True and data["uniform"] is True
    assert data["findings"] == list(check.findings) and len(data["findings"]) == 2


def test_read_then_check(tmp_path):
    rays = hemisphere_rays(64, "hammersley")
    path = write(tmp_path, "rays.txt", "\n".join(f"{x!r}, {y!r}, {z!r}" for x, y, z in
                                                 rays.astype(np.float64).tolist()))
    check = check_rays(read_rays(path), max_rays=128)
    assert check.findings == ()


def test_help_is_one_sentence_for_the_flag():
    assert "\n" not in RAY_FILE_HELP and "%" not in RAY_FILE_HELP
    assert ".npy" in RAY_FILE_HELP and "x y z" in RAY_FILE_HELP and "comma" in RAY_FILE_HELP
