# The course report's search, in kind: a Bayesian search (TPE) over prioritized DQN's settings
# on CartPole-v1, scored by the report's metric, episodes to solve: the first training episode
# at which the mean score of the last 100 episodes reaches 475 (CartPole-v1's threshold),
# minus 100, over the seeds' episode scores averaged episode by episode. Smaller is better.
# The report's tutorial settings took 685 episodes and its tuned ones 54. A window of 100
# episodes at 475 is 47.5k steps by itself, so each run gets 100k. Trials that trail the
# median at an evaluation are pruned. 20 trials x 2 seeds x 100k steps: about an hour on 2
# cores.
#   morl study studies/tune_cartpole.yaml   (killed, it resumes where it stopped)
name: tune_cartpole
envs:
  - id: CartPole-v1
agents:
  - preset: pdqn
scalarizers:
  - name: linear
    params: {weights: [1]}
seeds: [0, 1]
steps: 100000
evaluation:
  every: 10000
  episodes: 5
search:
  trials: 20
  sampler: tpe
  sampler_seed: 0
  parameters:
    batch_size: {type: int, low: 16, high: 256, log: true}
    epsilon_decay_steps: {type: int, low: 500, high: 20000, log: true}
    gamma: {type: float, low: 0.8, high: 0.999}
    learning_rate: {type: float, low: 1.0e-5, high: 1.0e-2, log: true}
    hidden_layers: {type: int, low: 1, high: 4}
    hidden_width: {type: int, low: 16, high: 256, log: true}
    target_update_every: {type: int, low: 10, high: 2000, log: true}
    priority_alpha: {type: float, low: 0.0, high: 1.0}
  objective:
    metric: episodes_to_solve
  pruner:
    kind: median
    startup_trials: 5
    warmup_evaluations: 2
