"""What every registered technique must satisfy, with no test written for any one of them
(the hard cases are tests/test_hard_cases.py's, parametrised the same way; the window's are
tests/test_gui_techniques.py's):

- its GPU pass equals its CPU twin (at least 99.9 % of the pixels within 1e-3) on the
  default scene and a real mesh, for every combination of the shared toggles it reads, with
  its blur where interleaved, and at every parameter's extremes;
- the inspection of one pixel gives the frame's value there;
- its converged reference is finite, in [0, 1], and the same when computed again;
- ``render --npz`` writes its parameters and its sample pattern, and the file replays to the
  same visibility;
- a parameter out of range is one line naming the flag and what is allowed, exit 2, on the
  command line, and a ValueError in the settings;
- its declarations agree with each other (bench axes, records, file tags).
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from gl.capture import Capture
from gl.estimate import covered_pixels
from gl.scene.loading import scene_for_mesh
from gl.settings import SHARED
from gl.techniques import TECHNIQUES, changed, file_tag, make_settings, technique
from gl.twin.blur import box_blur, depth_aware_blur
from inspector.main import main
from inspector.results.records import BenchRecord

from .conftest import MESHES, agreement

NAMES = list(TECHNIQUES)


@pytest.fixture(params=NAMES)
def spec(request):
    return technique(request.param)


@pytest.fixture(scope="module")
def bunny():
    return scene_for_mesh(MESHES / "bunny.ply")


def twin_of(pipeline):
    """The frame's AO as the technique's CPU twin computes it, before and after its blur."""
    pipeline.render(("visibility", "blurred_visibility"))  # blurred: neutral when not
    frame, s = pipeline.last_frame, pipeline.settings
    spec = technique(s.technique)
    position, normal = pipeline.read("position"), pipeline.read("normal")
    cpu = spec.visibility(position, normal, frame.projection, s, frame.pattern)
    blurred = None
    if frame.blur == "box":
        blurred = box_blur(cpu, position)
    elif frame.blur == "depth-aware":
        blurred = depth_aware_blur(cpu, position, normal, s.radius)
    return cpu, blurred


def toggle_combinations(spec):
    names = [n for n in ("cosine", "interpolate", "interleave") if n in spec.reads]
    return [dict(zip(names, values, strict=True))
            for values in itertools.product((False, True), repeat=len(names))]


def extremes(spec):
    """Settings at each parameter's ends (every choice of a choice, both of a bool)."""
    out = []
    for p in spec.parameters:
        if p.kind is bool:
            values = [not p.default]
        elif p.kind is str:
            values = [c for c in p.choices if c != p.default]
        else:
            values = [v for v in (p.low, p.high) if v is not None and v != p.default
                      and not (p.above and v == p.low)]
            # a count's top end in a small image; a huge float's end is a hard case's
            values = [v for v in values if p.kind is int or abs(v) <= 100]
        out += [{p.name: p.kind(v)} for v in values]
    return out


@pytest.mark.gl
@pytest.mark.parametrize("scene_name", ["default", "bunny"])
def test_gpu_equals_cpu_for_every_toggle(make_pipeline, default_scene, bunny, spec, scene_name):
    scene = default_scene if scene_name == "default" else bunny
    for toggles in toggle_combinations(spec):
        pipeline = make_pipeline(scene, make_settings(spec.name, **toggles), (160, 120))
        cpu, blurred = twin_of(pipeline)
        gpu = pipeline.read("visibility")
        assert agreement(gpu, cpu) >= 0.999, toggles
        assert np.abs(gpu - cpu).max() < 0.05, toggles
        covered = covered_pixels(pipeline.read("position"), pipeline.read("normal"))
        assert gpu[covered].min() < 0.6, toggles  # it does occlude
        if blurred is not None:
            assert agreement(pipeline.read("blurred_visibility"), blurred) >= 0.999, toggles


@pytest.mark.gl
def test_gpu_equals_cpu_at_every_parameters_extremes(make_pipeline, default_scene, spec):
    for change in extremes(spec):
        pipeline = make_pipeline(default_scene, make_settings(spec.name, **change), (120, 90))
        cpu, _ = twin_of(pipeline)
        gpu = pipeline.read("visibility")
        assert np.all(np.isfinite(gpu)) and gpu.min() >= 0 and gpu.max() <= 1, change
        assert agreement(gpu, cpu) >= 0.999, change


@pytest.mark.gl
def test_the_inspection_of_a_pixel_is_the_frames_value(make_pipeline, default_scene, spec):
    pipeline = make_pipeline(default_scene, make_settings(spec.name), (160, 120))
    pipeline.render(("visibility",))
    gpu = pipeline.read("visibility")
    p, n, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    occluded = np.argwhere((gpu < 0.8) & (p[..., 2] != 0))
    assert len(occluded) > 20
    for row, col in occluded[:: len(occluded) // 8]:
        i = spec.inspect(p, n, frame.projection, pipeline.settings, frame.pattern, (col, row))
        assert i.status == "ok" and i.pixel == (col, row)
        assert i.visibility == pytest.approx(float(gpu[row, col]), abs=1e-5)
        assert len(i.records()) == i.sample_count > 0
        assert len(spec.sample_kinds(i)) == i.sample_count
        assert set(spec.sample_kinds(i)) <= {k.name for k in spec.kinds}
        for field in type(i).fields:  # every column has a value for every sample
            for k in range(i.sample_count):
                field.value(i, k)
    background = np.argwhere(p[..., 2] == 0)[0]
    i = spec.inspect(p, n, frame.projection, pipeline.settings, frame.pattern,
                     (background[1], background[0]))
    assert i.status == "background" and i.visibility == 1


@pytest.mark.gl
def test_the_converged_reference_is_sane_and_deterministic(make_pipeline, default_scene, spec):
    # 160x120, as the GPU tests: at 64x48 the kernel's converged minimum is 0.82 (its bias,
    # 0.025 at radius 0.1, hides the contacts that coarse pixels leave)
    pipeline = make_pipeline(default_scene, make_settings(spec.name), (160, 120))
    pipeline.render(("visibility",))
    p, n, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    quality = spec.converged_reference.low
    a = spec.converged(p, n, frame.projection, pipeline.settings, quality)
    b = spec.converged(p, n, frame.projection, pipeline.settings, quality)
    assert a.shape == p.shape[:2] and a.dtype == np.float32
    assert np.all(np.isfinite(a)) and a.min() >= 0 and a.max() <= 1
    np.testing.assert_array_equal(a, b)
    covered = covered_pixels(p, n)
    assert np.all(a[~covered] == 1) and a[covered].min() < 0.6


@pytest.mark.gl
def test_render_npz_holds_the_pattern_and_replays(ctx, default_scene, spec, tmp_path):
    import subprocess
    import sys

    from gl.pipeline import Pipeline

    result = subprocess.run([sys.executable, "-m", "inspector", "render", "--technique",
                             spec.name, "--size", "80x60", "--out", str(tmp_path), "--npz"],
                            capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    settings = make_settings(spec.name)
    path = tmp_path / f"buffers_{file_tag(settings)}.npz"
    with np.load(path) as data:
        assert str(data["technique"]) == spec.name
        for p in spec.parameters:  # its parameters, by name
            assert data[p.name].item() == p.default
        pattern = spec.pattern(settings)
        assert sorted(str(k) for k in data["pattern_keys"]) == sorted(pattern)
        for name, array in pattern.items():
            np.testing.assert_array_equal(data[name], array)
        written = data["visibility"]
    capture = Capture.from_npz(path)
    pipeline = Pipeline(ctx, default_scene, settings, (8, 8))
    try:
        pipeline.replay(capture)
        pipeline.render(("visibility",))
        assert agreement(pipeline.read("visibility"), written) >= 0.999
    finally:
        pipeline.release()


def test_a_parameter_out_of_range_is_refused(spec, capsys):
    for p in spec.parameters:
        bad = []
        if p.kind in (int, float):
            if p.low is not None:
                bad.append(p.low - 1 if p.kind is int else (p.low if p.above else p.low - 1))
            if p.high is not None:
                bad.append(p.high + 1)
        elif p.kind is str:
            bad.append("no-such-" + p.name)
        for value in bad:
            with pytest.raises(ValueError, match=p.flag):
                make_settings(spec.name, **{p.name: value})
            if p.kind is bool:
                continue
            assert main(["render", "--technique", spec.name, p.flag, str(value)]) == 2
            err = capsys.readouterr().err.strip()
            assert "\n" not in err and p.flag in err and p.allowed() in err, err
    with pytest.raises(ValueError, match="has no parameter"):
        make_settings(spec.name, no_such_parameter=1)


def test_a_parameter_of_another_technique_is_refused(spec, capsys):
    others = {p.flag for t in TECHNIQUES.values() if t is not spec for p in t.parameters} - \
        {p.flag for p in spec.parameters}
    for flag in sorted(others)[:3]:
        owner = next(t for t in TECHNIQUES.values() for p in t.parameters if p.flag == flag)
        p = next(p for p in owner.parameters if p.flag == flag)
        value = p.text(p.default) if p.kind is not bool else None
        argv = ["render", "--technique", spec.name, flag] + ([value] if value else [])
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert flag in err and f"not {spec.name}'s" in err and "\n" not in err


def test_the_declarations_agree(spec):
    defaults = spec.values(make_settings(spec.name))
    assert defaults == spec.parameters.defaults
    assert spec.stepped in spec.parameters.by_name
    assert set(spec.reads) <= set(SHARED)
    assert spec.plot_line(defaults) in spec.plot_lines
    assert {k.name for k in spec.kinds} >= {"off screen", "background"}
    for axis in spec.bench_axes:  # the default text parses back to the default points
        assert axis.parse(spec.parameters, axis.text(axis.default)) == axis.default
        assert set(axis.parameters) <= set(spec.parameters.by_name)
    c = spec.converged_reference
    assert c.low <= c.window <= c.high and c.low <= c.bench <= c.high
    assert spec.converged_text(c.bench)
    # a record keeps what a plot needs of a setting
    settings = make_settings(spec.name, radius=0.07)
    record = BenchRecord.of(settings)
    again = BenchRecord.from_json(json.loads(json.dumps(record.to_json())))
    assert (again.technique, again.tag, again.rays, again.distribution, again.params) == \
        (spec.name, spec.point_tag(defaults), spec.samples_per_pixel(defaults),
         spec.plot_line(defaults), spec.parameters.as_dict(defaults))
    assert file_tag(settings).startswith("radius0_07_")
    # e and E: within the stepped parameter's range
    p = spec.parameters[spec.stepped]
    low = changed(settings, **{spec.stepped: int(p.low)})
    assert getattr(spec.values(spec.step_samples(low, -1)), spec.stepped) == p.low
    assert getattr(spec.values(spec.step_samples(low, +1)), spec.stepped) == p.low + 1
