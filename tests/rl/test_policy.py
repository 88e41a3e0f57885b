"""The features extractor: shapes, what it reads, bad observation spaces."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from marstta.rl.policy import STATE_FEATURES, MarsTTAExtractor, goal_features
from marstta.rl.policy_io import observation_space


def _batch(rng: np.random.Generator, n: int, b: int = 4) -> dict[str, torch.Tensor]:
    return {"state": torch.as_tensor(rng.normal(size=(b, 13)), dtype=torch.float32),
            "goal": torch.as_tensor(rng.normal(size=(b, 3)), dtype=torch.float32),
            "local_map": torch.as_tensor(rng.uniform(-0.5, 1, size=(b, 2, n, n)),
                                         dtype=torch.float32)}


@pytest.mark.parametrize("n", [16, 32, 48])
def test_output_width_is_the_two_branches(n):
    ext = MarsTTAExtractor(observation_space(n), map_features=40, vector_features=24)
    out = ext(_batch(np.random.default_rng(0), n))
    assert out.shape == (4, 64) and ext.features_dim == 64
    assert torch.isfinite(out).all()


def test_wide_map_gets_a_branch_of_its_own():
    """With a ``wide_map`` the output is ``2 * map_features + vector_features`` wide, the
    wide branch's features between the local map's and the vector's."""
    ext = MarsTTAExtractor(observation_space(32, wide_map_cells=24), map_features=40,
                           vector_features=24)
    rng = np.random.default_rng(1)
    obs = {**_batch(rng, 32), "wide_map": torch.as_tensor(
        rng.uniform(-0.5, 1, size=(4, 2, 24, 24)), dtype=torch.float32)}
    out = ext(obs)
    assert out.shape == (4, 104) and ext.features_dim == 104
    other = {**obs, "wide_map": obs["wide_map"].flip(-1)}
    changed = (ext(other) != out).any(dim=0)
    assert changed[40:80].any() and not changed[:40].any() and not changed[80:].any()
    with pytest.raises(ValueError, match="wide_map"):
        MarsTTAExtractor(observation_space(32, wide_map_cells=4))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_absolute_position_and_heading_are_ignored(seed):
    rng = np.random.default_rng(seed)
    torch.manual_seed(0)
    ext = MarsTTAExtractor(observation_space(16))
    obs = _batch(rng, 16)
    moved = {k: v.clone() for k, v in obs.items()}
    unread = [i for i in range(13) if i not in STATE_FEATURES]
    moved["state"][:, unread] = torch.as_tensor(rng.normal(scale=50, size=(4, len(unread))),
                                                dtype=torch.float32)
    assert torch.equal(ext(obs), ext(moved))
    # a read feature does change the output
    moved["state"][:, STATE_FEATURES[0]] += 3.0
    assert not torch.equal(ext(obs), ext(moved))


def test_goal_is_read_as_bearing_and_distance():
    goal = torch.tensor([[3.0, 4.0, 5.0], [0.0, -2.0, 2.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(goal_features(goal, 10.0).numpy(),
                               [[0.6, 0.8, 0.5], [0.0, -1.0, 0.2], [0.0, 0.0, 0.0]], atol=1e-6)
    torch.manual_seed(0)
    ext = MarsTTAExtractor(observation_space(16), distance_scale_m=10.0)
    obs = _batch(np.random.default_rng(2), 16)
    far = {k: v.clone() for k, v in obs.items()}
    far["goal"][:, 2] += 100.0  # the redundant distance entry is not read
    assert torch.equal(ext(obs), ext(far))
    far["goal"][:, :2] *= 2.0  # same bearing, twice as far
    assert not torch.equal(ext(obs), ext(far))


def test_elevation_is_clipped_and_cost_is_not():
    torch.manual_seed(0)
    ext = MarsTTAExtractor(observation_space(16), elevation_clip_m=0.5)
    obs = _batch(np.random.default_rng(1), 16)
    high, higher = ({k: v.clone() for k, v in obs.items()} for _ in range(2))
    high["local_map"][:, 0] = 0.5
    higher["local_map"][:, 0] = 7.0
    assert torch.equal(ext(high), ext(higher))
    higher["local_map"][:, 1] = 0.0
    assert not torch.equal(ext(high), ext(higher))


def test_bad_observation_spaces_are_named():
    box = spaces.Box(-1, 1, (13,))
    with pytest.raises(ValueError, match="Dict"):
        MarsTTAExtractor(box)
    full = observation_space(32).spaces
    with pytest.raises(ValueError, match="goal"):
        MarsTTAExtractor(spaces.Dict({k: v for k, v in full.items() if k != "goal"}))
    with pytest.raises(ValueError, match="local_map"):
        MarsTTAExtractor(spaces.Dict({**full, "local_map": spaces.Box(0, 1, (3, 32, 32))}))
    with pytest.raises(ValueError, match="state"):
        MarsTTAExtractor(spaces.Dict({**full, "state": spaces.Box(0, 1, (12,))}))
    with pytest.raises(ValueError, match="map_features"):
        MarsTTAExtractor(observation_space(32), map_features=0)
    with pytest.raises(ValueError, match="elevation_clip_m"):
        MarsTTAExtractor(observation_space(32), elevation_clip_m=float("nan"))
    with pytest.raises(ValueError, match="distance_scale_m"):
        MarsTTAExtractor(observation_space(32), distance_scale_m=0.0)
