"""The cache's dependency closure, checked against an independent reading of the source."""
import ast
from pathlib import Path

import numpy as np
import pytest

from hcs_lib import _cache

ROOT = Path(_cache.__file__).resolve().parent


def _modules():
    """Every module of hcs_lib, by dotted name -> file, found by walking the tree."""
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = ("hcs_lib",) + f.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()


def _imports(name):
    """hcs_lib modules that ``name`` names in an import statement, resolved by hand."""
    f = MODULES[name]
    pkg = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.Import):
            cands = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = pkg[:len(pkg) - node.level + 1] if node.level else []
            base = ".".join(base + (node.module.split(".") if node.module else []))
            cands = [base] + [base + "." + a.name for a in node.names]
        else:
            continue
        out |= {c for c in cands if c in MODULES and c != name}
    return out


def _transitive(name):
    seen, todo = set(), [name]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo += _imports(m)
    return seen


@pytest.mark.parametrize("name", sorted(MODULES))
def test_closure_contains_every_module_imported_directly_or_not(name):
    assert _transitive(name) <= set(_cache.module_closure(name))


def test_closure_follows_imports_from_a_subpackage(tmp_path, monkeypatch):
    # a package laid out in subpackages: relative imports resolve against their own package
    root = tmp_path / "hcs_lib"
    (root / "plant").mkdir(parents=True)
    (root / "learning").mkdir()
    for p in (root, root / "plant", root / "learning"):
        (p / "__init__.py").write_text("")
    (root / "plant" / "sim.py").write_text("import numpy as np\n")
    (root / "plant" / "roads.py").write_text("from .sim import DT\n")
    (root / "learning" / "net.py").write_text("def f():\n    from ..plant import roads\n")
    (root / "top.py").write_text("from .learning.net import f\nfrom .plant import sim as s\n")
    monkeypatch.setattr(_cache, "_ROOT", root)
    got = _cache.module_closure("hcs_lib.top")
    assert got == sorted(["hcs_lib", "hcs_lib.top", "hcs_lib.learning", "hcs_lib.learning.net",
                          "hcs_lib.plant", "hcs_lib.plant.roads", "hcs_lib.plant.sim"])
    assert "hcs_lib.plant.sim" in _cache.module_closure("hcs_lib.plant.roads")


def test_closure_rejects_what_is_not_a_module():
    for bad in ("hcs_lib.nothing", "numpy", "os.path"):
        with pytest.raises(ValueError, match="module"):
            _cache.module_closure(bad)


def test_cache_file_records_what_it_holds(tmp_path, monkeypatch):
    monkeypatch.setattr(_cache._config, "CACHE_DIR", tmp_path)
    params = {"n": 3, "who": "Larry"}
    _cache.cached("thing", params, lambda: {"a": np.arange(3)})
    meta = _cache.read_meta(_cache.cache_path("thing", params))
    assert meta == {"kind": "thing", "params": params, "deps": None}
    with pytest.raises(ValueError, match="reserved"):
        _cache.cached("other", {}, lambda: {"__meta__": np.zeros(1)})


CLOSURE_CHECKED = ["hcs_lib.experiments.data", "hcs_lib.experiments.ch08", "hcs_lib.learning.hybrid",
                   "hcs_lib.experiments.verdicts.ch05", "hcs_lib.plant.sim"]


def test_closure_holds_every_module_python_runs_to_import_it():
    """Importing hcs_lib.experiments.data runs hcs_lib/__init__ and hcs_lib/experiments/__init__ first: their code
    is part of what the module computes (fuzz finding NEW-C5), checked in a fresh interpreter for each module.

    One interpreter loads the libraries hcs_lib imports (none of them imports hcs_lib), then forks a child per
    module, which imports that module alone: what each child adds to ``sys.modules`` is what the module runs."""
    import subprocess
    import sys
    code = f"""
import os, sys, json
import numpy, scipy.special, sklearn.base, numba, threadpoolctl      # third-party only: no hcs_lib module
assert not [m for m in sys.modules if m.startswith("hcs_lib")]
out = {{}}
for name in {CLOSURE_CHECKED!r}:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        from hcs_lib import _cache as C          # the cache, loaded first, brings hcs_lib and _config along
        before = set(sys.modules)
        __import__(name)
        new = set(m for m in sys.modules if m.startswith("hcs_lib")) - before
        os.write(w, json.dumps(sorted(new - set(C.module_closure(name)) - C.PLUMBING)).encode())
        os._exit(0)
    os.close(w)
    with os.fdopen(r) as f:
        out[name] = json.loads(f.read() or "null")
    assert os.waitpid(pid, 0)[1] == 0, name
print(json.dumps(out))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    import json
    missing = json.loads(done.stdout)
    assert sorted(missing) == sorted(CLOSURE_CHECKED)
    assert all(v == [] for v in missing.values()), f"imported but not in their closure: {missing}"


def test_a_folder_where_an_entry_belongs_is_a_clear_error(tmp_path, monkeypatch):
    """Fuzz finding NEW-C3: a directory in place of a cache file."""
    monkeypatch.setattr(_cache._config, "CACHE_DIR", tmp_path)
    p = _cache.cache_path("k", {})
    p.mkdir(parents=True)
    with pytest.raises(IsADirectoryError, match="a folder stands where a cache entry belongs") as info:
        _cache.cached("k", {}, lambda: {"a": np.zeros(3)})
    assert info.value.filename == str(p)


def test_a_computation_runs_on_one_blas_thread_even_with_a_blas_it_loads_itself(tmp_path):
    # SciPy's own OpenBLAS (scipy.linalg's, numba's np.dot's) is not loaded until used: a computation that
    # loads it must still find it limited to one thread, or its results would depend on the core count
    import os
    import subprocess
    import sys
    code = ("import numpy as np, sys\n"
            "from hcs_lib import _cache\n"
            "assert 'scipy.linalg' not in sys.modules\n"
            "def compute():\n"
            "    import scipy.linalg  # noqa: F401\n"
            "    from threadpoolctl import threadpool_info\n"
            "    libs = [d for d in threadpool_info() if d['internal_api'] == 'openblas']\n"
            "    return {'n': np.array([d['num_threads'] for d in libs])}\n"
            "n = _cache.cached('blas', {}, compute)['n']\n"
            "print(len(n), int(n.max()))\n")
    env = {**os.environ, "HCS_CACHE_DIR": str(tmp_path), "OPENBLAS_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    n_libs, most = map(int, out.stdout.split())
    assert n_libs >= 2 and most == 1, out.stdout     # NumPy's and SciPy's OpenBLAS, each on one thread
