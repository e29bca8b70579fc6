"""The buffer declarations (gl/buffers.py) are where every part of the inspector learns its
buffers: the passes' outputs and their shaders' output locations, the presenter's
mappings, the pictures, the window's list and keys, and render's files."""

import re

import numpy as np
import pytest

from gl import buffers
from gl.buffers import BUFFER_VIEWS, VIEW_OF, BufferSpec, BufferView, outputs_of
from gl.passes.blur import BlurPass
from gl.passes.final import FinalPass
from gl.passes.forward import ForwardPass
from gl.passes.gbuffer import GBufferPass
from gl.passes.silhouette import SilhouettePass
from gl.present import MODES
from gl.resources import shader_dir
from gl.techniques import TECHNIQUES
from gl.user.passes import EngineLayoutPass, FrameworkLayoutPass
from inspector.main import main
from inspector.models.state import BUFFER_KEYS, SHOWABLE
from inspector.results.pictures import BUFFERS, ERROR_BUFFERS, buffer_about, to_rgb8

SCREEN_PASSES = (GBufferPass, BlurPass, SilhouettePass, FinalPass, ForwardPass,
                 FrameworkLayoutPass, EngineLayoutPass)  # the last two: a user shader's


def _technique_passes():
    for spec in TECHNIQUES.values():
        yield spec.pass_type
        yield spec.floor_type


def test_every_pass_writes_what_its_declarations_say():
    written = {}
    for cls in (*SCREEN_PASSES, *_technique_passes()):
        writer = {ForwardPass: "final"}.get(cls)
        names = list(cls.outputs)
        writer = writer or VIEW_OF[names[0]].writer
        assert cls.outputs == outputs_of(writer), cls.__name__
        written.update(cls.outputs)
    # every declared buffer has a pass that writes it, and no pass writes an undeclared one
    assert set(written) == set(VIEW_OF)


def test_the_gbuffer_shader_writes_its_colour_outputs_in_the_declared_order():
    """A writer's colour outputs are its shader's layout locations, in declaration order."""
    source = (shader_dir() / GBufferPass.shader).read_text()
    located = dict(re.findall(r"layout\(location = (\d+)\) out \w+ out_(\w+);", source))
    by_location = [name for _, name in sorted((int(i), n) for i, n in located.items())]
    colour = [n for n, spec in outputs_of("gbuffer").items() if not spec.depth]
    assert by_location == colour == ["diffuse", "position", "normal", "material", "view_z"]


def test_the_window_and_the_files_take_their_buffers_from_the_declarations():
    assert BUFFERS == ("diffuse", "position", "normal", "depth", "material", "visibility",
                       "final")
    assert (*BUFFERS, "blurred_visibility", "silhouette", *ERROR_BUFFERS) == SHOWABLE
    assert BUFFER_KEYS == {"1": "diffuse", "2": "position", "3": "normal", "4": "depth",
                           "5": "material", "6": "visibility", "0": "final"}
    assert buffers.NEUTRAL_VALUES == {"visibility": 1.0, "blurred_visibility": 1.0,
                                      "silhouette": 0.0}
    assert set(buffers.DISPLAYS) | {"constant"} == set(MODES)
    for name in SHOWABLE:
        assert buffer_about(name)


def test_a_picture_follows_the_display_mapping():
    rng = np.random.default_rng(1)
    data = rng.random((4, 5)).astype(np.float32)
    fg = np.ones((4, 5), bool)
    gray = to_rgb8("visibility", data, fg)
    assert np.array_equal(gray[..., 0], np.round(data * 255).astype(np.uint8))
    assert np.array_equal(to_rgb8("blurred_visibility", data, fg), gray)  # gray too
    normal = rng.uniform(-1, 1, (4, 5, 3)).astype(np.float32)
    assert np.array_equal(to_rgb8("normal", normal, fg),
                          np.round((normal * 0.5 + 0.5) * 255).astype(np.uint8))
    with pytest.raises(KeyError, match="view_z"):
        to_rgb8("view_z", data, fg)  # declared without a display mapping


@pytest.mark.parametrize(("bad", "message"), [
    ({"display": "sepia"}, "display 'sepia'"),
    ({"picture": True}, "needs a display mapping"),
    ({"npz": "float16"}, "npz type 'float16'"),
])
def test_a_declaration_that_cannot_be_shown_or_written_is_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        BufferView("extra", "gbuffer", BufferSpec(1, "f4"), "an extra buffer", **bad)


def test_the_declarations_name_each_buffer_and_key_once():
    names = [v.name for v in BUFFER_VIEWS]
    assert len(names) == len(set(names))
    with pytest.raises(KeyError, match="no buffer is declared with writer 'nobody'"):
        outputs_of("nobody")


@pytest.mark.gl
def test_render_writes_the_declared_pngs_and_npz_types(tmp_path):
    out = tmp_path / "out"
    assert main(["render", "--size", "48x32", "--rays", "8", "--out", str(out), "--npz"]) == 0
    pngs = sorted(p.name.split("_radius")[0] for p in out.glob("*.png"))
    assert pngs == sorted(v.name for v in BUFFER_VIEWS if v.picture)
    data = np.load(next(out.glob("*.npz")))
    for view in BUFFER_VIEWS:
        if view.npz is None:
            assert view.name not in data.files
        else:
            assert data[view.name].dtype == np.dtype(view.npz), view.name
