"""gep_cost: the impassability rules of Table 3 and eq 11, eq 12 and the semantic layer."""

import numpy as np
import pytest

from marstta.tta import (
    MAX_PASSABLE_COST,
    UNKNOWN_LABEL,
    TerrainClass,
    TTAParams,
    gep_cost,
    terrain_features,
)


def plane(slope_deg, n=60, res=0.02):
    y, x = np.mgrid[0:n, 0:n] * res
    return np.tan(np.radians(slope_deg)) * x


def centre(a):
    return a[a.shape[0] // 2, a.shape[1] // 2]


def test_sand_on_flat_ground_needs_labels_to_be_seen():
    f = terrain_features(np.zeros((60, 60)), 0.02, 15)
    labels = np.full((60, 60), TerrainClass.SAND, np.uint8)
    assert centre(gep_cost(f)) == 0.0  # geometry only: perfect ground
    assert centre(gep_cost(f, labels)) == 1.0  # GEP: sand is impassable


def test_steep_plane_is_impassable_and_gentle_plane_is_not():
    steep = gep_cost(terrain_features(plane(12.0), 0.02, 15))
    gentle = gep_cost(terrain_features(plane(6.0), 0.02, 15))
    assert centre(steep) == 1.0
    assert 0.0 < centre(gentle) < 1.0


def test_attitude_check_flips_a_cell_near_the_threshold():
    f = terrain_features(plane(9.9), 0.02, 15)
    assert centre(gep_cost(f)) < 1.0
    assert centre(gep_cost(f, attitude=(6.0, 0.0))) == 1.0  # 6 + 9.9 > 15
    assert centre(gep_cost(f, attitude=(0.0, -6.0))) == 1.0  # roll, either sign
    assert centre(gep_cost(f, attitude=(4.0, 4.0))) < 1.0  # 13.9 < 15


def test_equation_12_value():
    p = TTAParams()
    slope = 5.0
    f = terrain_features(plane(slope), 0.02, 15)
    labels = np.full((60, 60), TerrainClass.BEDROCK, np.uint8)
    c = centre(gep_cost(f, labels, p))
    step = centre(f.step_m)
    expected = (p.weight_slope * slope / p.slope_threshold_deg
                + p.weight_step * step / p.height_threshold_m
                + p.weight_semantic * p.semantic_cost[TerrainClass.BEDROCK])
    assert c == pytest.approx(expected, rel=1e-5)


def test_thresholds_for_step_and_roughness():
    z = np.zeros((60, 60))
    z[30, 30] = 0.2  # a 20 cm spike: step above 15 cm
    assert centre(gep_cost(terrain_features(z, 0.02, 15))) == 1.0
    rng = np.random.default_rng(0)
    rough = rng.normal(0.0, 0.05, (60, 60))  # 5 cm noise: rough
    p = TTAParams(height_threshold_m=10.0, slope_threshold_deg=89.0)
    f = terrain_features(rough, 0.02, 15)
    assert centre(f.roughness_m) > p.roughness_threshold_m
    assert centre(gep_cost(f, params=p)) == 1.0


def test_range_unknown_and_unlabelled_cells():
    rng = np.random.default_rng(2)
    z = np.cumsum(rng.normal(0, 0.002, (80, 80)), axis=1)
    z[20:40, 20:40] = np.nan
    labels = rng.integers(0, 9, (80, 80)).astype(np.uint8)
    labels[:, :10] = UNKNOWN_LABEL
    p = TTAParams(unknown_cost=0.3)
    f = terrain_features(z, 0.02, 5, p)
    cost = gep_cost(f, labels, p)
    assert cost.dtype == np.float32 and cost.shape == z.shape
    assert ((cost >= 0) & (cost <= 1)).all()
    passable = cost < 1
    assert (cost[passable] <= MAX_PASSABLE_COST).all()
    hole = ~f.valid
    sem = np.asarray(p.semantic_cost)[np.minimum(labels, 8)]
    # unknown geometry: unknown_cost, unless the class forbids the cell
    np.testing.assert_array_equal(cost[hole & (sem < 1)], np.float32(0.3))
    np.testing.assert_array_equal(cost[hole & (sem >= 1) & (labels != UNKNOWN_LABEL)], 1.0)
    impassable_class = np.isin(labels, [TerrainClass.ROCK, TerrainClass.SAND, TerrainClass.RIDGE])
    assert (cost[impassable_class] == 1.0).all()


def test_unknown_class_id_and_bad_arguments_raise():
    f = terrain_features(np.zeros((20, 20)), 0.02, 5)
    bad = np.zeros((20, 20), np.uint8)
    bad[3, 4] = 9
    with pytest.raises(ValueError, match="class id 9"):
        gep_cost(f, bad)
    with pytest.raises(ValueError, match="shape"):
        gep_cost(f, np.zeros((10, 20), np.uint8))
    with pytest.raises(ValueError, match="integer"):
        gep_cost(f, np.zeros((20, 20)))
    with pytest.raises(ValueError, match="pitch"):
        gep_cost(f, attitude=(np.nan, 0.0))
    with pytest.raises(ValueError, match="TerrainFeatures"):
        gep_cost(np.zeros((20, 20)))


@pytest.mark.parametrize(
    "field,value",
    [
        ("window_m", 0.0),
        ("window_m", np.nan),
        ("weight_slope", 0.6),
        ("weight_step", -0.1),
        ("slope_threshold_deg", np.nan),
        ("height_threshold_m", -0.15),
        ("roughness_threshold_m", 0.0),
        ("unknown_cost", 1.5),
        ("min_valid_fraction", 0.0),
        ("semantic_cost", (0.0,) * 8),
    ],
)
def test_params_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        TTAParams(**{field: value})


def test_the_window_is_metres_made_odd_cells_at_each_resolution():
    p = TTAParams()
    # the paper's 25 cells at 0.02 m; the env's maps at 0.05 m and 0.1 m
    assert [p.window_cells(r) for r in (0.02, 0.05, 0.1, 1.0)] == [25, 11, 5, 3]
    assert TTAParams(window_m=0.3).window_cells(0.1) == 3
    assert TTAParams(window_m=0.7).window_cells(0.1) == 7
    f = terrain_features(np.zeros((30, 30), np.float32), 0.05, params=p)
    assert f.window == 11


def test_semantic_cost_entry_is_named():
    costs = list(TTAParams().semantic_cost)
    costs[TerrainClass.SAND] = 2.0
    with pytest.raises(ValueError, match="sand"):
        TTAParams(semantic_cost=tuple(costs))
