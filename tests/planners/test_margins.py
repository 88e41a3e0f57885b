"""Planning margins: the edge band, the clearance band and its decay, the planning rover."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.core.rover import RoverSpec
from marstta.planners.margins import PlanningMargins, clearance_cost, edge_band

RES = 0.05
ROVER = RoverSpec()


def test_the_clearance_band_follows_the_distance_from_the_rovers_side():
    cost = np.zeros((41, 201), np.float32)
    cost[:, :20] = 1.0  # a wall along the left edge, columns 0-19
    m = PlanningMargins()
    out = clearance_cost(cost, RES, ROVER, m)
    half = ROVER.width_m / 2
    # analytic: centre in column c is (c - 19) cells from the wall, its side that less half
    for c in range(20, 201):
        d = (c - 19) * RES - half
        if d < m.clearance_m - 1e-9:
            want = m.clearance_cost
        elif d < m.clearance_m + m.decay_m - 1e-9:
            want = m.decay_cost * (1 - (d - m.clearance_m) / m.decay_m)
        else:
            want = 0.0
        assert out[20, c] == pytest.approx(want, abs=1e-5), c
    assert (out[:, :20] == 1.0).all()  # impassable stays impassable
    assert (out < 1.0).sum() == (cost < 1.0).sum()  # and nothing new becomes impassable


def test_the_band_never_lowers_a_cost_and_an_empty_map_is_unchanged():
    rng = np.random.default_rng(0)
    cost = rng.uniform(0, 1, (60, 60)).astype(np.float32)
    cost[20:25, 30:35] = 1.0
    out = clearance_cost(cost, RES, ROVER, PlanningMargins())
    assert (out >= cost).all()
    free = rng.uniform(0, 0.9, (30, 30)).astype(np.float32)
    np.testing.assert_array_equal(clearance_cost(free, RES, ROVER, PlanningMargins()), free)


def test_the_edge_band_keeps_the_centre_inside_the_margin():
    cost = np.zeros((100, 120), np.float32)
    out = edge_band(cost, RES, margin_m=1.0, rover=ROVER)
    band = int(np.ceil((1.0 - ROVER.width_m / 2) / RES - 1e-9))
    assert (out[:band] == 1).all() and (out[-band:] == 1).all()
    assert (out[:, :band] == 1).all() and (out[:, -band:] == 1).all()
    assert (out[band:-band, band:-band] == 0).all()


def test_the_planning_rover_turns_wider_by_the_reserve():
    assert PlanningMargins(steer_reserve=0.2).planning_rover(ROVER).min_turn_radius_m == (
        pytest.approx(ROVER.min_turn_radius_m / 0.8))
    assert PlanningMargins(steer_reserve=0.0).planning_rover(ROVER) == ROVER


@pytest.mark.parametrize("field,value", [("steer_reserve", 1.0), ("clearance_m", -0.1),
                                         ("clearance_cost", 1.0), ("decay_m", float("nan")),
                                         ("decay_cost", -0.5)])
def test_bad_margins_are_refused(field, value):
    with pytest.raises(ValueError, match=field):
        PlanningMargins(**{field: value})
