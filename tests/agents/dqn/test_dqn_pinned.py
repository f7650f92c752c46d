"""DQN results are pinned: a short seeded run ends on exactly these parameters.

The checksums were taken before the training loop became a collector with callbacks around an
agent protocol; any refactor of the loop, the env batch or the learner must leave them equal.
A change that alters results on purpose (a new default, a fixed bug) updates them and says so
in its commit.

The float32 matmuls of the numpy backend go through OpenBLAS, whose kernels (chosen for the
CPU at import) round differently: an AVX2 machine (OpenBLAS's Haswell or Zen kernels, equal to
each other) ends on other parameters than the AVX-512 machine the pins were first taken on.
So the pins are kept per kernel; the original ones stand for every kernel not listed.
"""

from __future__ import annotations

import hashlib

import pytest
import torch

from morl.agents.checkpoint import load_agent
from morl.train import TrainConfig, train

# (checksum of the final parameters, final evaluation's mean utility), by OpenBLAS kernel.
AVX512 = {
    "dqn": ("5b7c8d20c1938f30", 111.5),
    "pdqn": ("1fe8ae419ca43d27", 12.5),
    "n_step_dqn": ("b16dd668ef8894b8", 40.0),
}
AVX2 = {
    "dqn": ("d37657569de9567b", 89.0),
    "pdqn": ("3134c5e6b64a8092", 15.5),
    "n_step_dqn": ("6d252f7b6019b02c", 40.0),
}
PINS_BY_KERNEL = {"Haswell": AVX2, "Zen": AVX2}


def openblas_kernel() -> str | None:
    """The kernel family numpy's OpenBLAS chose on this machine (None if it is not OpenBLAS)."""
    from threadpoolctl import threadpool_info

    for library in threadpool_info():
        if library.get("internal_api") == "openblas" and "numpy" in library.get("filepath", ""):
            return library.get("architecture")
    return None


# The runs the pins were taken with. The thesis presets have since become its
# ReinforcementLearning.jl agents (another exploration schedule; pdqn's priorities), so the
# pins name the earlier settings: the geometric schedule, and pdqn's earlier replay, which is
# per_dqn's.
PINNED_RUNS = {
    "dqn": ("dqn", {"epsilon_schedule": "exponential", "bootstrap_truncated": True}),
    "pdqn": ("per_dqn", {}),
    "n_step_dqn": ("n_step_dqn", {}),
}


@pytest.mark.parametrize(("agent", "num_envs"), [("dqn", 1), ("pdqn", 4), ("n_step_dqn", 2)])
def test_a_short_seeded_dqn_run_ends_on_pinned_parameters(agent, num_envs):
    kernel = openblas_kernel()
    checksum, utility = PINS_BY_KERNEL.get(kernel, AVX512)[agent]
    preset, overrides = PINNED_RUNS[agent]
    config = TrainConfig(
        env_id="CartPole-v1",
        agent=preset,
        overrides=overrides,
        steps=3000,
        seed=0,
        eval_every=0,
        eval_episodes=2,
        num_envs=num_envs,
    )
    result = train(config, progress=False)
    learner, _ = load_agent(result.checkpoint)
    parameters = torch.cat([p.detach().flatten() for p in learner.online.parameters()]).numpy()
    got = hashlib.sha256(parameters.tobytes()).hexdigest()[:16]
    assert got == checksum, f"OpenBLAS kernel {kernel!r}"
    assert result.final_evaluation["utility_mean"] == utility
