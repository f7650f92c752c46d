# Linear, Chebyshev and lexicographic preferences on the lander, each with DQN and the shipped
# tuned settings: does each learn to land, and what does each trade away?
# 9 runs of 150k steps, 3 populations of 3 (62 min on one core beside other work):
#   morl study studies/scalarizers.yaml
# Goal: >= 80% landings at the final evaluation, median of the 3 seeds, for each.
# Measured: median final landings per 10 of 10 / 9 / 8 (linear / Chebyshev / lexicographic) on
# these seeds, and 5 / 5 / 5 on seeds 3 to 5 (benchmarks/RESULTS.md, "as shipped").
name: scalarizers
envs:
  - id: morl/MOLunarLander-v0
agents:
  # A linear preference is a scalar reward, w . r: scalar Q, the usual form (a vector Q
  # under the same weights landed less often: benchmarks/RESULTS.md, "studies/scalarizers.yaml").
  # The learning rate decays linearly to 0 over the run, which steadies its last evaluations
  # (RESULTS.md, "A learning rate annealed to 0").
  - preset: dqn
    hyperparams: tuned
    label: dqn-annealed
    overrides: {anneal_learning_rate: true}
    scalarizers: [gymnasium]
  # Chebyshev and lexicographic preferences are not sums of rewards: they rank actions by
  # their vector of Q-values. Chebyshev keeps the constant learning rate: annealed, it ends
  # hovering over the pad on two seeds of three (RESULTS.md, same section).
  - preset: dqn
    hyperparams: tuned
    label: vector-dqn
    overrides: {vector_mode: true}
    scalarizers: [chebyshev]
  - preset: dqn
    hyperparams: tuned
    label: vector-dqn-annealed
    overrides: {vector_mode: true, anneal_learning_rate: true}
    scalarizers: [lexicographic]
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
seeds: [0, 1, 2]
steps: 150000
evaluation:
  every: 10000
  episodes: 10
pareto:
  objectives: [landing, shaping, fuel]
  # Below any episode: landing >= -100, shaping above the lander's documented bound (-2417),
  # fuel >= -0.3 a step over at most 1000 steps.
  reference: [-101, -2418, -301]
