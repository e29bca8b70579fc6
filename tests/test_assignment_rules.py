"""The assignment's rules, switchable: its blocking rule alone (no own-texel rule), its
random rays, the framework's g-buffer precision (RGBA16F rounded toward zero, the normal in
two channels), and --as-assignment / "As the assignment" that follows the text in all."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gl.settings import SSAOSettings
from gl.techniques import (
    DEPARTURES,
    as_assignment,
    follows_assignment,
    inspector_rules,
    make_settings,
    technique,
)
from gl.twin.gbuffer import framework_normal, half_toward_zero

from .conftest import agreement
from .test_hard_cases import flat_ground, gpu_and_cpu


def _largest_half_at_most(x: np.ndarray) -> np.ndarray:
    """An independent rounding toward zero: numpy's nearest half, stepped toward zero when
    it overshot (in float64, the halves exactly)."""
    h = x.astype(np.float16)
    over = np.abs(h.astype(np.float64)) > np.abs(x.astype(np.float64))
    return np.where(over, np.nextafter(h, np.float16(0)), h).astype(np.float64)


def test_half_toward_zero_is_the_largest_half_not_beyond_the_value():
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-40, 40, 20000), rng.uniform(-1e-4, 1e-4, 5000),
                        rng.uniform(-1e-6, 1e-6, 2000), [0.0, -0.0, 1.0, -15.0, 65504.0,
                                                         7e4, -1e9]]).astype(np.float32)
    got = half_toward_zero(x).astype(np.float64)
    expected = np.clip(_largest_half_at_most(np.clip(x, -65504, 65504)), -65504, 65504)
    np.testing.assert_array_equal(got, expected)
    # at z = -15 (the framework's floor) one step is 2^-7: what its bands come from
    assert half_toward_zero(np.float32(-15.0039)) == -15.0


def test_the_framework_normal_encoding_round_trips_within_half_precision():
    rng = np.random.default_rng(5)
    n = rng.normal(size=(5000, 3))
    n = (n / np.linalg.norm(n, axis=1, keepdims=True)).astype(np.float32)
    decoded = framework_normal(n)
    np.testing.assert_allclose(np.linalg.norm(decoded, axis=1), 1.0, atol=2e-6)
    error = np.abs(decoded - n).max(axis=1)
    # away from the view axis the encoding keeps a normal to 4e-3; near +-z, where x, y
    # come from sqrt(1 - z^2) of a z that the rounding moved, it loses up to 0.05 (3
    # degrees), as the framework's did
    oblique = np.abs(n[:, 2]) < 0.9
    assert 1e-5 < error[oblique].max() < 4e-3
    assert 0.01 < error.max() < 0.1 and error[~oblique].max() == error.max()
    # along +-z the encoding has no value: the limit, the normal itself; zero stays zero
    special = np.array([[0, 0, 1], [0, 0, -1], [0, 0, 0]], np.float32)
    np.testing.assert_array_equal(framework_normal(special), special)


@pytest.mark.gl
def test_the_framework_gbuffer_is_the_float32_one_rounded_toward_zero(make_pipeline,
                                                                     default_scene):
    exact = make_pipeline(default_scene, SSAOSettings(), (200, 150))
    framework = make_pipeline(default_scene, SSAOSettings(gbuffer="framework"), (200, 150))
    a = {b: exact.render(("visibility",), force=True) and exact.read(b)
         for b in ("position", "normal", "view_z")}
    framework.render(("visibility",), force=True)
    b = {name: framework.read(name) for name in ("position", "normal", "view_z")}
    np.testing.assert_array_equal(b["position"][..., :3], half_toward_zero(a["position"][..., :3]))
    np.testing.assert_array_equal(b["view_z"], half_toward_zero(a["view_z"]))
    covered = a["position"][..., 2] != 0
    np.testing.assert_allclose(b["normal"][..., :3][covered],
                               framework_normal(a["normal"][..., :3][covered]), atol=1e-6)
    assert not np.array_equal(b["position"], a["position"])
    # the passes that read it, and their twins, follow it: GPU = CPU on it
    for name in ("hemisphere", "gtao"):
        pipeline = make_pipeline(default_scene, make_settings(name, gbuffer="framework"),
                                 (200, 150))
        gpu, cpu = gpu_and_cpu(pipeline)
        assert agreement(gpu, cpu) > 0.999


@pytest.mark.gl
def test_without_the_own_texel_rule_a_tiny_radius_gives_the_acne_the_rule_prevents(
        make_pipeline, tmp_path):
    ground = flat_ground(tmp_path)
    with_rule = make_pipeline(ground, make_settings("hemisphere", radius=1e-6), (200, 150))
    gpu, cpu = gpu_and_cpu(with_rule)
    assert np.all(gpu == 1) and np.all(cpu == 1)
    text = make_pipeline(ground, make_settings("hemisphere", radius=1e-6, own_texel=False),
                         (200, 150))
    gpu, cpu = gpu_and_cpu(text)
    covered = text.read("position")[..., 2] != 0
    # half the samples of a tilted plane's pixel read their own texel's centre, in front of
    # or behind them: the assignment's rule alone blocks those behind
    assert 0.2 < 1.0 - gpu[covered].mean() < 0.8
    assert agreement(gpu, cpu) > 0.999


def test_as_the_assignment_follows_the_text_in_every_departure():
    settings = as_assignment(make_settings("gtao", interleave=True, cosine=False))
    v = technique("hemisphere").values(settings)
    assert settings.technique == "hemisphere" and settings.cosine
    assert not settings.interleave and not settings.interpolate
    assert v.distribution == "uniform" and not v.own_texel and settings.gbuffer == "framework"
    assert follows_assignment(settings) and not follows_assignment(make_settings())
    for departure in DEPARTURES:  # each one alone breaks it
        back = inspector_rules(settings)
        one = departure.follow(back)
        assert departure.followed(one) and not follows_assignment(one)
    assert inspector_rules(settings) == make_settings("hemisphere")


def test_render_as_assignment_with_a_flag_over_it(tmp_path):
    run = subprocess.run([sys.executable, "-m", "inspector", "render", "--as-assignment",
                          "--distribution", "fibonacci", "--size", "40x30", "--out",
                          str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    first = run.stdout.splitlines()[0]
    assert "64 fibonacci rays, no own-texel rule" in first and "framework g-buffer" in first
    assert "as the assignment" not in first  # fibonacci is the inspector's, not the text's
    bad = subprocess.run([sys.executable, "-m", "inspector", "render", "--as-assignment",
                          "--technique", "kernel", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "error: --as-assignment follows the assignment's hemisphere rays; --technique kernel "
        "is another technique"]
