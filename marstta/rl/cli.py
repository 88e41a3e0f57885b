"""Command line of the RL training (``scripts/train_rl.py``; ``marstta train-rl``)."""

from __future__ import annotations

import argparse
import shlex
import shutil
import sys
from dataclasses import fields, replace
from pathlib import Path

from marstta.core.validation import parse_assignments

from .curriculum import DEFAULT_STAGES, CurriculumParams, parse_stages
from .shaping import ShapingParams


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The training options on parser ``p``."""
    p.add_argument("--out", default="runs/ppo", help="run folder (default: runs/ppo)")
    p.add_argument("--algo", default="ppo", choices=("ppo", "sac"), help="(default: ppo)")
    p.add_argument("--timesteps", type=int, default=1_000_000,
                   help="total env steps, a resumed run's included (default: 1e6)")
    p.add_argument("--seed", type=int, default=0, help="training seed (default: 0)")
    p.add_argument("--n-envs", type=int, default=2, help="env processes (default: 2)")
    p.add_argument("--dummy", action="store_true",
                   help="run the envs in this process (DummyVecEnv) instead of SubprocVecEnv")
    p.add_argument("--resume", action="store_true",
                   help="continue from OUT/checkpoints when it is there")
    p.add_argument("--checkpoint-every", type=float, default=300.0,
                   help="seconds between checkpoints (default: 300)")
    p.add_argument("--max-wall", type=float, default=None, metavar="SECONDS",
                   help="stop after this much wall time, resumed runs' included")
    p.add_argument("--stages", default=None, metavar="D:MIN:MAX,...",
                   help="curriculum stages, e.g. easy:8:12,medium:8:15 (default: "
                        "easy:8:12,easy:8:15,medium:8:15)")
    p.add_argument("--curriculum-success", type=float,
                   default=CurriculumParams.success_to_advance,
                   help="success rate that moves the curriculum on "
                        f"(default: {CurriculumParams.success_to_advance})")
    p.add_argument("--curriculum-window", type=int, default=100,
                   help="episodes the success rate is measured over (default: 100)")
    p.add_argument("--shaping-distance", type=float, default=ShapingParams.distance_weight,
                   help="shaping reward per metre closer to the goal, on top of the env's "
                        f"(default: {ShapingParams.distance_weight})")
    p.add_argument("--shaping-bearing", type=float, default=ShapingParams.bearing_weight_m,
                   help="shaping reward per radian of goal bearing removed "
                        f"(default: {ShapingParams.bearing_weight_m})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="any other TrainConfig field, e.g. --set n_steps=2048")
    p.add_argument("--env", action="append", default=[], metavar="NAME=VALUE",
                   help="MarsTTAConfig override for the training envs, e.g. "
                        "'rover={\"max_speed_mps\": 0.2}'")
    p.add_argument("--export", default=None, metavar="PATH",
                   help="copy the best policy (else the latest) here when training ends")


def run(args: argparse.Namespace) -> int:
    from .train import TrainConfig, train

    overrides = parse_assignments(args.set, "--set")
    names = {f.name for f in fields(TrainConfig)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(f"unknown --set fields {unknown}; valid are {sorted(names)}")
    for key in ("eval_seeds", "pi_layers", "vf_layers"):
        if key in overrides:
            overrides[key] = tuple(overrides[key])
    if "eval_stage" in overrides:  # one stage, written as in --stages
        (overrides["eval_stage"],) = parse_stages(str(overrides["eval_stage"]))
    config = TrainConfig(
        algo=args.algo, total_timesteps=args.timesteps, seed=args.seed, n_envs=args.n_envs,
        subprocess=not args.dummy, checkpoint_every_s=args.checkpoint_every,
        max_wall_time_s=args.max_wall,
        env_kwargs=parse_assignments(args.env, "--env"),
        curriculum=CurriculumParams(
            stages=DEFAULT_STAGES if args.stages is None else parse_stages(args.stages),
            success_to_advance=args.curriculum_success, window=args.curriculum_window),
        shaping=ShapingParams(args.shaping_distance, args.shaping_bearing))
    if args.algo != "ppo":  # the warm start is PPO's
        overrides.setdefault("warm_start_steps", 0)
    config = replace(config, **overrides)
    command = shlex.join(["scripts/train_rl.py", *sys.argv[1:]])
    train(config, args.out, resume=args.resume, metadata={"command": command})
    if args.export:
        out = Path(args.out)
        best = out / "best" / "policy.pt"
        source = best if best.is_file() else out / "checkpoints" / "policy.pt"
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, args.export)
        print(f"wrote {args.export} (from {source})")
    return 0
