"""The replay fields of an episode record (marstta.bench.trace): decimated plans keep
their ends and cusps, packed maps round-trip, a damaged one is refused."""

import numpy as np
import pytest

from marstta.bench.trace import decimate_path, pack_uint8, unpack_uint8


def test_decimated_path_keeps_ends_and_cusps():
    forward = np.c_[np.linspace(0.0, 5.0, 51), np.zeros(51), np.zeros(51)]
    back = np.c_[np.linspace(5.0, 3.0, 21)[1:], np.linspace(0.0, 1.0, 21)[1:], np.zeros(20)]
    path = np.vstack([forward, back])  # drives to x = 5, then reverses (heading kept)
    kept = decimate_path(path, spacing_m=0.5)
    assert len(kept) < len(path) / 3
    assert (kept[0] == path[0]).all() and (kept[-1] == path[-1]).all()
    assert any((k == path[50]).all() for k in kept)  # the cusp
    step = np.hypot(*np.diff(path[:, :2], axis=0).T).max()
    assert np.hypot(*np.diff(kept[:, :2], axis=0).T).max() <= 0.5 + step


def test_packed_maps_round_trip_and_damage_is_refused():
    a = np.arange(12, dtype=np.uint8).reshape(3, 4)
    assert (unpack_uint8(pack_uint8(a), (3, 4)) == a).all()
    with pytest.raises(ValueError, match="not 4 x 4"):
        unpack_uint8(pack_uint8(a), (4, 4))
    with pytest.raises(ValueError, match="not a packed uint8 map"):
        unpack_uint8("%%%", (3, 4))


def test_perceived_map_marks_unseen_cells_and_keeps_labels():
    from marstta.bench.trace import UNKNOWN_COST_CODE, perceived_map
    from marstta.core.grid import GridMap

    elevation = np.zeros((8, 8))
    elevation[:, 4:] = np.nan  # never seen: the analysis gives such cells a cost anyway
    grid = GridMap.from_layers(0.1, (1.0, 2.0), elevation=elevation, cost=np.full((8, 8), 0.5),
                               label=np.full((8, 8), 7, np.uint8))
    stored = perceived_map(grid)  # every 2nd cell: 0.2 m
    assert stored["shape"] == [4, 4] and stored["resolution"] == pytest.approx(0.2)
    code = unpack_uint8(stored["cost"], (4, 4))
    assert (code[:, :2] == 127).all() and (code[:, 2:] == UNKNOWN_COST_CODE).all()
    assert (unpack_uint8(stored["label"], (4, 4)) == 7).all()
