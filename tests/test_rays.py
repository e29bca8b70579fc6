"""Sample rays: exact count, unit length, upper hemisphere, and the right distribution."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from gl.rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS, sample_rays


def test_default_count_is_half_the_maximum():
    assert DEFAULT_RAY_COUNT == MAX_RAYS // 2


@given(n=st.integers(1, MAX_RAYS), distribution=st.sampled_from(DISTRIBUTIONS),
       seed=st.integers(0, 2**31))
@settings(max_examples=200, deadline=None)
def test_exact_count_unit_length_upper_hemisphere(n, distribution, seed):
    rays = sample_rays(n, distribution, seed)
    assert rays.shape == (n, 3)
    assert rays.dtype == np.float32
    assert np.all(np.abs(np.linalg.norm(rays.astype(np.float64), axis=1) - 1) <= 1e-6)
    assert np.all(rays[:, 2] >= 0)


@pytest.mark.parametrize("bad", [0, -1, MAX_RAYS + 1])
def test_count_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="between 1 and"):
        sample_rays(bad)


def test_unknown_distribution_is_refused():
    with pytest.raises(ValueError, match="unknown ray distribution"):
        sample_rays(8, "sobol")


def test_uniform_is_seeded_and_reproducible():
    np.testing.assert_array_equal(sample_rays(64, "uniform", 7), sample_rays(64, "uniform", 7))
    assert not np.array_equal(sample_rays(64, "uniform", 7), sample_rays(64, "uniform", 8))


def _pooled_uniform(seeds=range(200)):
    return np.concatenate([sample_rays(MAX_RAYS, "uniform", s) for s in seeds]).astype(np.float64)


def test_uniform_mean_z_is_one_half():
    z = _pooled_uniform()[:, 2]
    # z is uniform on [0, 1]: standard error of the mean sqrt(1/12/N)
    se = np.sqrt(1 / 12 / len(z))
    assert abs(z.mean() - 0.5) < 4 * se
    assert abs(z.var() - 1 / 12) < 0.005


def _equal_area_bins(rays, rings=4, sectors=16):
    # z uniform on [0, 1] <=> equal area: equal z bands times equal azimuth sectors
    band = np.minimum((rays[:, 2] * rings).astype(int), rings - 1)
    phi = np.mod(np.arctan2(rays[:, 1], rays[:, 0]), 2 * np.pi)
    sector = np.minimum((phi / (2 * np.pi) * sectors).astype(int), sectors - 1)
    return np.bincount(band * sectors + sector, minlength=rings * sectors)


def test_uniform_chi_square_over_equal_area_bins():
    counts = _equal_area_bins(_pooled_uniform())
    chi2, p = stats.chisquare(counts)
    assert p > 1e-3, f"chi-square {chi2:.1f} over 64 bins (p = {p:.2g})"


def test_chi_square_detects_a_cosine_weighted_set():
    # the same test must reject a set that is not area-uniform (cosine-distributed z)
    rng = np.random.default_rng(0)
    u, phi = rng.uniform(size=25600), rng.uniform(0, 2 * np.pi, 25600)
    z = np.sqrt(u)
    r = np.sqrt(1 - z * z)
    rays = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    assert stats.chisquare(_equal_area_bins(rays)).pvalue < 1e-6


@pytest.mark.parametrize("distribution", ["hammersley", "fibonacci"])
@pytest.mark.parametrize("n", [16, 64, 128])
def test_deterministic_sets_moments(distribution, n):
    rays = sample_rays(n, distribution).astype(np.float64)
    np.testing.assert_array_equal(rays, sample_rays(n, distribution, seed=99))
    z = rays[:, 2]
    # z = (i + 1/2)/n exactly: mean 1/2, E[z^2] = 1/3 - 1/(12 n^2)
    assert abs(z.mean() - 0.5) < 1e-6
    assert abs((z * z).mean() - (1 / 3 - 1 / (12 * n * n))) < 1e-6
    # azimuths spread evenly: the mean direction in the plane is near 0
    assert np.hypot(rays[:, 0].mean(), rays[:, 1].mean()) < 2.0 / n
