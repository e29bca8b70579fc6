"""The ray hemisphere dock's figures (gl.uniformity), in plain numpy."""

import numpy as np
import pytest

from gl.rays import hemisphere_rays, sample_rays
from gl.uniformity import equal_area_bins, uniformity


def test_mean_z_of_a_large_uniform_set_is_one_half():
    u = uniformity(hemisphere_rays(20000, "uniform", seed=3))
    assert abs(u.mean_z - 0.5) < 4 * u.mean_z_error
    assert u.mean_z_error == pytest.approx(np.sqrt(1 / 12 / 20000))


def test_chi_square_of_random_sets_spreads_around_its_dof():
    values = [uniformity(sample_rays(128, "uniform", seed)).chi_square for seed in range(200)]
    u = uniformity(sample_rays(128, "uniform", 0))
    assert (u.z_bins, u.phi_bins) == (4, 4)
    assert u.dof == 15
    assert np.mean(values) == pytest.approx(u.dof, rel=0.15)
    assert np.std(values) == pytest.approx(u.chi_square_spread, rel=0.25)


@pytest.mark.parametrize("distribution", ["hammersley", "fibonacci"])
def test_low_discrepancy_sets_are_far_more_even_than_random(distribution):
    u = uniformity(sample_rays(128, distribution))
    assert abs(u.mean_z - 0.5) < 1e-3
    assert u.chi_square < u.dof - 2 * u.chi_square_spread


def test_bins_keep_five_expected_rays_each():
    assert equal_area_bins(1) == (1, 1)
    assert uniformity(sample_rays(1)).chi_square is None
    for n in (10, 20, 40, 80, 160, 320, 1000):
        z, phi = equal_area_bins(n)
        assert n / (z * phi) >= 5
