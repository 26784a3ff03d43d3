"""The library's layers (README, "Architecture"): no module imports a module of a higher layer.

Every ``import`` and ``from ... import`` in every module counts, also the ones inside functions
(an import deferred for speed is still a dependency). A module may import its own layer and the
layers below it; ``icubwords_lib/__init__.py`` (the version) may be imported by every layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from icubwords_lib.base.checkout import LIBRARY

#: bottom to top; each package's docstring says what it owns and what it may import
LAYERS: tuple[str, ...] = (
    "base",
    "sim",
    "learning",
    "experiments",
    "findings",
    "reports",
    "runs",
    "course",
    "cli",
)


def layer_of(module: str) -> int | None:
    """The layer (index in :data:`LAYERS`) of a dotted module name of the library; None for the
    package itself (``icubwords_lib``: the version) and for modules outside the library."""
    parts = module.split(".")
    if parts[0] != "icubwords_lib" or len(parts) == 1:
        return None
    if parts[1] == "__main__":
        return len(LAYERS)
    return LAYERS.index(parts[1])


def module_name(path: Path, library: Path = LIBRARY) -> str:
    """The dotted name of the module at ``path`` of the package folder ``library``."""
    parts = list(path.relative_to(library.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_module(dotted: str, library: Path) -> bool:
    where = library.parent / Path(*dotted.split("."))
    return where.with_suffix(".py").is_file() or where.is_dir()


def imported_modules(path: Path, library: Path = LIBRARY) -> list[tuple[int, str]]:
    """(line, dotted module) of every import of the library in ``path``, relative ones resolved;
    ``from icubwords_lib.pkg import module`` counts as an import of that module."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = module_name(path, library).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "icubwords_lib"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "icubwords_lib":
                continue
            for alias in node.names:
                candidate = f"{target}.{alias.name}"
                found.append((node.lineno, candidate if _is_module(candidate, library) else target))
    return found


def upward_imports(library: Path = LIBRARY) -> list[str]:
    """``file:line imports module`` for every import of a higher layer than the importing file's,
    in every ``.py`` file of the package folder ``library``."""
    wrong = []
    for path in sorted(p for p in library.rglob("*.py") if "__pycache__" not in p.parts):
        mine = layer_of(module_name(path, library))
        if mine is None:
            continue
        for line, target in imported_modules(path, library):
            theirs = layer_of(target)
            if theirs is not None and theirs > mine:
                wrong.append(f"{path.relative_to(library.parent).as_posix()}:{line} imports {target}")
    return wrong


def test_every_module_sits_in_a_layer_package() -> None:
    loose = sorted(p.name for p in LIBRARY.glob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    assert loose == [], f"modules outside the layer packages: {loose}"
    packages = sorted(p.name for p in LIBRARY.iterdir() if (p / "__init__.py").is_file())
    assert packages == sorted(LAYERS)


@pytest.mark.parametrize("layer", LAYERS)
def test_each_layer_says_what_it_owns_and_may_import(layer: str) -> None:
    doc = ast.get_docstring(ast.parse((LIBRARY / layer / "__init__.py").read_text(encoding="utf-8")))
    assert doc, f"icubwords_lib/{layer}/__init__.py has no docstring"
    assert "Owns" in doc and "May import" in doc, f"icubwords_lib/{layer}'s docstring lacks Owns/May import"


def test_no_module_imports_a_higher_layer() -> None:
    wrong = upward_imports()
    assert wrong == [], "imports of a higher layer:\n" + "\n".join(wrong)


def test_the_layer_check_finds_upward_imports_and_allows_downward_ones(tmp_path: Path) -> None:
    """The checker itself, on a made-up package: an import of the command line inside a function of
    a base module is found, in either form; a command importing the base is not."""
    lib = tmp_path / "icubwords_lib"
    for layer in ("base", "cli"):
        (lib / layer).mkdir(parents=True)
        (lib / layer / "__init__.py").write_text('"""x"""\n')
    (lib / "cli" / "commands.py").write_text("from icubwords_lib.base import tool\n")
    (lib / "base" / "tool.py").write_text(
        "def f():\n    from icubwords_lib.cli import commands\n    import icubwords_lib.cli.commands\n"
    )
    assert upward_imports(lib) == [
        "icubwords_lib/base/tool.py:2 imports icubwords_lib.cli.commands",
        "icubwords_lib/base/tool.py:3 imports icubwords_lib.cli.commands",
    ]
