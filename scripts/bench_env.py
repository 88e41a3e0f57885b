"""Benchmark MarsTTA-v0: steps per second and real-time factor (state observations, no
camera, one core) on the medium preset, and one 1024 x 1024 Navcam stereo pair.

    .venv/bin/python scripts/bench_env.py [--steps 2000] [--no-write]

Writes the "env" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import numpy as np  # noqa: E402
from benchmd import machine_line, speed_probe_ms, write_section  # noqa: E402

from marstta.assets import terrain_preset  # noqa: E402
from marstta.envs import MarsTTAEnv, Terrain  # noqa: E402
from marstta.envs.rendering import BACKEND  # noqa: E402


def bench_steps(terrain: Terrain, steps: int, seed: int = 0) -> dict[str, float]:
    """Drive a seeded random-steering policy for ``steps`` env steps; time steps and resets."""
    env = MarsTTAEnv()
    rng = np.random.default_rng(seed)
    t_step = t_reset = 0.0
    sim = 0.0
    n = resets = 0
    t0 = time.perf_counter()
    env.reset(seed=seed, options={"terrain": terrain})
    t_reset += time.perf_counter() - t0
    while n < steps:
        action = np.array([1.0, rng.uniform(-1.0, 1.0)], np.float32)
        t0 = time.perf_counter()
        _, _, term, trunc, info = env.step(action)
        t_step += time.perf_counter() - t0
        n += 1
        sim += env.config.control_dt_s
        if term or trunc or n % 300 == 0:
            t0 = time.perf_counter()
            env.reset(options={"terrain": terrain})
            t_reset += time.perf_counter() - t0
            resets += 1
    substeps = round(env.config.control_dt_s / env.config.timestep_s)
    env.close()
    return {"steps": n, "steps_per_s": n / t_step, "rtf": sim / t_step,
            "physics_steps_per_s": n * substeps / t_step,
            "reset_ms": 1e3 * t_reset / (resets + 1)}


def bench_navcam(terrain: Terrain, repeats: int = 5) -> float:
    """Mean seconds for one 1024 x 1024 left + right Navcam render (after a warm-up)."""
    env = MarsTTAEnv(navcam_images=False, navcam_width=1024, navcam_height=1024,
                     render_mode="rgb_array")
    env.reset(seed=0, options={"terrain": terrain})
    env.navcam_images()  # context creation and texture upload are not counted
    t0 = time.perf_counter()
    for _ in range(repeats):
        env.navcam_images()
    dt = (time.perf_counter() - t0) / repeats
    env.close()
    return dt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    machine = machine_line()
    probe = speed_probe_ms()
    terrain = Terrain.load(terrain_preset("medium"))
    r = bench_steps(terrain, args.steps)
    stereo = bench_navcam(terrain)
    cfg = MarsTTAEnv().config
    rows = [
        "| quantity | value |",
        "|---|---|",
        f"| env steps per second (state obs, no camera) | {r['steps_per_s']:.0f} |",
        f"| real-time factor (sim s / wall s), target >= 100 | {r['rtf']:.0f} |",
        f"| MuJoCo steps per second | {r['physics_steps_per_s']:.0f} |",
        f"| reset on a loaded terrain (ms) | {r['reset_ms']:.1f} |",
        f"| Navcam stereo pair 1024 x 1024, {BACKEND or 'default GL'} (s) | {stereo:.3f} |",
    ]
    md = "\n".join([
        "## MarsTTA-v0 environment",
        "",
        f"`.venv/bin/python scripts/bench_env.py --steps {args.steps}` on the medium preset "
        f"({terrain.size_m[0]:.0f} m at {terrain.resolution} m), physics heightfield "
        f"{cfg.physics_resolution_m} m, timestep {cfg.timestep_s} s, control period "
        f"{cfg.control_dt_s} s, full throttle with random steering, one thread.",
        "",
        *rows,
        "",
        f"Machine: {machine}; machine-speed probe (`benchmd.speed_probe_ms`, lower is "
        f"faster) {probe:.0f} ms.",
    ])
    print(md)
    if not args.no_write:
        write_section("env", md)


if __name__ == "__main__":
    main()
