"""Numba's on-disk cache keyed per jitted module (pneumatic_env.numba_cache).

* On a copy of the project: appending a comment to the CLI or the plotting module changes
  no jitted module's key; appending one to ``kernel.py`` changes the key of every module that
  imports it (directly or not) and of no other.
* End to end, in fresh processes on a small package: a caller whose jitted callee in another
  module changed recompiles and returns the new value (numba's own stamp would load the
  stale machine code); an edit of a module no jitted code imports is a pure cache hit.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pneumatic_env import numba_cache as NC

ROOT = Path(__file__).resolve().parent.parent
JIT = re.compile(r"@(numba\.)?njit|njit\(")


def _copy_project(dst: Path) -> Path:
    for pkg in NC.PACKAGES:
        shutil.copytree(ROOT / pkg, dst / pkg, ignore=shutil.ignore_patterns("__pycache__", "_data"))
    return dst


def _jitted_modules(root: Path) -> list[Path]:
    return sorted(f for pkg in NC.PACKAGES for f in (root / pkg).rglob("*.py") if JIT.search(f.read_text()))


def _keys(root: Path) -> dict[str, str]:
    return {f.relative_to(root).as_posix(): NC.module_key(f, root) for f in _jitted_modules(root)}


def _append(path: Path, text: str = "\n# an edit\n") -> None:
    with open(path, "a") as f:
        f.write(text)


def test_packages_match_pyproject():
    """The packages the cache serves are the ones the project installs."""
    text = (ROOT / "pyproject.toml").read_text()
    include = re.search(r"\[tool\.setuptools\.packages\.find\]\s*include\s*=\s*\[([^\]]*)\]", text)
    assert include, "pyproject.toml has no [tool.setuptools.packages.find] include list"
    installed = {s.strip().strip('"').rstrip("*") for s in include.group(1).split(",") if s.strip()}
    assert installed == set(NC.PACKAGES)


def test_cli_or_plotting_edit_changes_no_key(tmp_path):
    root = _copy_project(tmp_path)
    before = _keys(root)
    assert "pneumatic_env/kernel.py" in before and "pneumatic_env/closed_loop.py" in before
    for name in ("cli.py", "plotting.py"):
        _append(root / "pneumatic_env" / name)
    assert _keys(root) == before


def test_kernel_edit_changes_the_keys_of_its_importers_only(tmp_path):
    root = _copy_project(tmp_path)
    before = _keys(root)
    kernel = root / "pneumatic_env" / "kernel.py"
    importers = {m for m in before if kernel in NC.dependencies(root / m, root)}
    # the plant's callers compile it into their own code: they depend on it
    assert {"pneumatic_env/kernel.py", "pneumatic_env/laws.py", "pneumatic_env/closed_loop.py",
            "pneumatic_env/vector_kernels.py"} <= importers
    # the reference and the finiteness checks do not import the plant
    assert {"pneumatic_env/references.py", "pneumatic_env/stability.py"}.isdisjoint(importers)
    _append(kernel)
    after = _keys(root)
    changed = {m for m in before if after[m] != before[m]}
    assert changed == importers


def test_dependencies_follow_module_level_imports_only(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\nfrom .c import X\nimport numpy\n"
                              "def f():\n    from . import d\n")
    for name in ("b", "c", "d"):
        (pkg / f"{name}.py").write_text("X = 1\n")
    deps = {p.name for p in NC.dependencies(pkg / "a.py", tmp_path, ("pkg",))}
    assert deps == {"a.py", "b.py", "c.py"}


# --- end to end: fresh processes, numba's cache statistics ---------------------------

_RUN = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("numba_cache", {module!r})
numba_cache = importlib.util.module_from_spec(spec)
spec.loader.exec_module(numba_cache)
sys.path.insert(0, {root!r})
numba_cache.install({root!r}, ("pkg",))
from pkg import caller
value = caller.g(1.0)
print(json.dumps({{"value": value, "hits": len(caller.g.stats.cache_hits),
                  "misses": len(caller.g.stats.cache_misses)}}))
"""


def _run(root: Path, cache: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    code = _RUN.format(root=str(root), module=NC.__file__)
    out = subprocess.run([sys.executable, "-c", code], env=env,
                         capture_output=True, text=True, timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture
def small_package(tmp_path):
    pkg = tmp_path / "src" / "pkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "callee.py").write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def f(x):
            return x + 1.0
        """))
    (pkg / "caller.py").write_text(textwrap.dedent("""
        from numba import njit

        from . import callee

        @njit(cache=True)
        def g(x):
            return 2.0 * callee.f(x)
        """))
    (pkg / "cli.py").write_text("from . import caller\n")
    return tmp_path / "src", tmp_path / "cache"


def test_callee_edit_recompiles_caller_cli_edit_does_not(small_package):
    root, cache = small_package
    first = _run(root, cache)
    assert first == {"value": 4.0, "hits": 0, "misses": 1}
    _append(root / "pkg" / "cli.py")
    assert _run(root, cache) == {"value": 4.0, "hits": 1, "misses": 0}  # nothing recompiled
    callee = root / "pkg" / "callee.py"
    callee.write_text(callee.read_text().replace("x + 1.0", "x + 3.0"))
    assert _run(root, cache) == {"value": 8.0, "hits": 0, "misses": 1}  # fresh, not stale


def test_project_functions_use_the_module_keyed_locator():
    """Every cached jitted function of the project is served by the module-keyed locator."""
    import importlib

    from numba.core.registry import CPUDispatcher

    seen = {}
    for f in _jitted_modules(ROOT):
        name = f.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".")
        for obj in vars(importlib.import_module(name)).values():
            if isinstance(obj, CPUDispatcher) and type(obj._cache).__name__ != "NullCache":
                seen[f"{name}.{obj.__name__}"] = type(obj._cache._impl.locator).__name__
    assert len(seen) >= len(_jitted_modules(ROOT))
    assert set(seen.values()) == {"ModuleKeyedLocator"}, {k: v for k, v in seen.items() if v != "ModuleKeyedLocator"}
