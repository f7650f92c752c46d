# The thesis study: three DQN-family agents under Gymnasium's weighting and the thesis's
# (5, 50, 1, 1), plus a linear sweep that moves weight from landing to leg-first, 3 seeds each.
# 54 runs x 150k steps: about 9 minutes on an idle 2-core machine (6 populations of 9 runs;
# benchmarks/RESULTS.md, "Where the thesis study's time goes"), less on a Ray cluster:
#   morl study studies/weights.yaml [--backend ray --address auto]
name: weights
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: basic_dqn
  - preset: dqn
  - preset: pdqn
scalarizers:
  - name: gymnasium
  - name: thesis
  # From all landing (10, 0) to all leg-first (0, 100); shaping and fuel keep weight 1 so that
  # every run still gets Gymnasium's guidance towards the pad. The midpoint (5, 50) is the
  # thesis preset above, so the sweep leaves it out rather than train it twice.
  - name: linear
    label: landing-to-leg
    sweep:
      list:
        - [10, 0, 1, 1]
        - [7.5, 25, 1, 1]
        - [2.5, 75, 1, 1]
        - [0, 100, 1, 1]
seeds: [0, 1, 2]
steps: 150000
evaluation:
  every: 10000
  episodes: 10
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
