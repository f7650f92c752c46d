# The three preferences of studies/scalarizers.yaml with one agent for all: pdqn with its tuned
# settings (the thesis's best agent; learning rate annealed to 0, double Q), on six seeds, at
# Gymnasium's 50 decisions a second (studies/scalarizers.yaml now holds each action for 4 steps).
# 18 runs of 150k steps, 6 populations of 3 (18 to 19 min each, two at a time on two cores):
#   morl study studies/scalarizers_pdqn.yaml --population 3
# Measured (benchmarks/RESULTS.md, "One agent for all three: tuned pdqn"): median final
# landings per 10 on seeds 0-2 / 3-5: linear 8 / 8, Chebyshev 4 / 6, lexicographic 6 / 8.
name: scalarizers_pdqn
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: pdqn
    hyperparams: tuned
    label: pdqn
    scalarizers: [gymnasium]
  - preset: pdqn
    hyperparams: tuned
    label: vector-pdqn
    overrides: {vector_mode: true}
    scalarizers: [chebyshev, lexicographic]
scalarizers:
  # Gymnasium's own weighting: landing + shaping + fuel.
  - name: gymnasium
  # The weighted distance to a utopian point (landing 100, one leg-first, shaping 300, no fuel).
  # At these weights shaping's distance is the largest at every step measured, so this agent
  # maximises shaping alone (benchmarks/RESULTS.md, "Why the lexicographic agent still fails").
  - name: chebyshev
    params: {weights: [1, 1, 1, 1], reference: [100, 1, 300, 0]}
  # Landing first (good enough at 50), then shaping, fuel and leg-first. The slack keeps the
  # actions within 10 of the best landing value (about the noise of the learned landing
  # values, which a sparse +-100 leaves close together: benchmarks/RESULTS.md, "The
  # lexicographic agent on the lander"), then within 1 of the best shaping value, for fuel to
  # decide among them (it is what lets the lander stop firing and come to rest).
  - name: lexicographic
    params:
      order: [landing, shaping, fuel, leg_first]
      thresholds: {landing: 50}
      slack: {landing: 10, shaping: 1}
seeds: [0, 1, 2, 3, 4, 5]
steps: 150000
evaluation:
  every: 10000
  episodes: 10
pareto:
  objectives: [landing, shaping, fuel]
  # Below any episode: landing >= -100, shaping above the lander's documented bound (-2417),
  # fuel >= -0.3 a step over at most 1000 steps.
  reference: [-101, -2418, -301]
