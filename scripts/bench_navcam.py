"""Benchmark the Navcam stereo map against the ground truth on the medium preset.

For several rover poses (seeded) on ``assets/terrains/medium.npz`` (semantic texture
at 0.01 m texels), one 1024 x 1024 Navcam pair is rendered, matched and fused into a
fresh map at 0.05 m (the preset's resolution, so map cells coincide with terrain
cells). Per range ring from the rover (0-2, 2-5, 5-10 m):

* **RMSE** of the measured cells (count > 0) against the terrain height, and of all
  known cells after the IDW fill;
* **coverage**: the share of the *visible* cells (hit by the left camera's
  rendered depth on the terrain, the ground truth) that the map measured, and that
  it knows after the fill.

Times on one core (OpenCV and numba single-threaded): render of the pair (apart),
matching (SGBM + masks), cloud (reprojection + world transform) and map update
(RANSAC, voxels, fusion, IDW). Prints a table and writes the "navcam" section of
docs/benchmarks.md.

    python scripts/bench_navcam.py [--poses 4] [--seed 5] [--size 1024]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from benchmd import machine_line, write_section  # noqa: E402

from marstta.core.rover import RoverSpec  # noqa: E402
from marstta.envs import Terrain, build_scene, terrain_texture  # noqa: E402
from marstta.envs.navcam import NavcamParams, NavcamRenderer, set_rover_pose  # noqa: E402
from marstta.envs.navcam_mapper import NavcamMapperParams  # noqa: E402
from marstta.envs.scene import SceneSettings  # noqa: E402
from marstta.tta import MapFusion  # noqa: E402
from marstta.tta.stereo import compute_disparity, reproject, to_world  # noqa: E402

PRESET = Path(__file__).resolve().parent.parent / "assets" / "terrains" / "medium.npz"
RINGS = ((0.0, 2.0), (2.0, 5.0), (5.0, 10.0), (0.0, 5.0))  # the last: the targets' "within 5 m"
TEXEL_M = 0.01
RMSE_TARGET_M = 0.03
COVERAGE_TARGET = 0.80
TIME_TARGET_S = 0.300
PANORAMA_HEADINGS = 8
#: keep-out from the map edge for the sampled rover positions (m)
EDGE_M = 6.0


def visible_cells(frame, rig, terrain_geom: int, fusion: MapFusion) -> np.ndarray:
    """Boolean (rows, cols) mask of the map cells the left camera sees (ground truth)."""
    ground = frame.segmentation[..., 0] == terrain_geom
    pts = to_world(rig.rays()[ground] * frame.depth[ground, None].astype(np.float64),
                   frame.world_from_rover @ rig.rover_from_left)
    mask = np.zeros(fusion.grid.shape, bool)
    inside = fusion.grid.contains(pts[:, :2])
    rc = fusion.grid.world_to_cell(pts[inside, :2])
    mask[rc[:, 0], rc[:, 1]] = True
    return mask


def ring_metrics(fusion: MapFusion, truth: np.ndarray, visible: np.ndarray,
                 xy: np.ndarray) -> list[dict]:
    """Per-ring RMSE (measured, filled) and coverage (measured, filled) of one map."""
    g = fusion.grid
    rows, cols = g.shape
    centres = g.cell_to_world(np.stack(np.mgrid[0:rows, 0:cols], axis=-1))
    dist = np.hypot(centres[..., 0] - xy[0], centres[..., 1] - xy[1])
    measured = g["count"] > 0
    known = np.isfinite(g["elevation"])
    err = g["elevation"].astype(np.float64) - truth
    out = []
    for lo, hi in RINGS:
        ring = (dist >= lo) & (dist < hi)
        vis = ring & visible
        out.append({
            "measured_rmse": _rms(err[ring & measured]),
            "filled_rmse": _rms(err[ring & known]),
            "coverage": float((vis & measured).sum() / max(vis.sum(), 1)),
            "coverage_filled": float((vis & known).sum() / max(vis.sum(), 1)),
            "visible": int(vis.sum()),
        })
    return out


def _rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def sample_poses(terrain: Terrain, n: int, rng: np.random.Generator) -> list[tuple]:
    """``n`` poses (x, y, yaw) at least ``EDGE_M`` from the edge, looking into the map."""
    sx, sy = terrain.size_m
    poses = []
    while len(poses) < n:
        x, y = rng.uniform(EDGE_M, sx - EDGE_M), rng.uniform(EDGE_M, sy - EDGE_M)
        to_centre = math.atan2(sy / 2 - y, sx / 2 - x)
        poses.append((x, y, to_centre + rng.uniform(-math.pi / 3, math.pi / 3)))
    return poses


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--poses", type=int, default=4)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024, help="Navcam image side (pixels)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    machine = machine_line()
    terrain = Terrain.load(PRESET)
    texture = terrain_texture(terrain, texel_size_m=TEXEL_M)
    scene = build_scene(terrain, SceneSettings(offscreen_size=max(1024, args.size)), texture)
    model = scene.model
    data = scene.new_data()
    params = NavcamMapperParams(navcam=NavcamParams(args.size, args.size))
    renderer = NavcamRenderer(model, params.navcam)
    rig = renderer.rig
    coarse = rig.downsampled(params.stereo.downsample)
    rng = np.random.default_rng(args.seed)
    times: dict[str, list[float]] = {"render": [], "match": [], "cloud": [], "map": []}
    metrics = []
    for k, (x, y, yaw) in enumerate(sample_poses(terrain, args.poses + 1, rng)):
        ground = float(terrain.height_at(np.array([x, y])))
        set_rover_pose(model, data, np.array([x, y, ground + RoverSpec().ride_height_m]), yaw)
        fusion = MapFusion((terrain.shape[0], terrain.shape[1]), terrain.resolution,
                           terrain.origin, params.fusion)
        t0 = time.perf_counter()
        frame = renderer.render(data)
        t1 = time.perf_counter()
        disp = compute_disparity(frame.left, frame.right, params.stereo)
        t2 = time.perf_counter()
        pts, _ = reproject(disp, coarse, params.stereo)
        world = to_world(pts, frame.world_from_rover @ rig.rover_from_left)
        t3 = time.perf_counter()
        fusion.integrate(world, rng)
        t4 = time.perf_counter()
        if k == 0:
            continue  # warm-up: JIT compilation and first-touch allocations
        for name, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            times[name].append(dt)
        truth_frame = renderer.render(data, depth=True, segmentation=True)
        visible = visible_cells(truth_frame, rig, scene.hfield_geom, fusion)
        metrics.append(ring_metrics(fusion, terrain.height.astype(np.float64), visible,
                                    np.array([x, y])))
        print(f"pose {k}: ({x:.1f}, {y:.1f}, yaw {math.degrees(yaw):.0f} deg) "
              f"{len(world)} points, match {t2 - t1:.3f} s, map {t4 - t3:.3f} s")
    fused = panorama_metrics(terrain, model, data, renderer, params, scene.hfield_geom, rng)
    renderer.close()
    write(args, metrics, times, machine, fused)


def panorama_metrics(terrain, model, data, renderer, params, terrain_geom, rng) -> list[dict]:
    """Ring metrics of one map fused from 8 headings turning on the spot at the centre."""
    rig = renderer.rig
    coarse = rig.downsampled(params.stereo.downsample)
    fusion = MapFusion((terrain.shape[0], terrain.shape[1]), terrain.resolution,
                       terrain.origin, params.fusion)
    visible = np.zeros(terrain.shape, bool)
    xy = np.array(terrain.origin) + np.array(terrain.size_m) / 2.0
    ground = float(terrain.height_at(xy))
    for k in range(PANORAMA_HEADINGS):
        set_rover_pose(model, data, np.array([*xy, ground + RoverSpec().ride_height_m]),
                       2.0 * math.pi * k / PANORAMA_HEADINGS)
        frame = renderer.render(data, depth=True, segmentation=True)
        pts, _ = reproject(compute_disparity(frame.left, frame.right, params.stereo), coarse,
                           params.stereo)
        fusion.integrate(to_world(pts, frame.world_from_rover @ rig.rover_from_left), rng)
        visible |= visible_cells(frame, rig, terrain_geom, fusion)
    return ring_metrics(fusion, terrain.height.astype(np.float64), visible, xy)


def write(args, metrics: list[list[dict]], times: dict[str, list[float]], machine: str,
          fused: list[dict]) -> None:
    med = {k: float(np.median(v)) for k, v in times.items()}
    pipeline = med["match"] + med["cloud"] + med["map"]
    lines = [
        "## Navcam stereo map (issue 5)",
        "",
        f"`python scripts/bench_navcam.py --poses {args.poses} --seed {args.seed} "
        f"--size {args.size}`: medium preset (24 m at 0.05 m, texture {TEXEL_M} m texels), "
        f"{args.poses} seeded rover poses, one {args.size} x {args.size} Navcam pair each, "
        f"SGBM on the pair averaged 2 x 2 (512 x 512), a fresh 0.05 m map per pose. RMSE "
        "against the terrain height at the cell centres; coverage = share of the cells "
        "the left camera sees (rendered ground-truth depth) that the map measured "
        "(and that it knows after the IDW fill). Mean over the poses.",
        "",
        "| range ring | RMSE measured (cm) | RMSE after IDW (cm) | coverage measured "
        "| coverage after IDW | visible cells | targets |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, (lo, hi) in enumerate(RINGS):
        m = {k: float(np.nanmean([p[i][k] for p in metrics])) for k in metrics[0][i]}
        target = "none"
        if (lo, hi) == (0.0, 5.0):
            met = m["measured_rmse"] <= RMSE_TARGET_M and m["coverage"] >= COVERAGE_TARGET
            target = (f"RMSE <= {RMSE_TARGET_M * 100:.0f} cm, coverage >= "
                      f"{COVERAGE_TARGET:.0%}: {'met' if met else 'missed'}")
        name = f"{lo:.0f}-{hi:.0f} m" + (" (all)" if (lo, hi) == (0.0, 5.0) else "")
        lines.append(f"| {name} | {m['measured_rmse'] * 100:.2f} "
                     f"| {m['filled_rmse'] * 100:.2f} | {m['coverage']:.1%} "
                     f"| {m['coverage_filled']:.1%} | {m['visible']:.0f} | {target} |")
    lines += [
        "",
        f"One map fused from {PANORAMA_HEADINGS} frames, turning on the spot at the map "
        "centre (visible = seen by any frame):",
        "",
        "| range ring | RMSE measured (cm) | RMSE after IDW (cm) | coverage measured "
        "| coverage after IDW | visible cells |",
        "|---|---|---|---|---|---|",
    ]
    for (lo, hi), m in zip(RINGS, fused, strict=True):
        lines.append(f"| {lo:.0f}-{hi:.0f} m | {m['measured_rmse'] * 100:.2f} "
                     f"| {m['filled_rmse'] * 100:.2f} | {m['coverage']:.1%} "
                     f"| {m['coverage_filled']:.1%} | {m['visible']} |")
    lines += [
        "",
        "| step (one core, median over poses) | time (ms) |",
        "|---|---|",
        f"| render the pair (apart, EGL / Mesa CPU) | {med['render'] * 1e3:.0f} |",
        f"| matching (grey, 2 x 2 average, SGBM, masks) | {med['match'] * 1e3:.0f} |",
        f"| cloud (Q reprojection, world transform) | {med['cloud'] * 1e3:.0f} |",
        f"| map update (RANSAC, voxels, fusion, IDW) | {med['map'] * 1e3:.0f} |",
        f"| **matching + cloud + map update** (target <= {TIME_TARGET_S * 1e3:.0f}) "
        f"| **{pipeline * 1e3:.0f}** ({'met' if pipeline <= TIME_TARGET_S else 'missed'}) |",
        "",
        f"Machine: {machine}. The 0-2 m ring is almost out of view: the Navcam, 1.9 m up "
        "and looking 30 deg down with a 45 deg field, sees the ground from about 2.4 m "
        "ahead of the rover centre.",
        "",
        "Pictures (`python scripts/navcam_figures.py`: medium preset, 1024 px, a panorama "
        "of 8 headings at the map centre, oracle labels):",
        "",
        "![left Navcam image and its disparity](img/navcam_stereo.png)",
        "",
        "![Figure 5 analog: elevation map from the Navcam, with labels, and the truth]"
        "(img/navcam_map.png)",
        "",
        "![Figure 6 analog: geometry-only vs TTA-GEP cost of the Navcam map]"
        "(img/navcam_cost.png)",
    ]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        write_section("navcam", text)


if __name__ == "__main__":
    main()
