"""Where the labels of MarsTTA-v0's Navcam map come from: oracle, learned network, none."""

from __future__ import annotations

import numpy as np
import pytest
from test_closed_loop import sand_patch_terrain

from marstta.core.classes import UNKNOWN_LABEL, TerrainClass
from marstta.envs.config import MarsTTAConfig
from marstta.envs.mars_env import MarsTTAEnv
from marstta.tta import gep_cost

#: The rover 4 m before the sand patch (x 14-19 m, y 8-16 m), looking at it.
OPTIONS = {"start": (10.0, 12.0, 0.0), "goal": (30.0, 12.0)}


def navcam_map(classifier: str, **overrides):
    """The Navcam map after reset on the sand-patch terrain, and the true labels."""
    env = MarsTTAEnv(perception="navcam", classifier=classifier, navcam_map_px=256,
                     edge_margin_m=1.0, **overrides)
    try:
        terrain = sand_patch_terrain()
        env.reset(seed=0, options={"terrain": terrain, **OPTIONS})
        seen = env.perception
        truth = terrain.resample(seen.grid.resolution).labels
        return seen, truth
    finally:
        env.close()


@pytest.mark.parametrize("overrides, message", [
    (dict(classifier="bogus"), "classifier must be one of"),
    (dict(classifier="learned"), "needs perception='navcam'"),
    (dict(classifier="none"), "needs perception='navcam'"),
    (dict(perception="navcam", classifier_weights="x.pt"), "only used with classifier='learned'"),
])
def test_config_rejects_bad_classifier_settings(overrides, message):
    with pytest.raises(ValueError, match=message):
        MarsTTAConfig(**overrides)


def test_missing_classifier_weights_fail_when_the_env_is_made(tmp_path):
    with pytest.raises(ValueError, match="weights"):
        MarsTTAEnv(perception="navcam", classifier="learned",
                   classifier_weights=str(tmp_path / "missing.pt"))


def test_no_classifier_gives_an_unlabelled_map_costed_by_geometry_only():
    seen, _ = navcam_map("none")
    assert "label" not in seen.grid
    np.testing.assert_array_equal(seen.grid["cost"], gep_cost(seen.features, None))


def _scores(seen, truth):
    """(share of labelled measured cells whose label is the truth, share of the measured
    sand cells labelled sand)."""
    labels = seen.grid["label"]
    labelled = np.isfinite(seen.grid["elevation"]) & (labels != UNKNOWN_LABEL)
    agree = float(np.mean(labels[labelled] == truth[labelled]))
    sand = labelled & (truth == TerrainClass.SAND)
    assert sand.sum() > 200, "the sand patch must be in view"
    return agree, float(np.mean(labels[sand] == TerrainClass.SAND))


def test_oracle_labels_are_the_ground_truth():
    seen, truth = navcam_map("oracle")
    agree, sand = _scores(seen, truth)
    assert agree > 0.97 and sand > 0.95  # only cells across the patch's edge differ


def test_learned_classifier_labels_the_map_from_the_images():
    seen, truth = navcam_map("learned")
    agree, sand = _scores(seen, truth)
    assert agree > 0.9 and sand > 0.8
    # the labels drive the cost: sand (semantic cost 1) is impassable where it is seen
    assert np.mean(seen.grid["cost"][seen.grid["label"] == TerrainClass.SAND] >= 1.0) > 0.9
