"""The course report: DQN with prioritized replay and a target network, and actor-critic
(one-step, n-step, full return), counted in episodes to solve.

The report is ``../shared/seeds/003_8e90f2bd4822ecd8.txt``; ``003:N`` below is its line N.

- CartPole-v1, the tutorial setting (003:249): 685 episodes; its soft-target reading; the tuned
  setting (003:250, PER alpha 0.308): 54 episodes;
- Acrobot-v1, the tutorial setting (003:268: "685", a copy of CartPole's row) and the tuned
  setting (003:269: 150 episodes; the text, 003:284, says 154);
- MountainCar-v0 with a 500-step limit (003:290, 347), the table of 003:331-335 (initial setting
  -500, tutorial -300, tutorial on the discretised state ``morl/MountainCarDiscretised-v0``
  -150, average reward after 5,000 episodes, 003:347) and the remark on PER (003:352: about
  -400), on both state spaces;
- the one-step / n-step / full-return actor-critic presets on CartPole-v1 at their own
  defaults, and at the report's setting (003:573, 603: learning rate 1e-5, layers of 1024 and
  512, 1,800 episodes) on CartPole-v1, Acrobot-v1 (with its two other settings, 003:604-605)
  and MountainCar-v0 (200 steps, 003:630-632), for its claims: the variance ordering
  (003:566-568, 652), 1 of 3 Acrobot settings converging (003:600-605), MountainCar at -200
  (003:632).

Where the report is silent, the tutorial's choices fill in (ReLU, epsilon from 1 to 0.01, a
gradient step every 4 transitions, replay of 100k from the first batch); each setting's source
line, and each of our departures with its reason, is in ``SETTINGS`` and ``DIFFERENCES``.
"Solved" is the mean of 100 training episodes reaching Gymnasium's reward threshold (the
report's own criterion on Acrobot, 003:89: -100; it states none for CartPole). Episodes to solve
are counted as the report counts them (``morl.curves.episodes_to_solve``; 003:89-93, its
``i_episode-100``): on the seeds' mean curve, the first episode at which the mean of the last
100 reaches the threshold, minus 100; each seed's own count is given beside it.

Budget and cost. The rows on the ``main`` studies train 3 seeds x 300k steps (the Acrobot tuned
row 100k, which covers its published count: see ``ACROBOT_TUNED_STEPS``). The rows of the
report's own episode counts (the MountainCar table, 5,000 episodes; the actor-critic setting,
500 to 2,000 episodes) train one seed (``LONG_SEEDS``) until that many episodes have ended (a
study agent's ``episodes``), with the steps those episodes would take at the env's time limit
as the upper bound, and checkpoints; ``--finished-only`` reports the runs finished so far. The
cost in one core's time, estimated before the runs at the per-step rates of REPORT.md's course
table of 2026-12-18 (solo runs, two at a time on the 2 cores), scaled for the new settings by
their speed relative to a row of that table measured side by side on 2026-12-24
(``OPENBLAS_NUM_THREADS=1``, 2,000 to 4,000 steps each), at most:

- the main studies, 30 runs: 57 min (the 27 runs of the earlier table 48 min; the 3 Acrobot
  tuned runs 10 min, 7.4 times the tutorial's 0.26 ms a step);
- the MountainCar table, 3 runs of up to 2.5M steps: 24 min (0.16 ms a step, the initial
  setting's batch of 314 0.26);
- the actor-critic setting, 11 runs of up to 250k to 1M steps: 5.7 h if every episode lasted
  its time limit, 3.7 h of it the one-step updates of the 1024-512 network (5 to 7 ms a step;
  n-step 1.6 to 1.8, full return 0.6 to 0.7; timed directly, alone or two at a time beside
  other jobs, the one-step update took 3 to 4 ms, so this is likely high). Episodes that end
  sooner cost less: REPORT.md gives each run's own wall time.

    .venv/bin/python paper_figs/course_report.py [--quick] [--finished-only]
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from common import (
    OUT,
    RESULTS,
    SUMMARY,
    Budget,
    banded,
    final_mean,
    finished_runs,
    finished_so_far,
    keep_runs,
    median_spread,
    parse_budget,
    pyplot,
    run_log,
    run_study_text,
    run_wall_seconds,
    running_mean,
    study_file,
    write_numbers,
)

from morl.agents import make_config
from morl.curves import SOLVED_WINDOW, episodes_to_solve

FULL = Budget(seeds=(0, 1, 2), steps=300_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=30_000, quick=True)
# The rows of the report's own episode counts train one seed at both budgets: at those counts
# the actor-critic setting alone takes 5.7 h a seed (see the module's docstring).
LONG_SEEDS = (0,)
QUICK_ACTOR_CRITIC_STEPS = 3_000  # the 1024-512 one-step update takes ~5 ms a step
CHECKPOINT_EVERY = 100_000  # the long studies' mid-run checkpoints (a killed run goes on)

TUTORIAL = {
    # The tutorial agent's row, the same in the three tables (003:249, 003:268, 003:334): batch
    # 64, epsilon decay 0.995, gamma 0.99, learning rate 5e-4, 2 layers of 64, target network
    # every 20, no PER.
    "hidden_sizes": [64, 64],
    "leaky_relu_slope": 0.0,  # silent: ReLU, the tutorial's
    # A PyTorch network (003:191-202: QNetwork1(...).to(device), optim.Adam), whose code is not
    # shown: nn.Linear's own initialisation.
    "init": "torch",
    "learning_rate": 5.0e-4,
    "batch_size": 64,
    "gamma": 0.99,
    "learning_starts": 64,  # silent: learning from the first batch
    "buffer_size": 100_000,  # 003:207: ReplayBuffer(action_size, int(1e5), ...)
    "train_every": 4,  # silent: the tutorial's gradient step every 4 transitions
    "target_update_every": 20,  # in env steps: the report does not say (TUTORIAL_SOFT)
    "epsilon_schedule": "per_episode",  # 003:83: eps = max(eps_end, eps_decay*eps), per episode
    "epsilon_start": 1.0,  # silent (003:44 names eps_start and eps_end, with no values)
    "epsilon_end": 0.01,
    "epsilon_decay": 0.995,
    # 003:57-59: gym's old step() gives one done, True at the time limit too, and agent.step
    # stores it: a time limit is learned as terminal.
    "bootstrap_truncated": False,
}
# The report's PER (listing 2): priority |TD error| + 0.001 (003:104-108), sampled with
# probability priority ** a (003:109-115), importance weights 1 / (N P) over the batch's
# largest (003:128-131), i.e. a fixed beta of 1. The text (003:33) says the weights' exponent
# decays as epsilon does; its code has no exponent, and the code is followed. The listing samples
# without replacement (003:142-144); ours samples with replacement (a sum tree). New
# transitions enter at the largest priority so far (silent: Schaul et al.'s).
REPORT_PER = {
    "prioritized": True,
    "priority_source": "td_error",
    "priority_eps": 1e-3,
    "priority_beta_start": 1.0,
    "priority_beta_end": 1.0,
}
TUNED = dict(
    TUTORIAL,
    # 003:250: batch 183, epsilon decay 0.946, gamma 0.8241, lr 8.6e-5, 4 layers of 90, target
    # every 28, a = 0.308, PER: 54 episodes.
    hidden_sizes=[90, 90, 90, 90],
    learning_rate=8.6e-5,
    batch_size=183,
    learning_starts=183,
    gamma=0.8241,
    target_update_every=28,
    epsilon_decay=0.946,
    **REPORT_PER,
    priority_alpha=0.308,
)
# The report does not say what its target period of 20 counts. As environment steps (above)
# the target is copied every 5 gradient steps, close to no target network at all. The common
# PyTorch DQN tutorial with the same batch, learning rate, network and epsilon decay blends the
# target in softly instead (tau 1e-3 after each gradient step, one every 4 steps): this row
# tries that reading beside the report's.
TUTORIAL_SOFT = dict(TUTORIAL, target_update_every=4, tau=1e-3)
# The PER remark (003:352) gives no a: the PER paper's 0.6 (the tutorial agent has no PER).
TUTORIAL_PER = dict(TUTORIAL, **REPORT_PER, priority_alpha=0.6)
ACROBOT_TUNED = dict(
    TUTORIAL,
    # 003:269: batch 388, epsilon decay 0.90, gamma 0.9985, lr 9.774e-5, 8 layers of 90, target
    # every 14, a: None, PER: NO; 150 episodes (the text, 003:284, says 154).
    hidden_sizes=[90] * 8,
    learning_rate=9.774e-5,
    batch_size=388,
    learning_starts=388,
    gamma=0.9985,
    target_update_every=14,
    epsilon_decay=0.90,
)
# A run that solves by episode 150, as the report's did, has played its 250 episodes (150 and
# the 100 of the window, whose mean >= -100 bounds their steps by 100 x 101) within
# 150 x 500 + 10,100 = 85,100 steps; 100k covers that and then some.
ACROBOT_TUNED_STEPS = 100_000
MOUNTAINCAR_INITIAL = dict(
    TUTORIAL,
    # 003:333: batch 314, epsilon decay 0.90, gamma 0.81, lr 0.002, 2 layers of 64, target every
    # 15, discrete states: No, PER: No; -500.
    batch_size=314,
    learning_starts=314,
    epsilon_decay=0.90,
    gamma=0.81,
    learning_rate=0.002,
    target_update_every=15,
)
MOUNTAINCAR_LIMIT = 500  # 003:290, 347: "increased the truncation steps to 500"; the table's
# -500 (003:333) is a return only a 500-step limit allows.
MOUNTAINCAR_EPISODES = 5_000  # 003:347, for the discretised row; silent for the others, given
# the same so that the rows compare.

# The actor-critic "Tutorial agent" (003:573 CartPole, 003:603 Acrobot): learning rate 1e-5,
# 1,800 episodes, 2 layers of 1024 and 512, one network with a policy and a value head
# (ActorCriticModel, 003:359-378), ReLU (003:370-373); the loss is the actor's
# -log pi(a) x Delta plus the critic's Delta ** 2 (003:405-411, 435): no entropy term, the
# critic at weight 1. Its layers are tf.keras.layers.Dense with no initialiser named
# (003:370-378): Keras's default, Glorot uniform weights and zero biases.
ACTOR_CRITIC = {
    "shared_trunk": True,
    "actor_hidden_sizes": [1024, 512],
    "activation": "relu",
    "init": "glorot",
    "learning_rate": 1e-5,
    "entropy_coef": 0.0,
    "value_coef": 1.0,
}
ACTOR_CRITIC_EPISODES = 1_800
# Acrobot's two other settings (003:604-605), each with its own episodes: the three are the
# report's "3 different runs" (003:600, Figure 15), one converging.
ACTOR_CRITIC_SETTING_1 = dict(ACTOR_CRITIC, learning_rate=4.8e-4, actor_hidden_sizes=[128] * 8)
ACTOR_CRITIC_SETTING_2 = dict(ACTOR_CRITIC, learning_rate=1e-4, actor_hidden_sizes=[128, 128])
SETTING_1_EPISODES, SETTING_2_EPISODES = 2_000, 500  # 003:604, 605


def registered_limit(env: str) -> int:
    """The env's own time limit: Gymnasium's, or the discretised MountainCar's 500."""
    import gymnasium

    from morl.envs.wrappers import MOUNTAINCAR_REPORT_STEPS

    if env == "morl/MountainCarDiscretised-v0":  # its entry point applies the limit
        return MOUNTAINCAR_REPORT_STEPS
    return int(gymnasium.spec(env).max_episode_steps)


@dataclass(frozen=True)
class Entry:
    """One row: a labelled agent setting on an env, with the report's number for it."""

    label: str
    preset: str
    settings: dict[str, Any]
    env: str
    published: dict[str, Any] = field(default_factory=dict)  # its value, "line", "note"
    study: str = "main"  # main: the budget's seeds; table, ac: LONG_SEEDS
    steps: int | None = None  # at the published budget; None: the budget's
    episodes: int | None = None  # the report's episode count: the first this many are read
    limit: int | None = None  # the env's max_episode_steps where we set it

    def full_steps(self) -> int | None:
        """Steps that cover ``episodes`` at the env's time limit, or ``steps``."""
        if self.episodes is None:
            return self.steps
        return self.episodes * (self.limit or registered_limit(self.env))


def _actor_critic(env: str, label: str, preset: str, settings: dict, episodes: int) -> Entry:
    return Entry(label, preset, settings, env, study="ac", episodes=episodes)


VARIANTS = {"one-step": "ac_one_step", "n-step": "ac_n_step", "full-return": "ac_full_return"}
# 003:352 does not say which state space; both are run, each beside no PER.
PER_REMARK = {"average_reward": -400, "line": "003:352", "note": "state space not stated"}
ENTRIES = (
    Entry(
        "tutorial", "dqn", TUTORIAL, "CartPole-v1", {"episodes_to_solve": 685, "line": "003:249"}
    ),
    Entry(
        "tutorial-soft-target",
        "dqn",
        TUTORIAL_SOFT,
        "CartPole-v1",
        {"episodes_to_solve": 685, "line": "003:249"},
    ),
    Entry("tuned", "dqn", TUNED, "CartPole-v1", {"episodes_to_solve": 54, "line": "003:250"}),
    Entry("ac_one_step", "ac_one_step", {}, "CartPole-v1"),
    Entry("ac_n_step", "ac_n_step", {}, "CartPole-v1"),
    Entry("ac_full_return", "ac_full_return", {}, "CartPole-v1"),
    Entry(
        "tutorial",
        "dqn",
        TUTORIAL,
        "Acrobot-v1",
        {
            "episodes_to_solve": 685,
            "line": "003:268",
            "copied_from": "CartPole's tutorial row (003:249)",
        },
    ),
    Entry(
        "tuned",
        "dqn",
        ACROBOT_TUNED,
        "Acrobot-v1",
        {
            "episodes_to_solve": 150,
            "line": "003:269",
            "text_says": 154,
            "note": "the text, 003:284, says 154",
        },
        steps=ACROBOT_TUNED_STEPS,
    ),
    Entry("tutorial-per", "dqn", TUTORIAL_PER, "morl/MountainCarDiscretised-v0", PER_REMARK),
    Entry(
        "tutorial-per", "dqn", TUTORIAL_PER, "MountainCar-v0", PER_REMARK, limit=MOUNTAINCAR_LIMIT
    ),
    *(
        Entry(
            label,
            "dqn",
            settings,
            env,
            {"average_reward": value, "line": line},
            study="table",
            episodes=MOUNTAINCAR_EPISODES,
            limit=MOUNTAINCAR_LIMIT if env == "MountainCar-v0" else None,
        )
        for label, settings, env, value, line in (
            ("initial", MOUNTAINCAR_INITIAL, "MountainCar-v0", -500, "003:333"),
            ("tutorial", TUTORIAL, "MountainCar-v0", -300, "003:334"),
            ("tutorial", TUTORIAL, "morl/MountainCarDiscretised-v0", -150, "003:335"),
        )
    ),
    *(
        _actor_critic(env, f"report-{name}", preset, ACTOR_CRITIC, ACTOR_CRITIC_EPISODES)
        for env in ("CartPole-v1", "Acrobot-v1", "MountainCar-v0")
        for name, preset in VARIANTS.items()
    ),
    _actor_critic(
        "Acrobot-v1", "report-setting-1", "ac_one_step", ACTOR_CRITIC_SETTING_1, SETTING_1_EPISODES
    ),
    _actor_critic(
        "Acrobot-v1", "report-setting-2", "ac_one_step", ACTOR_CRITIC_SETTING_2, SETTING_2_EPISODES
    ),
)
# Which variant the report's three Acrobot runs used is not stated: Figure 15 (003:612) comes
# before the separate full-return and n-step figures (003:617, 622), as Figure 12 does on
# CartPole, so they are read as the one-step learner of listing 6 (003:400-441).
ACROBOT_RUNS = ("report-one-step", "report-setting-1", "report-setting-2")

# Where our settings depart from the report's, and why (REPORT.md lists them).
DIFFERENCES = (
    "Target period (003:249-250, 268-269, 333-335): the tables do not say what it counts; ours "
    "counts environment steps, and the CartPole soft-target row tries the other reading.",
    "PER (listing 2, 003:102-166): ours samples with replacement from a sum tree, where the "
    "listing draws without replacement (003:142-144); the importance weights' exponent is 1, as "
    "the listing computes them (003:128-131), not decayed as epsilon is, as 003:33 says.",
    "Loss of the DQN rows: the report does not show its learn function; ours is Huber.",
    "Actor-critic (listings 6-8): ours stops the gradient of the advantage in the actor's loss "
    "(the report's Delta is inside its GradientTape, 003:416-435), does not bootstrap after a "
    "termination (003:430 has no done mask), and averages the loss over an update's steps "
    "(listing 7 sums them, 003:473-485). Optimiser (Adam), gamma (0.99) and the n-step "
    "horizon (5) are not stated; ours are the presets'.",
    "Seeds: the rows of the report's own episode counts train one seed (the report does not "
    "say how many runs its curves average); the others three.",
    "Silent in the report, chosen here: for the DQN rows ReLU, learning from the first batch, "
    "a gradient step every 4 transitions and epsilon from 1 to 0.01 (the tutorial's), and "
    "PyTorch's nn.Linear initialisation (its agent is PyTorch, 003:191-202); PER's a "
    "for the MountainCar remark, 0.6 (the PER paper's); 5,000 episodes for the MountainCar "
    "table's initial and tutorial rows too (003:347 gives it for the discretised one); the "
    "one-step learner for the three Acrobot runs (003:600-605: Figure 15 comes before the "
    "separate full-return and n-step figures, 003:612-622); 1,800 episodes on MountainCar, as "
    "on the other envs (003:630-632 give none).",
)


@dataclass(frozen=True)
class Option:
    """Where our value of a setting lives: an entry's option, as its config resolves it."""

    label: str
    env: str
    name: str


def _options(title: str, label: str, env: str, line: str, values: dict) -> tuple:
    """SETTINGS rows of one entry: each option's value in the report (at ``line``)."""
    return tuple(
        (f"{title}: {name}", value, line, Option(label, env, name))
        for name, value in values.items()
    )


# The report's settings beside ours: (setting, the report's value, its line, ours: an Option,
# or the value where no one option holds it). tests/reproductions/test_course_report_settings.py checks each
# line against the seed text and each Option against the resolved configs.
DQN_TABLE = ("batch_size", "epsilon_decay", "gamma", "learning_rate", "hidden_sizes")
DQN_TABLE += ("target_update_every", "prioritized")
SETTINGS = (
    *_options(
        "CartPole and Acrobot tutorial",
        "tutorial",
        "CartPole-v1",
        "003:249, 268",
        dict(zip(DQN_TABLE, (64, 0.995, 0.99, 5e-4, (64, 64), 20, False), strict=True)),
    ),
    ("DQN replay size", 100_000, "003:207", Option("tutorial", "CartPole-v1", "buffer_size")),
    *_options(
        "CartPole tuned",
        "tuned",
        "CartPole-v1",
        "003:250",
        dict(
            zip(DQN_TABLE, (183, 0.946, 0.8241, 8.6e-5, (90,) * 4, 28, True), strict=True),
            priority_alpha=0.308,
        ),
    ),
    ("PER: priority offset", 1e-3, "003:104-108", Option("tuned", "CartPole-v1", "priority_eps")),
    (
        "PER: importance weights' exponent",
        1.0,
        "003:128-131",
        Option("tuned", "CartPole-v1", "priority_beta_start"),
    ),
    *_options(
        "Acrobot tuned",
        "tuned",
        "Acrobot-v1",
        "003:269",
        dict(zip(DQN_TABLE, (388, 0.90, 0.9985, 9.774e-5, (90,) * 8, 14, False), strict=True)),
    ),
    *_options(
        "MountainCar initial",
        "initial",
        "MountainCar-v0",
        "003:333",
        dict(zip(DQN_TABLE, (314, 0.90, 0.81, 0.002, (64, 64), 15, False), strict=True)),
    ),
    *_options(
        "MountainCar tutorial",
        "tutorial",
        "MountainCar-v0",
        "003:334",
        dict(zip(DQN_TABLE, (64, 0.995, 0.99, 5e-4, (64, 64), 20, False), strict=True)),
    ),
    ("MountainCar: time limit", 500, "003:290, 347", MOUNTAINCAR_LIMIT),
    ("MountainCar table: episodes", 5_000, "003:347", MOUNTAINCAR_EPISODES),
    *_options(
        "Actor-critic",
        "report-one-step",
        "CartPole-v1",
        "003:573, 603",
        {"learning_rate": 1e-5, "actor_hidden_sizes": (1024, 512)},
    ),
    *_options(
        "Actor-critic network",
        "report-one-step",
        "CartPole-v1",
        "003:359-378",
        {"shared_trunk": True, "activation": "relu"},
    ),
    (
        "Actor-critic network: init (Keras Dense's default, none named)",
        "glorot",
        "003:370-378",
        Option("report-one-step", "CartPole-v1", "init"),
    ),
    *_options(
        "Actor-critic loss",
        "report-one-step",
        "CartPole-v1",
        "003:405-411, 435",
        {"entropy_coef": 0.0, "value_coef": 1.0},
    ),
    ("Actor-critic: episodes", 1_800, "003:573, 603", ACTOR_CRITIC_EPISODES),
    *_options(
        "Acrobot setting 1",
        "report-setting-1",
        "Acrobot-v1",
        "003:604",
        {"learning_rate": 4.8e-4, "actor_hidden_sizes": (128,) * 8},
    ),
    ("Acrobot setting 1: episodes", 2_000, "003:604", SETTING_1_EPISODES),
    *_options(
        "Acrobot setting 2",
        "report-setting-2",
        "Acrobot-v1",
        "003:605",
        {"learning_rate": 1e-4, "actor_hidden_sizes": (128, 128)},
    ),
    ("Acrobot setting 2: episodes", 500, "003:605", SETTING_2_EPISODES),
    (
        "Actor-critic on MountainCar: time limit",
        200,
        "003:630-632",
        registered_limit("MountainCar-v0"),
    ),
)

CARTPOLE_V0_THRESHOLD = 195.0


def entry(label: str, env: str, study: str | None = None) -> Entry:
    """The entry of ``label`` on ``env`` (in ``study`` where two studies share the pair)."""
    found = [e for e in ENTRIES if e.label == label and e.env == env and study in (None, e.study)]
    if len(found) != 1:
        raise KeyError(f"{len(found)} entries named {label!r} on {env!r}")
    return found[0]


def resolved(item: Entry) -> Any:
    """The entry's agent config, its preset and overrides resolved."""
    return make_config(item.preset, item.settings)


def env_label(item: Entry) -> str:
    """The env as the report's figures and tables name it (with a limit we set)."""
    return item.env if item.limit is None else f"{item.env} ({item.limit} steps)"


def study_name(item: Entry, suffix: str) -> str:
    """The study an entry trains in: ``course-[table-|ac-]<env>``, one env to a study."""
    env = item.env.split("/")[-1].lower().replace("-v", "v")
    group = "" if item.study == "main" else f"{item.study}-"
    limit = "" if item.study == "main" or item.limit is None else f"-{item.limit}"
    return f"course-{group}{env}{limit}{suffix}"


def entry_steps(item: Entry, budget: Budget) -> int:
    """The entry's steps at ``budget``: its own, capped at a quick budget's."""
    steps = item.full_steps()
    if steps is None:
        return budget.steps
    if not budget.quick:
        return steps
    return min(steps, QUICK_ACTOR_CRITIC_STEPS if item.study == "ac" else budget.steps)


def study_budget(entries: list[Entry], budget: Budget) -> Budget:
    """The budget of one study: the script's for ``main``, else LONG_SEEDS x its longest."""
    if entries[0].study == "main":
        return budget
    steps = max(entry_steps(item, budget) for item in entries)
    return dataclasses.replace(budget, seeds=LONG_SEEDS, steps=steps)


def study_text(name: str, entries: list[Entry], budget: Budget) -> str:
    """One env's entries as a study file (``budget``: the study's, from ``study_budget``)."""
    agents = []
    for item in entries:
        agent = {
            "preset": item.preset,
            "label": item.label,
            "overrides": copy.deepcopy(item.settings),
        }
        steps = entry_steps(item, budget)
        if steps != budget.steps:
            agent["steps"] = steps
        if item.episodes is not None:
            # The report's own count ends the run; its steps (the count at the env's time
            # limit) are only the upper bound.
            agent["episodes"] = item.episodes
        agents.append(agent)
    limit = entries[0].limit
    env = {"id": entries[0].env, **({"kwargs": {"max_episode_steps": limit}} if limit else {})}
    # A quick long study evaluates at its end only: ten evaluations of 10 episodes would
    # outlast its few thousand training steps.
    every = 0 if budget.quick and entries[0].study != "main" else None
    return study_file("course_report.py", name, budget, [env], agents, evaluation_every=every)


def studies(budget: Budget) -> dict[str, tuple[list[Entry], Budget]]:
    """Every study of the script, the main ones first, with its entries and budget."""
    grouped: dict[str, list[Entry]] = {}
    for item in sorted(ENTRIES, key=lambda e: e.study != "main"):  # stable: main studies first
        grouped.setdefault(study_name(item, budget.suffix), []).append(item)
    out = {}
    for name, entries in grouped.items():
        out[name] = (entries, study_budget(entries, budget))
    return out


def return_spread(scores: np.ndarray) -> float:
    """The std of training returns about their centred mean of SOLVED_WINDOW episodes: how far
    the episodes scatter about the learning curve, without the curve's own rise."""
    series = pd.Series(np.asarray(scores, dtype=np.float64))
    trend = series.rolling(SOLVED_WINDOW, center=True, min_periods=1).mean()
    return float((series - trend).std(ddof=0))


def window_mean(scores: np.ndarray, end: int | None = None) -> float:
    """The mean of the SOLVED_WINDOW training episodes that end at episode ``end`` (the last
    where None): the report's ``np.mean(scores_window)`` (003:75, 89)."""
    scores = np.asarray(scores, dtype=np.float64)[:end]
    return float(scores[-SOLVED_WINDOW:].mean()) if len(scores) else float("nan")


def epsilon_floor(config: Any, logs: list[pd.DataFrame]) -> dict[str, Any] | None:
    """For a per-episode epsilon: the episode at which it reaches its floor, and the step at
    which each run ended that episode (None where a run has fewer episodes)."""
    if getattr(config, "epsilon_schedule", None) != "per_episode":
        return None
    episode = math.ceil(
        math.log(config.epsilon_end / config.epsilon_start) / math.log(config.epsilon_decay)
    )
    steps = [int(log["step"].iloc[episode - 1]) if len(log) >= episode else None for log in logs]
    return {"episode": episode, "epsilon_end": config.epsilon_end, "steps": steps}


def row_numbers(root: Any, item: Entry, chosen: pd.DataFrame, threshold: float) -> dict:
    """One entry's numbers from its finished runs (``chosen``: their summary rows), over the
    report's episode count where it gives one."""
    logs = [run_log(root, run_id, "episodes").iloc[: item.episodes] for run_id in chosen["run_id"]]
    scores = [log["utility"].to_numpy() for log in logs]
    curves = [running_mean(score, SOLVED_WINDOW) for score in scores]
    over_seeds, over_seeds_solved = episodes_to_solve(scores, threshold)
    per_seed = [episodes_to_solve([score], threshold) for score in scores]
    at_195 = (
        episodes_to_solve(scores, CARTPOLE_V0_THRESHOLD)
        if item.env == "CartPole-v1"
        else (None, False)
    )
    config = resolved(item)
    copies = None
    if hasattr(config, "target_update_every") and config.tau == 1.0:
        copies = config.target_update_every / config.train_every  # gradient steps per copy
    return {
        "setting": item.label,
        "preset": item.preset,
        "prioritized": bool(getattr(config, "prioritized", False)),
        "env": env_label(item),
        "study": item.study,
        "published": item.published,
        "threshold": threshold,
        "steps": int(chosen["steps"].iloc[0]) if "steps" in chosen else None,
        "report_episodes": item.episodes,
        "episodes_covered": [len(score) for score in scores],
        # The report's measure, on the seeds' mean curve; a lower bound (the run's
        # episode count) where that curve never reaches the threshold.
        "episodes_to_solve_mean_curve": over_seeds,
        "mean_curve_solved": over_seeds_solved,
        "episodes_to_solve_per_seed": [value if solved else None for value, solved in per_seed],
        # How close the unsolved get: each seed's best mean of 100 episodes.
        "best_window_mean": median_spread(
            [
                float(curve[SOLVED_WINDOW - 1 :].max()) if len(curve) >= SOLVED_WINDOW else math.nan
                for curve in curves
            ]
        ),
        # The report's "average reward" (its score window at the end of training).
        "last_window_mean": median_spread([window_mean(score) for score in scores]),
        "return_spread": median_spread([return_spread(score) for score in scores]),
        "max_return": median_spread([float(score.max()) for score in scores]),
        "mean_episode_length": median_spread([float(log["length"].mean()) for log in logs]),
        "epsilon_floor": epsilon_floor(config, logs),
        "gradient_steps_per_target_copy": copies,
        # CartPole-v0's threshold (195 over 100 episodes), for a report that may
        # have counted with it: its own threshold is not stated.
        "episodes_to_195": at_195[0] if at_195[1] else None,
        "final_evaluation": median_spread([final_mean(root, r) for r in chosen["run_id"]]),
        "wall_seconds": run_wall_seconds(chosen),
    }


def _find(rows: list[dict], setting: str, env: str, study: str) -> dict | None:
    for row in rows:
        if (row["setting"], row["env"], row["study"]) == (setting, env, study):
            return row
    return None


def claims(rows: list[dict], scores: dict[tuple, list[np.ndarray]]) -> dict[str, dict]:
    """The report's claims, each with what it is measured as, our values and whether it holds
    here (None where its runs have not finished). ``scores``: each row's training returns
    over its seeds, by (setting, env, study)."""
    out: dict[str, dict] = {}
    for env in ("CartPole-v1", "Acrobot-v1", "MountainCar-v0"):
        found = {name: _find(rows, f"report-{name}", env, "ac") for name in VARIANTS}
        values = {n: r["return_spread"]["median"] for n, r in found.items() if r is not None}
        holds = None
        if len(values) == len(VARIANTS):
            holds = values["one-step"] > values["n-step"] > values["full-return"]
        out[f"one-step > n-step > full return in variance, {env}"] = {
            "lines": "003:566-568, 652",
            "measure": "the std of the training returns about their centred mean of 100 "
            f"episodes over the first {ACTOR_CRITIC_EPISODES:,} (median of seeds); the "
            "report reads its variance off its return curves (003:652)",
            "values": values,
            "holds": holds,
        }
    acrobot = {name: _find(rows, name, "Acrobot-v1", "ac") for name in ACROBOT_RUNS}
    converged = {
        name: (
            f"at episode {row['episodes_to_solve_mean_curve']:.0f}"
            if row["mean_curve_solved"]
            else f"not within {row['report_episodes']:,}"
        )
        for name, row in acrobot.items()
        if row is not None
    }
    count = sum(row["mean_curve_solved"] for row in acrobot.values() if row is not None)
    out["only 1 of the 3 Acrobot settings converges"] = {
        "lines": "003:600-605",
        "measure": "settings whose mean of 100 training episodes reaches -100 (the report's "
        "criterion, 003:89) within their episodes (1,800, 2,000, 500; one-step learner)",
        "values": {**converged, "converged": f"{count} of {len(converged)}"},
        "holds": count == 1 if len(converged) == len(ACROBOT_RUNS) else None,
    }
    car = {name: _find(rows, f"report-{name}", "MountainCar-v0", "ac") for name in VARIANTS}
    finals = {n: r["last_window_mean"]["median"] for n, r in car.items() if r is not None}
    out["MountainCar stays at -200 with all three actor-critic variants"] = {
        "lines": "003:630-632",
        "measure": f"mean of the last 100 of the first {ACTOR_CRITIC_EPISODES:,} training "
        "episodes at the 200-step limit (median of seeds)",
        "values": finals,
        "holds": all(v <= -200.0 for v in finals.values()) if len(finals) == 3 else None,
    }
    raw = _find(rows, "tutorial", "MountainCar-v0 (500 steps)", "table")
    discrete = _find(rows, "tutorial", "morl/MountainCarDiscretised-v0", "table")
    values, holds = {}, None
    if raw is not None and discrete is not None:
        values = {
            "continuous state": raw["last_window_mean"]["median"],
            "discretised state": discrete["last_window_mean"]["median"],
        }
        holds = values["discretised state"] > values["continuous state"]
    out["discretising the state helps MountainCar (the tutorial setting)"] = {
        "lines": "003:290-292, 347, 642-644",
        "measure": "mean of the last 100 of the first 5,000 training episodes (the report's "
        "average reward), the table's tutorial setting on each state space, median of seeds",
        "values": values,
        "holds": holds,
    }
    for state, env in (
        ("continuous", "MountainCar-v0 (500 steps)"),
        ("discretised", "morl/MountainCarDiscretised-v0"),
    ):
        per = _find(rows, "tutorial-per", env, "main")
        plain = scores.get(("tutorial", env, "table"))
        values, holds = {}, None
        if per is not None and plain:
            episodes = int(np.median(per["episodes_covered"]))
            reached = [s for s in plain if len(s) >= episodes]
            values = {"PER": per["last_window_mean"]["median"], "episodes": episodes}
            if reached:
                values["no PER, same episodes"] = float(
                    np.median([window_mean(s, episodes) for s in reached])
                )
                holds = values["PER"] > values["no PER, same episodes"]
        out[f"PER does better than plain DQN on MountainCar ({state} state)"] = {
            "lines": "003:352",
            "measure": "mean of the last 100 training episodes of the PER runs (300k steps) "
            "beside the tutorial setting without PER over the 100 episodes ending at the same "
            "episode (medians of seeds); the report does not say which state it used",
            "values": values,
            "holds": holds,
        }
    return out


def draw(panels: dict[str, tuple[float, dict[str, list[np.ndarray]]]], budget: Budget) -> None:
    """One panel per env: each setting's training-episode return as the running mean of the
    solving window (``panels``: by env, its threshold and each setting's curves over its
    seeds), the median over seeds in a min-max band, and the threshold."""
    plt = pyplot()
    figure, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for axis, (env, (threshold, by_label)) in zip(axes[0], panels.items(), strict=True):
        for color, (label, curves) in zip(colors, by_label.items(), strict=False):
            banded(axis, curves, color, label, first=1)  # episode 1 on (a log axis)
        axis.axhline(threshold, color="0.3", linestyle=":", label=f"solved ({threshold:g})")
        # Log episodes: a collapsed setting's thousands of short episodes beside a learning
        # one's hundreds.
        axis.set(title=env, xlabel="training episode (log scale)", xscale="log")
        axis.set_ylabel(f"return, running mean of {SOLVED_WINDOW} episodes")
        axis.legend(fontsize=6)
    figure.suptitle(
        f"The course report's settings in morl ({budget.label}; the report's own episode "
        f"counts: {len(LONG_SEEDS)} seed); band: min-max over seeds",
        fontsize=10,
    )
    figure.tight_layout()
    figure.savefig(OUT / f"course_report{budget.suffix}.png", dpi=130)
    plt.close(figure)


def collect(roots: dict[str, Path], budget: Budget) -> tuple[dict, dict]:
    """Every number of the course report's REPORT.md section, from the studies' results
    folders alone (``roots``: by study name; a folder without a summary yet leaves its rows
    pending), and the figure's panels: by env, its threshold and each row's curves."""
    rows, finished, planned, pending = [], 0, 0, []
    panels: dict[str, tuple[float, dict[str, list[np.ndarray]]]] = {}
    scores: dict[tuple, list[np.ndarray]] = {}
    for name, (entries, own) in studies(budget).items():
        planned += len(entries) * len(own.seeds)
        root = roots[name]
        runs = finished_runs(root) if (root / SUMMARY).is_file() else None
        finished += 0 if runs is None else len(runs)
        for item in entries:
            chosen = None if runs is None else runs[runs["agent"] == item.label]
            if chosen is None or chosen.empty:
                pending.append(f"{item.label} on {env_label(item)}")
                continue
            threshold = float(chosen["reward_threshold"].dropna().iloc[0])  # the env's
            row = row_numbers(root, item, chosen, threshold)
            rows.append(row)
            key = (row["setting"], row["env"], row["study"])
            scores[key] = [
                run_log(root, run_id, "episodes")["utility"].to_numpy()[: item.episodes]
                for run_id in chosen["run_id"]
            ]
            panel = panels.setdefault(row["env"], (threshold, {}))[1]
            label = item.label if item.study == "main" else f"{item.label} ({item.study})"
            panel[label] = [running_mean(score, SOLVED_WINDOW) for score in scores[key]]
    # Labelled by what the folders hold, so that the kept copies give the same label back.
    held = dataclasses.replace(budget, finished_only=finished < planned)
    numbers = {
        "budget": held.label,
        "long_seeds": len(LONG_SEEDS),
        "runs": {"finished": finished, "planned": planned},
        "pending": pending,
        "rows": rows,
        "claims": claims(rows, scores),
        "differences": list(DIFFERENCES),
        "settings": [
            {"setting": s, "report": value, "line": line, "ours": ours(where)}
            for s, value, line, where in SETTINGS
        ],
    }
    return numbers, panels


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folder ``rooted`` gives each study."""
    return collect({name: rooted(name) for name in studies(FULL)}, FULL)[0]


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK, offer_finished_only=True)
    seconds, roots = 0.0, {}
    for name, (entries, own) in studies(budget).items():
        text = study_text(name, entries, own)
        if not budget.finished_only:
            every = None if own is budget else CHECKPOINT_EVERY
            roots[name], wall = run_study_text(name, text, checkpoint_every=every)
            seconds += wall
        elif (RESULTS / name / "runs").is_dir():
            roots[name] = finished_so_far(name, text)
        else:
            roots[name] = RESULTS / name  # nothing trained yet: its rows are pending
    numbers, panels = collect(roots, budget)
    if panels:
        draw(panels, budget)
    numbers["wall_seconds"] = None if budget.finished_only else seconds
    write_numbers("course_report" + budget.suffix, numbers)
    if not budget.quick:
        keep_runs([root for root in roots.values() if (root / SUMMARY).is_file()])
    for row in numbers["rows"]:
        print(row["setting"], row["env"], row["published"], row["episodes_to_solve_mean_curve"])


def ours(where: Any) -> Any:
    """Our value of a SETTINGS row: an Option's, as its entry's config resolves it, or the
    value given."""
    if isinstance(where, Option):
        where = getattr(resolved(entry(where.label, where.env)), where.name)
    return list(where) if isinstance(where, tuple) else where


if __name__ == "__main__":
    main()
