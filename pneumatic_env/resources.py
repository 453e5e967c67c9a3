"""Where the project's data files are: presets (``configs/``) and shipped policies (``policies/``).

In the repository both folders sit at the top, beside the packages; a built wheel carries copies
inside the package (``pneumatic_env/_data/configs``, ``pneumatic_env/_data/policies``, mapped by
``setup.py`` at build time).  :func:`data_dir` looks in the installed package first, with
:mod:`importlib.resources`, and falls back to the source checkout, so an editable install, a
plain ``git clone`` on ``PYTHONPATH`` and a non-editable ``pip install .`` all find the same
files.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from pneumatic_env.exceptions import PolicyLoadError

__all__ = ["data_dir", "config_dir", "policies_dir", "shipped_policies", "resolve_policy_path", "RETIRED_POLICIES"]

#: policies shipped by earlier recipes, no longer shipped: name -> where the repository keeps them
#: for the record (not packaged; load one by that path from a source checkout)
RETIRED_POLICIES = {"residual_gain": "history/policies/residual_gain",
                    "residual_ppo": "history/policies/residual_ppo"}

_KINDS = ("configs", "policies")


def data_dir(kind: str) -> Path:
    """The folder of ``kind`` (``"configs"`` or ``"policies"``) as a filesystem path."""
    if kind not in _KINDS:
        raise ValueError(f"data_dir: kind {kind!r} is not one of {_KINDS}")
    packaged = resources.files("pneumatic_env") / "_data" / kind
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parent.parent / kind  # source checkout / editable install


def config_dir() -> Path:
    """The presets folder (``configs/``: ``<name>.yaml``, ``train/``, ``hardware/``, ...)."""
    return data_dir("configs")


def policies_dir() -> Path:
    """The shipped policies folder (``policies/<name>/policy.json`` + ``policy.npz``)."""
    return data_dir("policies")


def shipped_policies() -> list[str]:
    """Names of the shipped policies (usable as ``--policy NAME``)."""
    d = policies_dir()
    if not d.is_dir():
        return []
    return sorted(p.name for p in d.iterdir() if (p / "policy.json").is_file())


def resolve_policy_path(path_or_name: str | Path) -> Path:
    """A policy path as given if it exists, else the shipped policy of that name, else the path.

    ``"residual_anticipate"`` (or ``"policies/residual_anticipate"``) finds the shipped policy
    from any directory, also in a non-editable install; an existing path always wins.  The name
    of a retired policy (:data:`RETIRED_POLICIES`) is refused with a
    :class:`~pneumatic_env.exceptions.PolicyLoadError` saying where it went.
    """
    p = Path(path_or_name)
    if p.exists():
        return p
    parts = p.parts
    name = parts[-1] if len(parts) == 1 or (len(parts) == 2 and parts[0] == "policies") else None
    if name is not None:
        cand = policies_dir() / name
        if (cand / "policy.json").is_file():
            return cand
        if name in RETIRED_POLICIES:
            raise PolicyLoadError(
                f"{str(path_or_name)!r} is no longer a shipped policy: it is a previous recipe's policy, kept "
                f"for the record in {RETIRED_POLICIES[name]} of the repository (pass that path to load it); "
                f"the shipped policies are {', '.join(shipped_policies()) or 'none'}")
    return p
