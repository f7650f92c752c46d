"""Population training's stacked parameters and Adam, and the solo kernel run on them with a
leading member axis, against solo runs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from morl.agents.dqn.networks import QNetwork
from morl.agents.dqn.q_network_math import QNetworkMath
from morl.agents.numpy_optim import FlatParameters, NumpyAdam
from morl.agents.stacked import StackedAdam, StackedParameters


def _networks(count, reward_dim, seed0=0, hidden=(64, 64, 32)):
    return [
        QNetwork(8, 4, reward_dim, hidden, generator=torch.Generator().manual_seed(seed0 + k))
        for k in range(count)
    ]


def _steps(math_, optimizer, obs, grads, steps):
    """``steps`` gradient steps of a fixed loss <grad, Q(obs)>, returning the Q-values seen."""
    seen = []
    for t in range(steps):
        cache: list = []
        seen.append(math_.forward(obs[t], cache).copy())
        math_.backward(cache, grads[t])
        optimizer.step()
    return seen


@pytest.mark.parametrize("reward_dim", [None, 4])
@pytest.mark.parametrize("members", [1, 3, 8])
def test_each_member_takes_its_solo_steps(members, reward_dim):
    """Member k of a stacked population, fed member k's data, equals a solo network fed the
    same: bit for bit (measured here for K = 1, 3 and 8 over 25 Adam steps)."""
    rng = np.random.default_rng(0)
    steps, batch = 25, 16
    shape = (4,) if reward_dim is None else (4, reward_dim)
    obs = rng.standard_normal((steps, members, batch, 8)).astype(np.float32)
    grads = rng.standard_normal((steps, members, batch, *shape)).astype(np.float32) * 0.01

    stacked_nets = _networks(members, reward_dim)
    stacked = StackedParameters(stacked_nets)
    population = QNetworkMath(stacked_nets[0], stacked)
    population_seen = _steps(population, StackedAdam(stacked, 1e-3), obs, grads, steps)

    for k, solo_net in enumerate(_networks(members, reward_dim)):
        flat = FlatParameters(solo_net)
        solo = QNetworkMath(solo_net, flat)
        solo_seen = _steps(solo, NumpyAdam(flat, 1e-3), obs[:, k], grads[:, k], steps)
        for t in range(steps):
            assert np.array_equal(population_seen[t][k], solo_seen[t])
        for a, b in zip(stacked_nets[k].parameters(), solo_net.parameters(), strict=True):
            assert torch.equal(a, b)


def test_members_do_not_leak_into_each_other():
    rng = np.random.default_rng(1)
    obs = rng.standard_normal((10, 3, 8, 8)).astype(np.float32)
    grads = rng.standard_normal((10, 3, 8, 4)).astype(np.float32)
    runs = []
    for scale in (1.0, 100.0):  # member 1's gradient differs between the two runs
        nets = _networks(3, None)
        stacked = StackedParameters(nets)
        changed = grads.copy()
        changed[:, 1] *= scale
        _steps(QNetworkMath(nets[0], stacked), StackedAdam(stacked, 1e-2), obs, changed, 10)
        runs.append(stacked.values.copy())
    assert np.array_equal(runs[0][[0, 2]], runs[1][[0, 2]])
    assert not np.array_equal(runs[0][1], runs[1][1])


def test_member_state_is_a_solo_state():
    nets = _networks(2, None)
    stacked = StackedParameters(nets)
    optimizer = StackedAdam(stacked, 1e-3)
    math_ = QNetworkMath(nets[0], stacked)
    obs = np.ones((2, 4, 8), np.float32)
    cache: list = []
    math_.forward(obs, cache)
    math_.backward(cache, np.ones((2, 4, 4), np.float32))
    optimizer.step()
    torch_adam = torch.optim.Adam(nets[1].parameters(), lr=1e-3)
    torch_adam.load_state_dict(optimizer.member_state_dict(1))  # loads into torch's own Adam
    state = torch_adam.state_dict()["state"]
    assert int(state[0]["step"]) == 1
    first = stacked.row_view(optimizer.exp_avg, 1, 0)
    assert np.array_equal(state[0]["exp_avg"].numpy(), first)


def test_layouts_that_differ_are_refused():
    with pytest.raises(ValueError, match="another network layout"):
        StackedParameters([*_networks(1, None), *_networks(1, None, hidden=(8,))])


@pytest.mark.parametrize("reward_dim", [None, 3])
def test_stacked_dueling_networks_take_their_solo_steps(reward_dim):
    """The dueling head too: the kernel's one code, stacked, is each member's solo arithmetic."""
    rng = np.random.default_rng(2)
    members, steps, batch = 3, 5, 8
    shape = (4,) if reward_dim is None else (4, reward_dim)

    def nets():
        return [
            QNetwork(
                8, 4, reward_dim, (16, 8), dueling=True, generator=torch.Generator().manual_seed(k)
            )
            for k in range(members)
        ]

    obs = rng.standard_normal((steps, members, batch, 8)).astype(np.float32)
    grads = rng.standard_normal((steps, members, batch, *shape)).astype(np.float32)
    stacked_nets = nets()
    stacked = StackedParameters(stacked_nets)
    seen = _steps(
        QNetworkMath(stacked_nets[0], stacked), StackedAdam(stacked, 1e-2), obs, grads, steps
    )
    for k, solo_net in enumerate(nets()):
        flat = FlatParameters(solo_net)
        solo_seen = _steps(
            QNetworkMath(solo_net, flat), NumpyAdam(flat, 1e-2), obs[:, k], grads[:, k], steps
        )
        for t in range(steps):
            assert np.array_equal(seen[t][k], solo_seen[t])
