"""Benchmark MarsTTA-v0 for RL: env steps per second (state-and-map observation, no
camera) on one core and vectorised on all cores, where the step's time goes (MuJoCo's
own timers), reset times (fresh terrain, terrain pool, crossing tasks), and one
1024 x 1024 Navcam stereo pair.

    .venv/bin/python scripts/bench_env.py [--steps 2000] [--no-write]

Writes the "env" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core per env

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from benchmd import machine_line, speed_probe_ms, write_section  # noqa: E402
from stable_baselines3.common.vec_env import SubprocVecEnv  # noqa: E402

import marstta  # noqa: E402, F401  (registers MarsTTA-v0)
from marstta.assets import terrain_preset  # noqa: E402
from marstta.envs import MarsTTAEnv, Terrain  # noqa: E402
from marstta.envs.rendering import BACKEND  # noqa: E402

#: Episode cap of the step benchmarks (steps), and the pool of the pooled resets.
EPISODE_STEPS = 300
POOL = 4


def _policy(rng: np.random.Generator) -> np.ndarray:
    return np.array([1.0, rng.uniform(-1.0, 1.0)], np.float32)


def bench_steps(terrain: Terrain, steps: int, seed: int = 0, **env_kwargs) -> dict[str, float]:
    """Drive a seeded random-steering policy for ``steps`` env steps on ``terrain`` (env
    settings ``env_kwargs``); time the steps, and MuJoCo's share of them from its own
    timers (those that together cover mj_step1 + mj_step2, and the collision narrow
    phase)."""
    import mujoco  # after marstta.envs: it picks the GL backend first

    timer = mujoco.mjtTimer
    physics_timers = (timer.mjTIMER_POSITION, timer.mjTIMER_VELOCITY, timer.mjTIMER_ACTUATION,
                      timer.mjTIMER_CONSTRAINT, timer.mjTIMER_ADVANCE)
    narrow_timer = timer.mjTIMER_COL_NARROW
    env = MarsTTAEnv(**env_kwargs)
    rng = np.random.default_rng(seed)
    t_step = physics = narrow = 0.0
    n = 0
    env.reset(seed=seed, options={"terrain": terrain})
    while n < steps:
        action = _policy(rng)
        d = env.data
        for k in (*physics_timers, narrow_timer):
            d.timer[k].duration = 0.0
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(action)
        t_step += time.perf_counter() - t0
        physics += sum(d.timer[k].duration for k in physics_timers)
        narrow += d.timer[narrow_timer].duration
        n += 1
        if term or trunc or n % EPISODE_STEPS == 0:
            env.reset(options={"terrain": terrain})
    sim = n * env.config.control_dt_s
    env.close()
    return {"steps_per_s": n / t_step, "rtf": sim / t_step, "step_ms": 1e3 * t_step / n,
            "physics_ms": 1e3 * physics / n, "narrow_ms": 1e3 * narrow / n}


def bench_resets(n: int, **env_kwargs) -> float:
    """Mean reset time (ms) over ``n`` seeded resets, after warm-up resets (until the
    terrain pool, if any, holds all its terrains)."""
    env = MarsTTAEnv(**env_kwargs)
    seed = 0
    while seed < n or (env.config.terrain_pool and len(env._pool) < env.config.terrain_pool):
        env.reset(seed=seed)
        seed += 1
    t0 = time.perf_counter()
    for s in range(seed, seed + n):
        env.reset(seed=s)
    dt = (time.perf_counter() - t0) / n
    env.close()
    return 1e3 * dt


def _env_factory():
    return gym.make("marstta:MarsTTA-v0", max_episode_steps=EPISODE_STEPS,
                    new_terrain_each_reset=False)


def bench_vector(kind: str, num_envs: int, steps: int, terrain_path: str) -> float:
    """Env steps per second, all envs together, of ``kind`` ("gymnasium" async vector env
    or "sb3" SubprocVecEnv), every env on the terrain saved at ``terrain_path`` (kept
    across its automatic resets), after a warm-up."""
    options = {"terrain": terrain_path}
    if kind == "gymnasium":
        venv = gym.make_vec("marstta:MarsTTA-v0", num_envs=num_envs, vectorization_mode="async",
                            max_episode_steps=EPISODE_STEPS, new_terrain_each_reset=False)
        venv.reset(seed=0, options=options)
    else:
        venv = SubprocVecEnv([_env_factory] * num_envs)
        venv.set_options(options)
        venv.seed(0)
        venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):  # compile and settle in every worker
        venv.step(np.stack([_policy(rng) for _ in range(num_envs)]))
    t0 = time.perf_counter()
    for _ in range(steps // num_envs):
        venv.step(np.stack([_policy(rng) for _ in range(num_envs)]))
    rate = (steps // num_envs) * num_envs / (time.perf_counter() - t0)
    venv.close()
    return rate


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
    parser.add_argument("--resets", type=int, default=8)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    machine = machine_line()
    probe = speed_probe_ms()
    cores = os.cpu_count() or 1
    path = str(terrain_preset("medium"))
    terrain = Terrain.load(path)
    r = bench_steps(terrain, args.steps)
    vec_gym = bench_vector("gymnasium", cores, args.steps, path)
    vec_sb3 = bench_vector("sb3", cores, args.steps, path)
    fresh = bench_resets(max(2, args.resets // 4))
    pooled = bench_resets(args.resets, terrain_pool=POOL)
    crossing = bench_resets(args.resets, terrain_pool=POOL, task_family="crossing")
    stereo = bench_navcam(terrain)
    cfg = MarsTTAEnv().config
    python_ms = r["step_ms"] - r["physics_ms"]
    rows = [
        "| quantity | value | target |",
        "|---|---|---|",
        f"| env steps per second, one core | {r['steps_per_s']:.0f} | >= 1000 |",
        f"| real-time factor (sim s / wall s), one core | {r['rtf']:.0f} | >= 100 |",
        f"| env step (ms) | {r['step_ms']:.2f} | |",
        f"| of which MuJoCo, {cfg.control_dt_s / cfg.timestep_s:.0f} physics steps (ms) | "
        f"{r['physics_ms']:.2f} | |",
        f"| of which MuJoCo's collision narrow phase (wheel spheres on the hfield) (ms) | "
        f"{r['narrow_ms']:.2f} | |",
        f"| of which the rest: soil forces, observation, scoring (ms) | {python_ms:.2f} | |",
        f"| env steps per second, `gym.make_vec(..., vectorization_mode='async')`, "
        f"{cores} envs | {vec_gym:.0f} | |",
        f"| env steps per second, SB3 `SubprocVecEnv`, {cores} envs | {vec_sb3:.0f} | |",
        f"| reset, fresh terrain (ms) | {fresh:.0f} | |",
        f"| reset, terrain pool of {POOL} (ms) | {pooled:.0f} | <= 50 |",
        f"| reset, terrain pool of {POOL}, `crossing` task (reference plan) (ms) | "
        f"{crossing:.0f} | <= 50 |",
        f"| Navcam stereo pair 1024 x 1024, {BACKEND or 'default GL'} (s) | {stereo:.3f} | |",
    ]
    md = "\n".join([
        "## MarsTTA-v0 environment",
        "",
        f"`.venv/bin/python scripts/bench_env.py --steps {args.steps} --resets {args.resets}`: "
        f"steps on the medium preset ({terrain.size_m[0]:.0f} m at {terrain.resolution} m), "
        f"physics heightfield {cfg.physics_resolution_m} m, timestep {cfg.timestep_s} s, "
        f"control period {cfg.control_dt_s} s, full throttle with random steering, episodes "
        f"of at most {EPISODE_STEPS} steps, one thread per env; the MuJoCo rows sum its "
        f"timers. Resets on generated {cfg.terrain_size_m:.0f} m {cfg.difficulty} terrains "
        f"(mean of {args.resets}, after warm-up resets that fill the pool).",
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
