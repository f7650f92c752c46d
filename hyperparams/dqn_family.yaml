# Tuned settings of the DQN family (basic_dqn, dqn, double_dqn, dueling_dqn, pdqn, n_step_dqn),
# by env id. Each preset keeps its own options; these replace the thesis defaults.
# Translation of rl-baselines3-zoo's DQN keys: train_freq -> train_every; gradient_steps -1
# (as many as the env steps collected) -> gradient_steps = train_every; target_update_interval
# (env steps) -> target_update_every; exploration_fraction x n_timesteps -> epsilon_decay_steps
# with a linear schedule from 1.0 to exploration_final_eps; net_arch -> hidden_sizes with ReLU
# (leaky_relu_slope 0); SB3's default gradient clipping at norm 10 -> max_grad_norm 10;
# learning_starts 0 -> 128 (SB3 samples a first batch with replacement from fewer transitions).
# Measured figures: benchmarks/RESULTS.md, "Tuned settings".

morl/MOLunarLander-v0:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, LunarLander-v3 ("tuned"; published 154.4 +- 79.2
    at 100k steps, one run), under the gymnasium weighting
  steps: 150000
  settings: &zoo_lander
    hidden_sizes: [256, 256]
    leaky_relu_slope: 0.0
    learning_rate: 6.3e-4
    batch_size: 128
    buffer_size: 50000
    learning_starts: 128
    gamma: 0.99
    train_every: 4
    gradient_steps: 4
    target_update_every: 250
    epsilon_schedule: linear
    epsilon_start: 1.0
    epsilon_end: 0.1
    epsilon_decay_steps: 12000
    max_grad_norm: 10.0

Acrobot-v1:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, Acrobot-v1 ("tuned"; published -76.6 +- 11.8 at
    100k steps)
  steps: 100000
  settings: *zoo_lander

CartPole-v1:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, CartPole-v1 ("almost tuned"; published 500.0 +- 0.0
    at 50k steps)
  steps: 50000
  settings:
    hidden_sizes: [256, 256]
    leaky_relu_slope: 0.0
    learning_rate: 2.3e-3
    batch_size: 64
    buffer_size: 100000
    learning_starts: 1000
    gamma: 0.99
    train_every: 256
    gradient_steps: 128
    target_update_every: 10
    epsilon_schedule: linear
    epsilon_start: 1.0
    epsilon_end: 0.04
    epsilon_decay_steps: 8000
    max_grad_norm: 10.0

MountainCar-v0:
  source: >-
    rl-baselines3-zoo hyperparams/dqn.yml, MountainCar-v0 ("tuned"; published -100.8 +- 9.9
    at 120k steps)
  steps: 120000
  settings:
    hidden_sizes: [256, 256]
    leaky_relu_slope: 0.0
    learning_rate: 4.0e-3
    batch_size: 128
    buffer_size: 10000
    learning_starts: 1000
    gamma: 0.98
    train_every: 16
    gradient_steps: 8
    target_update_every: 600
    epsilon_schedule: linear
    epsilon_start: 1.0
    epsilon_end: 0.07
    epsilon_decay_steps: 24000
    max_grad_norm: 10.0
