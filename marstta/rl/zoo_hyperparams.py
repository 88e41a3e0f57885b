"""RL Zoo hyperparameters for ``MarsTTA-v0`` (the same PPO and SAC setups as
:mod:`marstta.rl.train`, without its curriculum, shaping and warm start)::

    python -m rl_zoo3.train --algo ppo --env MarsTTA-v0 --gym-packages marstta \\
        --conf-file marstta.rl.zoo_hyperparams

``--gym-packages marstta`` imports the package, which registers the env; RL Zoo reads
the ``hyperparams`` dict of this module (``--conf-file`` takes a module path).
"""

from __future__ import annotations

from .policy import MarsTTAExtractor
from .train import NORM_OBS_KEYS, TrainConfig

_C = TrainConfig()
_NORMALIZE = f"dict(norm_obs_keys={list(NORM_OBS_KEYS)!r})"

#: RL Zoo reads ``hyperparams[env_id]`` (one such module per algorithm).
hyperparams = {
    "MarsTTA-v0": {
        "policy": "MultiInputPolicy",
        "n_timesteps": float(_C.total_timesteps),
        "n_envs": _C.n_envs,
        "normalize": _NORMALIZE,
        "n_steps": _C.n_steps,
        "batch_size": _C.batch_size,
        "n_epochs": _C.n_epochs,
        "gamma": _C.gamma,
        "gae_lambda": _C.gae_lambda,
        "clip_range": _C.clip_range,
        "ent_coef": _C.ent_coef,
        "learning_rate": _C.learning_rate,
        "policy_kwargs": {"features_extractor_class": MarsTTAExtractor,
                          "log_std_init": _C.log_std_init,
                          "net_arch": {"pi": list(_C.pi_layers), "vf": list(_C.vf_layers)}},
    },
}
