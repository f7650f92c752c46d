# Linear, Chebyshev and lexicographic preferences on the lander, each with a DQN-family agent
# and the shipped tuned settings: does each learn to land, and what does each trade away?
# 9 runs of 150k decisions (600k steps of the lander), 2 populations on 2 cores (9 and 17 min):
#   morl study studies/scalarizers.yaml --workers 2
# Goal: >= 80% landings at the final evaluation, median of the 3 seeds, for each.
# Measured (benchmarks/RESULTS.md, "Holding each action for 4 steps"): median final landings
# per 10 of 10 / 10 / 9 (linear / Chebyshev / lexicographic) on these seeds, 9 / 10 / 10 on
# seeds 3 to 5 and 10 / 10 / 10 on seeds 6 to 8; of 20 fresh episodes per run, the nine seeds
# land 178, 180 and 168 of 180.
# Each action is held for 4 steps of the lander (12.5 decisions a second). At Gymnasium's 50
# one action changes the lander's future little, so the learned values of the 4 actions lie
# close together beside their noise: the lexicographic agent's landing key then kept nearly
# every action before a crash, and it missed the goal on seeds 6 to 8 in each of 19 variants
# tried at 50 decisions a second (RESULTS.md, the sections from "The lexicographic agent on
# the lander" to "An undiscounted landing objective").
name: scalarizers
envs:
  - id: morl/MOLunarLander-v0
    # make_env's action_repeat: episodes still end after 1000 steps of the lander (250
    # decisions), and the discount applies per decision.
    kwargs: {action_repeat: 4}
agents:
  # A linear preference is a scalar reward, w . r: scalar Q, the usual form (a vector Q
  # under the same weights landed less often: benchmarks/RESULTS.md, "studies/scalarizers.yaml").
  # pdqn with its tuned settings (the thesis's best agent: prioritized replay, double Q, the
  # learning rate annealed to 0), which were tuned at 50 decisions a second.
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
  # 10 was chosen for Huber-fitted landing values at 50 decisions a second (RESULTS.md, "The
  # lexicographic agent on the lander"), and kept unchanged when the actions came to be held
  # for 4 steps; the landing values then foresee a landing (a median 76 to 89 in the last 10
  # decisions before one, against 1.8 to 9.9 at 50 decisions a second).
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
