"""The engine never imports Qt or pyqtgraph (checked in a fresh interpreter)."""

import subprocess
import sys


def test_gl_imports_no_qt():
    code = (
        "import sys, pkgutil, importlib, gl\n"
        "for m in pkgutil.walk_packages(gl.__path__, 'gl.'):\n"
        "    importlib.import_module(m.name)\n"
        "bad = sorted(n for n in sys.modules if n.split('.')[0] in "
        "('PySide6', 'PyQt5', 'PyQt6', 'pyqtgraph', 'shiboken6'))\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == ""


def test_ruff_is_clean():
    """The lint rules in pyproject.toml hold for the whole tree."""
    from .conftest import ROOT

    result = subprocess.run([sys.executable, "-m", "ruff", "check", "gl", "inspector", "tests"],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
