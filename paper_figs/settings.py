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

import thesis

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
PRESETS = "morl/agents/presets.py"
CONFIG = "morl/agents/config.py"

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
        "morl/agents/on_policy_config.py ON_POLICY_PRESETS",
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
        "morl/agents/on_policy_config.py",
    ),
    Setting(
        "A2C discount", 0.99, "001:1051", option("a2c", "gamma"), "morl/agents/on_policy_config.py"
    ),
    Setting(
        "A2C critic loss weight",
        0.5,
        "001:1054",
        option("a2c", "value_coef"),
        "morl/agents/on_policy_config.py",
    ),
    Setting(
        "A2C entropy weight",
        0.001,
        "001:1056",
        option("a2c", "entropy_coef"),
        "morl/agents/on_policy_config.py",
    ),
    Setting(
        "A2C learning rate",
        1e-3,
        "001:1047 (ADAM())",
        option("a2c", "learning_rate"),
        "morl/agents/on_policy_config.py",
    ),
    Setting(
        "A2C networks (actor and critic)",
        "small_net_model: 32-32-16 leaky ReLU, Glorot uniform",
        "001:1044-1046 call it; defined at JuliaRL d5b95da shared.jl l.32-38 only",
        lambda: a2c_network(make_config("a2c", {})),
        "morl/agents/on_policy_config.py ON_POLICY_PRESETS",
    ),
    Setting(
        "A2C time limit learned as",
        "terminal",
        "JuliaRL lunar_lander.py l.369-370",
        lambda: "bootstrapped" if make_config("a2c", {}).bootstrap_truncated else "terminal",
        "morl/agents/on_policy_config.py ON_POLICY_PRESETS",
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
