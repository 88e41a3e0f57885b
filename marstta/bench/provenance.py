"""Which code produced a result: the package version and, in a git checkout, the commit.

Every stored episode carries :func:`code_version`; a benchmark run reuses a stored
episode only when its version is this code's, so a results folder cannot silently mix
episodes of different code (see :func:`marstta.bench.runner.run_benchmark`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any

import marstta

#: The source tree of the package (a git checkout when developing).
PACKAGE_DIR = Path(marstta.__file__).resolve().parent


def _git(*args: str) -> str | None:
    """Output of ``git args`` in the package's folder, None outside a checkout."""
    try:
        out = subprocess.run(["git", *args], cwd=PACKAGE_DIR, capture_output=True, text=True,
                             timeout=10.0)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.cache
def code_version() -> dict[str, Any]:
    """``{"version": package version, "commit": git commit or None outside a checkout,
    "changes": None, or a hash of the uncommitted changes to tracked files}``, so that
    two different uncommitted states are two versions."""
    commit = _git("rev-parse", "HEAD")
    diff = _git("diff", "HEAD") if commit is not None else None
    changes = hashlib.sha256(diff.encode()).hexdigest()[:12] if diff else None
    return {"version": marstta.__version__, "commit": commit, "changes": changes}


def config_hash(config: dict[str, Any]) -> str:
    """Short stable hash (16 hex digits) of a JSON-serialisable configuration."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
