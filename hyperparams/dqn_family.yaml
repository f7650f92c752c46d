# Tuned settings of the DQN family (basic_dqn, dqn, double_dqn, dueling_dqn, pdqn, n_step_dqn),
# by env id. Each preset keeps its own options; `settings` replace the thesis defaults, and an
# entry's `presets` refine them for one preset. Measured figures: benchmarks/RESULTS.md
# ("Tuned settings", with the commands). The network keeps the presets' leaky ReLU, and their Glorot
# initialisation unless an entry sets init (torch: PyTorch's default, as in SB3).
# rl-baselines3-zoo's DQN keys as morl's: train_freq -> train_every; gradient_steps -1 (as many
# as the env steps collected) -> gradient_steps = train_every; target_update_interval (env
# steps) -> target_update_every; exploration_fraction x n_timesteps -> epsilon_decay_steps,
# linear from 1.0 to exploration_final_eps; net_arch -> hidden_sizes. SB3 bootstraps truncated
# episodes, as these settings do (bootstrap_truncated; the thesis presets treat them as terminal).

morl/MOLunarLander-v0:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, LunarLander-v3 ("tuned"; published 154.4 +- 79.2 at
    100k steps, one run); here dqn's median final evaluation is 264.9 at 150k under the
    gymnasium weighting
  steps: 150000
  settings:
    hidden_sizes: [256, 256]
    learning_rate: 6.3e-4
    batch_size: 128
    buffer_size: 50000
    learning_starts: 0
    train_every: 4
    gradient_steps: 4
    target_update_every: 250
    epsilon_schedule: linear
    bootstrap_truncated: true
    bootstrap_gradient: false
    epsilon_decay_steps: 12000
    epsilon_end: 0.1
  presets:
    pdqn:
      source: >-
        the family's settings with the PER paper's quarter step size (Schaul et al. 2016),
        double Q-learning, and the learning rate annealed linearly to 0 over the run (as
        rl-zoo's lin_ schedules); morl's measurements (benchmarks/RESULTS.md, "Tuned
        settings"): at 150k a median final 235.8 on seeds 0 1 2 and 250.3 on seeds 3 4 5
        (without annealing 268.2 and 157.6: its greedy policy drifted from its best by the end;
        at the full step size prioritized replay diverged in 2 of 3 seeds). Those figures were
        measured with Schaul et al.'s priorities (|TD| ** 0.6, annealed importance weights), so
        these settings keep them in place of the pdqn preset's ReinforcementLearning.jl ones
      settings:
        learning_rate: 1.575e-4
        double_q: true
        anneal_learning_rate: true
        priority_source: td_error
        priority_alpha: 0.6
        priority_eps: 1.0e-6
        priority_initial: null
        priority_beta_start: 0.4
        priority_beta_end: 1.0
        priority_stratified: true
    per_dqn:
      source: >-
        pdqn's refinement above (per_dqn is the PER paper's prioritized replay, which those
        figures were measured with)
      settings:
        learning_rate: 1.575e-4
        double_q: true
        anneal_learning_rate: true

Acrobot-v1:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, Acrobot-v1 ("tuned"; published -76.6 +- 11.8 at
    100k steps); learning from the first full batch (128) where SB3 starts at 0
  steps: 100000
  settings:
    hidden_sizes: [256, 256]
    learning_rate: 6.3e-4
    batch_size: 128
    buffer_size: 50000
    learning_starts: 128
    train_every: 4
    gradient_steps: 4
    target_update_every: 250
    epsilon_schedule: linear
    bootstrap_truncated: true
    bootstrap_gradient: false
    epsilon_decay_steps: 12000
    epsilon_end: 0.1
  presets:
    pdqn:
      source: >-
        the PER paper's priorities, which tuned pdqn trained with before the pdqn preset
        became the thesis's ReinforcementLearning.jl one
      settings:
        priority_source: td_error
        priority_alpha: 0.6
        priority_eps: 1.0e-6
        priority_initial: null
        priority_beta_start: 0.4
        priority_beta_end: 1.0
        priority_stratified: true
CartPole-v1:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, CartPole-v1 ("almost tuned"; published 500.0 +- 0.0
    at 50k steps), with PyTorch's default initialisation, which SB3's networks have, and the
    learning rate annealed linearly to 0 over the run (here a final 500 in 5 of 6 seeds,
    median 500; without annealing every seed ends at 468 or above, median 485.3; with
    Glorot's initialisation a final 500 in 3 of 6 seeds)
  steps: 50000
  settings:
    init: torch
    anneal_learning_rate: true
    hidden_sizes: [256, 256]
    learning_rate: 2.3e-3
    batch_size: 64
    buffer_size: 100000
    learning_starts: 1000
    train_every: 256
    gradient_steps: 128
    target_update_every: 10
    epsilon_schedule: linear
    bootstrap_truncated: true
    bootstrap_gradient: false
    epsilon_decay_steps: 8000
    epsilon_end: 0.04
  presets:
    pdqn:
      source: >-
        the PER paper's priorities, which tuned pdqn trained with before the pdqn preset
        became the thesis's ReinforcementLearning.jl one
      settings:
        priority_source: td_error
        priority_alpha: 0.6
        priority_eps: 1.0e-6
        priority_initial: null
        priority_beta_start: 0.4
        priority_beta_end: 1.0
        priority_stratified: true
MountainCar-v0:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, MountainCar-v0 ("tuned"; published -100.8 +- 9.9 at
    120k steps)
  steps: 120000
  settings:
    hidden_sizes: [256, 256]
    learning_rate: 4.0e-3
    batch_size: 128
    buffer_size: 10000
    learning_starts: 1000
    gamma: 0.98
    train_every: 16
    gradient_steps: 8
    target_update_every: 600
    epsilon_schedule: linear
    bootstrap_truncated: true
    bootstrap_gradient: false
    epsilon_decay_steps: 24000
    epsilon_end: 0.07
  presets:
    pdqn:
      source: >-
        the PER paper's priorities, which tuned pdqn trained with before the pdqn preset
        became the thesis's ReinforcementLearning.jl one
      settings:
        priority_source: td_error
        priority_alpha: 0.6
        priority_eps: 1.0e-6
        priority_initial: null
        priority_beta_start: 0.4
        priority_beta_end: 1.0
        priority_stratified: true
