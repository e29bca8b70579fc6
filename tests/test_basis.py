"""Duff et al. 2017 basis: orthonormal in float32 everywhere, including n.z = -1."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gl.basis import duff_basis


def _orthonormality_error(n):
    n = np.asarray(n, dtype=np.float32)
    t, b = duff_basis(n)
    frame = np.stack([t, b, n], axis=-2).astype(np.float64)
    gram = frame @ np.swapaxes(frame, -1, -2)
    return np.abs(gram - np.eye(3)).max(axis=(-1, -2)), t, b


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return (v / np.linalg.norm(v)).astype(np.float32)


@pytest.mark.parametrize("nz", [-1.0, -1.0 + 1e-7, -0.999999, 0.0, 1.0])
def test_orthonormal_at_the_trouble_spots(nz):
    r = np.sqrt(max(0.0, 1 - nz * nz))
    for phi in np.linspace(0, 2 * np.pi, 17):
        n = np.float32([r * np.cos(phi), r * np.sin(phi), nz])
        err, t, b = _orthonormality_error(n)
        assert err < 1e-6, (nz, phi, err)
        assert np.all(np.isfinite(t)) and np.all(np.isfinite(b))


@pytest.mark.parametrize("n", [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)])
def test_axes_give_a_right_handed_frame(n):
    t, b = duff_basis(np.float32(n))
    np.testing.assert_allclose(np.cross(t, b), n, atol=1e-7)


def test_north_pole_is_the_identity_frame():
    t, b = duff_basis(np.float32([0, 0, 1]))
    np.testing.assert_array_equal(t, [1, 0, 0])
    np.testing.assert_array_equal(b, [0, 1, 0])


@given(st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(
    lambda v: np.linalg.norm(v) > 1e-3))
@settings(max_examples=500, deadline=None)
def test_random_normals_are_orthonormal(v):
    n = _unit(v)
    err, t, b = _orthonormality_error(n)
    assert err < 2e-6
    assert np.dot(np.cross(t.astype(np.float64), b), n) > 0.999


def test_vectorised_matches_one_at_a_time():
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(100, 3))
    normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).astype(np.float32)
    t, b = duff_basis(normals)
    for i in range(0, 100, 17):
        ti, bi = duff_basis(normals[i])
        np.testing.assert_array_equal(t[i], ti)
        np.testing.assert_array_equal(b[i], bi)
