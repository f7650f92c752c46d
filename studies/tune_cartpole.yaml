# The course report's search, in kind: a Bayesian search (TPE) over prioritized DQN's settings
# on CartPole-v1, scored by the report's metric, episodes to solve: the first training episode
# at which the mean score of the last 100 episodes reaches 475 (CartPole-v1's threshold),
# minus 100, over the seeds' episode scores averaged episode by episode. Smaller is better.
# The report's tutorial settings took 685 episodes and its tuned ones 54. Trials that trail
# the median at an evaluation are pruned. 20 trials x 2 seeds x 50k steps: about 30 minutes
# on 2 cores.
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
steps: 50000
evaluation:
  every: 5000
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
