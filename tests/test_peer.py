"""The bench's peer mode (gl/peer.py, ``bench --peer``): a peer pass in XeGTAO's
conventions gets the frame's view depth and normals on the same pixels as the project's
pass, is timed alternating with it, and a bad peer file is one line before anything is
timed."""

import json
from pathlib import Path

import numpy as np
import pytest

from gl.peer import BACKGROUND_DEPTH, Peer, peer_agreement, time_against_peer
from gl.pipeline import Pipeline
from gl.settings import SSAOSettings
from inspector.main import main

ROOT = Path(__file__).resolve().parent.parent
XEGTAO = ROOT.parent / "shared" / "peers" / "xegtao" / "xegtao_main.glsl"

# a peer's vertex stage (a triangle over the screen), and the start of its fragment stage
VERTEX_STAGE = """
#if defined VERTEX_SHADER
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
#elif defined FRAGMENT_SHADER
"""

# A peer that writes what it reads at its pixel (XeGTAO's pixCoord, from the top-left):
# the view depth, or with RAW_VISIBILITY the normal's z; 1 on the background with the
# early-out, as the port does.
ECHO = VERTEX_STAGE + """uniform sampler2D sourceViewspaceDepth;
uniform sampler2D viewspaceNormalTex;
uniform ivec2 ViewportSize;
uniform float backgroundDepth;
out float outWorkingAOTerm;
void main() {
    ivec2 pixCoord = ivec2(int(gl_FragCoord.x), ViewportSize.y - 1 - int(gl_FragCoord.y));
    float z = texelFetch(sourceViewspaceDepth, pixCoord, 0).x;
#if defined BG_EARLY_OUT
    if (z >= backgroundDepth) { outWorkingAOTerm = 1.0; return; }
#endif
#if defined RAW_VISIBILITY
    outWorkingAOTerm = texelFetch(viewspaceNormalTex, pixCoord, 0).z;
#else
    outWorkingAOTerm = z * (SLICE_COUNT / STEPS_PER_SLICE);
#endif
}
#endif
"""


@pytest.fixture
def echo(tmp_path):
    path = tmp_path / "echo.glsl"
    path.write_text(ECHO)
    return path


def test_a_peer_reads_the_frame_on_the_same_pixels(ctx, default_scene, echo):
    settings = SSAOSettings(enabled=True, technique="gtao")
    pipeline = Pipeline(ctx, default_scene, settings, (96, 72))
    peer = Peer(pipeline, echo)
    try:
        pipeline.render(("final",), force=True)
        position, normal = pipeline.read("position"), pipeline.read("normal")
        covered = position[..., 2] < 0
        assert covered.any() and (~covered).any()
        peer.prepare()
        peer.run(2, 4)  # depth * slices / steps, at every pixel: the background's too
        out = peer.visibility()
        np.testing.assert_allclose(out[covered], -position[..., 2][covered] * 0.5, rtol=1e-6)
        assert np.all(out[~covered] == np.float32(BACKGROUND_DEPTH * 0.5))
        peer.run(2, 4, ("BG_EARLY_OUT",))
        assert np.all(peer.visibility()[~covered] == 1.0)
        # the comparison reads the normal's z in XeGTAO's axes (z forward): -nz of the
        # project's, against the project's visibility, on the covered pixels
        visibility = pipeline.read("visibility")
        share, bias = peer_agreement(pipeline, peer, 2, 4, tolerance=1e9)["raw"]
        assert share == 1.0
        assert bias == pytest.approx(float(np.mean(-normal[..., 2][covered]
                                                   - visibility[covered])), abs=1e-5)
        times = time_against_peer(pipeline, peer, 2, 4, repeat=2)
        assert {k: len(v) for k, v in times.items()} == {"pass": 2, "peer": 2,
                                                         "peer_early_out": 2}
        assert all(ms > 0 for v in times.values() for ms in v)
    finally:
        peer.release()
        pipeline.release()


def test_bench_times_a_peer_against_each_gtao_setting(tmp_path, echo, capsys):
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "64x48", "--techniques", "hemisphere,gtao",
                 "--rays", "4", "--gtao-settings", "1x2,2x4", "--interleave", "both",
                 "--repeat", "2", "--no-reference", "--peer", str(echo),
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    peer = json.loads(out.read_text())["peer"]
    # the plain GTAO settings only (the peer has no interleaving), each timed 2 times
    assert [(r["slices"], r["steps"]) for r in peer["rows"]] == [(1, 2), (2, 4)]
    for row in peer["rows"]:
        assert len(row["runs"]["pass"]) == len(row["runs"]["peer_early_out"]) == 2
        assert row["ratio"] == pytest.approx(row["pass_ms"] / row["peer_early_out_ms"])
        assert f"GTAO {row['slices']}x{row['steps']}: pass {row['pass_ms']:.1f} ms" in text


@pytest.mark.parametrize(("source", "words"), [
    ("// nothing here", "not a peer pass"),
    ("#if defined VERTEX_SHADER\nvoid main() {}\n#elif defined FRAGMENT_SHADER\n"
     "void main() { oops }\n#endif\n", "does not build"),
])
def test_a_bad_peer_is_one_line_before_anything_is_timed(tmp_path, capsys, source, words):
    path = tmp_path / "peer.glsl"
    path.write_text(source)
    assert main(["bench", "--size", "32x24", "--techniques", "gtao", "--no-reference",
                 "--peer", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert main(["bench", "--techniques", "hemisphere", "--peer", str(path)]) == 2
    assert "gtao: add it to --techniques" in capsys.readouterr().err


@pytest.mark.skipif(not XEGTAO.is_file(), reason="XeGTAO's port is not beside the project")
def test_xegtao_port_runs_as_a_peer(ctx, default_scene):
    """Intel's XeGTAO main pass ported to GLSL (../shared/peers/): it builds and runs on
    the frame. Its raw visibility averages slices whose open value is not 1 (cos n + n sin
    n), so with one slice it is far from the project's; with the conventions aligned (its
    slice integrals over its open ones, the project's pass at its falloff) the two agree
    within 0.05 at almost every covered pixel, and the pass's own settings are left as
    they were."""
    from gl.techniques import technique

    spec = technique("gtao")
    for slices, steps in ((1, 2), (4, 8)):
        settings = SSAOSettings(enabled=True, technique="gtao").with_values(
            spec.parameters, slices=slices, steps=steps)
        pipeline = Pipeline(ctx, default_scene, settings, (160, 120))
        peer = Peer(pipeline, XEGTAO)
        try:
            pipeline.render(("final",), force=True)
            before = pipeline.read("visibility")
            agreement = peer_agreement(pipeline, peer, slices, steps)
            share, bias = agreement["aligned"]
            assert share > 0.9 and abs(bias) < 0.02, (slices, agreement)
            if slices == 1:  # the raw average: the open tilted floor above 1
                assert agreement["raw"][0] < 0.5 and agreement["raw"][1] > 0.1, agreement
            assert pipeline.settings == settings
            np.testing.assert_array_equal(pipeline.read("visibility"), before)
        finally:
            peer.release()
            pipeline.release()


# A peer that computes nothing: 1 everywhere, and a uniform the bench does not know.
CONSTANT = VERTEX_STAGE + """uniform sampler2D sourceViewspaceDepth;
uniform float MyStrength;
out float outWorkingAOTerm;
void main() { outWorkingAOTerm = 1.0; }
#endif
"""


def test_a_constant_peer_is_shown_for_what_it_is(tmp_path, capsys):
    """Within 0.05 of the pass on most pixels (most are open), a constant 1 still does not
    agree: its RMSE is as large as the pass's spread. The uniform it declares and the bench
    does not set is named before anything is timed. Against the references, the peer's
    figures stand beside the pass's."""
    path = tmp_path / "constant.glsl"
    path.write_text(CONSTANT)
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "96x72", "--techniques", "gtao", "--gtao-settings", "4x8",
                 "--interleave", "off", "--repeat", "1", "--truth-rays", "64",
                 "--gtao-converged", "64", "--peer", str(path), "--json", str(out)]) == 0
    captured = capsys.readouterr()
    assert "declares MyStrength, which the bench does not set: it stays zero" in captured.err
    row = json.loads(out.read_text())["peer"]["rows"][0]
    checks = row["checks"]
    assert checks["pass"]["within"] > 0.8  # what the share alone took for agreement
    assert checks["pass"]["skill"] >= 1.0 and checks["pass"]["agrees"] is False
    for name in ("converged", "truth"):
        assert checks[name]["skill"] >= 1.0
        assert checks[f"{name} (the pass)"]["rmse"] < checks[name]["rmse"]
    assert "against the pass" in captured.out and "does NOT agree" in captured.out


@pytest.mark.skipif(not XEGTAO.is_file(), reason="XeGTAO's port is not beside the project")
def test_xegtao_agrees_with_the_pass_where_a_constant_does_not(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "160x120", "--techniques", "gtao", "--gtao-settings",
                 "4x8", "--interleave", "off", "--repeat", "1", "--truth-rays", "64",
                 "--gtao-converged", "64", "--peer", str(XEGTAO), "--json", str(out)]) == 0
    capsys.readouterr()
    check = json.loads(out.read_text())["peer"]["rows"][0]["checks"]["pass"]
    assert check["agrees"] is True and check["skill"] < 0.5
