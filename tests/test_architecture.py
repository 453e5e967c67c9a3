"""The architecture rules (docs/architecture.md), read from the source with ``ast``.

* **Layers**: every module of ``pneumatic_env/``, ``baselines/``, ``agents/`` and
  ``evaluation/`` belongs to one layer of :data:`LAYERS` (lowest first), and no module imports
  a module of a higher layer.  Every import counts: at the top of a file, inside functions,
  and by string (a gymnasium entry point ``"pkg.mod:Class"``, a subcommand's module name
  ``"pkg.mod"``: any string constant that is a project module's dotted name).
* **No import circles** among those modules (same edges).  An edge goes to the module named:
  ``from a.b import c`` is an edge to ``a.b.c`` when that is a module, else to ``a.b``, with
  relative imports resolved.  Parent packages are not counted (importing ``a.b.c`` runs
  ``a/__init__``, but a package's ``__init__`` is not a dependency of design).  Imports under
  ``if TYPE_CHECKING:`` are left out (they never run).
* **Module size**: a module over :data:`MAX_LINES` lines states why in its docstring, on a
  line starting with ``size:`` (e.g. ``size: one jitted kernel and its layout, kept together``).
* **Framework-free core**: ``pneumatic_env.kernel`` and ``pneumatic_env.laws``, and every
  project module they import (transitively), import none of gymnasium, torch,
  stable_baselines3; and importing them in a fresh interpreter loads none of those (this runs
  ``pneumatic_env/__init__`` too, whose gymnasium registration waits for gymnasium).

Known exceptions (:data:`KNOWN_CIRCLES`, :data:`KNOWN_OVERSIZED`) name their reason, and an
entry that no longer applies fails the test, so the lists can only shrink.
"""

from __future__ import annotations

import ast
import fnmatch
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("pneumatic_env", "baselines", "agents", "evaluation")
#: Lines above which a module must state a reason (``size:`` in its docstring).
MAX_LINES = 500
FRAMEWORKS = ("gymnasium", "torch", "stable_baselines3")
#: Known exceptions, each naming its reason; an entry that no longer applies fails the test, so
#: the list only shrinks.  (None today: the benchmark and the LMI synthesis are packages of
#: small modules, evaluation.position_benchmark states its size.)
KNOWN_CIRCLES: tuple[frozenset[str], ...] = ()
KNOWN_OVERSIZED: tuple[str, ...] = (
    # grew past the limit in the parallel work that landed with the layout (training with the
    # gate, freqresp bounds): to be split or given a size: line
    "evaluation.freqresp",
)
CORE = ("pneumatic_env.kernel", "pneumatic_env.laws")
#: The layers, lowest first: (name, module patterns (fnmatch)).  A module imports only modules
#: of its own layer or lower ones; docs/architecture.md gives the reasons.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("support", ("pneumatic_env.exceptions", "pneumatic_env.resources", "pneumatic_env.seeds",
                 "pneumatic_env.signals", "pneumatic_env.threads", "pneumatic_env.engines",
                 "pneumatic_env.outdir", "pneumatic_env.plotting", "pneumatic_env.numba_cache",
                 "pneumatic_env.shutdown", "pneumatic_env.textfile", "pneumatic_env.jsonable",
                 "pneumatic_env.terminal")),
    ("plant", ("pneumatic_env.params", "pneumatic_env.stability", "pneumatic_env.kernel",
               "pneumatic_env.laws", "pneumatic_env.preview", "pneumatic_env.references", "pneumatic_env.position_refs",
               "pneumatic_env.linearization")),
    ("loop", ("pneumatic_env.config", "pneumatic_env.closed_loop", "pneumatic_env.constraints", "pneumatic_env.rows",
              "pneumatic_env.vector_kernels", "pneumatic_env.position_loop")),
    ("controllers", ("pneumatic_env.controllers", "pneumatic_env.controllers.*", "pneumatic_env.rollout")),
    ("envs", ("pneumatic_env", "pneumatic_env.registration", "pneumatic_env.env", "pneumatic_env.vector",
              "pneumatic_env.position", "pneumatic_env.position_vector", "pneumatic_env.residual",
              "pneumatic_env.replay", "pneumatic_env.hardware", "pneumatic_env.hardware.*",
              "pneumatic_env.identification", "pneumatic_env.identification.*")),
    ("synthesis", ("baselines", "baselines.*")),
    ("agents", ("agents", "agents.*")),
    ("evaluation", ("evaluation", "evaluation.*")),
    ("command line", ("pneumatic_env.cli",)),
)


def module_files(root: Path | None = None) -> dict[str, Path]:
    """Module name -> file, for every .py file of the three packages (``__init__`` = the package)."""
    root = ROOT if root is None else root
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def imported_names(module: str, path: Path, known: dict[str, Path] | None = None) -> set[str]:
    """Every absolute module name ``module`` (file ``path``) imports, anywhere in the file.

    ``from a.b import c`` gives ``a.b.c`` if that is a module of ``known``, else ``a.b``
    (without ``known``: ``a.b``).
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    base = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            up = base[:len(base) - node.level + 1] if node.level else []
            stem = ".".join(up + ([node.module] if node.module else []))
            for a in node.names:
                sub = f"{stem}.{a.name}"
                names.add(sub if known is not None and sub in known else stem)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return names


def string_imports(path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules that string constants of ``path`` name (``"a.b"`` or ``"a.b:obj"``).

    The whole string must be the name (a docstring or a message that mentions a module does
    not count); only dotted names or ``module:attr`` count, so a bare word like ``"agents"``
    is not read as an import.
    """
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            name, _, attr = node.value.partition(":")
            if name in known and ("." in name or attr) and (not attr or attr.isidentifier()):
                out.add(name)
    return out


def import_graph(files: dict[str, Path] | None = None) -> dict[str, set[str]]:
    """module -> the project modules it imports (edges as in the module docstring)."""
    files = module_files() if files is None else files
    return {mod: {n for n in imported_names(mod, path, files) | string_imports(path, files)
                  if n in files and n != mod}
            for mod, path in files.items()}


def layer_of(module: str, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> int | None:
    """Index in ``layers`` of the layer ``module`` belongs to (the first match), None if none."""
    for i, (_, patterns) in enumerate(layers):
        if any(fnmatch.fnmatchcase(module, p) for p in patterns):
            return i
    return None


def up_arrows(graph: dict[str, set[str]],
              layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> list[str]:
    """One line per edge from a lower layer to a higher one (``a (layer) -> b (layer)``)."""
    out = []
    for mod in sorted(graph):
        la = layer_of(mod, layers)
        for target in sorted(graph[mod]):
            lb = layer_of(target, layers)
            if la is not None and lb is not None and lb > la:
                out.append(f"{mod} ({layers[la][0]}) -> {target} ({layers[lb][0]})")
    return out


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module (each an import circle)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def one_cycle(graph: dict[str, set[str]], comp: list[str]) -> list[str]:
    """A concrete circle a -> b -> ... -> a inside the component ``comp`` (for the message)."""
    members = set(comp)
    start = comp[0]
    prev: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return [start, *reversed(path[:-1]), start] if len(path) > 1 else [start, v, start]
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return comp  # pragma: no cover - a component always has a circle through its first node


def circles(known: tuple[frozenset[str], ...] = ()) -> list[str]:
    """One line per import circle (``a -> b -> a (component: ...)``), except the ``known`` ones."""
    graph = import_graph()
    return [" -> ".join(one_cycle(graph, c)) + (f" (component of {len(c)}: {', '.join(c)})" if len(c) > 2 else "")
            for c in strongly_connected(graph) if frozenset(c) not in known]


def oversized() -> list[str]:
    """Modules over MAX_LINES lines without a ``size:`` line in their docstring."""
    out = []
    for mod, path in module_files().items():
        text = path.read_text()
        n = text.count("\n")
        if n <= MAX_LINES:
            continue
        doc = ast.get_docstring(ast.parse(text)) or ""
        if not any(line.strip().lower().startswith("size:") for line in doc.splitlines()):
            out.append(f"{mod} ({n} lines)")
    return out


# ---- the rules ----------------------------------------------------------------------------
def test_no_import_circles() -> None:
    """No circle in the module graph of pneumatic_env/, baselines/, agents/ (in-function imports too)."""
    found = circles(KNOWN_CIRCLES)
    assert not found, f"{len(found)} import circle(s):\n" + "\n".join(found)
    comps = {frozenset(c) for c in strongly_connected(import_graph())}
    stale = [sorted(k) for k in KNOWN_CIRCLES if k not in comps]
    assert not stale, f"KNOWN_CIRCLES entries no longer circles (remove them): {stale}"


def test_modules_over_the_size_limit_state_a_reason() -> None:
    """A module over MAX_LINES lines has a ``size:`` line in its docstring saying why."""
    big = oversized()
    new = [b for b in big if b.split(" ")[0] not in KNOWN_OVERSIZED]
    assert not new, (f"module(s) over {MAX_LINES} lines without a 'size:' reason line in the docstring: "
                     + ", ".join(new))
    stale = sorted(set(KNOWN_OVERSIZED) - {b.split(" ")[0] for b in big})
    assert not stale, f"KNOWN_OVERSIZED entries no longer oversized or gone (remove them): {stale}"


@pytest.mark.parametrize("core", CORE)
def test_core_imports_no_framework(core: str) -> None:
    """kernel and laws (and the project modules they import) import no gymnasium/torch/sb3."""
    files = module_files()
    assert core in files, f"{core} is missing"
    graph = import_graph(files)
    seen, todo = set(), [core]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(graph[m])
    bad = sorted(f"{m} imports {name}" for m in seen for name in imported_names(m, files[m])
                 if name.split(".")[0] in FRAMEWORKS)
    assert not bad, f"{core} must stay framework free: " + "; ".join(bad)


def test_every_module_has_a_layer() -> None:
    """Each module of the four packages belongs to one layer of LAYERS (a new module is placed)."""
    missing = sorted(m for m in module_files() if layer_of(m) is None)
    assert not missing, "modules without a layer (add them to LAYERS and docs/architecture.md): " + ", ".join(missing)


def test_no_import_runs_up_a_layer() -> None:
    """No import (top level, in a function, or by string) goes from a lower layer to a higher one."""
    bad = up_arrows(import_graph())
    assert not bad, f"{len(bad)} import(s) up a layer:\n" + "\n".join(bad)


@pytest.mark.parametrize("core", CORE)
def test_core_loads_no_framework_in_a_fresh_interpreter(core: str) -> None:
    """``import pneumatic_env.kernel`` (laws) in a new process loads no gymnasium, torch, sb3."""
    code = (f"import sys, {core}\n"
            f"print(sorted(m for m in {FRAMEWORKS!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", f"import {core} loaded {out.stdout.strip()}"


def test_gymnasium_ids_registered_after_a_plain_import() -> None:
    """``import pneumatic_env`` then gymnasium finds every id (the registration waits for gymnasium)."""
    code = ("import pneumatic_env, gymnasium\n"
            "from pneumatic_env.registration import ENVS\n"
            "print(sorted(set(ENVS) - set(gymnasium.registry)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", f"ids not registered: {out.stdout.strip()}"


def test_cli_help_imports_no_subcommand_module() -> None:
    """``pneumatic-force --help`` lists the subcommands without importing their modules."""
    code = ("import sys, contextlib, io\n"
            "from pneumatic_env import cli\n"
            "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
            "    cli.main(['--help'])\n"
            "print(sorted(m for m, _ in cli.SUBCOMMANDS.values() if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", f"--help imported subcommand modules: {out.stdout.strip()}"


# ---- the checker itself -------------------------------------------------------------------
def test_checker_finds_a_circle_through_a_function_import(tmp_path: Path) -> None:
    """A relative import inside a function closes a circle; the checker names it."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from .a import x\n    return x\n")
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import a\n")
    files = {"pkg": pkg / "__init__.py", "pkg.a": pkg / "a.py", "pkg.b": pkg / "b.py", "pkg.c": pkg / "c.py"}
    graph = import_graph(files)
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.a"} and graph["pkg.c"] == set()
    comps = strongly_connected(graph)
    assert comps == [["pkg.a", "pkg.b"]]
    assert one_cycle(graph, comps[0]) == ["pkg.a", "pkg.b", "pkg.a"]


def test_checker_finds_string_imports_and_up_arrows(tmp_path: Path) -> None:
    """A string entry point is an edge; an edge from a lower layer to a higher one is named."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "low.py").write_text('"""A docstring naming pkg.high."""\nENTRY = "pkg.high:Env"\nWORD = "pkg"\n'
                               'MSG = "pkg.high: a message"\n')
    (pkg / "high.py").write_text("from . import low\n")
    files = {"pkg": pkg / "__init__.py", "pkg.low": pkg / "low.py", "pkg.high": pkg / "high.py"}
    graph = import_graph(files)
    assert graph["pkg.low"] == {"pkg.high"} and graph["pkg.high"] == {"pkg.low"}
    layers = (("low", ("pkg", "pkg.low")), ("high", ("pkg.high",)))
    assert up_arrows(graph, layers) == ["pkg.low (low) -> pkg.high (high)"]
    assert layer_of("pkg.other", layers) is None


def test_no_issue_numbers_in_code_or_docs() -> None:
    """A reader of the project cannot look up "issue 10": code and docs name the rule instead."""
    pattern = re.compile(r"\bissues? ?#?[0-9]+", re.IGNORECASE)
    skip = {".git", ".venv", "venv", "out", "runs", "build", "dist", "__pycache__", ".ruff_cache", ".pytest_cache"}
    bad = []
    for path in sorted(ROOT.rglob("*")):
        rel = path.relative_to(ROOT)
        if skip & set(rel.parts) or path.suffix not in (".py", ".md", ".yaml", ".yml", ".toml", ".sh", ".txt"):
            continue
        if path.name == "test_architecture.py" or not path.is_file():
            continue
        for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if pattern.search(line):
                bad.append(f"{rel}:{k}: {line.strip()[:100]}")
    assert not bad, "issue numbers cited (name the rule instead):\n" + "\n".join(bad)
