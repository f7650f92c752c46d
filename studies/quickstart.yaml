# Quickstart: how the weight on the leg-first objective trades against a safe landing.
# 12 DQN runs of 150k steps on the lander (about 3 minutes on 2 cores):
#   morl study studies/quickstart.yaml
# writes results/quickstart/ with the Pareto front, indicators, figures and report.md.
name: quickstart
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
scalarizers:
  # Gymnasium's own reward: leg-first is worth nothing.
  - name: gymnasium
  # The thesis's family (5, w, 1, 1): w = 50 is the thesis weighting; 0 and 200 bracket it.
  - name: linear
    label: leg-weight
    sweep:
      axis: {base: [5, 0, 1, 1], axis: leg_first, values: [0, 50, 200]}
seeds: [0, 1, 2]
steps: 150000
evaluation:
  every: 25000
  episodes: 10
pareto:
  objectives: [landing, leg_first]
  # Worse than any policy can score: landing >= -100 and leg_first >= -1 per episode.
  reference: [-150, -1.5]
