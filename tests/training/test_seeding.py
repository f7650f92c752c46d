import numpy as np
import pytest

from morl.seeding import EVALUATION, TRAINING, derive_seeds


def test_runs_and_purposes_never_share_seeds():
    """Fifty runs' training-env and evaluation seeds are all distinct from each other."""
    seen = {}
    for seed in range(50):
        for purpose, count in ((TRAINING, 8), (EVALUATION, 10)):
            for value in derive_seeds(seed, purpose, count):
                assert value not in seen, (seed, purpose, seen.get(value))
                seen[value] = (seed, purpose)
    assert len(seen) == 50 * 18


def test_derived_seeds_are_stable_and_prefix_consistent():
    first = derive_seeds(3, EVALUATION, 10)
    assert first == derive_seeds(3, EVALUATION, 10)
    assert derive_seeds(3, EVALUATION, 4) == first[:4]  # more episodes keep the first ones
    assert all(isinstance(v, int) and 0 <= v < 2**32 for v in first)
    assert derive_seeds(3, TRAINING, 10) != first


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="count must be >= 0"):
        derive_seeds(0, TRAINING, -1)
    with pytest.raises(ValueError, match="seed must be >= 0"):
        derive_seeds(-5, TRAINING, 1)


def test_training_and_evaluation_episodes_start_apart():
    """The first observation of a run's training env is none of its evaluation starts."""
    from morl.envs.adapters import make_env

    env = make_env("morl/MOLunarLander-v0")
    train_start = env.reset(seed=derive_seeds(0, TRAINING, 1)[0])[0]
    eval_starts = [env.reset(seed=s)[0] for s in derive_seeds(0, EVALUATION, 5)]
    other_run = [env.reset(seed=s)[0] for s in derive_seeds(1, EVALUATION, 5)]
    env.close()
    starts = [train_start, *eval_starts, *other_run]
    assert len({tuple(np.round(s, 6)) for s in starts}) == len(starts)
