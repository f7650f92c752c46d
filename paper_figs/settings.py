"""Each seed document's settings beside ours: the value it gives, the line it gives it on (in
``../shared/seeds/``, or the source file of the code it ran), our value as the code resolves
it, and where that lives. REPORT.md renders these tables; ``tests/test_paper_settings.py``
checks that every row without a note of difference has our value equal to the published one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cleanrl
import thesis
import tutorial

from morl.agents import make_config, recommended_num_envs


@dataclass(frozen=True)
class Setting:
    """One setting of a seed document beside ours."""

    name: str
    published: Any  # the document's value (compared with ours where ``differs`` is empty)
    line: str  # where the document gives it: "001:236", or a source file and line
    ours: Callable[[], Any]  # our value, as the code resolves it now
    where: str  # where ours lives in the code
    differs: str = ""  # how and why ours differs; empty: ours is the published value

    def matches(self) -> bool:
        """Whether our value is the published one (floats to 1e-9 relative)."""
        ours, published = self.ours(), self.published
        if isinstance(published, float) or isinstance(ours, float):
            return math.isclose(float(ours), float(published), rel_tol=1e-9)
        if isinstance(published, tuple | list):
            return tuple(ours) == tuple(published)
        return ours == published


def option(preset: str, name: str) -> Callable[[], Any]:
    """Our value of hyperparameter ``name`` in ``preset``, resolved when asked."""
    return lambda: getattr(make_config(preset, {}), name)


def pdqn_priority(config: Any) -> str:
    """A prioritized config's priority, in the words of the thesis row."""
    source = {"td_loss": "Huber loss", "td_error": "|TD error|"}[config.priority_source]
    return f"({source} + {config.priority_eps:g}) ** {config.priority_alpha:g}"


def fixed_beta(config: Any) -> float | str:
    """The importance-sampling exponent of a config that keeps it fixed, else "annealed"."""
    if config.priority_beta_start == config.priority_beta_end:
        return config.priority_beta_start
    return "annealed"


def a2c_network(config: Any) -> str:
    """An on-policy config's networks, in the words of the thesis row."""
    sizes = "-".join(map(str, config.actor_hidden_sizes))
    if config.critic_hidden_sizes != config.actor_hidden_sizes:
        sizes += " (critic " + "-".join(map(str, config.critic_hidden_sizes)) + ")"
    activation = {"leaky_relu": "leaky ReLU"}.get(config.activation, config.activation)
    init = {"glorot": "Glorot uniform"}.get(config.init, config.init)
    return f"small_net_model: {sizes} {activation}, {init}"


RLZOO = "ReinforcementLearningZoo v0.1.7"  # the thesis's Manifest.toml pins it (RL.jl 0.6.0)
RLCORE = "ReinforcementLearningCore v0.4.6"
PRESETS = "morl/agents/dqn/presets.py"
CONFIG = "morl/agents/dqn/config.py"

THESIS: tuple[Setting, ...] = (
    Setting(
        "steps per run (DQN family)",
        150_000,
        "001:234",
        lambda: thesis.FULL.steps,
        "paper_figs/thesis.py FULL",
    ),
    Setting(
        "steps of the longer PDQN run (figure 4.7)",
        400_000,
        "001:311, 001:318",
        lambda: thesis.LONG_STEPS[False],
        "paper_figs/thesis.py LONG_STEPS",
    ),
    Setting("minibatch", 64, "001:236", option("dqn", "batch_size"), CONFIG),
    Setting(
        "min_replay_history (transitions before learning)",
        100,
        "001:239",
        option("dqn", "learning_starts"),
        CONFIG,
    ),
    Setting(
        "replay capacity",
        "the run's length",
        "001:243 (capacity = duration)",
        lambda: "the run's length" if make_config("dqn", {}).buffer_size is None else "other",
        CONFIG + " buffer_size=None",
    ),
    Setting(
        "explorer kind",
        ":exp, 0.01 + 0.99 exp(-t / 3000)",
        "001:629-634",
        lambda: {"asymptotic": ":exp, 0.01 + 0.99 exp(-t / 3000)"}.get(
            make_config("dqn", {}).epsilon_schedule, make_config("dqn", {}).epsilon_schedule
        ),
        PRESETS + " THESIS_EXPLORATION",
    ),
    Setting("epsilon's stable value", 0.01, "001:632", option("dqn", "epsilon_end"), PRESETS),
    Setting(
        "epsilon's decay steps", 3000, "001:241", option("dqn", "epsilon_decay_steps"), PRESETS
    ),
    Setting(
        "epsilon at the first step (ϵ_init)",
        1.0,
        f"{RLCORE} epsilon_greedy_explorer.jl l.53-63 (default)",
        option("dqn", "epsilon_start"),
        CONFIG,
    ),
    Setting(
        "environment steps per gradient step (DQN, PDQN)",
        4,
        "001:251 (updatefreq)",
        option("dqn", "train_every"),
        CONFIG,
    ),
    Setting(
        "environment steps per gradient step (BasicDQN)",
        1,
        f"001:615-627 (no updatefreq); {RLZOO} basic_dqn.jl (an update at every call)",
        option("basic_dqn", "train_every"),
        PRESETS,
    ),
    Setting(
        "target network (BasicDQN)",
        False,
        "001:615-627 (BasicDQNLearner has none)",
        option("basic_dqn", "use_target_network"),
        PRESETS,
    ),
    Setting(
        "gradient through the bootstrap max Q(s', a) (BasicDQN)",
        True,
        f"{RLZOO} basic_dqn.jl l.84-88 (computed inside the gradient)",
        option("basic_dqn", "bootstrap_gradient"),
        PRESETS,
    ),
    Setting(
        "target copied every (environment steps)",
        100,
        "001:253 (targetupdatefreq)",
        option("dqn", "target_update_every"),
        CONFIG,
        differs="RL.jl counts its learner's calls, one per step and one more at each "
        "episode's end; ours counts transitions (at most one copy in 100 steps earlier per "
        "episode)",
    ),
    Setting(
        "target update",
        "hard copy",
        f"{RLZOO} dqn.jl l.102-111 (copyto!)",
        lambda: "hard copy" if make_config("dqn", {}).tau == 1.0 else "soft",
        CONFIG,
    ),
    Setting(
        "hidden layers",
        (64, 64, 32),
        "001:263-266, 001:484-489",
        option("dqn", "hidden_sizes"),
        CONFIG,
    ),
    Setting(
        "leaky ReLU slope",
        0.01,
        "001:263 (leakyrelu; NNlib 0.7.5's default slope)",
        option("dqn", "leaky_relu_slope"),
        CONFIG,
    ),
    Setting(
        "initialisation",
        "glorot",
        "001:263 (initW = glorotuniform(rng); Flux's zero biases)",
        option("dqn", "init"),
        CONFIG,
    ),
    Setting(
        "optimiser learning rate",
        1e-3,
        "001:619 (ADAM(); Flux 0.11.1's default η)",
        option("dqn", "learning_rate"),
        CONFIG,
    ),
    Setting("Adam epsilon", 1e-8, "001:619 (Flux 0.11.1's ϵ)", option("dqn", "adam_eps"), CONFIG),
    Setting(
        "discount",
        0.99,
        f"{RLZOO} dqn.jl l.44-57 (γ default; the thesis sets none)",
        option("dqn", "gamma"),
        CONFIG,
    ),
    Setting("TD loss", "huber", "001:624 (huberloss, δ = 1)", option("dqn", "loss"), CONFIG),
    Setting(
        "double Q-learning", False, f"{RLZOO} dqn.jl l.128-136", option("dqn", "double_q"), CONFIG
    ),
    Setting(
        "time limit (1,000 steps) learned as",
        "terminal",
        "JuliaRL lunar_lander.py l.369-370 (done = true at the limit)",
        lambda: "bootstrapped" if make_config("dqn", {}).bootstrap_truncated else "terminal",
        PRESETS + " THESIS_EXPLORATION",
    ),
    Setting(
        "PDQN priority",
        "(Huber loss + 1e-10) ** 0.5",
        f"001:896 (huberlossunreduced); {RLZOO} prioritized_dqn.jl l.148-151",
        lambda: pdqn_priority(make_config("pdqn", {})),
        PRESETS + " THESIS_PRIORITIES",
    ),
    Setting(
        "PDQN priority of a new transition",
        100.0,
        f"{RLZOO} prioritized_dqn.jl l.66 (default_priority)",
        option("pdqn", "priority_initial"),
        PRESETS,
    ),
    Setting(
        "PDQN minibatch",
        "64 independent proportional draws",
        f"{RLZOO} common.jl l.14-26 (a sample per index)",
        lambda: (
            "stratified"
            if make_config("pdqn", {}).priority_stratified
            else "64 independent proportional draws"
        ),
        PRESETS + " THESIS_PRIORITIES",
    ),
    Setting(
        "PDQN importance-sampling exponent (fixed)",
        0.5,
        f"{RLZOO} prioritized_dqn.jl l.67, l.132-133 (β_priority)",
        lambda: fixed_beta(make_config("pdqn", {})),
        PRESETS,
    ),
    Setting(
        "A2C environments",
        16,
        "001:1027 (NENV)",
        lambda: recommended_num_envs("a2c"),
        "morl/agents/actor_critic/config.py ON_POLICY_PRESETS",
    ),
    Setting(
        "A2C transitions per run",
        2_400_000,
        "001:1081 (StopAfterStep of the 16-env batch)",
        lambda: thesis.FULL.steps * thesis.A2C_ENVS,
        "paper_figs/thesis.py A2C_ENVS",
    ),
    Setting(
        "A2C rollout (steps per env per update)",
        10,
        "001:1029 (UPDATEFREQ)",
        option("a2c", "n_steps"),
        "morl/agents/actor_critic/config.py",
    ),
    Setting(
        "A2C discount",
        0.99,
        "001:1051",
        option("a2c", "gamma"),
        "morl/agents/actor_critic/config.py",
    ),
    Setting(
        "A2C critic loss weight",
        0.5,
        "001:1054",
        option("a2c", "value_coef"),
        "morl/agents/actor_critic/config.py",
    ),
    Setting(
        "A2C entropy weight",
        0.001,
        "001:1056",
        option("a2c", "entropy_coef"),
        "morl/agents/actor_critic/config.py",
    ),
    Setting(
        "A2C learning rate",
        1e-3,
        "001:1047 (ADAM())",
        option("a2c", "learning_rate"),
        "morl/agents/actor_critic/config.py",
    ),
    Setting(
        "A2C networks (actor and critic)",
        "small_net_model: 32-32-16 leaky ReLU, Glorot uniform",
        "001:1044-1046 call it; defined at JuliaRL d5b95da shared.jl l.32-38 only",
        lambda: a2c_network(make_config("a2c", {})),
        "morl/agents/actor_critic/config.py ON_POLICY_PRESETS",
    ),
    Setting(
        "A2C time limit learned as",
        "terminal",
        "JuliaRL lunar_lander.py l.369-370",
        lambda: "bootstrapped" if make_config("a2c", {}).bootstrap_truncated else "terminal",
        "morl/agents/actor_critic/config.py ON_POLICY_PRESETS",
    ),
    Setting(
        "random seed",
        "MersenneTwister(123), the env unseeded",
        "001:602",
        lambda: ", ".join(map(str, thesis.FULL.seeds)),
        "paper_figs/thesis.py FULL",
        differs="one run per setting in the thesis, not reproducible (the env draws from OS "
        "entropy); ours: three seeded runs, each reproducible",
    ),
    Setting(
        "learner and explorer calls at an episode's end",
        "one more of each",
        f"{RLCORE} agent.jl l.118-126 (POST_EPISODE_STAGE)",
        lambda: "none",
        "morl/train.py",
        differs="RL.jl's agent also updates and steps its explorer on the "
        "terminal state, one extra step of epsilon's clock and of the learner per episode "
        "(about 0.1% to 1% of the calls at 100 to 1,000 steps an episode); not reproduced",
    ),
)


def tutorial_option(name: str) -> Callable[[], Any]:
    """Our value of ``name`` in the tutorial's agent: the dqn preset with its overrides."""
    return lambda: getattr(make_config("dqn", tutorial.SETTINGS), name)


TF_AGENTS = "TF-Agents DqnAgent's default (dqn_agent.py), which the tutorial leaves unset"
TUTORIAL_SCRIPT = "paper_figs/tutorial.py SETTINGS"

TUTORIAL: tuple[Setting, ...] = (
    Setting("env", "CartPole-v0", "002:119", lambda: "CartPole-v0", "paper_figs/tutorial.py"),
    Setting(
        "iterations (one collect step each)",
        10_000,
        "002:104, 002:107",
        lambda: tutorial.FULL.steps,
        "paper_figs/tutorial.py FULL",
    ),
    Setting(
        "initial collect steps (random policy)",
        100,
        "002:106",
        tutorial_option("random_steps"),
        TUTORIAL_SCRIPT,
    ),
    Setting("replay capacity", 100_000, "002:108", tutorial_option("buffer_size"), TUTORIAL_SCRIPT),
    Setting("minibatch", 64, "002:110", tutorial_option("batch_size"), TUTORIAL_SCRIPT),
    Setting(
        "learning rate (Adam)",
        1e-3,
        "002:111, 002:164",
        tutorial_option("learning_rate"),
        TUTORIAL_SCRIPT,
    ),
    Setting("evaluation episodes", 10, "002:114", lambda: 10, "paper_figs/common.py study_file"),
    Setting(
        "evaluation every (iterations)",
        1000,
        "002:115",
        lambda: 1000,
        "paper_figs/tutorial.py study_text",
    ),
    Setting(
        "hidden layers", (100, 50), "002:136", tutorial_option("hidden_sizes"), TUTORIAL_SCRIPT
    ),
    Setting(
        "activation",
        "relu",
        "002:146",
        lambda: "relu" if tutorial_option("leaky_relu_slope")() == 0.0 else "leaky relu",
        TUTORIAL_SCRIPT,
    ),
    Setting(
        "initialisation",
        "He truncated normal; output uniform +-0.03, bias -0.2",
        "002:147-159",
        tutorial_option("init"),
        TUTORIAL_SCRIPT,
        differs="the DQN core initialises Glorot uniform or as PyTorch does; the tutorial's "
        "own initialisers are not an option of it (every seed reaches the plateau with "
        "Glorot's, REPORT.md's table above)",
    ),
    Setting(
        "TD loss",
        "mse",
        "002:173 (element_wise_squared_loss)",
        tutorial_option("loss"),
        TUTORIAL_SCRIPT,
    ),
    Setting(
        "gradient steps per collect step",
        1,
        "002:250-256",
        tutorial_option("train_every"),
        TUTORIAL_SCRIPT,
    ),
    Setting(
        "epsilon (fixed)",
        0.1,
        TF_AGENTS + " (epsilon_greedy)",
        tutorial_option("epsilon_end"),
        TUTORIAL_SCRIPT,
    ),
    Setting("discount", 1.0, TF_AGENTS + " (gamma)", tutorial_option("gamma"), TUTORIAL_SCRIPT),
    Setting(
        "target network update period",
        1,
        TF_AGENTS + " (target_update_period)",
        tutorial_option("target_update_every"),
        TUTORIAL_SCRIPT,
    ),
    Setting(
        "time limit (200 steps) learned as",
        "bootstrapped",
        "TF-Agents' TimeLimit wrapper (suite_gym.load, 002:120) keeps the step's discount",
        lambda: "bootstrapped" if tutorial_option("bootstrap_truncated")() else "terminal",
        TUTORIAL_SCRIPT,
    ),
    Setting(
        "published final average return",
        "200 (the plateau of its plot)",
        "not in seed 002: its text never states it (002:269 'the average returns look like' "
        "introduces a figure the text does not hold)",
        lambda: "200 (the plateau of its plot)",
        "paper_figs/tutorial.py PUBLISHED",
        differs="a number read off the tutorial's published plot, not from its text",
    ),
)


def cleanrl_dqn_option(name: str) -> Callable[[], Any]:
    """Our value of ``name`` in CleanRL's DQN: the dqn preset with cleanrl.py's overrides."""
    return lambda: getattr(make_config("dqn", cleanrl.DQN_SETTINGS), name)


CLEANRL_DQN = "CleanRL's dqn.py defaults (not in the seeds)"
DDPG = "morl/agents/ddpg/config.py"

CLEANRL: tuple[Setting, ...] = (
    Setting(
        "PPO table: CartPole-v1",
        488.75,
        "004:120",
        lambda: cleanrl.PUBLISHED[("cleanrl-ppo", "CartPole-v1")][0],
        "paper_figs/cleanrl.py PUBLISHED",
    ),
    Setting(
        "PPO table: Acrobot-v1",
        -82.48,
        "004:121",
        lambda: cleanrl.PUBLISHED[("cleanrl-ppo", "Acrobot-v1")][0],
        "paper_figs/cleanrl.py PUBLISHED",
    ),
    Setting(
        "PPO table: MountainCar-v0",
        -200.0,
        "004:122",
        lambda: cleanrl.PUBLISHED[("cleanrl-ppo", "MountainCar-v0")][0],
        "paper_figs/cleanrl.py PUBLISHED",
    ),
    Setting(
        "DDPG exploration noise",
        "gaussian 0.1",
        "004:39",
        lambda: (lambda c: f"{c.exploration} {c.exploration_noise:g}")(make_config("ddpg", {})),
        DDPG,
    ),
    Setting(
        "DDPG networks",
        (256, 256),
        "004:48-49, 004:63-65",
        lambda: make_config("ddpg", {}).actor_hidden_sizes,
        DDPG,
    ),
    Setting(
        "DDPG critic input",
        "observation and action at the first layer",
        "004:48, 004:52",
        lambda: (
            "observation and action at the first layer"
            if make_config("ddpg", {}).critic_action_layer == 0
            else "later"
        ),
        DDPG,
    ),
    Setting(
        "DDPG learning rates (critic, actor)",
        (3e-4, 3e-4),
        "004:103-104",
        lambda: (
            make_config("ddpg", {}).critic_learning_rate,
            make_config("ddpg", {}).actor_learning_rate,
        ),
        DDPG,
    ),
    Setting("DDPG minibatch", 256, "004:111", lambda: make_config("ddpg", {}).batch_size, DDPG),
    Setting("DDPG target rate tau", 0.005, "004:111", lambda: make_config("ddpg", {}).tau, DDPG),
    Setting(
        "DDPG actor update every (critic steps)",
        2,
        "CleanRL's ddpg_continuous_action.py (policy_frequency; not in seed 004)",
        lambda: make_config("ddpg", {}).policy_delay,
        DDPG,
    ),
    Setting(
        "DQN network",
        (120, 84),
        CLEANRL_DQN,
        cleanrl_dqn_option("hidden_sizes"),
        "paper_figs/cleanrl.py DQN_SETTINGS",
    ),
    Setting(
        "DQN learning rate",
        2.5e-4,
        CLEANRL_DQN,
        cleanrl_dqn_option("learning_rate"),
        "paper_figs/cleanrl.py DQN_SETTINGS",
    ),
    Setting(
        "DQN replay, batch",
        (10_000, 128),
        CLEANRL_DQN,
        lambda: (cleanrl_dqn_option("buffer_size")(), cleanrl_dqn_option("batch_size")()),
        "paper_figs/cleanrl.py DQN_SETTINGS",
    ),
    Setting(
        "DQN learning starts, train every, target every",
        (10_000, 10, 500),
        CLEANRL_DQN,
        lambda: tuple(
            cleanrl_dqn_option(n)()
            for n in ("learning_starts", "train_every", "target_update_every")
        ),
        "paper_figs/cleanrl.py DQN_SETTINGS",
    ),
    Setting(
        "DQN epsilon",
        "linear 1 to 0.05 over half the run",
        CLEANRL_DQN,
        lambda: (
            "linear 1 to 0.05 over half the run"
            if (cleanrl_dqn_option("epsilon_schedule")(), cleanrl_dqn_option("epsilon_end")())
            == ("linear", 0.05)
            else "other"
        ),
        "paper_figs/cleanrl.py study_text",
    ),
    Setting(
        "DQN time limit learned as",
        "bootstrapped",
        CLEANRL_DQN + " (its replay's dones are terminations)",
        lambda: "bootstrapped" if cleanrl_dqn_option("bootstrap_truncated")() else "terminal",
        "paper_figs/cleanrl.py DQN_SETTINGS",
    ),
)
