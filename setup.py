"""Build hook: map the repository's ``configs/`` and ``policies/`` into the package.

The presets (``configs/**/*.yaml``) and the shipped policies (``policies/**``) live at the top
of the repository, beside the packages.  A built wheel copies them into
``pneumatic_env/_data/configs`` and ``pneumatic_env/_data/policies`` so that a non-editable
install finds them with :mod:`importlib.resources` (see :mod:`pneumatic_env.resources`); an
editable checkout reads them from the repository itself.  Every file under those folders is
picked up, so new presets and new config subfolders need no edit here.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
#: repository folder -> folder inside the built package
DATA_MAP = {"configs": "pneumatic_env/_data/configs", "policies": "pneumatic_env/_data/policies"}
#: files of those folders that stay out of the wheel
SKIP = {"__pycache__", ".DS_Store"}


def copy_data(build_lib: str | Path, root: Path = ROOT) -> list[Path]:
    """Copy every file of ``root/configs`` and ``root/policies`` into the package in ``build_lib``."""
    written = []
    for src, dst in DATA_MAP.items():
        src_dir = root / src
        if not src_dir.is_dir():
            continue
        target = Path(build_lib) / dst
        if target.exists():
            shutil.rmtree(target)
        for f in sorted(src_dir.rglob("*")):
            if f.is_file() and not (SKIP & set(f.relative_to(src_dir).parts)):
                out = target / f.relative_to(src_dir)
                out.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, out)
                written.append(out)
    return written


class BuildPyWithData(build_py):
    """``build_py`` that also copies ``configs/`` and ``policies/`` into the package."""

    def run(self) -> None:
        """Build the packages, then copy the data folders into them (not for editable installs)."""
        super().run()
        if not self.editable_mode:  # an editable install reads the repository folders directly
            copy_data(self.build_lib)


if __name__ == "__main__":  # setuptools' build backend runs this file as __main__
    setup(cmdclass={"build_py": BuildPyWithData})
