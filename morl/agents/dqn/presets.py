"""Named presets of the DQN family: each is a set of options of the one off-policy learner.

The flat namespace of every algorithm's presets is ``morl.agents.registry``."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

# DQNConfig's defaults are the thesis's network, optimiser, batch, replay and clocks (seed
# 001:226-266, 001:581-648). Its ReinforcementLearning.jl agents differ from them in what the
# three thesis presets below add, each traced in paper_figs/REPORT.md's settings table.
THESIS_EXPLORATION: MappingProxyType[str, Any] = MappingProxyType(
    {
        # EpsilonGreedyExplorer(kind = :exp, stable = 0.01, decaysteps = 3000) (001:629-634).
        "epsilon_schedule": "asymptotic",
        "epsilon_end": 0.01,
        "epsilon_decay_steps": 3000,
        # The thesis's lander ended an episode at its 1,000-step limit with done = true, which
        # ReinforcementLearning.jl stores as terminal (no timeout flag in that version).
        "bootstrap_truncated": False,
    }
)
THESIS_PRIORITIES: MappingProxyType[str, Any] = MappingProxyType(
    # ReinforcementLearningZoo v0.1.7's PrioritizedDQNLearner with huber_loss_unreduced
    # (001:896), the version the thesis's Manifest pins: a transition's priority is
    # (its Huber loss + 1e-10) ** 0.5 (beta_priority = 0.5 serves as alpha), a new transition
    # enters at default_priority 100, the minibatch is drawn index by index, and the loss is
    # the importance-weighted batch mean with weights p ** -0.5 over the batch's largest (beta
    # fixed at 0.5).
    {
        "prioritized": True,
        "priority_source": "td_loss",
        "priority_alpha": 0.5,
        "priority_eps": 1e-10,
        "priority_initial": 100.0,
        # Each of the 64 indices drawn on its own (common.jl's sample loop), with replacement.
        "priority_stratified": False,
        "priority_beta_start": 0.5,
        "priority_beta_end": 0.5,
    }
)

# A preset names only what it changes from DQNConfig's defaults.
PRESETS: MappingProxyType[str, MappingProxyType[str, Any]] = MappingProxyType(
    {
        # BasicDQNLearner has no update frequency: a gradient step every transition, and no
        # target network (001:619-624 give it no updatefreq; 001:251 gives it DQN and PDQN).
        "basic_dqn": MappingProxyType(
            {
                "use_target_network": False,
                "train_every": 1,
                # Its bootstrap max_a Q(s', a) is computed inside the gradient, so the update
                # differentiates through it (a residual gradient).
                "bootstrap_gradient": True,
                **THESIS_EXPLORATION,
            }
        ),
        "dqn": MappingProxyType(dict(THESIS_EXPLORATION)),
        "pdqn": MappingProxyType({**THESIS_EXPLORATION, **THESIS_PRIORITIES}),
        # The earlier pdqn: Schaul et al.'s proportional PER (|TD| ** 0.6, new transitions at
        # the largest priority, importance weights annealed from 0.4 to 1), with the family's
        # geometric exploration.
        "per_dqn": MappingProxyType({"prioritized": True}),
        "double_dqn": MappingProxyType({"double_q": True}),
        "dueling_dqn": MappingProxyType({"dueling": True}),
        "n_step_dqn": MappingProxyType({"n_step": 3}),
        "envelope": MappingProxyType(
            {
                "envelope": True,
                "hidden_sizes": (256, 256),
                "learning_rate": 3e-4,
                "batch_size": 64,
                "train_every": 1,
                "target_update_every": 200,
                "max_grad_norm": 1.0,
                "prioritized": True,
                "learning_starts": 100,
                # 3-step returns carry the lander's sparse landing reward back faster. They
                # are off-policy for every weight but the episode's own, as n-step DQN's are
                # for its greedy policy; chosen on held-out seeds (benchmarks/RESULTS.md,
                # "3-step returns").
                "n_step": 3,
            }
        ),
        # morl-baselines' GPILS (gpi_pd.py, GPIPD with dyna and gpi_pd off) is where these
        # numbers come from; the round settings are DQNConfig's defaults, which are its
        # timesteps_per_iter (10,000), num_eval_episodes_for_front (5) and the top 4 corners.
        "gpi_ls": MappingProxyType(
            {
                "gpi_ls": True,
                # Envelope's network, the observation and w concatenated into 2 x 256, where
                # morl-baselines multiplies 256 observation features by 256 weight features
                # into 3 more layers of 256 with layer norm and dropout 0.01.
                "hidden_sizes": (256, 256),
                "learning_rate": 3e-4,
                "batch_size": 128,
                # One gradient step a transition, as morl-baselines takes before step 5,000;
                # from there on it takes 20 (its gradient_updates, gated by dynamics_rollout_starts
                # even with the model off), 20 times the arithmetic per step.
                "train_every": 1,
                "target_update_every": 1000,
                "learning_starts": 100,
                "random_steps": 100,  # its actions before learning_starts are uniform
                "epsilon_start": 0.01,  # its epsilon is a constant 0.01
                "epsilon_end": 0.01,
                "prioritized": True,
                "priority_alpha": 0.6,
                # It floors a priority at 0.01 (a clip) where ours adds priority_eps.
                "priority_eps": 0.01,
                # Its loss takes no importance weights: beta 0 makes them all 1.
                "priority_beta_start": 0.0,
                "priority_beta_end": 0.0,
            }
        ),
    }
)

PRESET_DESCRIPTIONS: MappingProxyType[str, str] = MappingProxyType(
    {
        "basic_dqn": "the thesis's BasicDQN: replay, a gradient step every transition, no "
        "target network (bootstraps from the online network, with the gradient through it)",
        "dqn": "the thesis's DQN: replay and a target network updated every "
        "target_update_every steps",
        "pdqn": "the thesis's prioritized DQN (ReinforcementLearning.jl's): priorities "
        "(Huber loss) ** 0.5, new transitions at 100, importance weights at a fixed beta 0.5",
        "per_dqn": "DQN with Schaul et al.'s proportional prioritized replay (sum tree, "
        "|TD| ** alpha, annealed importance weights)",
        "double_dqn": "DQN with double Q-learning targets",
        "dueling_dqn": "DQN with a dueling value/advantage head",
        "n_step_dqn": "DQN with 3-step returns",
        "envelope": "Envelope Q-learning: one weight-conditioned Q(s, w) for every linear "
        "preference (multi-policy), with prioritized replay and 3-step returns",
        "gpi_ls": "GPI-LS: a weight-conditioned Q(s, w) trained round by round on the corner "
        "weights linear support proposes, acting by generalized policy improvement over them "
        "(multi-policy), with prioritized replay",
    }
)
