"""``ssao-inspector check``: the probes of a user's shader from the command line, one shader
or a folder of them (a row per shader, a column per probe, as CSV and JSON), each in a
process of its own; bad input one line and exit status 2; a shader that never finishes
stopped and named."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from gl.user.probes import PROBE_IDS

from .conftest import ROOT

SHADERS = ROOT / "tests" / "shaders"
pytestmark = pytest.mark.gl


def _check(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "inspector", "check", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=timeout)


def test_a_correct_shader_passes_and_the_json_says_so(tmp_path):
    out = tmp_path / "check.json"
    result = _check(SHADERS / "assignment_correct.fp", "--json", out)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "11 of 11 probes pass" in result.stdout
    assert "UnusedKnob: it stays zero" in result.stdout
    record = json.loads(out.read_text())
    assert list(record)[:3] == ["shader", "contract", "rays"]
    assert record["contract"] == "assignment"
    assert record["rays"]["count"] == 50 and record["rays"]["unit"] is True
    assert [p["id"] for p in record["probes"]] == list(PROBE_IDS)
    assert all(p["passed"] for p in record["probes"])


def test_a_folder_gives_one_table(tmp_path):
    out, table = tmp_path / "all.json", tmp_path / "all.csv"
    result = _check(SHADERS, "--json", out, "--csv", table)
    assert result.returncode == 1  # the classic mistakes fail
    records = json.loads(out.read_text())
    names = [r["shader"].rsplit("/", 1)[-1] for r in records]
    assert names == sorted(p.name for p in SHADERS.iterdir() if p.suffix in (".fp", ".glsl"))
    rows = {r["shader"].rsplit("/", 1)[-1]: r for r in csv.DictReader(table.open())}
    assert rows["no_cosine.fp"]["cosine_weighting"] == "FAIL"
    assert rows["no_cosine.fp"]["normal_frame"] == "PASS"
    assert rows["engine_correct.glsl"]["contract"] == "engine"
    assert rows["engine_correct.glsl"]["passed"] == str(len(PROBE_IDS))
    assert rows["syntax_error.fp"]["compiles"] == "FAIL"


@pytest.mark.parametrize(("make", "words"), [
    (lambda d: d / "missing.fp", "no such file"),
    (lambda d: (d / "x.fp").write_bytes(b"\x89PNG\r\n\x1a\n\0") and d / "x.fp", "binary"),
    (lambda d: (d / "v.glsl").write_text("void main(){ gl_Position = vec4(0.0); }")
     and d / "v.glsl", "a vertex shader"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, make, words):
    result = _check(make(tmp_path))
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.count("\n") == 1 and words in result.stderr
    assert "Traceback" not in result.stderr


def test_a_ray_file_with_text_in_it_is_refused(tmp_path):
    rays = tmp_path / "rays.txt"
    rays.write_text("0 0 1\n0.5 0.5 oops\n")
    result = _check(SHADERS / "assignment_correct.fp", "--rays-file", rays)
    assert result.returncode == 2
    assert "rays.txt" in result.stderr and "line 2" in result.stderr
    assert result.stderr.count("\n") == 1


def test_the_users_rays_are_checked_and_named(tmp_path):
    """A full-sphere set still runs (its effect can be seen) and is named."""
    import numpy as np
    rng = np.random.default_rng(0)
    sphere = rng.normal(size=(50, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    path = tmp_path / "sphere.npy"
    np.save(path, sphere)
    out = tmp_path / "c.json"
    result = _check(SHADERS / "assignment_correct.fp", "--rays-file", path, "--json", out)
    below = int((sphere[:, 2] < 0).sum())
    assert f"rays: {below} of 50 rays point below" in result.stdout, result.stdout
    record = json.loads(out.read_text())
    assert record["rays"]["hemisphere"] is False and record["rays"]["source"] == str(path)


def test_a_shader_that_never_finishes_is_stopped_and_named(tmp_path):
    path = tmp_path / "forever.fp"
    # llvmpipe ends every loop after 65535 turns (its loop limiter), so a shader that
    # would hang a GPU ends there too; one this slow (60,000 reads a pixel, some minutes
    # for the probes' frames) stands for it
    path.write_text("uniform sampler2DRect PositionBuffer;\nvoid main() {\n"
                    "  float x = 0.0;\n  for (int i = 0; i < 60000; i++) {\n"
                    "    x += texture2DRect(PositionBuffer, vec2(mod(float(i), 97.0), "
                    "gl_FragCoord.y)).z;\n  }\n  gl_FragColor = vec4(x);\n}\n")
    result = _check(path, "--timeout", "8", timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert "did not finish within 8 s" in result.stdout


def test_a_class_folder_with_a_folder_per_student(tmp_path):
    """Submissions as a course staff has them: every student's file called ssao.fp, each in
    a folder of its own; one row each, told apart by their paths."""
    for student, shader in (("alice", "assignment_correct.fp"), ("bob", "no_cosine.fp")):
        (tmp_path / student).mkdir()
        (tmp_path / student / "ssao.fp").write_text((SHADERS / shader).read_text())
    table = tmp_path / "class.csv"
    result = _check(tmp_path, "--csv", table)
    assert result.returncode == 1
    rows = {r["shader"]: r for r in csv.DictReader(table.open())}
    alice, bob = str(tmp_path / "alice" / "ssao.fp"), str(tmp_path / "bob" / "ssao.fp")
    assert set(rows) == {alice, bob}
    assert rows[alice]["passed"] == str(len(PROBE_IDS))
    assert rows[bob]["cosine_weighting"] == "FAIL"
