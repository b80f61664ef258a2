"""The layers import downwards only: the API layer knows nothing of files (``io``)."""

import ast
from pathlib import Path

import granulargas

PACKAGE = Path(granulargas.__file__).parent


def _imports(module: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(module.read_text())):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def _below(layer: str, forbidden: tuple[str, ...]) -> list[str]:
    bad = []
    for module in sorted((PACKAGE / layer).glob("*.py")):
        for name in _imports(module):
            if name.startswith(forbidden):
                bad.append(f"{layer}/{module.name} imports {name}")
    return bad


def test_api_does_not_import_io_or_higher_layers():
    higher = tuple(f"granulargas.{x}" for x in ("io", "analysis", "sweep", "figures", "cli"))
    assert _below("api", higher) == []


def test_io_does_not_import_higher_layers():
    higher = tuple(f"granulargas.{x}" for x in ("analysis", "sweep", "figures", "cli"))
    assert _below("io", higher) == []


def test_core_imports_only_core():
    higher = tuple(
        f"granulargas.{x}" for x in ("api", "io", "analysis", "sweep", "figures", "cli", "errors")
    )
    assert _below("_core", higher) == []


def test_the_version_has_one_source():
    """pyproject.toml reads the version from granulargas/_version.py (setuptools dynamic)."""
    import importlib.metadata
    import tomllib

    project = tomllib.loads((PACKAGE.parents[1] / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert importlib.metadata.version("granulargas") == granulargas.__version__
