"""Learning benchmarks: median over seeds of the greedy evaluation return, per case.

Each case is one environment, agent preset, scalarizer and step budget. Both the best
evaluation reached within the budget and the final one are reported (median of the seeds).

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/learning.py cartpole --seeds 0 1 2
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/learning.py --list
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/learning.py lander_dqn --sb3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

os.environ.setdefault("OMP_NUM_THREADS", "1")

from morl.agents.dqn.learner import epsilon_at  # noqa: E402  (after the thread setting)
from morl.hyperparams import tuned_settings  # noqa: E402

LANDER = "morl/MOLunarLander-v0"


def sb3_dqn_schedule(config: Any, steps: int) -> dict[str, Any]:
    """stable-baselines3 DQN's arguments that carry a morl DQN config's optimiser step, replay
    and update schedule (``buffer_size`` None, the whole run, becomes ``steps``)."""
    return {
        "learning_rate": config.learning_rate,
        "batch_size": config.batch_size,
        "buffer_size": config.buffer_size or steps,
        "learning_starts": config.learning_starts,
        "gamma": config.gamma,
        "train_freq": config.train_every,
        "gradient_steps": config.gradient_steps,
        "target_update_interval": config.target_update_every,
    }


# The zoo cases train rl-baselines3-zoo's tuned DQN settings for their envs (network, learning
# rate, batch, buffer, update schedule, exploration) as morl ships them in morl.hyperparams,
# where each entry names its source; ZOO_LANDER is the family's lander entry without pdqn's
# refinement.
ZOO_CARTPOLE = tuned_settings("dqn", "CartPole-v1")
ZOO_ACROBOT = tuned_settings("dqn", "Acrobot-v1")
ZOO_MOUNTAINCAR = tuned_settings("dqn", "MountainCar-v0")
ZOO_LANDER = tuned_settings("dqn", LANDER)


def _lander_case(agent: str, overrides: dict, eval_every: int, eval_episodes: int) -> tuple:
    """The lander target case: Gymnasium's weighting, 150k steps, evaluation mean >= 200."""
    return (LANDER, agent, "gymnasium", 150_000, overrides, eval_every, eval_episodes, 200.0)


# The same at the thesis's replay ratio (one gradient step per 4 transitions): prioritized
# replay at one step per transition re-fits its highest-priority transitions until it diverges.
TUNED_LANDER = {**ZOO_LANDER, "gradient_steps": 1}


class Case(NamedTuple):
    """One learning benchmark: an env, an agent preset with overrides, a budget and a target."""

    env_id: str
    agent: str
    scalarizer: str | None
    steps: int
    overrides: dict
    eval_every: int
    eval_episodes: int
    target: float | None
    num_envs: int | None = None  # None: the preset's own
    reference: str | None = None  # the published figure this case is compared with


# rl-baselines3-zoo's A2C for LunarLander-v2 (200k steps; published 155.8 +- 80.4).
ZOO_A2C_LANDER = {
    "n_steps": 5,
    "gamma": 0.995,
    "learning_rate": 8.3e-4,
    "anneal_learning_rate": True,
    "optimizer": "rmsprop",
    "entropy_coef": 1e-5,
    "max_grad_norm": 0.5,
}
# rl-baselines3-zoo's PPO for LunarLander-v2 and LunarLanderContinuous-v2 (1M steps, 16 envs;
# published 242.1 +- 31.8 and 270.9 +- 32.1), with SB3's PPO defaults for the rest.
ZOO_PPO_LANDER = {
    "n_steps": 1024,
    "minibatches": 16 * 1024 // 64,
    "epochs": 4,
    "learning_rate": 3e-4,
    "anneal_learning_rate": False,
    "gae_lambda": 0.98,
    "gamma": 0.999,
    "entropy_coef": 0.01,
    "adam_eps": 1e-5,
}
GYM_LANDER = "LunarLander-v3"
CONTINUOUS_LANDER = "morl/MOLunarLanderContinuous-v0"

ON_POLICY_CASES = {
    # CleanRL's PPO table (500k steps): CartPole-v1 488.75, Acrobot-v1 -82.48, MountainCar -200.
    "ppo_cartpole": Case(
        "CartPole-v1",
        "ppo",
        None,
        500_000,
        {},
        50_000,
        10,
        488.0,
        reference="CleanRL PPO 488.75 +- 18.40 at 500k",
    ),
    "ppo_acrobot": Case(
        "Acrobot-v1",
        "ppo",
        None,
        500_000,
        {},
        50_000,
        10,
        -86.0,
        reference="CleanRL PPO -82.48 +- 5.93 at 500k",
    ),
    "ppo_mountaincar": Case(
        "MountainCar-v0",
        "ppo",
        None,
        500_000,
        {},
        50_000,
        10,
        None,
        reference="CleanRL PPO -200 at 500k",
    ),
    "a2c_lander_zoo": Case(
        LANDER,
        "a2c",
        "gymnasium",
        200_000,
        ZOO_A2C_LANDER,
        20_000,
        10,
        None,
        8,
        "rl-zoo A2C 155.8 +- 80.4 at 200k",
    ),
    "a2c_gym_lander_zoo": Case(
        GYM_LANDER,
        "a2c",
        None,
        200_000,
        ZOO_A2C_LANDER,
        20_000,
        10,
        None,
        8,
        "rl-zoo A2C 155.8 +- 80.4 at 200k",
    ),
    "ppo_lander_zoo": Case(
        LANDER,
        "ppo",
        "gymnasium",
        1_000_000,
        ZOO_PPO_LANDER,
        100_000,
        10,
        None,
        16,
        "rl-zoo PPO 242.1 +- 31.8 at 1M",
    ),
    "ppo_gym_lander_zoo": Case(
        GYM_LANDER,
        "ppo",
        None,
        1_000_000,
        ZOO_PPO_LANDER,
        100_000,
        10,
        None,
        16,
        "rl-zoo PPO 242.1 +- 31.8 at 1M",
    ),
    "ppo_lander_continuous_zoo": Case(
        CONTINUOUS_LANDER,
        "ppo",
        "gymnasium",
        1_000_000,
        ZOO_PPO_LANDER,
        100_000,
        10,
        None,
        16,
        "rl-zoo PPO 270.9 +- 32.1 at 1M",
    ),
    # The thesis's A2C (16 envs, 10-step rollouts) on the lander at 150k, in both weightings.
    "a2c_lander_thesis_gymnasium": Case(LANDER, "a2c", "gymnasium", 150_000, {}, 15_000, 10, 200.0),
    "a2c_lander_thesis_thesis": Case(LANDER, "a2c", "thesis", 150_000, {}, 15_000, 10, None),
    # The course report's variants on CartPole-v1 (one env; see variants_table).
    "ac_one_step_cartpole": Case(
        "CartPole-v1", "ac_one_step", None, 100_000, {}, 10_000, 10, 475.0
    ),
    "ac_n_step_cartpole": Case("CartPole-v1", "ac_n_step", None, 100_000, {}, 10_000, 10, 475.0),
    "ac_full_return_cartpole": Case(
        "CartPole-v1", "ac_full_return", None, 100_000, {}, 10_000, 10, 475.0
    ),
}

GYM_CONTINUOUS_LANDER = "LunarLanderContinuous-v3"
# rl-zoo's Pendulum-v1 settings for DDPG and TD3 (20k steps; published -152.1 +- 94.3 and
# -151.9 +- 90.2), on 64-64 nets instead of 400-300, which the numpy step trains in seconds.
ZOO_PENDULUM = {
    "actor_hidden_sizes": [64, 64],
    "critic_hidden_sizes": [64, 64],
    "actor_learning_rate": 1e-3,
    "critic_learning_rate": 1e-3,
    "gamma": 0.98,
    "buffer_size": 200_000,
    "learning_starts": 10_000,
    "exploration_noise": 0.1,
}

ZOO_TD3_LANDER = "rl-zoo TD3 207.5 +- 67.6 at 300k"
ZOO_DDPG_LANDER = "rl-zoo DDPG 230.2 +- 92.4 at 300k"


def lander_cases(name: str, preset: str, reference: str) -> dict[str, Case]:
    """The continuous-lander goal (a final evaluation >= 200 within 150k steps) for ``preset``
    on morl's lander (``<name>_lander``, the Gymnasium weighting) and on Box2D's
    (``<name>_gym_lander``)."""
    return {
        f"{name}_lander": Case(
            CONTINUOUS_LANDER,
            preset,
            "gymnasium",
            150_000,
            {},
            10_000,
            10,
            200.0,
            reference=reference,
        ),
        f"{name}_gym_lander": Case(
            GYM_CONTINUOUS_LANDER,
            preset,
            None,
            150_000,
            {},
            10_000,
            10,
            200.0,
            reference=reference,
        ),
    }


DDPG_CASES = {
    **lander_cases("td3", "td3_lander", ZOO_TD3_LANDER),
    # The same with 3-step returns and gamma 0.99, and with one critic besides.
    **lander_cases("td3_nstep", "td3_lander_nstep", ZOO_TD3_LANDER),
    **lander_cases("ddpg_nstep", "ddpg_lander_nstep", ZOO_DDPG_LANDER),
    # rl-zoo's own settings (400-300 nets), the reference runs at their 300k budget.
    "td3_zoo_lander": Case(
        CONTINUOUS_LANDER,
        "td3_zoo_lander",
        "gymnasium",
        300_000,
        {},
        20_000,
        10,
        200.0,
        reference=ZOO_TD3_LANDER,
    ),
    "ddpg_zoo_lander": Case(
        CONTINUOUS_LANDER,
        "ddpg_zoo_lander",
        "gymnasium",
        300_000,
        {},
        20_000,
        10,
        200.0,
        reference=ZOO_DDPG_LANDER,
    ),
    "td3_pendulum": Case(
        "Pendulum-v1",
        "td3",
        None,
        20_000,
        ZOO_PENDULUM,
        2_000,
        10,
        None,
        reference="rl-zoo TD3 -151.9 +- 90.2 at 20k",
    ),
    "ddpg_pendulum": Case(
        "Pendulum-v1",
        "ddpg",
        None,
        20_000,
        {**ZOO_PENDULUM, "policy_delay": 1},
        2_000,
        10,
        None,
        reference="rl-zoo DDPG -152.1 +- 94.3 at 20k",
    ),
}

CASES = {
    # name: (env_id, agent, scalarizer spec, steps, overrides, eval_every, eval_episodes, target)
    "cartpole": ("CartPole-v1", "dqn", None, 50_000, ZOO_CARTPOLE, 5_000, 10, 475.0),
    "cartpole_thesis": ("CartPole-v1", "dqn", None, 50_000, {}, 5_000, 10, 475.0),
    # Gymnasium's Box2D LunarLander-v3 (scalar reward), as a check of the agent apart from the port.
    "gym_lander_dqn": ("LunarLander-v3", "dqn", None, 150_000, {}, 25_000, 5, 200.0),
    "lander_dqn": _lander_case("dqn", {}, 25_000, 5),
    "lander_pdqn": _lander_case("pdqn", {}, 25_000, 5),
    # The same runs evaluated more often and with more episodes (10 every 10k steps).
    "lander_dqn_eval10k": _lander_case("dqn", {}, 10_000, 10),
    "lander_pdqn_eval10k": _lander_case("pdqn", {}, 10_000, 10),
    "lander_dqn_zoo": _lander_case("dqn", ZOO_LANDER, 10_000, 10),
    # The zoo and tuned cases were measured with the PER paper's replay, which is per_dqn's
    # since pdqn became the thesis's ReinforcementLearning.jl PDQN.
    "lander_pdqn_zoo": _lander_case("per_dqn", ZOO_LANDER, 10_000, 10),
    "lander_dqn_tuned": _lander_case("dqn", TUNED_LANDER, 10_000, 10),
    "lander_pdqn_tuned": _lander_case("per_dqn", TUNED_LANDER, 10_000, 10),
    "acrobot": ("Acrobot-v1", "dqn", None, 100_000, ZOO_ACROBOT, 10_000, 10, None),
    "acrobot_thesis": ("Acrobot-v1", "dqn", None, 100_000, {}, 10_000, 10, None),
    "mountaincar": ("MountainCar-v0", "dqn", None, 120_000, ZOO_MOUNTAINCAR, 10_000, 10, None),
    "mountaincar_thesis": ("MountainCar-v0", "dqn", None, 120_000, {}, 10_000, 10, None),
}
CASES = {name: Case(*case) for name, case in CASES.items()} | ON_POLICY_CASES | DDPG_CASES


def _seed_record(seed: int, curve: dict[int, float], target: float | None, seconds: float) -> dict:
    """One seed's outcome from its evaluation curve (step -> mean evaluation return)."""
    reached = [step for step, value in curve.items() if target is not None and value >= target]
    return {
        "seed": seed,
        "final": curve[max(curve)],
        "best": max(curve.values()),
        "first_step_at_target": reached[0] if reached else None,
        "curve": {str(k): round(v, 1) for k, v in curve.items()},
        "seconds": round(seconds, 1),
    }


def _episode_figures(episodes: list[dict], target: float | None) -> dict:
    """Training-episode figures of the course report: the episodes until the mean return of
    the last 100 training episodes first reaches ``target`` ("episodes to solve"), and the
    standard deviation of the training returns over the run's last 100 episodes."""
    utilities = [row["utility"] for row in episodes]
    solved = None
    if target is not None:
        for k in range(100, len(utilities) + 1):
            if statistics.fmean(utilities[k - 100 : k]) >= target:
                solved = k
                break
    last = utilities[-100:]
    return {
        "episodes": len(utilities),
        "episodes_to_solve": solved,
        "last100_mean": round(statistics.fmean(last), 1) if last else None,
        "last100_std": round(statistics.pstdev(last), 1) if len(last) > 1 else None,
    }


def _summary(name: str, per_seed: list[dict], **extra: object) -> dict:
    """The case's medians over its seeds."""
    case = CASES[name]
    env_id, steps, target = case.env_id, case.steps, case.target
    return {
        "case": name,
        "env": env_id,
        "steps": steps,
        "target": target,
        "seeds": [r["seed"] for r in per_seed],
        "median_final": statistics.median(r["final"] for r in per_seed),
        "finals": [r["final"] for r in per_seed],
        "median_best": statistics.median(r["best"] for r in per_seed),
        "seeds_at_target": sum(r["first_step_at_target"] is not None for r in per_seed),
        "reference": case.reference,
        "median_seconds": statistics.median(r["seconds"] for r in per_seed),
        **extra,
    }


def case_config(
    name: str,
    seed: int,
    steps: int | None = None,
    extra_overrides: dict | None = None,
    hyperparams: str = "case",
):
    """The TrainConfig of one seed of a case (optionally shorter, or with more overrides).

    ``hyperparams``: "case" trains the case's own overrides; "tuned" replaces them with the
    settings shipped in morl.hyperparams for its agent and env (``--hyperparams tuned``)."""
    from morl import scalarizers
    from morl.train import TrainConfig

    case = CASES[name]
    overrides = case.overrides
    if hyperparams == "tuned":
        overrides = tuned_settings(case.agent, case.env_id)
    spec = case.scalarizer
    return TrainConfig(
        env_id=case.env_id,
        agent=case.agent,
        scalarizer=None if spec is None else scalarizers.parse(spec).to_config(),
        seed=seed,
        steps=case.steps if steps is None else steps,
        overrides={**overrides, **(extra_overrides or {})},
        eval_every=case.eval_every,
        eval_episodes=case.eval_episodes,
        num_envs=case.num_envs,
    )


def run_case(
    name: str,
    seeds: list[int],
    progress: bool,
    steps: int | None = None,
    extra_overrides: dict | None = None,
    hyperparams: str = "case",
) -> dict:
    """Train the case once per seed (``case_config`` says how); the per-seed records and
    their summary."""
    from morl.train import train

    case = CASES[name]
    target = case.target
    per_seed = []
    for seed in seeds:
        config = case_config(name, seed, steps, extra_overrides, hyperparams)
        start = time.perf_counter()
        result = train(config, progress=progress)
        by_step: dict[int, list[float]] = {}
        for row in result.evaluations:
            by_step.setdefault(row["step"], []).append(row["utility"])
        curve = {step: statistics.fmean(values) for step, values in sorted(by_step.items())}
        per_seed.append(_seed_record(seed, curve, target, time.perf_counter() - start))
        per_seed[-1].update(_episode_figures(result.episodes, target))
        print(json.dumps({"case": name, **per_seed[-1]}), flush=True)
    return _summary(
        name,
        per_seed,
        agent=case.agent,
        scalarizer=case.scalarizer,
        steps=config.steps,
        overrides=extra_overrides or {},
        hyperparams=hyperparams,
    )


def sb3_learn_with_evaluations(
    model, steps: int, eval_every: int, evaluate: Callable[[], float]
) -> dict[int, float]:
    """Train an SB3 ``model`` for ``steps`` in one ``learn`` call, scoring it with
    ``evaluate()`` each time its step count passes a multiple of ``eval_every``; the curve
    (step -> score).

    One call, not one per evaluation: SB3 measures its schedules (DQN's exploration, annealed
    learning rates) against the total of the ``learn`` call, so ``learn(eval_every,
    reset_num_timesteps=False)`` in a loop restarts every schedule from the end of the last
    chunk (DQN's epsilon reached its end value within the first chunk and never rose again).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    curve: dict[int, float] = {}

    class Evaluations(BaseCallback):
        def _on_step(self) -> bool:
            due = self.num_timesteps // eval_every * eval_every
            if due >= eval_every and due not in curve:
                curve[due] = evaluate()
            return True

    model.learn(steps, callback=Evaluations())
    return curve


def sb3_exploration(config: Any, steps: int) -> Callable[[float], float]:
    """SB3 DQN's exploration schedule for a morl DQN config: SB3 asks it for epsilon at each
    step by the share of the run still to go, which gives the step count back."""
    if config.epsilon_schedule == "per_episode":
        raise SystemExit("SB3's exploration is a function of steps: no per_episode schedule")

    def epsilon(progress_remaining: float) -> float:
        return epsilon_at(config, round((1.0 - progress_remaining) * steps))

    return epsilon


def run_sb3_case(name: str, seeds: list[int]) -> dict:
    """The same case with stable-baselines3's DQN, mapped from the morl hyperparameters.

    SB3's exploration is a function of its training progress, so the config's own schedule
    replaces its linear one (``sb3_exploration``); a time limit is bootstrapped or learned as
    terminal as the config says (SB3's ``handle_timeout_termination``). PyTorch's default
    initialisation stays (SB3 has no Glorot option); gradient clipping is off as in morl's
    presets. The morl lander is scalarized for SB3 with ``ScalarizedReward``; evaluation is the
    same ``evaluate_policy`` (same seeds) with SB3's deterministic action.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3 import DQN

    from morl import scalarizers
    from morl.agents import make_config
    from morl.envs.adapters import make_env
    from morl.evaluate import evaluate_policy

    torch.set_num_threads(1)
    env_id, agent, spec, steps, overrides, eval_every, eval_episodes, target = CASES[name][:8]
    if agent != "dqn":
        raise SystemExit(f"case {name!r}: only the dqn preset has an SB3 counterpart")
    config = make_config(agent, overrides)
    scalarizer = scalarizers.parse(spec) if spec else None
    per_seed = []
    for seed in seeds:
        if scalarizer is None:
            env = gym.make(env_id)
        else:
            from morl.envs.wrappers import ScalarizedReward

            env = ScalarizedReward(make_env(env_id), scalarizer)
        model = DQN(
            "MlpPolicy",
            env,
            **sb3_dqn_schedule(config, steps),
            exploration_fraction=config.epsilon_decay_steps / steps,
            exploration_initial_eps=config.epsilon_start,
            exploration_final_eps=config.epsilon_end,
            max_grad_norm=1e10,
            replay_buffer_kwargs={"handle_timeout_termination": config.bootstrap_truncated},
            policy_kwargs={
                "net_arch": list(config.hidden_sizes),
                "activation_fn": torch.nn.LeakyReLU,
            },
            seed=seed,
            device="cpu",
            verbose=0,
        )
        model.exploration_schedule = sb3_exploration(config, steps)

        def evaluate(model=model, seed=seed) -> float:
            returns = evaluate_policy(
                env_id,
                {},
                lambda obs: int(model.predict(obs, deterministic=True)[0]),
                eval_episodes,
                seed,
            )
            utilities = returns @ scalarizer.weights if scalarizer is not None else returns[:, 0]
            return float(utilities.mean())

        start = time.perf_counter()
        curve = sb3_learn_with_evaluations(model, steps, eval_every, evaluate)
        per_seed.append(_seed_record(seed, curve, target, time.perf_counter() - start))
        print(json.dumps({"case": name, "peer": "sb3", **per_seed[-1]}), flush=True)
    return _summary(name, per_seed, peer="sb3")


def sb3_on_policy_kwargs(agent: str, overrides: dict, num_envs: int) -> tuple[str, dict]:
    """SB3's A2C or PPO with the settings of a morl actor-critic preset and overrides.

    Both use 64-64 tanh actor and critic networks with orthogonal initialisation. A morl
    config with clip_range is PPO; without, A2C. SB3 knows one optimiser per algorithm with
    Adam or RMSprop for A2C, and a schedule for the annealed learning rate.
    """
    from stable_baselines3.common.utils import get_linear_fn

    from morl.agents import make_config

    config = make_config(agent, overrides)
    rate = (
        get_linear_fn(config.learning_rate, 0.0, 1.0)
        if config.anneal_learning_rate
        else config.learning_rate
    )
    common = {
        "n_steps": config.n_steps,
        "gamma": config.gamma,
        "gae_lambda": config.gae_lambda,
        "learning_rate": rate,
        "ent_coef": config.entropy_coef,
        "vf_coef": config.value_coef,
        "max_grad_norm": config.max_grad_norm or 1e10,
        "normalize_advantage": config.normalize_advantage,
    }
    if config.advantage != "gae" or config.shared_trunk:
        raise SystemExit(f"{agent}: only GAE with separate networks has an SB3 counterpart")
    if config.clip_range is None:
        return "A2C", {**common, "use_rms_prop": config.optimizer == "rmsprop"}
    return "PPO", {
        **common,
        "batch_size": num_envs * config.n_steps // config.minibatches,
        "n_epochs": config.epochs,
        "clip_range": config.clip_range,
        "clip_range_vf": config.clip_range_value,
        "target_kl": config.target_kl,
    }


def run_sb3_on_policy_case(name: str, seeds: list[int]) -> dict:
    """The same actor-critic case with SB3's A2C or PPO on the same env, evaluated by the same
    ``evaluate_policy`` (same seeds) with SB3's deterministic action. The morl lander is
    scalarized for SB3 with ``ScalarizedReward``."""
    import stable_baselines3
    import torch
    from stable_baselines3.common.env_util import make_vec_env

    from morl import scalarizers
    from morl.agents import recommended_num_envs
    from morl.envs.adapters import make_env
    from morl.envs.wrappers import ScalarizedReward
    from morl.evaluate import evaluate_policy

    torch.set_num_threads(1)
    case = CASES[name]
    num_envs = case.num_envs or recommended_num_envs(case.agent)
    algorithm, kwargs = sb3_on_policy_kwargs(case.agent, case.overrides, num_envs)
    scalarizer = scalarizers.parse(case.scalarizer) if case.scalarizer else None
    per_seed = []
    for seed in seeds:
        if scalarizer is None:
            env = make_vec_env(case.env_id, n_envs=num_envs, seed=seed)
        else:
            env = make_vec_env(
                lambda: ScalarizedReward(make_env(case.env_id), scalarizer),
                n_envs=num_envs,
                seed=seed,
            )
        model = getattr(stable_baselines3, algorithm)(
            "MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs
        )

        def evaluate(model=model, seed=seed) -> float:
            def act(obs):
                action = model.predict(obs, deterministic=True)[0]
                return int(action) if action.ndim == 0 else action

            returns = evaluate_policy(case.env_id, {}, act, case.eval_episodes, seed)
            utilities = returns @ scalarizer.weights if scalarizer is not None else returns[:, 0]
            return float(utilities.mean())

        start = time.perf_counter()
        curve = sb3_learn_with_evaluations(model, case.steps, case.eval_every, evaluate)
        per_seed.append(_seed_record(seed, curve, case.target, time.perf_counter() - start))
        print(json.dumps({"case": name, "peer": "sb3", **per_seed[-1]}), flush=True)
    return _summary(name, per_seed, peer=f"sb3 {algorithm}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"any of: {', '.join(CASES)}")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--progress", action="store_true")
    parser.add_argument(
        "--sb3", action="store_true", help="run SB3's DQN, A2C or PPO on the same cases"
    )
    parser.add_argument("--steps", type=int, default=None, help="shorter runs, for diagnostics")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra hyperparameter override on top of the case's (morl runs only)",
    )
    parser.add_argument(
        "--hyperparams",
        choices=("case", "tuned"),
        default="case",
        help="tuned: train the settings shipped in morl.hyperparams instead of the case's own",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="also append each case's summary to this file, one JSON object a line (the "
        "record paper_figs/report.py reads, e.g. benchmarks/thesis_control.jsonl)",
    )
    args = parser.parse_args()
    if args.list or not args.cases:
        for name, case in CASES.items():
            print(name, tuple(case[:4]), case.overrides or "preset defaults")
        return
    if args.steps is not None and args.steps < 1:
        raise SystemExit(f"--steps must be at least 1, got {args.steps}")
    for name in args.cases:
        if name not in CASES:
            raise SystemExit(f"unknown case {name!r}; cases: {', '.join(CASES)}")
        if args.sb3:
            if args.set or args.steps:
                raise SystemExit("--set and --steps apply to morl runs only, not with --sb3")
            peer = run_sb3_on_policy_case if name in ON_POLICY_CASES else run_sb3_case
            summary = peer(name, args.seeds)
        else:
            bad = [item for item in args.set if "=" not in item]
            if bad:
                raise SystemExit(f"--set {bad[0]!r}: expected KEY=VALUE, e.g. gradient_steps=1")
            extra = dict(item.split("=", 1) for item in args.set)
            summary = run_case(name, args.seeds, args.progress, args.steps, extra, args.hyperparams)
        print(json.dumps(summary), flush=True)
        if args.out is not None:
            record = {**summary, "command": " ".join(sys.argv[1:]), "date": time.strftime("%F")}
            with args.out.open("a") as out:
                out.write(json.dumps(record) + "\n")


if __name__ == "__main__":
    main()
