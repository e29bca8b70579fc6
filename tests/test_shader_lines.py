"""Where a shader error is reported: the line of the file it is on, also after an
#include that sits in the other stage's branch."""

import pytest

from gl.programs import ShaderError, build_program

pytestmark = pytest.mark.gl


def test_an_error_after_an_include_in_the_other_stage_is_on_its_own_line(
        ctx, tmp_path, monkeypatch):
    import gl.programs

    (tmp_path / "five_lines.glsl").write_text("// 1\n// 2\n// 3\n// 4\n// 5\n")
    (tmp_path / "after_include.glsl").write_text(
        "#version 330 core\n#if defined VERTEX_SHADER\n#include \"five_lines.glsl\"\n"
        "void main() { gl_Position = vec4(0); }\n#elif defined FRAGMENT_SHADER\n"
        "out vec4 c;\nvoid main() { c = vec4(undefined_thing); }\n#endif\n")
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: tmp_path)
    with pytest.raises(ShaderError) as error:
        build_program(ctx, "after_include.glsl")
    assert "after_include.glsl:7(" in error.value.log, error.value.log
