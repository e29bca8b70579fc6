"""The `bench` command: every field in the JSON and CSV, the plot, timing-only mode, the
Pareto front, and bad input as one line with exit status 2."""

import csv
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from inspector.bench.config import BenchConfig
from inspector.bench.run import run_bench
from inspector.main import main
from inspector.results.bench_files import write_csv, write_json, write_plot
from inspector.results.records import CSV_FIELDS, RECORD_FIELDS, pareto_front

from .conftest import ROOT

TINY = {"size": (64, 48), "grids": {"rays": (4, 16), "distributions": ("uniform", "fibonacci")},
        "repeat": 2, "truth_rays": 64, "converged": {"hemisphere": 256}, "interleave": (False,),
        "techniques": ("hemisphere",)}


@pytest.mark.gl
def test_bench_json_csv_and_plot_hold_every_field(ctx, default_scene, tmp_path):
    stages = []
    result = run_bench(ctx, default_scene, BenchConfig(**TINY),
                       progress=lambda stage, done, total: stages.append((stage, done, total)))
    paths = {"json": tmp_path / "b.json", "csv": tmp_path / "b.csv", "png": tmp_path / "b.png"}
    write_json(result, paths["json"])
    write_csv(result, paths["csv"])
    write_plot(result, paths["png"])

    data = json.loads(paths["json"].read_text())
    assert {"machine", "scene", "size", "records"} <= set(data)
    assert data["machine"]["gl_renderer"]
    assert data["machine"]["cpu"]
    assert data["size"] == [64, 48]
    assert data["scene"]["name"] == "default"
    assert data["scene"]["triangles"] > 0
    assert data["references"]["raytraced"]["backend"] == "embree"
    assert data["references"]["raytraced"]["rays_per_second"] > 0
    records = data["records"]
    assert [(r["distribution"], r["rays"]) for r in records] == [
        ("uniform", 4), ("uniform", 16), ("fibonacci", 4), ("fibonacci", 16)]
    for r in records:
        assert set(RECORD_FIELDS) <= set(r)
        assert r["radius"] == pytest.approx(0.1)
        assert r["cosine"] is True
        assert r["interpolate"] is False
        assert 0 < r["ssao_ms"] <= r["frame_ms"]
        assert len(r["ssao_ms_runs"]) == 2
        for key in ("rmse_converged", "rmse_raytraced", "p99_raytraced"):
            assert 0 < r[key] <= 1, key
        assert -1 <= r["bias_raytraced"] <= 1
    # more rays, less sampling error (the same distribution at 4x the count)
    assert records[1]["rmse_converged"] < records[0]["rmse_converged"]
    assert records[3]["rmse_converged"] < records[2]["rmse_converged"]
    assert any(r["pareto_converged"] for r in records)

    with open(paths["csv"], newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(CSV_FIELDS)
    assert len(rows) == 4
    assert float(rows[0]["rmse_raytraced"]) == pytest.approx(records[0]["rmse_raytraced"])

    image = Image.open(paths["png"])
    assert image.format == "PNG"
    assert image.width > 800
    assert image.height > 300
    assert np.asarray(image.convert("L")).std() > 5  # something is drawn

    names = list(dict.fromkeys(s for s, _, _ in stages))
    assert names == ["converged reference (hemisphere)", "ray-traced truth", "settings"]
    assert stages[-1] == ("settings", 12, 12)  # 4 settings, a warm-up and 2 timed runs each


@pytest.mark.gl
def test_no_reference_only_times(ctx, default_scene, tmp_path):
    config = BenchConfig(**{**TINY, "grids": {"rays": (4, 16), "distributions": ("hammersley",)},
                            "references": False})
    result = run_bench(ctx, default_scene, config)
    assert result.references is None
    write_json(result, tmp_path / "t.json")
    for r in json.loads((tmp_path / "t.json").read_text())["records"]:
        assert r["ssao_ms"] > 0
        assert r["frame_ms"] > 0
        assert r["rmse_converged"] is None
        assert r["rmse_raytraced"] is None
        assert r["bias_raytraced"] is None
        assert r["p99_raytraced"] is None
    # the final image with SSAO off, both ways, timed in the same run
    without = json.loads((tmp_path / "t.json").read_text())["without_ssao"]
    assert len(without["runs"]["forward"]) == len(without["runs"]["deferred"]) == TINY["repeat"]
    assert without["forward_ms"] > 0 and without["deferred_ms"] > 0
    assert without["ratio"] == pytest.approx(without["deferred_ms"] / without["forward_ms"])


def test_pareto_front():
    points = [(1.0, 0.5), (2.0, 0.2), (2.0, 0.3), (3.0, 0.25), (4.0, 0.1), (0.5, math.nan)]
    assert pareto_front(points) == [True, True, False, False, True, False]
    assert pareto_front([(1.0, 0.2), (1.0, 0.2)]) == [True, True]  # ties dominate nothing


@pytest.mark.gl
def test_bench_command_line(tmp_path):
    # its own process: the command makes its own GL context (one per process)
    out = tmp_path / "bench.json"
    result = subprocess.run(
        [sys.executable, "-m", "inspector", "bench", "--size", "48x32", "--rays", "4,8",
         "--distributions", "hammersley", "--repeat", "1", "--truth-rays", "32",
         "--converged-rays", "128", "--json", str(out), "--plot", str(tmp_path / "p.png")],
        capture_output=True, text=True, cwd=ROOT, timeout=240,
    )
    assert result.returncode == 0, result.stderr
    assert "hammersley" in result.stdout
    assert "wrote" in result.stdout
    assert re.search(r"SSAO off, the final image alone: forward pass \d+\.\d ms, g-buffer and "
                     r"final passes \d+\.\d ms \(\d+\.\d\dx; medians of 1\)", result.stdout)
    assert "ray-traced truth" in result.stderr  # the tqdm bars
    # by default every technique, plain and interleaved: 2 ray counts, GTAO's 4 settings,
    # the kernel's 6 sample counts and the bitmask's 4 settings
    records = json.loads(out.read_text())["records"]
    gtao = [("gtao", n) for n in (4, 16, 64, 256)]
    kernel = [("kernel", n) for n in (4, 8, 16, 32, 64, 128)]
    bitmask = [("bitmask", n) for n in (4, 16, 64, 256)]
    assert [(r["interleave"], r["technique"], r["rays"]) for r in records] == [
        (il, t, n) for il in (False, True)
        for t, n in [("hemisphere", 4), ("hemisphere", 8), *gtao, *kernel, *bitmask]]
    assert (tmp_path / "bench.csv").is_file()
    assert (tmp_path / "p.png").is_file()


@pytest.mark.parametrize(("argv", "message"), [
    (["--rays", "4,abc"], "--rays: rays must be an integer from 1 to 128, got 'abc'"),
    (["--rays", "4,200"], "--rays: rays must be an integer from 1 to 128, got '200'"),
    (["--rays", "4,,8"], "comma-separated"),
    (["--distributions", "uniform,sobol"],
     "--distributions: distribution must be one of uniform, hammersley, fibonacci"),
    (["--radius", "-1"], "--radius: must be a number above 0"),
    (["--techniques", "gtao", "--rays", "4"], "--rays is hemisphere's, which --techniques "
                                             "leaves out"),
    (["--techniques", "gtao", "--seed", "4"], "--seed is hemisphere's, not gtao's"),
    (["--techniques", "hbao"], "unknown AO technique 'hbao'"),
    (["--repeat", "0"], "--repeat must be at least 1, got 0"),
    (["--size", "0x10"], "size must be between"),
    (["--truth-rays", "0"], "--truth-rays must be between 1 and"),
    (["--plot", "{tmp}/p.jpg"], "expected a .png"),
    (["--json", "{tmp}/missing/b.json"], "does not exist"),
    (["--json", "{tmp}"], "is a folder"),
    (["--no-reference", "--plot", "{tmp}/p.png"], "--no-reference"),
    (["--no-reference", "--maps", "{tmp}/maps"], "--maps draws the error"),
    (["{tmp}/no_such_scene.toml"], "no such scene file"),
])
def test_bad_input_is_one_line_and_exit_2(argv, message, tmp_path, capsys):
    # all of these are refused before a GL context is made
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith("error: "), err
    assert message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.gl
def test_bench_sets_interleaved_records_beside_plain_ones(ctx, default_scene):
    config = BenchConfig(**{**TINY, "size": (96, 64),
                            "grids": {"rays": (8,), "distributions": ("hammersley",)},
                            "interleave": (False, True)})
    plain, interleaved = run_bench(ctx, default_scene, config).records
    assert (plain.interleave, interleaved.interleave) == (False, True)
    assert plain.blur_ms == 0 and interleaved.blur_ms > 0
    # the cost of the ambient term includes the blur; the floor ratio is the pass's alone
    assert interleaved.ssao_ms > interleaved.blur_ms
    for r in (plain, interleaved):
        assert r.floor_ms > 0 and r.pass_ms > 0
        assert r.floor_ratio == pytest.approx(r.pass_ms / r.floor_ms)
    # the blurred, interleaved result is a different estimate from the plain one
    assert interleaved.rmse("converged") != plain.rmse("converged")


def test_anchor_lines_set_the_published_figure_beside_the_run():
    from dataclasses import replace

    from inspector.bench.report import anchor_lines
    from inspector.results.records import BenchRecord, BenchResult

    record = BenchRecord(rays=18, distribution="fibonacci", radius=0.1, ssao_ms=0.25)
    result = BenchResult(machine={"gl_renderer": "NVIDIA H100"}, scene={}, size=(1920, 1080),
                         config={}, covered_pixels=0, references=None, records=[record],
                         without_ssao={})
    lines = anchor_lines(result)
    assert len(lines) == 2  # RTX 2060 and Iris Xe publish 1080p figures
    assert "0.25 ms on NVIDIA H100" in lines[0] and "0.56 ms on NVIDIA RTX 2060" in lines[0]
    assert anchor_lines(replace(result, size=(640, 480))) == []


@pytest.mark.gl
def test_bench_writes_each_settings_error_map_against_the_truth(tmp_path, capsys):
    """--maps: the truth's visibility and one error map per setting (visibility - truth
    through the diverging map: where the setting is darker than the truth, blue)."""
    maps = tmp_path / "maps"
    assert main(["bench", "--size", "48x36", "--techniques", "hemisphere", "--rays", "4,16",
                 "--distributions", "fibonacci", "--interleave", "off", "--repeat", "1",
                 "--truth-rays", "32", "--converged-rays", "64", "--maps", str(maps)]) == 0
    names = sorted(p.name for p in maps.iterdir())
    assert names == ["error_radius0_1_rays16.png", "error_radius0_1_rays4.png",
                     "truth_visibility.png"]
    for name in names:
        image = np.asarray(Image.open(maps / name))
        assert image.shape == (36, 48, 3)
    assert "wrote 3 maps" in capsys.readouterr().out


@pytest.mark.gl
def test_bench_maps_and_lines_tell_model_values_apart(tmp_path, capsys):
    """Two bitmask thicknesses at one slices x steps: two maps (the thickness that is not
    the default named in the file), two plot lines, each named by its thickness."""
    maps = tmp_path / "maps"
    out = tmp_path / "b.json"
    assert main(["bench", "--size", "48x36", "--techniques", "bitmask", "--bitmask-settings",
                 "1x2", "--bitmask-thickness", "0.02,0.05", "--interleave", "off",
                 "--repeat", "1", "--truth-rays", "32", "--bitmask-converged", "2",
                 "--maps", str(maps), "--json", str(out)]) == 0
    names = sorted(p.name for p in maps.iterdir())
    assert names == ["error_radius0_1_bitmask1x2.png",
                     "error_radius0_1_bitmask1x2_thickness0_02.png", "truth_visibility.png"]
    thin, default = (np.asarray(Image.open(maps / n)) for n in names[1::-1])
    assert not np.array_equal(thin, default)  # not one map written twice
    records = json.loads(out.read_text())["records"]
    assert [r["distribution"] for r in records] == ["bitmask t0.02", "bitmask t0.05"]
    table = capsys.readouterr().out
    assert "bitmask t0.02  n" in table  # the column as wide as the longest name


def test_the_plots_caption_says_what_each_techniques_labels_count():
    from gl.techniques import make_settings
    from inspector.results.bench_files import point_tags
    from inspector.results.records import BenchRecord

    records = [BenchRecord.of(make_settings(name)) for name in
               ("hemisphere", "gtao", "kernel", "bitmask", "gtao")]
    assert point_tags(records) == \
        "rays (hemisphere), slices x steps (gtao, bitmask), samples (kernel)"


OWN_RAYS = np.array([[0.0, 0.0, 1.0], [0.8, 0.0, 0.6], [0.0, 0.8, 0.6], [-0.8, 0.0, 0.6],
                     [0.0, -0.8, 0.6], [0.6, 0.6, 0.52915026]])


@pytest.mark.gl
def test_bench_rays_file_runs_the_users_rays_against_the_same_references(tmp_path, capsys):
    """`bench --rays-file FILE`: the hemisphere pass runs the file's rays alone (one record
    a technique that takes rays, named after the file; GTAO's grid unchanged), against the
    references of the settings' own rays."""
    path = tmp_path / "mine.txt"
    np.savetxt(path, OWN_RAYS, fmt="%.8f")
    common = ["--size", "64x48", "--repeat", "1", "--truth-rays", "64", "--converged",
              "256", "--interleave", "off"]
    assert main(["bench", *common, "--techniques", "hemisphere,gtao", "--gtao-settings",
                 "1x2,2x4", "--rays-file", str(path), "--json", str(tmp_path / "b.json")]) == 0
    data = json.loads((tmp_path / "b.json").read_text())
    own = [r for r in data["records"] if r["technique"] == "hemisphere"]
    assert len(own) == 1 and own[0]["rays"] == 6
    assert own[0]["distribution"] == "hemisphere rays: mine.txt"
    assert own[0]["params"]["distribution"] == "mine.txt" and own[0]["params"]["seed"] is None
    assert len([r for r in data["records"] if r["technique"] == "gtao"]) == 2
    assert data["config"]["rays_file"] == "mine.txt"
    np.testing.assert_allclose(data["config"]["rays"], OWN_RAYS, atol=1e-7)
    # the errors are those of these rays: the settings' own 6 rays give others
    assert main(["bench", *common, "--techniques", "hemisphere", "--rays", "6",
                 "--distributions", "fibonacci", "--json", str(tmp_path / "c.json")]) == 0
    settings_own = json.loads((tmp_path / "c.json").read_text())["records"][0]
    assert abs(settings_own["rmse_raytraced"] - own[0]["rmse_raytraced"]) > 1e-3
    assert data["references"]["raytraced"]["rays"] == 64
    capsys.readouterr()


@pytest.mark.gl
def test_bench_own_rays_visibility_is_renders(ctx, default_scene, tmp_path):
    """The visibility the bench measures with the user's rays is render --rays-file's."""
    path = tmp_path / "mine.txt"
    np.savetxt(path, OWN_RAYS, fmt="%.8f")
    done = subprocess.run([sys.executable, "-m", "inspector", "render", "--rays-file", str(path),
                           "--size", "64x48", "--npz", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, timeout=120)  # a context of its own
    assert done.returncode == 0, done.stderr
    rendered = np.load(next((tmp_path / "r").glob("*.npz")))["visibility"]
    seen = []
    config = BenchConfig(**{**TINY, "grids": {}, "references": False, "repeat": 1,
                            "rays": tuple(map(tuple, OWN_RAYS)), "rays_source": "mine.txt"})
    result = run_bench(ctx, default_scene, config,
                       on_visibility=lambda s, v, truth, covered: seen.append(v))
    assert len(seen) == 1 and result.records[0].rays == 6
    np.testing.assert_allclose(seen[0], rendered, atol=1e-6)


@pytest.mark.parametrize(("argv", "message"), [
    (["--techniques", "gtao"], "has neither"),
    (["--rays", "4,8"], "--rays with --rays-file"),
    (["--distributions", "uniform"], "--distributions with --rays-file"),
])
def test_bench_rays_file_refusals(argv, message, tmp_path, capsys):
    path = tmp_path / "r.txt"
    np.savetxt(path, [[0.0, 0.0, 1.0]])
    assert main(["bench", "--rays-file", str(path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_bench_rays_file_with_text_is_one_line(tmp_path, capsys):
    path = tmp_path / "r.txt"
    path.write_text("0 0 1\nnot a ray\n")
    assert main(["bench", "--rays-file", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "line 2" in err, err


@pytest.mark.gl
def test_bench_normals_rebuilt_from_depth_cost_their_error(ctx, default_scene):
    """bench --normals: every setting again on normals rebuilt from the depth, a record
    each, against the same references: rebuilding them costs accuracy against the truth
    (the stored normals are the surfaces' own)."""
    config = BenchConfig(**{**TINY, "grids": {"rays": (16,), "distributions": ("fibonacci",)},
                            "normals": ("stored", "three_tap", "best_of_neighbours")})
    result = run_bench(ctx, default_scene, config)
    by = {r.normals: r for r in result.records}
    assert [r.normals for r in result.records] == ["stored", "three_tap", "best_of_neighbours"]
    truth = {k: r.rmse("raytraced") for k, r in by.items()}
    assert truth["stored"] < truth["best_of_neighbours"] < truth["three_tap"], truth
    assert by["three_tap"].label == "fibonacci, three tap normals"
    assert by["three_tap"].to_json()["normals"] == "three_tap"
    assert result.config["normals"] == ["stored", "three_tap", "best_of_neighbours"]


def test_bench_normals_refuses_an_unknown_reconstruction(capsys):
    assert main(["bench", "--normals", "sobel"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "three_tap, best_of_neighbours" in err
