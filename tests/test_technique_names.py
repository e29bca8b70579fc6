"""A technique is a unit: no string literal equal to a registered technique's name appears
in gl/ or inspector/ outside the files whose path names that technique (its own modules)
and the registry. Everything else asks the registry (gl/techniques)."""

from __future__ import annotations

import ast
import tokenize
from pathlib import Path

from gl.settings import DEFAULT_TECHNIQUE
from gl.techniques import TECHNIQUES

from .conftest import ROOT

PACKAGES = ("gl", "inspector")
REGISTRY = Path("gl") / "techniques" / "__init__.py"
# The one name written elsewhere, and where: the technique the settings start with (they are
# below the techniques, so cannot ask the registry; the registry checks it is one of them).
DEFAULT = (Path("gl") / "settings.py", DEFAULT_TECHNIQUE)


def literal_tokens(path: Path) -> list[tuple[int, str]]:
    """(line, value) of every plain string literal token in a Python file (f-strings are
    not plain literals: their pieces are not names)."""
    out = []
    with open(path, "rb") as f:
        for token in tokenize.tokenize(f.readline):
            if token.type != tokenize.STRING:
                continue
            prefix = token.string[: len(token.string) - len(token.string.lstrip("rRbBuUfF"))]
            if "f" in prefix.lower() or "b" in prefix.lower():
                continue
            try:
                value = ast.literal_eval(token.string)
            except (ValueError, SyntaxError):
                continue
            out.append((token.start[0], value))
    return out


def leaks(root: Path, names) -> list[str]:
    """"path:line: 'name'" for each literal equal to a technique's name in a file whose
    path does not name it (the registry excepted)."""
    found = []
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            relative = path.relative_to(root)
            if relative == REGISTRY:
                continue
            for line, value in literal_tokens(path):
                if (relative, value) == DEFAULT:
                    continue
                if value in names and value not in str(relative):
                    found.append(f"{relative}:{line}: {value!r}")
    return found


def test_no_technique_name_is_written_outside_its_own_files():
    assert leaks(ROOT, set(TECHNIQUES)) == []


def test_the_check_sees_a_leak(tmp_path):
    (tmp_path / "gl").mkdir()
    (tmp_path / "inspector" / "docks").mkdir(parents=True)
    (tmp_path / "gl" / "rays.py").write_text('A = "ok"\nB = f"gtao{1}"\n')
    (tmp_path / "inspector" / "docks" / "view.py").write_text(
        'if name == "gtao":\n    pass\nDOC = """about gtao"""\n')
    (tmp_path / "inspector" / "gtao_view.py").write_text('KIND = "gtao"\n')  # its own file
    assert leaks(tmp_path, {"gtao"}) == ["inspector/docks/view.py:1: 'gtao'"]

