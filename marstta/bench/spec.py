"""What one benchmark episode is: an agent, a terrain seed and the settings around them."""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import asdict, dataclass, field
from typing import Any

_NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")

#: The most seeds :func:`parse_seeds` gives: a million episodes per agent is years of
#: simulation, so a longer list is a typo (and would fill the memory before it ran).
MAX_SEEDS = 1_000_000

#: Settings of an episode that are fields of the spec itself, not ``env`` overrides.
SPEC_SETTINGS = ("difficulty", "perception")
#: Keys of a spec's ``task``: the reset options of a frozen task (``MarsTTA-v0``).
TASK_KEYS = ("start", "goal", "terrain_sha256")


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode: ``agent`` on the terrain of ``seed``.

    ``difficulty`` picks the terrain preset, ``perception`` the map the agent plans on
    (``ground_truth`` or ``navcam``), ``env`` holds :class:`MarsTTAConfig` overrides and
    ``agent_options`` keyword arguments of the agent; ``suite`` names the suite and
    split the episode belongs to (``"v1/test"``; empty outside a suite). The episode's
    start and goal are drawn by the environment from ``seed``, so every agent meets the
    same task, unless ``task`` fixes them (a frozen task of a suite file): then ``seed``
    is the terrain's seed and ``task`` holds the reset options :data:`TASK_KEYS`
    (``start`` (x, y, yaw), ``goal`` (x, y), ``terrain_sha256``: the env refuses a
    terrain that does not hash to it).
    """

    agent: str
    seed: int
    difficulty: str = "medium"
    perception: str = "ground_truth"
    env: dict[str, Any] = field(default_factory=dict)
    agent_options: dict[str, Any] = field(default_factory=dict)
    suite: str = ""
    task: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.suite and not _NAME.match(self.suite.replace("/", "_")):
            raise ValueError(f"suite must be a plain name, got {self.suite!r}")
        for name in ("agent", "difficulty", "perception"):
            if not _NAME.match(str(getattr(self, name))):
                raise ValueError(f"{name} must be a plain name, got {getattr(self, name)!r}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        for name in ("env", "agent_options", "task"):
            if not isinstance(getattr(self, name), dict):
                raise ValueError(f"{name} must be a dict, got {getattr(self, name)!r}")
        if self.task and set(self.task) != set(TASK_KEYS):
            raise ValueError(f"task must hold exactly {list(TASK_KEYS)}, got "
                             f"{sorted(self.task, key=str)}")
        own = sorted(set(self.env) & set(SPEC_SETTINGS))
        if own:
            raise ValueError(f"env sets {own}: the spec's own settings (marstta bench "
                             f"{', '.join('--' + n for n in own)}), not env overrides")
        json.dumps(self.env)  # settings must be JSON, so that results can be stored
        json.dumps(self.agent_options)
        json.dumps(self.task)

    def reset_options(self) -> dict[str, Any] | None:
        """The ``reset(options=...)`` of the episode: the frozen task on the terrain of
        ``seed``, or None (the env draws the task)."""
        return {"terrain_seed": self.seed, **self.task} if self.task else None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def key(self) -> str:
        """File-name-safe unique name of the episode (settings hashed in)."""
        named = {"env": self.env, "agent": self.agent_options}
        if self.suite:  # outside a suite the keys stay those of earlier versions
            named["suite"] = self.suite
        if self.task:
            named["task"] = self.task
        settings = json.dumps(named, sort_keys=True)
        digest = hashlib.sha1(settings.encode()).hexdigest()[:8]
        return f"{self.agent}__{self.difficulty}__{self.perception}__s{self.seed:06d}__{digest}"


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"100:150"`` (half-open range), ``"1,5,9"`` or a mix ``"1,10:13"``;
    at most :data:`MAX_SEEDS` of them."""
    ranges: list[range] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            a, _, b = part.partition(":")
            lo = int(a)
            hi = int(b) if b else lo + 1
            if hi <= lo or (not b and ":" in part):
                raise ValueError
        except ValueError:
            raise ValueError(f"bad seeds {text!r}: use 'A:B' (A < B), 'A,B,C' or a mix") from None
        ranges.append(range(lo, hi))
    if not ranges or min(r.start for r in ranges) < 0:
        raise ValueError(f"bad seeds {text!r}: need at least one seed, all >= 0")
    if sum(len(r) for r in ranges) > MAX_SEEDS:
        raise ValueError(f"bad seeds {text!r}: more than {MAX_SEEDS} seeds")
    return sorted({s for r in ranges for s in r})


def make_specs(agents: list[str], seeds: list[int], **common: Any) -> list[EpisodeSpec]:
    """Every (agent, seed) pair with the same settings, agents varying fastest."""
    return [EpisodeSpec(agent=a, seed=s, **common) for s in seeds for a in agents]
