"""Numba's on-disk cache, keyed per jitted module on that module and what it imports.

Every ``@njit(cache=True)`` function of the project is compiled once and its machine code is
kept in numba's cache folder (``~/.cache/pneumatic-force/numba`` unless ``NUMBA_CACHE_DIR``
or ``XDG_CACHE_HOME`` say otherwise).  Numba decides whether a cached function is fresh by a
stamp of the function's *own* source file.  That is not enough here: ``closed_loop.py``
calls the jitted plant of ``kernel.py`` and compiles it *into* its own machine code, so an
edit of ``kernel.py`` alone would leave ``closed_loop``'s cached code running the old plant.

So this module gives numba a cache locator (:class:`ModuleKeyedLocator`) whose freshness
stamp is :func:`module_key`: a hash of the function's module **and of every project module
it imports, transitively** (module-level ``import`` and ``from ... import`` statements; a
jitted function can only see its module's globals, which come from its own text or from
those imports).  Consequences:

* an edit of a module no jitted module imports (the CLI, plotting, configs, docs, tests)
  recompiles nothing;
* an edit of ``kernel.py`` recompiles ``kernel``'s functions and those of every module that
  imports it, directly or through another module (``laws``, ``closed_loop``, the vector
  kernels, the benchmark runner, ...), and nothing else (``references``, ``stability``);
* each function keeps one index file in the cache (numba's layout); a stale index is
  overwritten when its function compiles again, so the cache does not grow with edits.

The locator serves the files of :data:`PACKAGES` only; any other numba user in the process
keeps numba's own locators.  :func:`install` puts it in place; ``import pneumatic_env``
calls it before any jitted module is defined.  ``NUMBA_DEBUG_CACHE=1`` prints numba's
cache hits and misses.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import os
import sys
from pathlib import Path

#: the project's top-level packages (``[tool.setuptools.packages.find] include`` of
#: pyproject.toml): the files whose jitted functions this cache serves
PACKAGES = ("pneumatic_env", "baselines", "agents", "evaluation")

#: the repository (or site-packages) folder that holds :data:`PACKAGES`
ROOT = Path(__file__).resolve().parent.parent

#: cache folder used when neither ``NUMBA_CACHE_DIR`` nor numba's config names one
_CACHE_SUBDIR = ("pneumatic-force", "numba")


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/pneumatic-force/numba`` (``~/.cache/...`` without ``XDG_CACHE_HOME``)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base.joinpath(*_CACHE_SUBDIR)


@functools.cache
def _read(path: str, mtime_ns: int, size: int) -> bytes:
    """File bytes, memoized on (path, mtime, size) so an edit during the process is re-read."""
    with open(path, "rb") as f:
        return f.read()


def _source(path: Path) -> bytes:
    st = path.stat()
    return _read(str(path), st.st_mtime_ns, st.st_size)


def _module_file(root: Path, dotted: str) -> Path | None:
    """The source file of module ``dotted`` under ``root`` (``a/b.py`` or ``a/b/__init__.py``)."""
    p = root.joinpath(*dotted.split("."))
    if p.with_suffix(".py").is_file():
        return p.with_suffix(".py")
    if (p / "__init__.py").is_file():
        return p / "__init__.py"
    return None


@functools.cache
def _imports_of(path: str, mtime_ns: int, size: int, root: str, packages: tuple[str, ...]) -> tuple[str, ...]:
    """Project modules imported at module level by the file ``path`` (not inside functions)."""
    file, top = Path(path), Path(root)
    rel = file.relative_to(top)
    # the package the file's relative imports start from
    package = rel.parts[:-1]
    tree = ast.parse(_read(path, mtime_ns, size), filename=path)
    found: set[str] = set()

    def add(dotted: str, names: list[str] | None) -> None:
        if dotted.split(".")[0] not in packages:
            return
        if names:  # from X import a, b: a submodule X.a, else an attribute of X
            for name in names:
                sub = _module_file(top, f"{dotted}.{name}") if name != "*" else None
                mod = sub or _module_file(top, dotted)
                if mod is not None:
                    found.add(str(mod))
        else:
            mod = _module_file(top, dotted)
            if mod is not None:
                found.add(str(mod))

    def visit(node: ast.AST) -> None:
        for n in ast.iter_child_nodes(node):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue  # an import inside a function is no global of the module
            if isinstance(n, ast.Import):
                for a in n.names:
                    add(a.name, None)
            elif isinstance(n, ast.ImportFrom):
                if n.level:
                    base = package[: len(package) - n.level + 1]
                    dotted = ".".join(base + ((n.module,) if n.module else ()))
                else:
                    dotted = n.module or ""
                add(dotted, [a.name for a in n.names])
            else:
                visit(n)

    visit(tree)
    found.discard(path)
    return tuple(sorted(found))


def dependencies(path: str | Path, root: str | Path = ROOT,
                 packages: tuple[str, ...] = PACKAGES) -> list[Path]:
    """The module ``path`` and every project module it imports, transitively, sorted.

    Only module-level imports of modules inside ``packages`` (under ``root``) count; an
    import of numpy, numba or an import inside a function body does not.
    """
    root = Path(root).resolve()
    start = Path(path).resolve()
    seen = {start}
    stack = [start]
    while stack:
        f = stack.pop()
        st = f.stat()
        for g in _imports_of(str(f), st.st_mtime_ns, st.st_size, str(root), tuple(packages)):
            gp = Path(g)
            if gp not in seen:
                seen.add(gp)
                stack.append(gp)
    return sorted(seen)


def module_key(path: str | Path, root: str | Path = ROOT,
               packages: tuple[str, ...] = PACKAGES) -> str:
    """Hex SHA-256 of the module ``path`` and of its :func:`dependencies` (names and bytes).

    The same sources give the same key wherever the tree lives (paths are taken relative to
    ``root``); any byte changed in one of them changes it.
    """
    root = Path(root).resolve()
    h = hashlib.sha256()
    for f in dependencies(path, root, packages):
        data = _source(f)
        h.update(f.relative_to(root).as_posix().encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


#: (root, packages) pairs whose jitted files the locator serves; :func:`install` adds to it
_SERVED: list[tuple[Path, tuple[str, ...]]] = []


def _served(py_file: str) -> tuple[Path, tuple[str, ...]] | None:
    try:
        f = Path(py_file).resolve()
    except OSError:
        return None
    for root, packages in _SERVED:
        try:
            rel = f.relative_to(root)
        except ValueError:
            continue
        if len(rel.parts) > 1 and rel.parts[0] in packages:
            return root, packages
    return None


def _make_locator_class():
    from numba.core import caching

    class ModuleKeyedLocator(caching.UserProvidedCacheLocator):
        """Numba cache locator: numba's cache folder, freshness = :func:`module_key`.

        Numba's own stamp hashes only the function's file; this one hashes that file and
        every project module it imports, so a jitted callee's edit in another module
        invalidates its callers too.
        """

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._served = _served(py_file)

        def get_source_stamp(self):
            root, packages = self._served
            return ("pneumatic-force module key", module_key(self._py_file, root, packages))

        @classmethod
        def from_function(cls, py_func, py_file):
            from numba.core import config

            if not config.CACHE_DIR or _served(py_file) is None:
                return None  # not ours: numba's next locator takes it
            return super().from_function(py_func, py_file)

    return ModuleKeyedLocator


def install(root: str | Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> bool:
    """Serve the jitted files of ``packages`` under ``root`` with :class:`ModuleKeyedLocator`.

    Sets numba's cache folder to :func:`default_cache_dir` unless ``NUMBA_CACHE_DIR`` is set
    (an explicit folder is respected; a worktree's files get their own subfolder in it, by
    numba's layout).  Call it before the jitted modules are imported.  Returns False (and
    keys the whole cache folder on all project sources instead, the safe fallback) if this
    numba has no pluggable locators.
    """
    root = Path(root).resolve()
    if "NUMBA_CACHE_DIR" not in os.environ:
        os.environ["NUMBA_CACHE_DIR"] = str(default_cache_dir())
    import numba  # noqa: F401  (reads NUMBA_CACHE_DIR on first import)
    from numba.core import config

    if not config.CACHE_DIR:  # numba was imported before the variable was set
        config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    entry = (root, tuple(packages))
    if entry not in _SERVED:
        _SERVED.append(entry)
    try:
        from numba.core.caching import CacheImpl

        classes = CacheImpl._locator_classes
    except (ImportError, AttributeError):  # pragma: no cover - another numba layout
        _fallback_cache_dir(root, packages)
        return False
    if not any(getattr(c, "__name__", "") == "ModuleKeyedLocator" for c in classes):
        classes.insert(0, _make_locator_class())
    return True


def _fallback_cache_dir(root: Path, packages: tuple[str, ...]) -> None:  # pragma: no cover
    """Without pluggable locators: one cache folder per hash of all project sources."""
    h = hashlib.sha1()
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    cache = str(Path(os.environ["NUMBA_CACHE_DIR"]) / f"all-{h.hexdigest()[:16]}")
    os.environ["NUMBA_CACHE_DIR"] = cache
    if "numba" in sys.modules:
        sys.modules["numba"].config.CACHE_DIR = cache
