"""The layering, checked by tools: the import-linter contracts in pyproject.toml, no import
cycle anywhere (every import at any depth, function-level and TYPE_CHECKING ones too), the
headless commands running without loading Qt, and ruff's rules."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap

import pytest
import tomllib

from .conftest import ROOT

QT_PACKAGES = ("PySide6", "PyQt5", "PyQt6", "pyqtgraph", "shiboken6")


def import_cycles(*packages: str) -> list[list[str]]:
    """The strongly connected components of more than one module in the import graph of
    ``packages`` (grimp: every import statement counts, wherever it is), each sorted."""
    import grimp

    graph = grimp.build_graph(*packages, include_external_packages=False, cache_dir=None)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(module: str) -> None:  # Tarjan's algorithm
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for other in sorted(graph.find_modules_directly_imported_by(module)):
            if other not in index:
                visit(other)
                low[module] = min(low[module], low[other])
            elif other in on_stack:
                low[module] = min(low[module], index[other])
        if low[module] == index[module]:
            component = []
            while True:
                other = stack.pop()
                on_stack.discard(other)
                component.append(other)
                if other == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return cycles


def test_no_module_of_the_project_is_in_an_import_cycle():
    assert import_cycles("gl", "inspector") == []


def test_the_cycle_check_sees_function_level_and_type_checking_imports(tmp_path, monkeypatch):
    package = tmp_path / "knot"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("def f():\n    from . import b\n")
    (package / "b.py").write_text(textwrap.dedent("""\
        from typing import TYPE_CHECKING
        if TYPE_CHECKING:
            from .c import C
        """))
    (package / "c.py").write_text("from .a import f\n")
    (package / "d.py").write_text("from . import a\n")  # imports into the cycle, not in it
    monkeypatch.syspath_prepend(str(tmp_path))
    assert import_cycles("knot") == [["knot.a", "knot.b", "knot.c"]]


def test_the_import_linter_contracts_hold():
    code = "from importlinter.cli import lint_imports_command; lint_imports_command()"
    result = subprocess.run([sys.executable, "-c", code, "--no-cache"],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    assert f"{len(contracts['contracts'])} kept, 0 broken" in result.stdout, result.stdout


def test_gl_imports_no_qt():
    """Every module of the engine, imported in a fresh interpreter, loads no Qt."""
    code = (
        "import sys, pkgutil, importlib, gl\n"
        "for m in pkgutil.walk_packages(gl.__path__, 'gl.'):\n"
        "    importlib.import_module(m.name)\n"
        f"bad = sorted(n for n in sys.modules if n.split('.')[0] in {QT_PACKAGES!r})\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == ""


@pytest.mark.gl
@pytest.mark.parametrize("argv", [
    ["render", "--size", "32x24", "--rays", "4", "--npz", "--out", "{tmp}"],
    ["bench", "--size", "32x24", "--rays", "4", "--distributions", "fibonacci",
     "--interleave", "both", "--repeat", "1", "--truth-rays", "8", "--converged-rays", "16",
     "--json", "{tmp}/b.json", "--plot", "{tmp}/b.png"],
])
def test_render_and_bench_load_no_qt(argv, tmp_path):
    """Each headless command, run through the program's entry point in a fresh
    interpreter, does its work without a single Qt module in sys.modules."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code = (
        "import sys\n"
        "from inspector.main import main\n"
        f"rc = main({argv!r})\n"
        f"bad = sorted(n for n in sys.modules if n.split('.')[0] in {QT_PACKAGES!r})\n"
        "print('QT:' + ','.join(bad))\n"
        "sys.exit(rc)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "QT:"
    assert any(tmp_path.iterdir())  # it wrote its files


def test_ruff_is_clean():
    """The lint rules in pyproject.toml hold for the whole tree."""
    result = subprocess.run([sys.executable, "-m", "ruff", "check", "gl", "inspector", "tests"],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def _lint_copy(tmp_path, changes: dict[str, str]) -> str:
    """lint-imports' report on a copy of the tree with ``changes`` (path: text appended,
    a new file made)."""
    import shutil

    for package in ("gl", "inspector"):
        shutil.copytree(ROOT / package, tmp_path / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    for path, text in changes.items():
        target = tmp_path / path
        target.parent.mkdir(parents=True, exist_ok=True)
        with target.open("a", encoding="utf-8") as f:
            f.write(text)
    code = "from importlinter.cli import lint_imports_command; lint_imports_command()"
    result = subprocess.run([sys.executable, "-c", code, "--no-cache"], capture_output=True,
                            text=True, cwd=tmp_path, env={"PYTHONPATH": str(tmp_path)})
    return result.stdout + result.stderr


@pytest.mark.parametrize("changes", [
    {"gl/techniques/bitmask/twin.py": "\nfrom ..gtao import params as _gtao\n"},
    # a fifth technique, in no contract by name, importing one of the four
    {"gl/techniques/fifth/__init__.py": "from ..kernel.pattern import kernel_offsets\n"},
    # a family reaching up into a technique
    {"gl/techniques/slices/twin.py": "\nfrom ..hemisphere import params as _hemisphere\n"},
])
def test_the_technique_contract_catches_a_technique_importing_another(changes, tmp_path):
    report = _lint_copy(tmp_path, changes)
    assert re.search(r"No technique imports another[^\n]*BROKEN", report), report
    assert "6 kept, 1 broken" in report, report
