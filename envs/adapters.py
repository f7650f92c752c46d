"""Every environment as a vector-reward environment, so agents treat them all alike.

``make_env`` returns the morl lander with its reward unchanged, and wraps any single-objective
gymnasium environment so that its reward is a float32 vector of shape (1,), with
``reward_dim == 1``, ``objectives == ("reward",)`` and a ``reward_space``.

MO-Gymnasium's ids (``mo-lunar-lander-v3``, ``mo-mountaincar-v0``, ...) work wherever an id is
accepted when mo-gymnasium is installed: it is imported, which registers them, only when an id
is not registered otherwise (importing it also imports pygame). Their objectives get the names
MO-Gymnasium's documentation gives them, where this module knows the env (``MO_GYMNASIUM_OBJECTIVES``),
else ``objective_0``, ``objective_1``, ...

``VectorRewardSyncVectorEnv`` is Gymnasium's ``SyncVectorEnv`` with rewards of shape
``(num_envs, reward_dim)``; ``gymnasium.make_vec("morl/MOLunarLander-v0", num_envs=n)`` returns
one (through ``lander_vector_env``, the ids' ``vector_entry_point``).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode, SyncVectorEnv


def _mountain_car_objectives(env: Any) -> tuple[str, ...]:
    # MOMountainCar's options remove, merge or add objectives; the names follow its step().
    names = ["time_penalty"]
    if not env.remove_move_penalty:
        names += (
            ["move_penalty"] if env.merge_move_penalty else ["reverse_penalty", "forward_penalty"]
        )
    if env.add_speed_objective:
        names.append("speed")
    return tuple(names)


# Objective names of MO-Gymnasium's envs, which define none themselves, from their docstrings:
# "module.Class" of the unwrapped env -> its names, or a function of the env that gives them.
MO_GYMNASIUM_OBJECTIVES: dict[str, tuple[str, ...] | Callable[[Any], tuple[str, ...]]] = {
    "mo_gymnasium.envs.lunar_lander.lunar_lander.MOLunarLander": (
        "landed",
        "shaping",
        "main_fuel",
        "side_fuel",
    ),
    "mo_gymnasium.envs.mountain_car.mountain_car.MOMountainCar": _mountain_car_objectives,
    "mo_gymnasium.envs.continuous_mountain_car.continuous_mountain_car.MOContinuousMountainCar": (
        "time_penalty",
        "fuel",
    ),
    "mo_gymnasium.envs.deep_sea_treasure.deep_sea_treasure.DeepSeaTreasure": (
        "treasure",
        "time_penalty",
    ),
}


def objective_names(env: gym.Env) -> tuple[str, ...] | None:
    """The objective names of a vector-reward env: its own ``objectives``, else those of
    ``MO_GYMNASIUM_OBJECTIVES``, else None."""
    base = env.unwrapped
    names = getattr(base, "objectives", None)
    if names is None:
        known = MO_GYMNASIUM_OBJECTIVES.get(f"{type(base).__module__}.{type(base).__qualname__}")
        names = known(base) if callable(known) else known
    return None if names is None else tuple(str(name) for name in names)


class VectorRewardEnv(gym.Wrapper):
    """Exposes ``reward_dim``, ``objectives`` and ``reward_space`` at the top of the wrapper
    stack, and turns a scalar reward into a float32 vector of one element."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        base = env.unwrapped
        reward_space = getattr(base, "reward_space", None)
        if reward_space is None:
            self.reward_dim = 1
            self.objectives: tuple[str, ...] = ("reward",)
            low, high = (
                env.unwrapped.reward_range
                if hasattr(base, "reward_range")
                else (
                    -np.inf,
                    np.inf,
                )
            )
            self.reward_space = gym.spaces.Box(
                np.float32(low), np.float32(high), shape=(1,), dtype=np.float32
            )
            self._scalar_reward = True
        else:
            self.reward_space = reward_space
            self.reward_dim = int(getattr(base, "reward_dim", reward_space.shape[0]))
            names = objective_names(env)
            if names is None or len(names) != self.reward_dim:
                names = tuple(f"objective_{i}" for i in range(self.reward_dim))
            self.objectives = names
            self._scalar_reward = False

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._scalar_reward:
            reward = np.array([reward], dtype=np.float32)
        return obs, reward, terminated, truncated, info


def _mo_gymnasium_installed() -> bool:
    from importlib.util import find_spec

    return find_spec("mo_gymnasium") is not None


def ensure_registered(env_id: str) -> None:
    """Register MO-Gymnasium's ids if ``env_id`` is not registered and mo-gymnasium is
    installed; the morl ids are always registered. Ids that name their module
    (``"module:id"``) are refused (:func:`refuse_module_id`), before gymnasium's lookup
    would import the module."""
    import morl.envs  # noqa: F401  (registers the morl environments)

    refuse_module_id(env_id)
    if env_id in gym.registry or not _mo_gymnasium_installed():
        return
    import mo_gymnasium  # noqa: F401  (registers MO-Gymnasium's environments)


def env_kwarg_names(env_id: str) -> tuple[str, ...] | None:
    """The keyword arguments ``make_env(env_id, ...)`` accepts, or None where they are not known
    (an entry point that takes ``**kwargs`` or cannot be inspected)."""
    ensure_registered(env_id)
    spec = gym.spec(env_id)
    creator = spec.entry_point
    try:
        if isinstance(creator, str):
            creator = load_env_creator(creator)
        parameters = inspect.signature(creator).parameters.values()
    except (TypeError, ValueError, ImportError, AttributeError, gym.error.Error):
        # gymnasium.error.DependencyNotInstalled (e.g. MuJoCo absent) is not an ImportError;
        # making the env says so to the user, where the study is validated.
        return None
    if any(parameter.kind is parameter.VAR_KEYWORD for parameter in parameters):
        return None
    own = [
        parameter.name
        for parameter in parameters
        if parameter.kind in (parameter.POSITIONAL_OR_KEYWORD, parameter.KEYWORD_ONLY)
    ]
    # gymnasium.make's own keywords, which make_env passes on, and make_env's own wrappers.
    return tuple(
        sorted(
            {
                *own,
                "max_episode_steps",
                "disable_env_checker",
                "action_repeat",
                "one_hot_observation",
            }
        )
    )


def env_ids() -> tuple[str, ...]:
    """Every id ``make_env`` accepts: gymnasium's registry, with the morl ids and, where
    mo-gymnasium is installed, MO-Gymnasium's (this imports mo-gymnasium)."""
    import morl.envs  # noqa: F401  (registers the morl environments)

    if _mo_gymnasium_installed():
        import mo_gymnasium  # noqa: F401  (registers MO-Gymnasium's environments)
    return tuple(sorted(gym.registry))


class EnvCreationError(ValueError):
    """gymnasium could not make the env; the message names it and says why."""


def refuse_module_id(env_id: str) -> None:
    """Refuse Gymnasium's ``"module:id"`` form, which imports ``module`` and so runs its code.

    An id is data (it comes from study files and run configs that others share); importing
    code is asked for by name instead, with ``import_env_module`` (``--env-module`` in the
    command line).
    """
    module, sep, name = env_id.partition(":")
    if sep:
        raise EnvCreationError(
            f"env id {env_id!r} names a module to import ({module!r}); an id never imports "
            f"code (allowed: a registered id such as {name!r}, with the module that "
            f"registers it imported by --env-module {module})"
        )


def import_env_module(module: str | None) -> None:
    """Import ``module`` (which runs its code) so that the env ids it registers exist; None
    (no ``--env-module`` given) imports nothing."""
    if module is None:
        return
    try:
        importlib.import_module(module)
    except ImportError as error:
        raise EnvCreationError(f"--env-module {module}: cannot import it: {error}") from None


def make_env(
    env_id: str, action_repeat: int = 1, one_hot_observation: bool = False, **kwargs: Any
) -> gym.Env:
    """``gymnasium.make(env_id, **kwargs)`` with a vector reward (see the module docstring).

    MO-Gymnasium's ids work when mo-gymnasium is installed. The passive environment checker is
    off by default (``disable_env_checker=True``): it warns about vector rewards and costs time
    on every step; pass ``disable_env_checker=False`` to keep it. ``action_repeat`` above 1
    holds each action for that many steps of the env (``morl.envs.wrappers.ActionRepeat``,
    outside its time limit, so ``max_episode_steps`` still counts the env's own steps).
    ``one_hot_observation=True`` turns a grid env's whole-number cells into one-hot vectors
    (``morl.envs.wrappers.OneHotObservation``).
    """
    from morl.envs.wrappers import ActionRepeat, OneHotObservation

    ActionRepeat.check_repeat(action_repeat)
    if not isinstance(one_hot_observation, bool):
        raise ValueError(
            f"one_hot_observation={one_hot_observation!r} is invalid; allowed: true or false"
        )
    ensure_registered(env_id)
    kwargs.setdefault("disable_env_checker", True)
    try:
        env = gym.make(env_id, **kwargs)
    except gym.error.Error as error:
        hint = ""
        if isinstance(error, gym.error.NameNotFound) and not _mo_gymnasium_installed():
            hint = " (MO-Gymnasium's ids need mo-gymnasium: pip install mo-gymnasium)"
        raise EnvCreationError(f"cannot make environment {env_id!r}: {error}{hint}") from error
    except (TypeError, ValueError, AssertionError) as error:
        # The env's constructor refused its keyword arguments; gymnasium re-raises a
        # TypeError with its own long suffix, so the constructor's own words are shown.
        cause = error.__cause__ if isinstance(error.__cause__, Exception) else error
        given = {k: v for k, v in kwargs.items() if k != "disable_env_checker"}
        raise EnvCreationError(
            f"cannot make environment {env_id!r} with {given}: {cause}"
        ) from error
    if one_hot_observation:
        try:
            env = OneHotObservation(env)
        except ValueError as error:
            raise EnvCreationError(f"cannot make environment {env_id!r}: {error}") from None
    if action_repeat > 1:
        env = ActionRepeat(env, action_repeat)
    return VectorRewardEnv(env)


class VectorRewardSyncVectorEnv(SyncVectorEnv):
    """gymnasium's SyncVectorEnv with rewards of shape [num_envs, reward_dim].

    Gymnasium's own SyncVectorEnv keeps one float per env for the rewards and fails on vector
    rewards. The envs must have a vector reward (``reward_dim``, as ``make_env``'s do).

    By default it runs in same-step autoreset mode: an episode's last observation arrives in
    ``info["final_obs"]`` (masked by ``info["_final_obs"]``) and the returned observation is
    already the next episode's first, so no reset transition is ever produced. Gymnasium's
    other modes are available through ``autoreset_mode``; in ``NEXT_STEP`` mode the reset
    step's rewards are zero vectors.
    """

    def __init__(
        self,
        env_fns: Sequence[Callable[[], gym.Env]],
        copy: bool = False,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
    ) -> None:
        super().__init__(env_fns, copy=copy, autoreset_mode=autoreset_mode)
        first = self.envs[0]
        self.reward_dim = int(first.get_wrapper_attr("reward_dim"))
        self.objectives = tuple(first.get_wrapper_attr("objectives"))
        self.reward_space = first.get_wrapper_attr("reward_space")
        self._rewards = np.zeros((self.num_envs, self.reward_dim), dtype=np.float32)


def make_vector_env(env_id: str, num_envs: int, **kwargs: Any) -> VectorRewardSyncVectorEnv:
    """``num_envs`` copies of ``make_env(env_id, **kwargs)`` in one same-step-autoreset vector env."""
    if num_envs < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    return VectorRewardSyncVectorEnv([lambda: make_env(env_id, **kwargs) for _ in range(num_envs)])


def lander_vector_env(
    num_envs: int = 1,
    *,
    continuous: bool = False,
    autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
    copy: bool = True,
    **kwargs: Any,
) -> VectorRewardSyncVectorEnv:
    """The lander ids' ``vector_entry_point``: ``gymnasium.make_vec(id, num_envs=n)``.

    ``n`` landers, each made as ``gymnasium.make`` makes it (time limit included), in a
    :class:`VectorRewardSyncVectorEnv` whose rewards have shape ``(n, 4)``. The autoreset mode
    and ``copy`` default to those of Gymnasium's ``make_vec`` (``NEXT_STEP``, copied
    observations); both can be passed to ``make_vec`` as keyword arguments. Other keyword
    arguments (``render_mode``, ``enable_wind``, ``max_episode_steps``, ...) go to each env.
    """
    from morl.envs import CONTINUOUS_ID, DISCRETE_ID

    if num_envs < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    env_id = CONTINUOUS_ID if continuous else DISCRETE_ID
    return VectorRewardSyncVectorEnv(
        [lambda: make_env(env_id, **kwargs) for _ in range(num_envs)],
        copy=copy,
        autoreset_mode=autoreset_mode,
    )
