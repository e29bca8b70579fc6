"""Where the shader and scene files live, in a checkout and in an installed package.

In a checkout they are the top-level ``shaders/`` and ``scenes/`` folders; a non-editable
install puts them inside this package as ``gl/shaders`` and ``gl/scenes`` (see
pyproject.toml). Looking in the checkout first lets a developer edit a shader and see it
without reinstalling.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    for candidate in (_PACKAGE.parent / name, _PACKAGE / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"the '{name}' folder is missing from {_PACKAGE.parent}")


def shader_dir() -> Path:
    return _data_dir("shaders")


def scene_dir() -> Path:
    return _data_dir("scenes")


def default_scene_path() -> Path:
    return scene_dir() / "default.toml"
