"""Each package's `__all__` is what it exports: every entry exists, and every public function,
class or constant that the package defines and shows in its namespace is listed."""

import ast
import importlib
import inspect
import pathlib
import pkgutil
import types

import pytest

import qsam_jax

PACKAGES = ["qsam_jax"] + sorted(
    f"qsam_jax.{info.name}" for info in pkgutil.iter_modules(qsam_jax.__path__) if info.ispkg and not info.name.startswith("_")
)


def assigned_at_top_level(package: types.ModuleType) -> set[str]:
    """The names that the package's own module files assign at their top level (its constants)."""
    folder = pathlib.Path(package.__file__).parent
    names = set()
    for path in folder.rglob("*.py"):
        for node in ast.parse(path.read_text()).body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
            for target in targets:
                for leaf in ast.walk(target):
                    if isinstance(leaf, ast.Name):
                        names.add(leaf.id)
    return names


def defined_in(obj, package_name: str) -> bool:
    """Whether a function or class was defined in the package (through any wrapper, e.g. `jax.custom_vjp`)."""
    for candidate in (obj, inspect.unwrap(obj) if callable(obj) else obj):
        module = getattr(candidate, "__module__", None) or ""
        if module == package_name or module.startswith(package_name + "."):
            return True
    return False


def public_definitions(package: types.ModuleType) -> set[str]:
    constants = assigned_at_top_level(package)
    names = set()
    for name, obj in vars(package).items():
        if name.startswith("_") or isinstance(obj, types.ModuleType):
            continue
        if inspect.isclass(obj) or inspect.isfunction(obj) or callable(obj):
            if defined_in(obj, package.__name__):
                names.add(name)
        elif name in constants:
            names.add(name)
    return names


def test_every_public_package_is_checked():
    assert {"qsam_jax.ground", "qsam_jax.spheres", "qsam_jax.source", "qsam_jax.cli"} <= set(PACKAGES)


@pytest.mark.parametrize("name", PACKAGES)
def test_every_entry_of_all_exists_once_and_is_public(name):
    package = importlib.import_module(name)
    listed = package.__all__
    assert len(set(listed)) == len(listed), sorted(n for n in listed if listed.count(n) > 1)
    assert [n for n in listed if n.startswith("_")] == []
    assert [n for n in listed if not hasattr(package, n)] == []


@pytest.mark.parametrize("name", PACKAGES)
def test_every_public_definition_in_the_namespace_is_in_all(name):
    package = importlib.import_module(name)
    assert sorted(public_definitions(package) - set(package.__all__)) == []
