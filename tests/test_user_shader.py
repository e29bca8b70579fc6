"""The user's own SSAO shader (gl/user/shader.py) and its probes (gl/user/probes.py): the
two contracts recognised from the text, compiled as the framework's driver compiled them
(no #version, non-ASCII comments, a variable called ``sample``, unused uniforms), errors on
the file's own lines, and each classic mistake named by its probe."""

from __future__ import annotations

import numpy as np
import pytest

from gl.rays import hemisphere_rays
from gl.user.probes import (
    PROBE_IDS,
    TURNS,
    centre_pixel,
    check_shader,
    every_turn,
    pit_frame,
    reference_value,
    scene_frame,
)
from gl.user.shader import (
    ASSIGNMENT,
    ENGINE,
    UserRun,
    UserShaderError,
    encode_normals,
    read_user_shader,
)

from .conftest import ROOT

SHADERS = ROOT / "tests" / "shaders"
RAYS = hemisphere_rays(50, "uniform", seed=0)

# each classic mistake, and the probe that must name it
MISTAKES = {
    "no_cosine.fp": ("cosine_weighting", "no cosine weighting"),
    "eye_space_rays.fp": ("normal_frame", "orthonormal frame about the normal"),
    "not_orthonormal.fp": ("normal_frame", "orthonormal frame about the normal"),
    "background_blocked.fp": ("background_sample", "background samples blocked"),
    "background_dark.fp": ("background_pixel", "background pixels are not 1"),
    "syntax_error.fp": ("compiles", "syntax_error.fp:37:"),
    "skewed_frame.fp": ("in_range", "outside [0, 1]"),  # normal_frame names it too
}


def test_the_contracts_are_recognised_from_the_text():
    student = read_user_shader(SHADERS / "assignment_correct.fp")
    assert (student.contract, student.version, student.max_rays) == (ASSIGNMENT, None, 100)
    assert student.unknown_uniforms == ("UnusedKnob",)
    assert "UnusedKnob: it stays zero" in student.notes()[0]
    # what real students' files carry: non-ASCII comments, a name later GLSL reserves
    assert "é" in student.source and "vec3 sample" in student.source
    engine = read_user_shader(SHADERS / "engine_correct.glsl")
    assert (engine.contract, engine.version, engine.max_rays) == (ENGINE, 330, 128)
    assert engine.unknown_uniforms == ("Strength",)
    assert student.name == "assignment_correct"


@pytest.mark.parametrize(("text", "words"), [
    ("attribute vec3 p;\nvoid main() { gl_Position = vec4(p, 1.0); }\n", "a vertex shader"),
    ("uniform float x;\nfloat f() { return x; }\n", "no main function"),
    ("#version 330\nvoid main() { gl_FragColor = vec4(1.0); }\n", "neither contract"),
    ("void main() { }\n", "neither contract"),
])
def test_files_of_neither_contract_are_refused_in_one_line(tmp_path, text, words):
    path = tmp_path / "mine.fp"
    path.write_text(text)
    with pytest.raises(UserShaderError) as info:
        read_user_shader(path)
    assert words in str(info.value) and str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_a_binary_or_missing_file_is_refused(tmp_path):
    png = tmp_path / "picture.fp"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0")
    with pytest.raises(UserShaderError, match="binary"):
        read_user_shader(png)
    with pytest.raises(UserShaderError, match="cannot read"):
        read_user_shader(tmp_path / "none.fp")


def _with_error_at(text: str, line: int) -> str:
    """``text`` with an undeclared name used on its line ``line`` (from 1)."""
    lines = text.splitlines()
    main = next(i for i, s in enumerate(lines) if s.startswith("void main"))
    assert line > main + 1
    lines.insert(line - 1, "    undeclared_name = 1.0;")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("name", "head"), [
    ("assignment_correct.fp", ""), ("assignment_correct.fp", "#version 120\n"),
    ("engine_correct.glsl", None)])
def test_compile_errors_name_the_file_and_its_own_lines(ctx, tmp_path, name, head):
    text = (SHADERS / name).read_text()
    if head:
        text = head + text
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("void main")) + 3
    path = tmp_path / "mine.fp"
    path.write_text(_with_error_at(text, line), encoding="utf-8")
    with pytest.raises(UserShaderError) as info:
        UserRun(ctx, read_user_shader(path))
    first = str(info.value).splitlines()[0]
    assert first.startswith(f"mine.fp:{line}:") and "undeclared_name" in first


def test_a_latin1_comment_compiles(ctx, tmp_path):
    path = tmp_path / "latin.fp"
    text = (SHADERS / "assignment_correct.fp").read_text()
    path.write_bytes(("// r\xe9sum\xe9 en Latin-1\n" + text).encode("latin-1",
                                                                      errors="replace"))
    UserRun(ctx, read_user_shader(path)).release()


def test_the_framework_encoding_round_trips():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[:3] = [(0, 0, 1), (0.6, 0, 0.8), (0, -1, 0)]
    e = encode_normals(n[None])[0].astype(np.float64)
    z = 2 * np.sum(e * e, axis=1) - 1
    xy = e / np.linalg.norm(e, axis=1, keepdims=True) * np.sqrt(1 - z * z)[:, None]
    keep = n[:, 2] > -0.999
    np.testing.assert_allclose(np.column_stack([xy, z])[keep], n[keep], atol=2e-3)
    np.testing.assert_allclose(e[0], (1.0, 0.0))  # +z: the encoding's limit, decodable


def test_the_users_shader_matches_the_reference_pixel_for_pixel(ctx):
    """The correct student shader builds its frame as the reference's turn 0 does: the two
    agree on every probed pixel of the scene frame and the pit."""
    run = UserRun(ctx, read_user_shader(SHADERS / "assignment_correct.fp"))
    try:
        for capture, radius in ((scene_frame(), 0.1), (pit_frame(0.3, 1.0), 0.6)):
            out = run.run(capture, RAYS, radius)
            rows, cols = np.nonzero(capture.position[..., 2] != 0)
            picks = np.linspace(0, len(rows) - 1, 40).astype(int)
            for r, c in zip(rows[picks], cols[picks], strict=True):
                expected = reference_value(capture, (c, r), RAYS, radius)
                assert abs(out[r, c] - expected) < 2e-3, ((c, r), out[r, c], expected)
    finally:
        run.release()


def test_the_pit_probes_answer_holds_for_every_turn():
    """The probes' round pit gives the same answer whichever way the frame turns: that is
    what lets a student's own frame pass."""
    from gl.user.probes import BEYOND, INSIDE, ON_RIM, PIT_RADIUS, PROBE_RADIUS, rays_at
    capture = pit_frame(PIT_RADIUS, 1.0)
    values = every_turn(capture, centre_pixel(), rays_at(INSIDE + ON_RIM + BEYOND),
                        PROBE_RADIUS)
    assert len(values) == 2 * len(TURNS)
    assert values.max() - values.min() < 1e-9
    assert 0.3 < values[0] < 0.9  # something open, something blocked


@pytest.mark.parametrize("name", ["assignment_correct.fp", "engine_correct.glsl"])
def test_a_correct_shader_passes_every_probe(ctx, name):
    results = check_shader(ctx, read_user_shader(SHADERS / name), RAYS, 0.1)
    assert [r.id for r in results] == list(PROBE_IDS)
    assert all(r.passed for r in results), [r.line() for r in results if not r.passed]


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_each_classic_mistake_is_named_by_its_probe(ctx, name):
    probe, words = MISTAKES[name]
    results = {r.id: r for r in check_shader(ctx, read_user_shader(SHADERS / name), RAYS,
                                             0.1)}
    assert not results[probe].passed
    assert words in results[probe].message, results[probe].message
    if probe != "compiles":  # the probes that do not depend on the mistake still pass
        for pid in {"compiles", "finite_output", "in_range"} - {probe}:
            assert results[pid].passed, results[pid].message
    if name == "skewed_frame.fp":
        assert not results["normal_frame"].passed


DOCS = ROOT / "docs" / "pages" / "your-shader.md"


def test_the_documentation_lists_every_probe_and_its_examples_pass(ctx, tmp_path):
    """docs/pages/your-shader.md: every probe with what it builds (gl/user/probes.py:
    ABOUT), and its two minimal shaders pass every probe."""
    import re

    from gl.user.probes import ABOUT

    text = DOCS.read_text()
    for pid in PROBE_IDS:
        assert f"| `{pid}` | {ABOUT[pid]} |" in text, pid
    examples = re.findall(r"```glsl\n(.*?)```", text, re.DOTALL)
    assert len(examples) == 2
    for i, source in enumerate(examples):
        path = tmp_path / f"example{i}.glsl"
        path.write_text(source)
        shader = read_user_shader(path)
        assert shader.contract == (ASSIGNMENT, ENGINE)[i]
        results = check_shader(ctx, shader, RAYS, 0.1)
        assert all(r.passed for r in results), [r.line() for r in results if not r.passed]
