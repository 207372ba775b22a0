"""Layering: the science packages never import front-ends (no import circle through DesignResult.save)."""

import ast
from pathlib import Path

import pytest

import anchorplan

PACKAGE = Path(anchorplan.__file__).parent
SCIENCE = ("pipeline", "positioning", "ranging", "statistics", "geometry", "analysis", "environment")


def imported_modules(path: Path) -> set[str]:
    """Every module an ``import`` or ``from … import`` names anywhere in a file (function bodies too)."""
    package = "anchorplan." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                names.add(f"{base}.{node.module}" if node.module else base)
            else:
                names.add(node.module)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) == "import_module":
            names.update(arg.value for arg in node.args if isinstance(arg, ast.Constant) and isinstance(arg.value, str))
    return names


@pytest.mark.parametrize("subpackage", SCIENCE)
def test_no_front_end_imported_by_science_packages(subpackage):
    files = sorted((PACKAGE / subpackage).rglob("*.py"))
    assert files
    offending = {str(path.relative_to(PACKAGE)): sorted(name for name in imported_modules(path)
                                                        if name.startswith("anchorplan.frontends"))
                 for path in files}
    assert {path: names for path, names in offending.items() if names} == {}


def test_the_checker_sees_lazy_and_relative_imports(tmp_path):
    # the check must not pass vacuously: a lazy import inside a method is found
    source = PACKAGE / "frontends" / "results.py"
    assert "anchorplan.pipeline._result" in imported_modules(source)
    assert "anchorplan.frontends._warm_writer" in imported_modules(source)  # inside run_side_by_side
