"""A short training run learns to read the map.

The task is a fork: drift sand over one half of the lane ahead, the side drawn per episode,
the start pose jittered per episode. A training run clones the TTA-GEP planner
(``hybrid_gep``, DART demonstrations) into the policy, then runs one PPO update. The trained
policy must pass the sand band on the free side with no wheel ever on sand in most
held-out episodes, while the same network untrained (its near-zero actions stand the rover
still) and the map-blind straight-to-goal controller (it drives into the sand and is
entrapped) pass in none: the way past is to read the side off the map patch.

One training run is chaotic (another CPU gives other demonstrations, other weights), so the
test trains a family of training seeds (:mod:`families`: each seed draws its own
demonstrations, initial weights and PPO samples) and every member must pass clear in at
least ``MIN_CLEAR`` of the ``HELD_OUT`` episodes, the untrained network and straight in at
most ``MAX_CONTROL``.

Measured with ``MARSTTA_FAMILY=20`` (training seeds 0-19, one torch thread, AMD EPYC, at
732cc3f, the navigator before its follower and margins of issue 28; seeds 0 and 1 the
same at 5353692): 20/20 members pass. With the navigator of issue 28 as the teacher
(``TEACHER_OPTIONS``), ``MARSTTA_FAMILY=4`` on 2026-12-22: 4/4 members pass, seeds 0-3
passing clear in 23, 23, 24, 21 of 24 (the 20-seed family not re-measured). At 732cc3f,
trained, passes clear in /24 by seed 0-19: 22 24 24 20 23 23 24 23 24 18 21 23 21 23 21
20 24 22 23 23 (min 18, median 23); untrained 0/24 in every member; straight 0/24. The
teacher itself passes clear in 24/24, with little room: its wheel centres pass 0.07-0.46
m from the sand's edge (median 0.24 m). A failed episode is mostly a clone that lags the
teacher and meets the band's near edge 0.2-0.5 m short of the offset it needs (most at
starts that head toward the sand), now and then one that turns back early over the far
corner; with fewer demonstrations, some take the wrong side.

What it replaced: the fork with one fixed start, whose 24 held-out episodes were two
trajectories (every episode of a side the same), so that the count was 0, 6, 18 or 24 and
a one-sided Fisher test on it judged one coin per side (Intel 18/24, AMD 6/24); and four
256-step PPO updates, whose noise drifted the clone off its narrow track (at 5f146ea,
clones at 24/24 fell to 19-21/24, one to 12/24 after 4096 steps), where one 1024-step
update keeps it (22-24/24 on four seeds). Fewer demonstrations (3000 steps: 18-24/24 on
four seeds) or BC epochs (20: 21-23/24) make the clone worse.
"""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
from families import Family, seeds
from rl_helpers import SMALL_ENV  # noqa: F401  (registers MarsTTA-v0)
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.core.classes import TerrainClass
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.envs.terrain import Terrain
from marstta.nav.agents import make_agent
from marstta.planners.margins import PlanningMargins
from marstta.rl.imitation import demonstrations, warm_start
from marstta.rl.policy import MarsTTAExtractor
from marstta.rl.train import NORM_OBS_KEYS

RES = 0.05
SIZE = (16.0, 12.0)  # x, y (m)
START, GOAL = (1.0, 6.0, 0.0), (12.0, 6.0)
#: each episode's start: x drawn within START_X, y within START[1] +- START_DY, yaw within
#: +- START_DYAW (rad), uniformly; every held-out episode is another trajectory
START_X = (1.0, 1.5)
START_DY = 0.25
START_DYAW = 0.1
SAND_X = (6.0, 9.5)  # the sand band along x (m)
#: the sand covers the lane from this far past the centre line to the map's edge
OVERLAP_M = 0.3
#: past the sand band (m along x)
PASSED_X = SAND_X[1] + 0.5
PATCH_M = 0.3  # 32 cells of 0.3 m: the policy sees 4.8 m ahead
EPISODE_STEPS = 300
#: an evaluation episode also ends, not clear, once the rover has gained less than
#: STALL_M along x over STALL_STEPS steps (the untrained network's near-zero actions stand
#: it still; a driving rover gains about 2 m)
STALL_STEPS = 50
STALL_M = 0.1

#: the training run: DART demonstrations of the teacher, behaviour cloning, then PPO
TEACHER = "hybrid_gep"
#: the teacher plans without the clearance band beside the sand (keeping the band's
#: decaying cost): in this fork, a lane half covered by sand, the band's wider berth is a
#: sharper swerve than 4000 demonstration steps clone (training seed 0: 11-12/24 with the
#: band, 23/24 without)
TEACHER_OPTIONS = {"margins": PlanningMargins(clearance_m=0.0)}
DEMO_STEPS = 4000
DART_NOISE = 0.5
BC_EPOCHS = 40
PPO_STEPS = 1024  # one rollout, one update
#: held-out episodes (half with the sand on each side), their reset seeds from HELD_OUT_SEED
HELD_OUT = 24
HELD_OUT_SEED = 1000
#: a member passes: trained clear in >= MIN_CLEAR of HELD_OUT (2 below the measured least),
#: each control in <= MAX_CONTROL (measured: 0)
MIN_CLEAR = 16
MAX_CONTROL = 1
#: the default family: training seeds 0, 1
TRAINING_SEEDS = 2


@cache
def fork(side: int) -> Terrain:
    """Flat soil with drift sand over the half of the lane on ``side`` (+1 left, -1
    right) within ``SAND_X``, from ``OVERLAP_M`` past the centre line."""
    ny, nx = int(SIZE[1] / RES), int(SIZE[0] / RES)
    x = (np.arange(nx) + 0.5) * RES
    y = (np.arange(ny) + 0.5) * RES
    labels = np.full((ny, nx), TerrainClass.SOIL, np.uint8)
    across = side * (y - START[1]) > -OVERLAP_M
    labels[np.ix_(across, (x > SAND_X[0]) & (x < SAND_X[1]))] = TerrainClass.SAND
    return Terrain(height=np.zeros((ny, nx)), labels=labels, resolution=RES,
                   metadata={SAND_KINDS_KEY: "drift"})


class TwoChoice(gym.Wrapper):
    """Each reset: the sand on a side drawn from the reset's seed (else the running
    generator; ``options={"side": +1 or -1}`` sets it instead), a start pose drawn within
    ``START_X``, ``START_DY``, ``START_DYAW``, the fixed goal; truncated once past the sand
    band."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(0)
        self.side = 1

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.side = 1 if self._rng.random() < 0.5 else -1
        if options and "side" in options:
            self.side = int(options["side"])
        u = self._rng.uniform(-1.0, 1.0, 3)
        start = (START_X[0] + (u[0] + 1.0) / 2.0 * (START_X[1] - START_X[0]),
                 START[1] + START_DY * u[1], START[2] + START_DYAW * u[2])
        return self.env.reset(seed=seed, options={"terrain": fork(self.side),
                                                  "start": start, "goal": GOAL})

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        # the choice is made once the sand band is behind: the episode ends there
        return obs, reward, terminated, truncated or bool(obs["state"][0] > PASSED_X), info


def two_choice_env() -> gym.Env:
    env = gym.make("MarsTTA-v0", max_episode_steps=EPISODE_STEPS, edge_margin_m=1.0,
                   map_patch_resolution_m=PATCH_M)
    return TwoChoice(env)


def passes_clear(act) -> int:
    """Held-out episodes in which the rover gets past the sand band with no wheel ever on
    sand; ``act(env, obs, info)`` gives the actions. The first half has the sand on the
    left, the second on the right (one terrain change between them)."""
    env = two_choice_env()
    clear = 0
    for k in range(HELD_OUT):
        side = 1 if k < HELD_OUT // 2 else -1
        obs, info = env.reset(seed=HELD_OUT_SEED + k, options={"side": side})
        touched, xs = False, []
        for _ in range(EPISODE_STEPS):
            obs, _, term, trunc, info = env.step(act(env, obs, info))
            touched |= bool(np.any(info["wheel_classes"] == TerrainClass.SAND))
            xs.append(float(obs["state"][0]))
            stalled = len(xs) > STALL_STEPS and xs[-1] - xs[-1 - STALL_STEPS] < STALL_M
            if touched or term or trunc or stalled:
                break
        clear += int(not touched and obs["state"][0] > PASSED_X)
    env.close()
    return clear


def policy_actor(model: PPO, venv: VecNormalize):
    return lambda env, obs, info: model.predict(venv.normalize_obs(obs), deterministic=True)[0]


def agent_actor(name: str):
    agents = {}

    def act(env, obs, info):
        if env not in agents or info.get("sim_time", 1.0) == 0.0:
            agents[env] = make_agent(name)
            agents[env].reset(env, obs, info)
        return agents[env].act(obs, info)

    return act


def training_run(seed: int) -> dict[str, int]:
    """Train on the fork with training seed ``seed``; held-out episodes passed clear by the
    trained policy and by the same network untrained."""
    venv = VecNormalize(DummyVecEnv([two_choice_env]), norm_obs_keys=list(NORM_OBS_KEYS))
    kwargs = dict(n_steps=PPO_STEPS, batch_size=256, n_epochs=4, learning_rate=5e-5,
                  seed=seed, device="cpu",
                  policy_kwargs={"features_extractor_class": MarsTTAExtractor,
                                 "log_std_init": -1.0})
    untrained = PPO("MultiInputPolicy", venv, **kwargs)  # the same initial weights
    model = PPO("MultiInputPolicy", venv, **kwargs)
    # the demonstrations' own seed, away from the PPO seeds (the env's resets)
    demos = demonstrations(two_choice_env, TEACHER, DEMO_STEPS, noise_std=DART_NOISE,
                           seed=100 + seed, teacher_options=TEACHER_OPTIONS)
    warm_start(model, demos, epochs=BC_EPOCHS)
    model.learn(PPO_STEPS)
    result = {"trained": passes_clear(policy_actor(model, venv)),
              "untrained": passes_clear(policy_actor(untrained, venv))}
    venv.close()
    print(f"training seed {seed}: passes clear of the sand in {result['trained']}/{HELD_OUT}"
          f" trained, {result['untrained']}/{HELD_OUT} untrained", flush=True)
    return result


def test_a_short_training_run_learns_to_avoid_the_sand_it_sees():
    straight = passes_clear(agent_actor("straight"))  # map-blind: no training seed
    print(f"straight passes clear of the sand in {straight}/{HELD_OUT}")
    family = Family.run("fork: trained vs untrained and straight", seeds(TRAINING_SEEDS),
                        training_run)
    assert straight <= MAX_CONTROL, f"straight passes clear in {straight}/{HELD_OUT}"

    def beats_the_controls(r: dict[str, int]) -> None:
        assert r["trained"] >= MIN_CLEAR and r["untrained"] <= MAX_CONTROL, (
            f"passes clear in {r['trained']}/{HELD_OUT} trained (needs >= {MIN_CLEAR}), "
            f"{r['untrained']}/{HELD_OUT} untrained (needs <= {MAX_CONTROL})")

    family.require(beats_the_controls)
