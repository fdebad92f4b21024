"""The library's shape (issue 29): no module reaches into another's private names, and every compiled
kernel lives in a subpackage's ``_kernels`` module."""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent / "hcs_lib"

#: Private names a module may still take from another, (importing module, name): none (the experiments'
#: modules share their settings through hcs_lib.experiments.protocol).
ALLOWED: set = set()


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _is_module(name: str) -> bool:
    p = ROOT.parent.joinpath(*name.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_uses(mod: str, path: pathlib.Path) -> list:
    """(module, full name, line) of each private name of another hcs_lib module that ``mod`` uses: imported
    (at module level or inside a function), or read as ``alias._name`` of an imported hcs_lib module.
    A private module (``from .. import _cache``, ``from . import _kernels``) is not a private name."""
    pkg = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    aliases, found = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - (node.level - 1)]
                src = ".".join(base + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            if not src.startswith("hcs_lib"):
                continue
            for a in node.names:
                full = f"{src}.{a.name}"
                if _is_module(full):
                    aliases[a.asname or a.name] = full
                elif _private(a.name):
                    found.append((mod, full, node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("hcs_lib"):
                    aliases[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and _private(node.attr)):
            full = f"{aliases[node.value.id]}.{node.attr}"
            if not _is_module(full):
                found.append((mod, full, node.lineno))
    return found


def test_no_module_uses_another_modules_private_names():
    uses = [u for mod, path in _modules() for u in private_uses(mod, path)]
    bad = [f"{m} line {line}: {name}" for m, name, line in uses if (m, name) not in ALLOWED]
    assert not bad, "private names of other modules in use:\n" + "\n".join(bad)
    stale = ALLOWED - {(m, name) for m, name, _ in uses}
    assert not stale, f"allowed exceptions no longer needed (remove them from ALLOWED): {sorted(stale)}"


def test_the_checker_sees_private_imports_and_attributes(tmp_path):
    f = tmp_path / "x.py"
    f.write_text("from hcs_lib.plant.sim import _params\nfrom hcs_lib import _cache\nfrom hcs_lib.plant import sim\n"
                 "def g():\n    from hcs_lib.learning.networks import _check_bool\n"
                 "    return sim._params, _cache._closure_hash, _cache.cached\n")
    names = sorted(name for _, name, _ in private_uses("hcs_lib.x", f))
    assert names == ["hcs_lib._cache._closure_hash", "hcs_lib.learning.networks._check_bool",
                     "hcs_lib.plant.sim._params", "hcs_lib.plant.sim._params"]


def _compiled(node) -> bool:
    """Decorated with numba's njit or jit (``@nb.njit(...)``, ``@numba.jit``, ``@njit``)."""
    return any("jit" in ast.unparse(d) for d in node.decorator_list)


def test_every_compiled_kernel_lives_in_a_kernels_module():
    found, outside = 0, []
    for mod, path in _modules():
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _compiled(node):
                found += 1
                if not path.name.endswith("_kernels.py"):
                    outside.append(f"{mod}.{node.name} (line {node.lineno})")
    assert not outside, "compiled kernels outside a _kernels module:\n" + "\n".join(outside)
    assert found >= 71     # the kernels are found at all (71 when they were moved)


def test_kernels_modules_import_nothing_that_imports_them():
    kernels = [p for sub in ("plant", "learning", "validation") for p in sorted((ROOT / sub).glob("*_kernels.py"))]
    assert len(kernels) == 4     # plant, learning, validation (HMM, DTW) and validation's quantiser
    for path in kernels:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level:
                src = (node.module or "").split(".")
                # only other subpackages' kernels modules (learning's kernels call the plant's and the quantiser's),
                # and the kernels' decorator (hcs_lib._jit, which imports nothing of hcs_lib)
                assert node.level == 2 and (src[-1].endswith("_kernels") or src[-1] == "_jit"), \
                    f"{path.name}: {ast.unparse(node)}"
            if isinstance(node, ast.Import):
                assert all(not a.name.startswith("hcs_lib") for a in node.names), ast.unparse(node)
    for node in ast.walk(ast.parse((ROOT / "_jit.py").read_text())):
        assert not (isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("hcs_lib")))
        assert not isinstance(node, ast.Import) or all(not a.name.startswith("hcs_lib") for a in node.names)
