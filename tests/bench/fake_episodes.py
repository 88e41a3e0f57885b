"""Episode functions for the runner tests (imported by worker processes by name)."""

import os
import time
from pathlib import Path

from marstta.bench import EpisodeSpec


def deterministic(spec: EpisodeSpec) -> dict:
    """A result that depends only on the spec."""
    return {"success": spec.seed % 2 == 0, "outcome": "success" if spec.seed % 2 == 0
            else "entrapped", "path_length_m": 10.0 + spec.seed, "reference_length_m": 10.0,
            "collisions": spec.seed % 3}


def counted(spec: EpisodeSpec) -> dict:
    """Like ``deterministic``, and leaves a mark per run in ``MARS_TEST_MARKS``."""
    marks = Path(os.environ["MARS_TEST_MARKS"])
    marks.mkdir(parents=True, exist_ok=True)
    (marks / f"{spec.key}.{os.getpid()}.{len(list(marks.iterdir()))}").touch()
    return deterministic(spec)


def dies_once(spec: EpisodeSpec) -> dict:
    """Kills its own worker process the first time it runs seed 3."""
    marks = Path(os.environ["MARS_TEST_MARKS"])
    marks.mkdir(parents=True, exist_ok=True)
    flag = marks / "killed"
    if spec.seed == 3 and not flag.exists():
        flag.touch()
        os._exit(9)  # as abrupt as a SIGKILL: no cleanup, no exception
    return deterministic(spec)


def always_dies(spec: EpisodeSpec) -> dict:
    if spec.seed == 1:
        os._exit(9)
    return deterministic(spec)


def raises(spec: EpisodeSpec) -> dict:
    if spec.seed == 2:
        raise RuntimeError("the rover fell off the world")
    return deterministic(spec)


def sleeps(spec: EpisodeSpec) -> dict:
    """Leaves ``<pid>.pid`` in ``MARS_TEST_MARKS`` and sleeps far longer than any test."""
    marks = Path(os.environ["MARS_TEST_MARKS"])
    marks.mkdir(parents=True, exist_ok=True)
    (marks / f"{os.getpid()}.pid").touch()
    time.sleep(600.0)
    return deterministic(spec)
