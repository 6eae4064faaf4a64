"""The import statements of the workspace's sources, read with ``ast`` (nothing is imported).

``modules(pkg)`` maps each dotted module name of ``src/<pkg>/<pkg>/`` to its file;
``imports(name, path)`` lists its imports, relative ones resolved, each marked
``runtime`` (executed when the module is imported: not inside a function, not under
``if TYPE_CHECKING:``).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("flexaxis_msgs_py", "flexaxis_planner", "flexaxis_sim")


@dataclass(frozen=True)
class Import:
    """``import module`` (names empty) or ``from module import names`` at ``line``."""

    importer: str
    module: str
    names: tuple[str, ...]
    line: int
    runtime: bool

    @property
    def top(self) -> str:
        return self.module.split(".")[0]


def package_dir(pkg: str) -> Path:
    return ROOT / "src" / pkg / pkg


@cache
def modules(pkg: str) -> dict[str, Path]:
    """Dotted module name → file, for every .py file of ``pkg`` (packages by their __init__)."""
    found = {}
    for path in sorted(package_dir(pkg).rglob("*.py")):
        parts = list(path.relative_to(package_dir(pkg).parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def all_modules() -> dict[str, Path]:
    return {name: path for pkg in PACKAGES for name, path in modules(pkg).items()}


def is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def subpackage(name: str, path: Path) -> str:
    """The package a module belongs to: itself for a package, else its parent."""
    return name if is_package(path) else name.rpartition(".")[0]


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


@cache
def imports(name: str, path: Path) -> tuple[Import, ...]:
    """Every import statement of one module, relative imports resolved against ``name``."""
    base = subpackage(name, path)
    found: list[Import] = []

    def visit(node: ast.AST, runtime: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                found.extend(Import(name, a.name, (), child.lineno, runtime) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    anchor = base.rsplit(".", child.level - 1)[0] if child.level > 1 else base
                    module = f"{anchor}.{child.module}" if child.module else anchor
                else:
                    module = child.module or ""
                found.append(Import(name, module, tuple(a.name for a in child.names), child.lineno, runtime))
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, False)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    visit(ast.Module(body=[stmt], type_ignores=[]), False)
                for stmt in child.orelse:
                    visit(ast.Module(body=[stmt], type_ignores=[]), runtime)
            else:
                visit(child, runtime)

    visit(ast.parse(path.read_text(), str(path)), True)
    return tuple(found)


def targets(imp: Import, known: dict[str, Path]) -> list[str]:
    """The workspace modules an import loads: ``from pkg import sub`` loads ``pkg.sub``."""
    subs = [f"{imp.module}.{n}" for n in imp.names if f"{imp.module}.{n}" in known]
    if len(subs) < len(imp.names) or not imp.names:
        subs.append(imp.module)
    return [t for t in subs if t in known]
