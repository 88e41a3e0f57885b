"""The Terrain object: validation, lookups, resampling, files."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marstta.core.classes import NUM_CLASSES, TerrainClass
from marstta.envs import Terrain


def _random_terrain(rows=40, cols=30, res=0.1, seed=0, origin=(1.0, -2.0)) -> Terrain:
    rng = np.random.default_rng(seed)
    return Terrain(height=rng.normal(size=(rows, cols)), labels=rng.integers(0, 9, (rows, cols)),
                   resolution=res, origin=origin, seed=seed, params={"a": [1, 2]},
                   metadata={"note": "x"})


def test_arrays_are_converted_copied_and_read_only():
    h = np.zeros((4, 5))
    lab = np.zeros((4, 5), dtype=np.int64)
    t = Terrain(height=h, labels=lab, resolution=0.5)
    assert t.height.dtype == np.float32 and t.labels.dtype == np.uint8
    assert t.shape == (4, 5) and t.size_m == (2.5, 2.0)
    h[0, 0] = 7.0
    assert t.height[0, 0] == 0.0
    with pytest.raises(ValueError):
        t.height[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"height": np.zeros((3, 3)), "labels": np.zeros((3, 4), np.uint8)}, "shape"),
        ({"height": np.full((3, 3), np.nan), "labels": np.zeros((3, 3), np.uint8)}, "finite"),
        ({"height": np.full((3, 3), 1e39), "labels": np.zeros((3, 3), np.uint8)}, "finite"),
        ({"height": np.zeros((3, 3)), "labels": np.full((3, 3), 9, np.uint8)}, "unknown class"),
        ({"height": np.zeros((3, 3)), "labels": np.full((3, 3), 255, np.uint8)},
         "unknown class"),
        ({"height": np.zeros((3, 3)), "labels": np.zeros((3, 3), np.uint8), "resolution": 0.0},
         "resolution"),
        ({"height": np.zeros(3), "labels": np.zeros(3, np.uint8)}, "2-D"),
        ({"height": np.zeros((3, 3)), "labels": np.zeros((3, 3), np.uint8),
          "params": {"x": object()}}, "JSON"),
    ],
)
def test_bad_construction_names_the_problem(kwargs, message):
    kwargs.setdefault("resolution", 0.1)
    with pytest.raises(ValueError, match=message):
        Terrain(**kwargs)


def test_height_at_is_exact_on_a_plane_and_hits_cell_centres():
    rows, cols, res, origin = 20, 30, 0.25, (-3.0, 2.0)
    yy, xx = np.meshgrid(origin[1] + (np.arange(rows) + 0.5) * res,
                         origin[0] + (np.arange(cols) + 0.5) * res, indexing="ij")
    t = Terrain(height=0.3 * xx - 0.2 * yy + 1.0, labels=np.zeros((rows, cols), np.uint8),
                resolution=res, origin=origin)
    rng = np.random.default_rng(1)
    # inside the hull of the cell centres bilinear interpolation of a plane is exact
    pts = np.column_stack([rng.uniform(xx.min(), xx.max(), 200),
                           rng.uniform(yy.min(), yy.max(), 200)])
    np.testing.assert_allclose(t.height_at(pts), 0.3 * pts[:, 0] - 0.2 * pts[:, 1] + 1.0,
                               atol=1e-5)
    np.testing.assert_allclose(t.height_at(np.stack([xx, yy], -1)), t.height, atol=1e-6)
    assert t.height_at(np.zeros((2, 3, 2)) + [0.0, 5.0]).shape == (2, 3)


def test_label_at_and_out_of_map_points():
    t = _random_terrain()
    x0, y0 = t.origin
    pts = np.array([[x0 + 0.05, y0 + 0.05], [x0 + 2.95, y0 + 3.95], [x0 + 3.0, y0 + 4.0]])
    np.testing.assert_array_equal(t.label_at(pts), [t.labels[0, 0], t.labels[39, 29],
                                                    t.labels[39, 29]])
    for bad in ([x0 - 0.01, y0], [x0, y0 + 4.01], [np.nan, 0.0]):
        with pytest.raises(ValueError, match="outside the map|non-finite"):
            t.height_at(np.array(bad))
        with pytest.raises(ValueError):
            t.label_at(np.array(bad))
    with pytest.raises(ValueError, match="shape"):
        t.height_at(np.zeros((4, 3)))


def test_resample_integer_factor_is_block_mean_and_majority():
    rng = np.random.default_rng(2)
    h = rng.normal(size=(12, 18))
    lab = rng.integers(0, 3, (12, 18)).astype(np.uint8)
    t = Terrain(height=h, labels=lab, resolution=0.02)
    c = t.resample(0.06)
    assert c.shape == (4, 6) and c.resolution == pytest.approx(0.06)
    blocks = h.astype(np.float32).astype(np.float64).reshape(4, 3, 6, 3)
    np.testing.assert_allclose(c.height, blocks.mean(axis=(1, 3)), atol=1e-6)
    lb = lab.reshape(4, 3, 6, 3).transpose(0, 2, 1, 3).reshape(4, 6, 9)
    counts = np.stack([(lb == k).sum(-1) for k in range(3)], -1)
    np.testing.assert_array_equal(c.labels, counts.argmax(-1))  # argmax: ties to lower id
    assert c.metadata["resampled_from_resolution"] == pytest.approx(0.02)


@settings(max_examples=25, deadline=None)
@given(st.integers(10, 60), st.integers(10, 60),
       st.sampled_from([1.5, 2.0, 2.5, 3.0, 4.0, 7.0]), st.integers(0, 10**6))
def test_resample_preserves_mean_height_and_a_dominant_label(rows, cols, ratio, seed):
    rng = np.random.default_rng(seed)
    h = rng.normal(size=(rows, cols))
    n_r, n_c = int(rows // ratio), int(cols // ratio)
    if n_r < 1 or n_c < 1:
        return
    # crop to a whole number of coarse cells, so both grids cover the same area
    rows2, cols2 = int(round(n_r * ratio)), int(round(n_c * ratio))
    if not (np.isclose(rows2, n_r * ratio) and np.isclose(cols2, n_c * ratio)):
        return
    split = cols2 // 2  # sand on the left, rock on the right
    lab = np.full((rows2, cols2), TerrainClass.SAND, np.uint8)
    lab[:, split:] = TerrainClass.ROCK
    t = Terrain(height=h[:rows2, :cols2], labels=lab, resolution=0.02)
    c = t.resample(0.02 * ratio)
    assert c.shape == (n_r, n_c)
    assert c.height.mean() == pytest.approx(t.height.astype(np.float64).mean(), abs=1e-5)
    assert c.height.min() >= t.height.min() - 1e-5 and c.height.max() <= t.height.max() + 1e-5
    lo = np.arange(n_c) * ratio  # fine-column span of each coarse column
    left, right = lo + ratio <= split + 1e-9, lo >= split - 1e-9
    assert (c.labels[:, left] == TerrainClass.SAND).all()
    assert (c.labels[:, right] == TerrainClass.ROCK).all()
    mixed = ~(left | right)  # the straddling column: the larger area wins, a tie the lower id
    share = (split - lo[mixed]) / ratio
    expect = np.where(share > 0.5 + 1e-9, TerrainClass.SAND, TerrainClass.ROCK)
    np.testing.assert_array_equal(c.labels[0, mixed], expect)


def test_resample_rejects_finer_or_too_coarse():
    t = _random_terrain()
    with pytest.raises(ValueError, match="finer"):
        t.resample(0.05)
    with pytest.raises(ValueError, match="larger"):
        t.resample(10.0)
    with pytest.raises(ValueError, match="resolution"):
        t.resample(-1)


def test_save_load_round_trip_is_exact(tmp_path):
    t = _random_terrain()
    path = tmp_path / "t.npz"
    t.save(path)
    u = Terrain.load(path)
    assert u.height.tobytes() == t.height.tobytes()
    assert u.labels.tobytes() == t.labels.tobytes()
    assert (u.resolution, u.origin, u.seed) == (t.resolution, t.origin, t.seed)
    assert u.params == t.params and u.metadata == t.metadata
    with np.load(path, allow_pickle=False) as npz:  # no object arrays inside
        assert all(npz[k].dtype != object for k in npz.files)


def _rewrite(path, out, **replace):
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays.update(replace)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    np.savez(out, **arrays)


def test_corrupt_and_tampered_files_give_clear_errors(tmp_path):
    t = _random_terrain()
    good = tmp_path / "good.npz"
    t.save(good)
    data = good.read_bytes()
    cases = {}
    (tmp_path / "trunc.npz").write_bytes(data[: len(data) // 2])
    cases["trunc.npz"] = "corrupt|truncated"
    (tmp_path / "junk.npz").write_bytes(b"not a terrain at all")
    cases["junk.npz"] = "corrupt|truncated"
    h = t.height.copy()
    h[3, 4] += 0.5
    _rewrite(good, tmp_path / "tamper.npz", height=h)
    cases["tamper.npz"] = "SHA-256"
    _rewrite(good, tmp_path / "nolabels.npz", labels=None)
    cases["nolabels.npz"] = "lacks"
    doc = json.loads(np.load(good)["meta"].tobytes())
    doc["format_version"] = 99
    _rewrite(good, tmp_path / "version.npz",
             meta=np.frombuffer(json.dumps(doc).encode(), np.uint8))
    cases["version.npz"] = "format version"
    _rewrite(good, tmp_path / "badjson.npz", meta=np.frombuffer(b"{oops", np.uint8))
    cases["badjson.npz"] = "JSON"
    _rewrite(good, tmp_path / "dtype.npz", height=t.height.astype(np.float64))
    cases["dtype.npz"] = "float32"
    labels = t.labels.copy()
    labels[0, 0] = 77
    _rewrite(good, tmp_path / "labels.npz", labels=labels)
    cases["labels.npz"] = "unknown class"
    for name, message in cases.items():
        with pytest.raises(ValueError, match=message):
            Terrain.load(tmp_path / name)
    with pytest.raises(ValueError, match="does not exist"):
        Terrain.load(tmp_path / "missing.npz")
    # a flipped byte inside the compressed data is caught too
    broken = bytearray(data)
    broken[len(broken) // 3] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(broken))
    with pytest.raises(ValueError):
        Terrain.load(tmp_path / "flip.npz")
    assert zipfile.is_zipfile(good)


def test_class_fractions_sum_to_one():
    t = _random_terrain()
    f = t.class_fractions()
    assert len(f) == NUM_CLASSES and sum(f.values()) == pytest.approx(1.0)
    assert f["sand"] == pytest.approx((t.labels == TerrainClass.SAND).mean())
