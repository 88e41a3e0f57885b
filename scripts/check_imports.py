"""Check the import contracts of ``pyproject.toml`` with import-linter (``make test`` runs it).

import-linter reads a package from one folder on disk, but ``marstta.envs``, ``marstta.tta``
and ``marstta.planners`` live in top-level folders mapped by
``[tool.setuptools.package-dir]``. So this lays out a copy of the Python files as they are
installed (``build/import-tree/marstta/...``), puts it first on the path and runs
``lint-imports``; its exit status is this script's.

    python scripts/check_imports.py
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "build" / "import-tree"


def lay_out_tree(pyproject: Path, tree: Path) -> Path:
    """Copy every package's ``*.py`` files to its installed place under ``tree``."""
    config = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]
    package_dir = config.get("package-dir", {})
    shutil.rmtree(tree, ignore_errors=True)
    for package in config["packages"]:
        source = pyproject.parent / package_dir.get(package, package.replace(".", "/"))
        target = tree.joinpath(*package.split("."))
        target.mkdir(parents=True, exist_ok=True)
        for module in source.glob("*.py"):
            shutil.copy2(module, target / module.name)
    return tree


def main() -> int:
    tree = lay_out_tree(ROOT / "pyproject.toml", TREE)
    path = os.pathsep.join([str(tree), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    lint = Path(sys.executable).with_name("lint-imports")
    return subprocess.call([str(lint), str(ROOT / "pyproject.toml")], cwd=tree,
                           env=env)


if __name__ == "__main__":
    sys.exit(main())
