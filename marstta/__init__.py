"""MarsTTA: planetary-rover navigation over rough, unstructured terrain.

Subpackages, in the order of the data flow (docs/architecture.md): :mod:`marstta.core`
(class ids, validation, the grid map, the rover spec), :mod:`marstta.envs` (terrains and
the MuJoCo environment), :mod:`marstta.tta` (traversability analysis),
:mod:`marstta.planners` (path search), :mod:`marstta.nav` (the closed-loop agents),
:mod:`marstta.bench` (the benchmark), :mod:`marstta.rl` (RL baselines) and
:mod:`marstta.viz` (figures).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("marstta")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from gymnasium.envs.registration import register as _register

# MarsTTA-v0: the entry point is a string, so mujoco loads only when the env is made.
_register(id="MarsTTA-v0", entry_point="marstta.envs.mars_env:MarsTTAEnv",
          max_episode_steps=1500)

__all__ = ["__version__"]
