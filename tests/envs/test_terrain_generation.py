"""Procedural terrains: determinism, class fractions, the geometry of each class."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.cli import main
from marstta.core.classes import TerrainClass
from marstta.envs import Terrain, generate_terrain, terrain_texture
from marstta.envs.terrain.generation import DIFFICULTIES, rock_area_fraction, terrain_params
from marstta.tta import TTAParams, terrain_features
from marstta.viz.terrain_preview import preview_image


@pytest.fixture(scope="module")
def terrains():
    """One 10 m terrain per preset (0.02 m cells, the paper's resolution)."""
    return {d: generate_terrain(11, size_m=10.0, difficulty=d)
            for d in ("easy", "medium", "hard", "sand_field")}


def test_same_seed_same_bytes_different_seed_differs():
    a = generate_terrain(5, size_m=8.0, difficulty="hard")
    b = generate_terrain(5, size_m=8.0, difficulty="hard")
    c = generate_terrain(6, size_m=8.0, difficulty="hard")
    assert a.height.tobytes() == b.height.tobytes() and a.labels.tobytes() == b.labels.tobytes()
    assert a.metadata == b.metadata and a.params == b.params
    assert a.height.tobytes() != c.height.tobytes()
    assert (a.labels != c.labels).mean() > 0.05


def test_overriding_one_class_keeps_the_others_draws():
    a = generate_terrain(5, size_m=8.0, sand_fraction=0.0, bedrock_fraction=0.0)
    b = generate_terrain(5, size_m=8.0, sand_fraction=0.0, bedrock_fraction=0.0, rock_k=0.15)
    assert a.metadata["craters"] == b.metadata["craters"]
    assert len(b.metadata["rocks"]) > len(a.metadata["rocks"])


@pytest.mark.parametrize("difficulty", ["easy", "medium", "hard", "sand_field"])
def test_sand_is_smooth_and_gentle_for_the_geometry(terrains, difficulty):
    """The paper's point: geometry alone rates sand as good ground."""
    t = terrains[difficulty]
    params = TTAParams()
    f = terrain_features(t.height, t.resolution, params=params)
    sand = t.labels == TerrainClass.SAND
    assert sand.mean() > 0.02
    judged = sand & f.valid
    # only windows cut by the map border lack enough known cells
    border = np.zeros_like(sand)
    half = params.window_cells(t.resolution) // 2
    border[:half, :] = border[-half:, :] = border[:, :half] = border[:, -half:] = True
    assert not (sand & ~f.valid & ~border).any()
    assert judged.sum() > 0.9 * sand.sum()
    assert f.slope_deg[judged].max() < params.slope_threshold_deg
    assert f.roughness_m[judged].max() < params.roughness_threshold_m
    assert f.step_m[judged].max() < params.height_threshold_m
    # ... while the rocks stand out
    rock = (t.labels == TerrainClass.ROCK) & f.valid
    if rock.any():
        assert f.step_m[rock].max() > params.height_threshold_m


def test_sand_stays_smooth_at_the_physics_resolution():
    t = generate_terrain(4, size_m=20.0, resolution=0.05, difficulty="medium")
    f = terrain_features(t.height, t.resolution)
    sand = (t.labels == TerrainClass.SAND) & f.valid
    assert sand.sum() > 0.05 * t.labels.size
    assert f.slope_deg[sand].max() < 10.0 and f.roughness_m[sand].max() < 0.03


@pytest.mark.parametrize("difficulty", ["medium", "hard"])
def test_every_rock_is_taller_than_the_height_threshold(terrains, difficulty):
    t = terrains[difficulty]
    rocks = np.asarray(t.metadata["rocks"])
    assert rocks.shape[0] > 0
    res = t.resolution
    yy, xx = np.meshgrid((np.arange(t.shape[0]) + 0.5) * res, (np.arange(t.shape[1]) + 0.5) * res,
                         indexing="ij")
    rock_cells = t.labels == TerrainClass.ROCK
    for x, y, d, h in rocks:  # per-rock check in the test only: a brute-force reference
        r = np.hypot(xx - x, yy - y)
        body = rock_cells & (r < 0.5 * d)
        ring = (r > 0.75 * d) & (r < 0.75 * d + 0.1) & ~rock_cells
        assert body.any() and ring.any()
        assert t.height[body].max() - np.median(t.height[ring]) > 0.15
        assert h >= 0.15


def test_requested_fractions_are_met():
    t = generate_terrain(2, size_m=20.0, sand_fraction=0.12, bedrock_fraction=0.08)
    got = t.metadata["class_fractions"]
    assert got == t.class_fractions()
    assert got["sand"] == pytest.approx(0.12, abs=0.005)  # exact quantile, nothing covers sand
    assert got["bedrock"] == pytest.approx(0.08, abs=0.015)  # minus rocks, tracks, pits on it
    fr = [generate_terrain(s, size_m=20.0, sand_fraction=0.0, bedrock_fraction=0.0)
          .metadata["class_fractions"]["rock"] for s in range(3)]
    medium = DIFFICULTIES["medium"]
    want = rock_area_fraction(medium.rock_k, medium.rock_diameter_m)
    assert t.metadata["requested_fractions"]["rock"] == pytest.approx(want)
    assert np.mean(fr) == pytest.approx(want, rel=0.3)
    none = generate_terrain(2, size_m=8.0, sand_fraction=0.0, bedrock_fraction=0.0, rock_k=0.0,
                            ridge_density=0.0, trace_density=0.0, hole_density=0.0)
    assert (none.labels == TerrainClass.SOIL).all()


def test_difficulty_orders_the_hazards(terrains):
    rock = [terrains[d].class_fractions()["rock"] for d in ("easy", "medium", "hard")]
    assert rock[0] < rock[1] < rock[2]
    slopes = [np.nanmedian(terrain_features(terrains[d].height, 0.02).slope_deg)
              for d in ("easy", "medium", "hard")]
    assert slopes[0] < slopes[1] < slopes[2]


def test_ridges_are_labelled_where_steep():
    t = generate_terrain(1, size_m=20.0, resolution=0.04, ridge_density=8.0, sand_fraction=0.0)
    ridge = t.labels == TerrainClass.RIDGE
    assert ridge.mean() > 0.02
    gy, gx = np.gradient(t.height.astype(np.float64), t.resolution)
    slope_deg = np.degrees(np.arctan(np.hypot(gx, gy)))
    assert np.median(slope_deg[ridge]) > 10.0
    assert np.median(slope_deg[ridge]) > 2 * np.median(slope_deg[t.labels == TerrainClass.SOIL])


def test_traces_and_holes_are_shallow_depressions():
    t = generate_terrain(3, size_m=20.0, trace_density=10.0, hole_density=20.0, rock_k=0.0,
                         sand_fraction=0.0, bedrock_fraction=0.0, ridge_density=0.0)
    for cls in (TerrainClass.TRACE, TerrainClass.HOLE):
        assert (t.labels == cls).any()
    assert 0.0 < (t.labels == TerrainClass.HOLE).mean() < 0.01


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"difficulty": "insane"}, "difficulty"),
        ({"sand_fraction": 1.5}, "sand_fraction"),
        ({"rock_k": -0.1}, "rock_k"),
        ({"crater_diameter_m": (2.0, 1.0)}, "crater_diameter_m"),
        ({"crater_diameter_m": 3.0}, "crater_diameter_m"),
        ({"no_such_parameter": 1}, "unknown terrain parameters"),
        ({"size_m": 0.1}, "16 cells"),
        ({"resolution": -0.02}, "resolution"),
        ({"dune_amplitude_m": 1.0}, "10 deg"),
    ],
)
def test_bad_arguments_raise_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        generate_terrain(0, **{"size_m": 8.0, **kwargs})


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_bad_seed(seed):
    with pytest.raises(ValueError, match="seed"):
        generate_terrain(seed, size_m=8.0)


def test_presets_are_valid_and_overridable():
    p = terrain_params("hard", rock_k=0.2)
    assert p.rock_k == 0.2 and p.sand_fraction == terrain_params("hard").sand_fraction


def test_texture_has_class_statistics_that_overlap(terrains):
    t = terrains["medium"]
    tex = terrain_texture(t)
    assert tex.dtype == np.uint8 and tex.shape == (*t.shape, 3)
    assert tex.tobytes() == terrain_texture(t).tobytes()
    assert tex.tobytes() != terrain_texture(t, seed=99).tobytes()
    lum = tex.astype(np.float64).mean(-1)
    soil, sand = lum[t.labels == TerrainClass.SOIL], lum[t.labels == TerrainClass.SAND]
    rock = lum[t.labels == TerrainClass.ROCK]
    assert sand.mean() > soil.mean() > rock.mean()  # sand lighter, rocks dark
    assert soil.std() > 3 and sand.std() > 3  # textured, not flat colours
    assert np.percentile(sand, 5) < np.percentile(soil, 95)  # the classes overlap
    coarse = terrain_texture(t, texel_size_m=0.04)
    assert coarse.shape == (t.shape[0] // 2, t.shape[1] // 2, 3)
    with pytest.raises(ValueError, match="texel_size_m"):
        terrain_texture(t, texel_size_m=0.0)


def test_preview_and_cli(tmp_path, terrains):
    img = preview_image(terrains["hard"])
    assert img.shape == (*terrains["hard"].shape, 3) and 0 <= img.min() and img.max() <= 1
    out, png = tmp_path / "t.npz", tmp_path / "t.png"
    assert main(["terrain", "--seed", "3", "--difficulty", "hard", "--size", "8",
                 "--out", str(out), "--png", str(png), "--set", "rock_k=0.1"]) == 0
    t = Terrain.load(out)
    assert t.seed == 3 and t.params["difficulty"] == "hard" and t.params["rock_k"] == 0.1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["terrain", "--difficulty", "nope", "--size", "8", "--out", str(out)]) == 2
