"""The architecture, enforced (docs/architecture.md): sizes of modules and functions, the layering of
bie_mpi's subpackages by their imports, no private names imported across modules, and the tests'
own layout. Everything is read with ast (nothing is imported)."""
import ast
import sys

import pytest

from mpi_util import REPO_ROOT

MAX_MODULE_LINES = 300
MAX_FUNCTION_LINES = 60
# The folders held to these sizes (tests/: the module size only, test_test_modules_within_the_module_size).
SIZED = ("bie_mpi", "benchmarks", "postprocess")
# Where no module may import a _private name of another (the tests too).
PRIVATE_CHECKED = ("bie_mpi", "benchmarks", "postprocess", "tests")
# subpackage -> the bie_mpi subpackages it must not import from.
FORBIDDEN = {
    "bie_mpi.bem": ("bie_mpi.solvers", "bie_mpi.results", "bie_mpi.app", "bie_mpi.config"),
    "bie_mpi.solvers": ("bie_mpi.bem", "bie_mpi.results", "bie_mpi.app", "bie_mpi.config"),
    "bie_mpi.results": ("bie_mpi.app",),
}
# Subpackages that import nothing of bie_mpi but themselves (not the package root either).
SELF_CONTAINED = ("bie_mpi.runtime",)
STDLIB_ONLY = ("bie_mpi/runtime/environment.py",)


def _files(*folders):
    for folder in folders:
        yield from sorted(p for p in (REPO_ROOT / folder).rglob("*.py") if "__pycache__" not in p.parts)


def _rel(path):
    return path.relative_to(REPO_ROOT).as_posix()


def _tree(path):
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _module_name(path):
    parts = list(path.relative_to(REPO_ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path):
    """[(line, imported module (absolute), imported name or None)] of every import in the file, at any
    depth; relative imports resolved against the file's package."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            out += [(node.lineno, module, a.name) for a in node.names]
    return out


def _targets(module, name):
    """The modules an import reaches: `from bie_mpi import config` reaches bie_mpi.config too."""
    return [module] + ([f"{module}.{name}"] if name and name != "*" else [])


def _functions(path):
    return [(f"{_rel(path)}:{node.name}", node.lineno, node.end_lineno - node.lineno + 1)
            for node in ast.walk(_tree(path)) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _within(module, package):
    return module == package or module.startswith(package + ".")


@pytest.mark.parametrize("folder", SIZED)
def test_module_and_function_sizes(folder):
    big = [f"{_rel(p)}: {n} lines" for p in _files(folder)
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    long = [f"{name} (line {line}): {n} lines" for p in _files(folder) for name, line, n in _functions(p)
            if n > MAX_FUNCTION_LINES]
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_test_modules_within_the_module_size():
    big = [f"{_rel(p)}: {n} lines" for p in _files("tests")
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert not big, big


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layering(package):
    folder = package.replace(".", "/")
    bad = [f"{_rel(p)}:{line}: {module}{'.' + name if name else ''}"
           for p in _files(folder) for line, module, name in _imports(p)
           if any(_within(t, f) for t in _targets(module, name) for f in FORBIDDEN[package])]
    assert not bad, f"{package} imports from {FORBIDDEN[package]}: {bad}"


@pytest.mark.parametrize("package", SELF_CONTAINED)
def test_self_contained(package):
    folder = package.replace(".", "/")
    bad = []
    for p in _files(folder):
        for line, module, name in _imports(p):
            target = _targets(module, name)[-1]
            if _within(target, "bie_mpi") and not _within(target, package):
                bad.append(f"{_rel(p)}:{line}: {target}")
    assert not bad, f"{package} imports from the rest of bie_mpi: {bad}"


@pytest.mark.parametrize("path", STDLIB_ONLY)
def test_stdlib_only(path):
    """runtime.environment runs before numpy and PETSc load: the standard library only."""
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    bad = [f"{path}:{line}: {module}" for line, module, _ in _imports(REPO_ROOT / path)
           if module.split(".")[0] not in stdlib]
    assert not bad, bad


def test_no_private_names_imported_across_modules():
    """No `from m import _x` and no `import m._x` (dunders aside) in bie_mpi, benchmarks, postprocess or
    tests: what another module uses is public."""
    private = lambda s: s.startswith("_") and not (s.startswith("__") and s.endswith("__"))  # noqa: E731
    bad = [f"{_rel(p)}:{line}: {module}{'.' + name if name else ''}"
           for p in _files(*PRIVATE_CHECKED) for line, module, name in _imports(p)
           if (name and private(name)) or any(private(part) for part in module.split("."))]
    assert not bad, bad


@pytest.mark.parametrize("folder", ["postprocess", "benchmarks"])
def test_scripts_never_import_the_tests(folder):
    test_modules = {"tests", "conftest"} | {p.stem for p in _files("tests")}
    bad = [f"{_rel(p)}:{line}: {module}" for p in _files(folder) for line, module, _ in _imports(p)
           if module.split(".")[0] in test_modules]
    assert not bad, bad


def test_tests_mirror_the_package():
    """tests/unit/<subpackage> for each of bie_mpi's subpackages, integration/ and postprocess/ beside it;
    no __init__.py, so every basename is unique (pytest's default import mode, conftest's sys.path)."""
    tests = REPO_ROOT / "tests"
    subpackages = {p.parent.name for p in (REPO_ROOT / "bie_mpi").glob("*/__init__.py")}
    assert subpackages <= {p.name for p in (tests / "unit").iterdir() if p.is_dir()}
    assert (tests / "integration").is_dir() and (tests / "postprocess").is_dir()
    files = list(_files("tests"))
    assert not [p for p in files if p.name == "__init__.py"]
    names = [p.name for p in files if p.name != "conftest.py"]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    assert not [_rel(p) for p in files if p.parent == tests and p.name.startswith("test_")]
