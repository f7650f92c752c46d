"""What exists to run: env ids, agent presets, hyperparameters, scalarizers.

The study's validation asks these questions; the answers come from the parts that own them, so
a plugin scalarizer or a newly registered env is accepted without touching the study code.
"""

from __future__ import annotations

from typing import Any


def env_ids() -> tuple[str, ...]:
    """Every env id registered with gymnasium, the morl envs included (MO-Gymnasium's once
    ``env_known`` has registered them)."""
    import gymnasium

    import morl.envs  # noqa: F401 - registers the morl envs

    return tuple(sorted(gymnasium.envs.registry.keys()))


def env_known(env_id: str) -> bool:
    """Whether ``make_env`` accepts ``env_id``: a registered id, or one of MO-Gymnasium's
    where mo-gymnasium is installed (registered on demand, as ``make_env`` does)."""
    import gymnasium

    from morl.envs.adapters import ensure_registered

    ensure_registered(env_id)
    return env_id in gymnasium.envs.registry


def env_facts(
    env_id: str, kwargs: dict[str, Any]
) -> tuple[tuple[str, ...], float | None, Any, Any]:
    """The objective names, the solved threshold (spec reward_threshold), the action space and
    the observation space."""
    from morl.envs.adapters import make_env

    env = make_env(env_id, **kwargs)
    try:
        objectives = tuple(str(name) for name in env.get_wrapper_attr("objectives"))
        threshold = env.spec.reward_threshold if env.spec is not None else None
        space = env.action_space
        observations = env.observation_space
    finally:
        env.close()
    return objectives, None if threshold is None else float(threshold), space, observations


def env_settings(env_id: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Every keyword argument the env is made with: its constructor's defaults, then its
    registration's kwargs, then ``kwargs``, keeping only JSON values. A run's results depend
    on these, so a changed env default changes its run id (an entry point that cannot be
    inspected gives what is known: the registration's and the given kwargs)."""
    import inspect
    import json

    import gymnasium
    from gymnasium.envs.registration import load_env_creator

    from morl.envs.adapters import ensure_registered

    ensure_registered(env_id)
    try:
        spec = gymnasium.spec(env_id)
    except gymnasium.error.Error:
        return dict(kwargs)
    defaults: dict[str, Any] = {}
    try:
        creator = spec.entry_point
        if isinstance(creator, str):
            creator = load_env_creator(creator)
        for parameter in inspect.signature(creator).parameters.values():
            if parameter.default is not inspect.Parameter.empty:
                defaults[parameter.name] = parameter.default
    except (TypeError, ValueError, ImportError, AttributeError):
        pass
    merged = {**defaults, **dict(spec.kwargs), **kwargs}

    def plain(value: Any) -> bool:
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            return False
        return True

    return {key: value for key, value in sorted(merged.items()) if plain(value)}


def env_return_bounds(
    env_id: str, kwargs: dict[str, Any]
) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
    """The documented bounds (low, high) of an episode's return vector of ``env_id``, from
    the env's ``episode_return_bounds`` and its time limit; None when it documents none."""
    from morl.envs.adapters import make_env

    env = make_env(env_id, **kwargs)
    try:
        try:
            bounds = env.get_wrapper_attr("episode_return_bounds")
        except AttributeError:
            return None
        limit = env.spec.max_episode_steps if env.spec is not None else None
        if limit is None:
            return None
        low, high = bounds(int(limit))
    finally:
        env.close()
    return tuple(float(v) for v in low), tuple(float(v) for v in high)


def agent_presets() -> tuple[str, ...]:
    """The names of the agent presets, of every algorithm."""
    from morl.agents import preset_names

    return tuple(sorted(preset_names()))


def agent_hyperparameters(preset: str | None) -> tuple[str, ...]:
    """Every hyperparameter an override of ``preset`` may name (its algorithm's); for None,
    those of every algorithm."""
    from morl.agents import ALGORITHMS, algorithm_of

    if preset is not None:
        return algorithm_of(preset).config_class.names()
    names = {name for algorithm in ALGORITHMS.values() for name in algorithm.config_class.names()}
    return tuple(sorted(names))


def agent_action_space_problem(preset: str, action_space: Any) -> str | None:
    """Why ``preset`` cannot act in ``action_space`` (with the presets that can), or None."""
    from morl.agents.registry import unsupported_action_space

    return unsupported_action_space(preset, action_space)


def agent_problem(preset: str, overrides: dict[str, Any]) -> str | None:
    """Why ``overrides`` do not make a valid config of ``preset``, or None."""
    from morl.agents import make_config

    try:
        make_config(preset, overrides)
    except (KeyError, TypeError, ValueError) as error:
        return str(error)
    return None


def scalarizer_names() -> tuple[str, ...]:
    """Every registered scalarizer, plugins included."""
    from morl import scalarizers

    return tuple(sorted(scalarizers.available()))


def scalarizer_problem(
    name: str, params: dict[str, Any], objectives: tuple[str, ...]
) -> str | None:
    """Why the scalarizer ``name(**params)`` does not fit an env with ``objectives``, or None."""
    from morl import scalarizers

    try:
        scalarizer = scalarizers.get(name, **params)
    except (TypeError, ValueError) as error:
        return str(error)
    if scalarizer.num_objectives != len(objectives):
        return (
            f"scalarizer {name!r} has {scalarizer.num_objectives} objectives, but the env has "
            f"{len(objectives)} ({', '.join(objectives)})"
        )
    try:
        # A named preset's objectives (gymnasium's, the thesis's) must be the env's, in order:
        # its weights mean nothing on another layout of as many objectives.
        scalarizer.check_compatible(len(objectives), objectives, where="env")
    except ValueError as error:
        return str(error)
    return None
