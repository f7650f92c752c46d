# One Envelope run against a linear sweep of single-policy DQN runs, at equal total steps per
# seed: 5 sweep weights x 60k steps against one Envelope run of 300k steps.
#   morl study studies/envelope_vs_sweep.yaml
# The analysis evaluates each Envelope run under 20 equally spaced weights (5 episodes each);
# its points and the sweep's join one front, and the per-seed indicators compare the two.
name: envelope_vs_sweep
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: envelope
    steps: 300000
    # One-step returns, as measured (benchmarks/RESULTS.md, "Envelope against a linear sweep");
    # the preset's 3-step returns came later and are not measured on this study.
    overrides: {n_step: 1}
    scalarizers: [gymnasium]
  - preset: dqn
    hyperparams: tuned
    scalarizers: [landing-to-fuel]
scalarizers:
  # Envelope's default preference (its greedy evaluation during training); it learns all.
  - name: gymnasium
  - name: linear
    label: landing-to-fuel
    sweep:
      list:
        - [1, 0, 1, 0]
        - [1, 0, 1, 0.5]
        - [1, 0, 1, 1]
        - [1, 0, 1, 2]
        - [1, 0, 1, 4]
seeds: [0, 1, 2]
steps: 60000
evaluation:
  every: 20000
  episodes: 5
pareto:
  objectives: [landing, fuel]
  # Below any episode: landing >= -100, fuel >= -0.3 a step over at most 1000 steps.
  reference: [-101, -301]
  policy_weights: 20
  policy_episodes: 5
