"""The benchmark harness: episodes of agents on held-out terrains, run locally or on Ray.

:mod:`.spec` names an episode, :mod:`.runner` runs many (process pool or Ray) and
stores each result atomically, :mod:`.stats` aggregates them and :mod:`.report`
writes the CSV, Markdown table and plots.
"""

from .runner import run_benchmark
from .spec import EpisodeSpec, make_specs, parse_seeds
from .stats import aggregate
from .suite import FROZEN_SUITES, SUITES, FrozenSuite, Suite, get_suite

__all__ = ["EpisodeSpec", "FROZEN_SUITES", "FrozenSuite", "SUITES", "Suite", "aggregate",
           "get_suite", "make_specs", "parse_seeds", "run_benchmark"]
