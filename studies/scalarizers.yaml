# Linear, Chebyshev and lexicographic preferences on the lander, each with a DQN-family agent
# and the shipped tuned settings: does each learn to land, and what does each trade away?
# 9 runs of 150k steps, 2 populations (18 and 29 min, one per core):
#   morl study studies/scalarizers.yaml --workers 2
# Goal: >= 80% landings at the final evaluation, median of the 3 seeds, for each.
# Measured (benchmarks/RESULTS.md, "Each preference with the learner its values need"): median
# final landings per 10 of 8 / 9 / 8 (linear / Chebyshev / lexicographic) on these seeds,
# 8 / 9 / 8 on seeds 3 to 5, and 8 / 9 / 6 on seeds 6 to 8: the lexicographic agent misses there,
# and seven changes to its entry did no better there (RESULTS.md, "The lexicographic agent on
# seeds 6 to 8"), nor did the rest count in the observation, a dueling head or advantage
# learning (RESULTS.md, "The lexicographic agent: the rest count, a dueling head, and where its
# crashes come from").
name: scalarizers
envs:
  - id: morl/MOLunarLander-v0
agents:
  # A linear preference is a scalar reward, w . r: scalar Q, the usual form (a vector Q
  # under the same weights landed less often: benchmarks/RESULTS.md, "studies/scalarizers.yaml").
  # pdqn with its tuned settings (the thesis's best agent: prioritized replay, double Q, the
  # learning rate annealed to 0) lands as often on fresh seeds as on these.
  - preset: pdqn
    hyperparams: tuned
    label: pdqn
    scalarizers: [gymnasium]
  # Chebyshev and lexicographic preferences are not sums of rewards: they rank actions by
  # their vector of Q-values, learned with the squared loss. Fitted with Huber's (delta 1), the
  # +-100 landing reward leaves the landing values near 0 at every state, crashes included, so
  # neither rule could see a crash coming (benchmarks/RESULTS.md, "What the landing values
  # know"). The learning rate decays linearly to 0 over the run.
  - preset: dqn
    hyperparams: tuned
    label: vector-dqn-annealed-mse
    overrides: {vector_mode: true, anneal_learning_rate: true, loss: mse}
    scalarizers: [chebyshev-augmented, lexicographic]
scalarizers:
  # Gymnasium's own weighting: landing + shaping + fuel.
  - name: gymnasium
  # The weighted distance to a utopian point (landing 100, one leg-first, shaping 300, no fuel),
  # augmented by half the sum of the distances. Shaping's distance is the largest at every
  # step measured, so plain Chebyshev maximises shaping alone and is left to noise where
  # shaping does not tell two actions apart: on the pad, between coming to rest and shuffling
  # on its legs. The augmentation gives the other objectives a say there (RESULTS.md, "What
  # the landing values know").
  - name: chebyshev
    label: chebyshev-augmented
    params: {weights: [1, 1, 1, 1], reference: [100, 1, 300, 0], augmentation: 0.5}
  # Landing first (good enough at 50), then shaping, fuel and leg-first. The slack keeps the
  # actions within 10 of the best landing value, then within 1 of the best shaping value, for
  # fuel to decide among them (it is what lets the lander stop firing and come to rest). The
  # 10 was chosen for Huber-fitted landing values (RESULTS.md, "The lexicographic agent on
  # the lander"); with the squared loss the actions' landing values before a crash are 4 to 6
  # apart, inside it, and slacks of 3 and 5 did no better on seeds 6 to 8 (RESULTS.md, "Each
  # preference with the learner its values need").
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
