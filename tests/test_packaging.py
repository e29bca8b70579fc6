"""A non-editable install finds shaders/ and scenes/ from any folder."""

import shutil
import subprocess
import sys

import pytest

from .conftest import ROOT


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    target = tmp_path_factory.mktemp("site")
    build = tmp_path_factory.mktemp("build")
    # from a copy of the sources: pip builds in the tree it is given, and setuptools keeps
    # what an earlier build left in its build/ folder (a renamed shader would come along)
    source = build / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", "out", ".pytest_cache",
        ".ruff_cache", ".benchmarks"))
    result = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q",
         "--target", str(target), str(source)],
        capture_output=True, text=True, cwd=build,
    )
    assert result.returncode == 0, result.stderr
    return target


def test_installed_package_has_its_shaders_and_scenes(installed, tmp_path):
    code = (
        "import gl, gl.resources as r, gl.scene.loading as s\n"
        "print(gl.__file__)\n"
        "print(r.shader_dir())\n"
        "print(len(list(r.shader_dir().glob('*.glsl'))))\n"
        "print(s.load_scene().triangle_count)\n"
        "import inspector.app.window, inspector.docks.controls, inspector.results.colormaps as c\n"
        "print(len(c.stops('viridis')))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=tmp_path, env={"PYTHONPATH": str(installed), "PATH": "/usr/bin"})
    assert result.returncode == 0, result.stderr
    module, shaders, count, triangles, stops = result.stdout.split()
    assert module.startswith(str(installed)) and shaders.startswith(str(installed))
    assert int(count) == len(list((ROOT / "shaders").glob("*.glsl")))
    assert int(triangles) > 50000
    assert int(stops) == 256  # the colour maps are package data too


def test_every_package_folder_is_installed():
    """A new folder under gl/ or inspector/ (a technique's, gl/techniques/<name>/) needs
    its line in pyproject.toml's packages (setuptools cannot find packages and map
    shaders/ into gl at once): a checkout and an editable install import it without,
    a wheel would leave it out. This names the folder the list misses."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    folders = {".".join(p.parent.relative_to(ROOT).parts)
               for top in ("gl", "inspector") for p in (ROOT / top).rglob("__init__.py")}
    assert folders, "no package folders found"
    assert not folders - listed, f"not in pyproject.toml's packages: {sorted(folders - listed)}"


def test_installed_package_registers_every_technique(installed, tmp_path):
    code = "import gl.techniques as t\nprint(','.join(t.TECHNIQUES))\n"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=tmp_path, env={"PYTHONPATH": str(installed), "PATH": "/usr/bin"})
    assert result.returncode == 0, result.stderr
    from gl.techniques import BUILT_IN
    assert set(result.stdout.strip().split(",")) == set(BUILT_IN)
