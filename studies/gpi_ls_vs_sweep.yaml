# One GPI-LS run against a linear sweep of single-policy DQN runs, at equal total steps per
# seed, on morl's lander with MO-Gymnasium's reward layout (landing, shaping, main_fuel,
# side_fuel), so that its fronts compare with those published on mo-lunar-lander-v3:
# 5 sweep weights x 60k steps against one GPI-LS run of 300k steps, as in
# studies/envelope_vs_sweep.yaml.
#   morl study studies/gpi_ls_vs_sweep.yaml --checkpoint-every 50000
# The analysis evaluates each GPI-LS run under 20 equally spaced weights (5 episodes each); its
# points and the sweep's join one front, and the per-seed indicators compare the two.
name: gpi_ls_vs_sweep
envs:
  - id: morl/MOLunarLander-v0
    kwargs: {reward_layout: mo-gymnasium}
agents:
  - preset: gpi_ls
    steps: 300000
    scalarizers: [gymnasium]
  - preset: dqn
    hyperparams: tuned
    scalarizers: [landing-to-fuel]
scalarizers:
  # Gymnasium's scalar reward in this layout: landing + shaping - 0.3 main - 0.03 side throttle
  # (GPI-LS's default weight; it learns the weights linear support proposes).
  - name: linear
    label: gymnasium
    params: {weights: [1, 1, 0.3, 0.03]}
  # The sweep: the fuel terms at 0, 0.5, 1, 2 and 4 times Gymnasium's weight on them, as
  # envelope_vs_sweep.yaml weighs morl's fuel objective.
  - name: linear
    label: landing-to-fuel
    sweep:
      list:
        - [1, 1, 0, 0]
        - [1, 1, 0.15, 0.015]
        - [1, 1, 0.3, 0.03]
        - [1, 1, 0.6, 0.06]
        - [1, 1, 1.2, 0.12]
seeds: [0, 1, 2]
steps: 60000
evaluation:
  every: 20000
  episodes: 5
pareto:
  objectives: [landing, shaping, main_fuel, side_fuel]
  # morl-baselines' reference for mo-lunar-lander-v3 (its morld_lunar_lander.py example).
  reference: [-101, -1001, -101, -101]
  policy_weights: 20
  policy_episodes: 5
