#!/usr/bin/env python3
"""Run every command of the ```bash blocks in README.md and docs/*.md, as written.

Each file runs in its own fresh copy of the repository (the tracked and untracked-but-not-
ignored files, so nothing is written into the tree), from the copy's root, in one bash
session per file: a ``. .venv/bin/activate`` in one command holds for the next ones of that
file, as it would for a reader typing them.  Progress bars stay on.  Commands that would run
for long are shortened only by a documented option of their own, by the rules in ``RULES``
(printed by ``--rules``; the table is in docs/development.md).  A failure names the file, the
line and the command as run, and shows the tail of its stderr.

Usage (from anywhere; uses the ``python``/``pneumatic-force`` on PATH, i.e. the active venv)::

    python .ci/docs_commands.py                       # every page
    python .ci/docs_commands.py --file docs/x.md      # one page
    python .ci/docs_commands.py --list                # the commands as they would run
    python .ci/docs_commands.py --file README.md --keep DIR   # keep the copy (its .venv)

Exit status 0 if every command succeeds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

#: (what, regex on one simple command, option, cap, how): the shortening rules.
#: how = "cap": the option's value is min(value, cap), and the option is appended if absent;
#: how = "cap-if-given": only a given value is capped; how = "skip": not run (reason in option).
RULES: list[tuple[str, str, str, str, str]] = [
    ("training", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) train\b", "--total-timesteps", "4096", "cap"),
    ("distillation", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) distill\b", "--rounds", "1", "cap"),
    ("distillation", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) distill\b", "--episodes", "1", "cap"),
    ("distillation", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) distill\b", "--n-envs", "8", "cap"),
    ("distillation", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) distill\b", "--steps", "300", "cap"),
    ("MPC teacher headroom", r"scripts/teacher_headroom\.py\b", "--plants", "1", "cap"),
    ("MPC teacher headroom", r"scripts/teacher_headroom\.py\b", "--max-scenarios", "1", "cap"),
    ("benchmark over many plants", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) benchmark\b",
     "--plants", "2", "cap-if-given"),
    ("plain-SB3 thread benchmark", r"scripts/bench_sb3_threads\.py\b", "--steps", "1024", "cap"),
    ("plain-SB3 thread benchmark", r"scripts/bench_sb3_threads\.py\b", "--repeats", "1", "cap"),
    ("throughput benchmark", r"scripts/bench_throughput\.py\b", "--repeats", "1", "cap"),
    ("throughput benchmark", r"scripts/bench_throughput\.py\b", "--seconds", "0.05", "cap"),
    ("render benchmark", r"scripts/bench_render\.py\b", "--frames", "5", "cap"),
    ("paper-suite benchmark", r"scripts/bench_paper_suite\.py\b", "--repeats", "1", "cap"),
    ("paper-suite benchmark", r"scripts/bench_paper_suite\.py\b", "--big-plants", "0", "cap"),
    ("env-step benchmark", r"scripts/bench_env_step\.py\b", "--repeats", "5", "cap"),
    ("env-step benchmark", r"scripts/bench_env_step\.py\b", "--steps", "500", "cap"),
    ("identification excitation", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) hardware excite\b",
     "--seconds", "12", "cap"),
    ("identification fit", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) identify\b", "--max-nfev", "8", "cap"),
    ("identification fit", r"^(pneumatic-force|python3? -m pneumatic_env\.cli) identify\b", "--bootstrap", "20", "cap"),
    ("identification benchmark", r"scripts/identify_truths\.py\b", "--truths", "1", "cap"),
    ("identification benchmark", r"scripts/identify_truths\.py\b", "--seconds", "12", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--seconds", "12", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--max-nfev", "4", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--bootstrap", "5", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--tune-max-scenarios", "1", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--rounds", "0", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--episodes", "1", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--n-envs", "2", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--steps", "300", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--max-scenarios", "2", "cap"),
    ("transfer comparison", r"scripts/transfer_check\.py\b", "--noise-seeds", "1", "cap"),
    ("the test suite", r"^python3? -m pytest\b|^pytest\b",
     ".ci/run runs the test suite as its own step, in the same venv", "", "skip"),
    ("the docs check itself", r"\.ci/docs_commands\.py\b", "it would recurse", "", "skip"),
    ("the CI script itself", r"^\.ci/(run|check_install\.sh)\b", "it is CI itself", "", "skip"),
]

_SPLIT = re.compile(r"(\s*(?:&&|\|\||;|\|)\s*)")
_FENCE = re.compile(r"^\s*```\s*([\w+-]*)")
TIMEOUT_S = 1800.0  # per command [s]; a shared machine can be slow


@dataclass
class Command:
    """One documented command: where it is, as written, and as run."""

    file: str
    line: int
    written: str
    run: str | None  # None: skipped
    note: str = ""


def pages(root: Path) -> list[Path]:
    """README.md and docs/*.md of ``root``, in that order."""
    out = [root / "README.md"] if (root / "README.md").exists() else []
    return out + sorted((root / "docs").glob("*.md"))


def extract(path: Path, root: Path) -> list[tuple[int, str]]:
    """(line number, command) of every command in the ```bash blocks of ``path``.

    Backslash-continued lines join into one command (numbered by its first line); blank
    lines and whole-line comments are dropped.
    """
    cmds: list[tuple[int, str]] = []
    lang: str | None = None
    pending, start = "", 0
    for i, line in enumerate(path.read_text().splitlines(), 1):
        m = _FENCE.match(line)
        if m:
            lang = m.group(1).lower() if lang is None else None
            continue
        if lang not in ("bash", "sh", "shell"):
            continue
        text = line.strip()
        if not pending and (not text or text.startswith("#")):
            continue
        if not pending:
            start = i
        if text.endswith("\\"):
            pending += text[:-1].rstrip() + " "
            continue
        cmds.append((start, pending + text))
        pending = ""
    if pending:
        cmds.append((start, pending.strip()))
    return cmds


def _strip_comment(cmd: str) -> tuple[str, str]:
    """Split a trailing shell comment (`` # ...`` outside quotes) off a command."""
    quote = ""
    for k, ch in enumerate(cmd):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (k == 0 or cmd[k - 1].isspace()):
            return cmd[:k].rstrip(), cmd[k:]
    return cmd, ""


def _set_option(seg: str, opt: str, cap: str, how: str) -> str:
    m = re.search(rf"(\s){re.escape(opt)}(?:\s+|=)(\S+)", seg)
    if m:
        try:
            val = float(m.group(2))
            new = cap if float(cap) < val else m.group(2)
        except ValueError:
            new = cap
        return seg[:m.start()] + f"{m.group(1)}{opt} {new}" + seg[m.end():]
    return seg if how == "cap-if-given" else f"{seg} {opt} {cap}"


def shorten(cmd: str) -> tuple[str | None, str]:
    """The command as run (None: skipped) and a note naming the rules applied."""
    body, comment = _strip_comment(cmd)
    parts = _SPLIT.split(body)
    notes: list[str] = []
    for k in range(0, len(parts), 2):
        seg = parts[k]
        bare = re.sub(r"^(\w+=\S+\s+)+", "", seg.strip())  # VAR=value prefixes
        for what, rx, opt, cap, how in RULES:
            if not re.search(rx, bare):
                continue
            if how == "skip":
                if len(parts) == 1:
                    return None, f"skipped ({what}: {opt})"
                parts[k] = "true"
                notes.append(f"{bare.split()[0]} skipped ({opt})")
                continue
            new = _set_option(seg.rstrip(), opt, cap, how)
            if new != seg.rstrip():
                notes.append(f"{what}: {opt} {cap}")
            seg = parts[k] = new + seg[len(seg.rstrip()):]
    run = "".join(parts)
    return run, "; ".join(notes)


def _rel(f: Path, root: Path) -> str:
    """``f`` relative to ``root`` if inside it, else as given."""
    try:
        return str(f.resolve().relative_to(root.resolve()))
    except ValueError:
        return str(f)


def collect(files: list[Path], root: Path) -> list[Command]:
    """Every documented command of ``files``, shortened."""
    out = []
    for f in files:
        rel = _rel(f, root)
        for line, cmd in extract(f, root):
            run, note = shorten(cmd)
            out.append(Command(rel, line, cmd, run, note))
    return out


def copy_repo(dest: Path) -> None:
    """Copy the repository's files (tracked + untracked, not ignored) into ``dest``."""
    try:
        ls = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                            cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
        files = [REPO / f.decode() for f in ls if f]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: everything
        files = [p for p in REPO.rglob("*") if p.is_file() and ".git" not in p.parts]
    for f in files:
        if f.is_file():
            t = dest / f.relative_to(REPO)
            t.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, t)


def run_file(cmds: list[Command], copy: Path, verbose: bool,
             timeout: float = TIMEOUT_S) -> list[tuple[Command, float, int, str, str]]:
    """Run ``cmds`` (one file) in one bash session in ``copy``; (cmd, seconds, rc, first line, stderr tail)."""
    results = []
    status = copy / ".docs_commands_status"
    script = ["set -o pipefail"]
    todo = [c for c in cmds if c.run is not None]
    for i, c in enumerate(todo):
        script += [f"echo '@@start {i}' >&2", f"echo '@@start {i}'", f"date +%s.%N > {shlex.quote(str(status))}.{i}",
                   c.run, f"rc=$?; echo \"$rc\" > {shlex.quote(str(status))}.{i}.rc",
                   "if [ \"$rc\" -ne 0 ]; then exit \"$rc\"; fi"]
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    t0 = time.time()
    # its own process group, so that a timeout ends every child (pip, python) too
    proc = subprocess.Popen(["bash", "-c", "\n".join(script)], cwd=copy, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout * max(1, len(todo)))
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        err += f"\n(timed out after {timeout * max(1, len(todo)):.0f} s)"
    outs = re.split(r"^@@start \d+\n", out, flags=re.M)[1:]
    errs = re.split(r"^@@start \d+\n", err, flags=re.M)[1:]
    for i, c in enumerate(todo):
        start = status.with_name(f"{status.name}.{i}")
        rcf = status.with_name(f"{status.name}.{i}.rc")
        if not start.exists():
            results.append((c, 0.0, -1, "", "(not run: an earlier command failed)"))
            continue
        t_start = float(start.read_text())
        t_end = rcf.stat().st_mtime if rcf.exists() else time.time()
        rc = int(rcf.read_text()) if rcf.exists() else 124
        o = outs[i] if i < len(outs) else ""
        e = errs[i] if i < len(errs) else ""
        first = next((ln for ln in (o + "\n" + e).splitlines() if ln.strip()), "")
        results.append((c, t_end - t_start, rc, first[:160], "\n".join(e.splitlines()[-25:])))
    if verbose:
        print(f"  ({time.time() - t0:.1f} s for the file)")
    return results


def _editable_root() -> Path | None:
    """The folder the active environment's ``pneumatic_env`` is installed from (None if absent)."""
    out = subprocess.run([sys.executable, "-c", "import pneumatic_env, pathlib; "
                          "print(pathlib.Path(pneumatic_env.__file__).resolve().parent.parent)"],
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    root = Path(out.stdout.strip()) if out.returncode == 0 and out.stdout.strip() else None
    return root if root is not None and (root / "pyproject.toml").is_file() else None


def _restore_editable(root: Path | None, page_cmds: list[Command]) -> None:
    """Point the environment back at ``root`` after a page ran ``pip install -e`` in its copy.

    A documented ``pip install -e ".[extra]"`` run in the page's temporary copy re-points the
    editable install there; the copy is deleted after the page, so the next page would find no
    package.  The extra's dependencies stay installed.
    """
    if root is None or not any(c.run and re.search(r"pip install\b.*\s-e\b", c.run) for c in page_cmds):
        return
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "-e", str(root)],
                   check=True, stdout=subprocess.DEVNULL)


def main(argv: list[str] | None = None) -> int:
    """Command line of the check; 0 if every command succeeds."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", action="append", default=[], help="check only this page (repeatable)")
    ap.add_argument("--skip", action="append", default=[], help="leave this page out (repeatable)")
    ap.add_argument("--list", action="store_true", help="print the commands as they would run, run nothing")
    ap.add_argument("--rules", action="store_true", help="print the shortening rules as a Markdown table")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S,
                    help=f"seconds per command before the page's session is ended (default {TIMEOUT_S:g})")
    ap.add_argument("--keep", type=Path, default=None,
                    help="with one --file: run in this (new or empty) folder and keep it")
    args = ap.parse_args(argv)
    if args.rules:
        print("| command | option | value |\n|---|---|---|")
        for what, rx, opt, cap, how in RULES:
            val = "not run" if how == "skip" else (f"at most {cap}" + (" (if given)" if how == "cap-if-given" else ""))
            print(f"| {what} (`{rx}`) | {opt if how != 'skip' else '(' + opt + ')'} | {val} |")
        return 0
    files = [Path(f) if Path(f).is_absolute() else REPO / f for f in args.file] if args.file else pages(REPO)
    skip = {(REPO / s).resolve() for s in args.skip}
    files = [f for f in files if f.resolve() not in skip]
    for f in files:
        if not f.is_file():
            print(f"docs_commands: {f}: no such file", file=sys.stderr)
            return 2
    cmds = collect(files, REPO)
    if args.list:
        for c in cmds:
            print(f"{c.file}:{c.line}: {c.run if c.run is not None else '(skipped)'}"
                  + (f"    [{c.note}]" if c.note else ""))
        return 0
    if args.keep is not None and len(files) != 1:
        print("docs_commands: --keep needs exactly one --file", file=sys.stderr)
        return 2
    failed = 0
    t_all = time.time()
    editable = _editable_root() if args.keep is None else None
    for f in files:
        fc = [c for c in cmds if c.file == _rel(f, REPO)]
        if not fc:
            continue
        print(f"{fc[0].file}: {sum(c.run is not None for c in fc)} command(s)", flush=True)
        for c in fc:
            if c.run is None:
                print(f"  SKIP {c.file}:{c.line}: {c.written}  [{c.note}]")
        if args.keep is not None:
            copy = args.keep
            copy.mkdir(parents=True, exist_ok=True)
            tmp = None
        else:
            tmp = tempfile.TemporaryDirectory(prefix="docs-commands-")
            copy = Path(tmp.name)
        try:
            copy_repo(copy)
            for c, dt, rc, first, tail in run_file(fc, copy, verbose=False, timeout=args.timeout):
                if rc == -1:
                    print(f"  SKIP {c.file}:{c.line}: {c.run}  (not run: an earlier command failed)")
                    continue
                tag = "ok  " if rc == 0 else "FAIL"
                print(f"  {tag} {c.file}:{c.line} ({dt:.1f} s): {c.run}" + (f"    [{c.note}]" if c.note else ""))
                if rc == 0:
                    print(f"       first output: {first}")
                else:
                    failed += 1
                    print(f"       exit status {rc}; stderr tail:")
                    print("\n".join("         | " + ln for ln in tail.splitlines()))
        finally:
            if tmp is not None:
                tmp.cleanup()
                _restore_editable(editable, fc)
    n = sum(c.run is not None for c in cmds)
    print(f"docs_commands: {n - failed} of {n} command(s) ok in {time.time() - t_all:.0f} s"
          + (f", {failed} failed" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
