"""Opening a checkpoint never runs code; bad checkpoints are refused in one line; round trips stay exact."""

from __future__ import annotations

import io
import pickle

import numpy as np
import pytest
import torch
from random_transitions import feed

from morl import scalarizers
from morl.agents import DQNConfig, DQNLearner
from morl.agents.checkpoint import (
    CheckpointError,
    checkpoint_bytes,
    load_agent,
    read_checkpoint,
    save_checkpoint,
    upgrade_trusted_checkpoint,
)
from morl.agents.protocol import RunSettings

OBS, ACTIONS, D = 4, 3, 2


def _learner(**overrides) -> DQNLearner:
    config = DQNConfig().with_overrides(
        {"learning_starts": 10, "batch_size": 8, "hidden_sizes": [16], **overrides}
    )
    scalarizer = scalarizers.get("linear", weights=[1.0, 0.5])
    return DQNLearner(config, ACTIONS, RunSettings((OBS,), D, scalarizer, total_steps=500, seed=5))


def _feed(agent: DQNLearner, steps: int, seed: int) -> None:
    feed(agent, steps, seed, done_rate=0.1)


class _WritesMarker:
    """Unpickling this calls exec, which writes the marker file: what a hostile file would do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').write('ran')",))


def _one_line(error: pytest.ExceptionInfo) -> str:
    message = str(error.value)
    assert "\n" not in message and message, message
    return message


def test_a_checkpoint_whose_pickle_runs_code_is_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "marker"
    crafted = tmp_path / "run" / "checkpoint.pt"
    crafted.parent.mkdir()
    # The format-2 layout, so that only the hostile object makes it unsafe.
    torch.save(
        {"checkpoint_format": 2, "agent": {"payload": _WritesMarker(marker)}, "metadata": {}},
        crafted,
    )
    for source in (crafted, crafted.parent, crafted.read_bytes()):
        with pytest.raises(CheckpointError) as error:
            read_checkpoint(source)
        assert "would import exec" in _one_line(error) and "refused unopened" in str(error.value)
        with pytest.raises(CheckpointError):
            load_agent(source)
    assert not marker.exists()
    # The crafted file is genuinely hostile: an unrestricted load runs its code.
    torch.load(crafted, weights_only=False)
    assert marker.read_text() == "ran"


@pytest.mark.parametrize(
    ("protocol", "complaint"),
    [(2, "would import exec"), (4, "corrupt or not a morl checkpoint")],
)
def test_a_plain_pickle_that_runs_code_is_refused_too(tmp_path, protocol, complaint):
    marker = tmp_path / "marker"
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(pickle.dumps({"agent": _WritesMarker(marker)}, protocol=protocol))
    with pytest.raises(CheckpointError) as error:
        read_checkpoint(path)
    assert complaint in _one_line(error)
    assert not marker.exists()


def test_truncated_and_foreign_files_are_refused_in_one_line(tmp_path):
    whole = checkpoint_bytes(_learner())
    with pytest.raises(CheckpointError, match=r"^checkpoint \(bytes\) is corrupt or truncated"):
        read_checkpoint(whole[: len(whole) // 2])
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match=str(path)) as error:
        load_agent(path)
    _one_line(error)
    tensor_only = io.BytesIO()
    torch.save(torch.zeros(3), tensor_only)
    with pytest.raises(CheckpointError, match="is not a morl checkpoint") as error:
        read_checkpoint(tensor_only.getvalue())
    _one_line(error)
    newer = io.BytesIO()
    torch.save({"checkpoint_format": 99, "agent": {}, "metadata": {}}, newer)
    with pytest.raises(CheckpointError, match="checkpoint_format=99; this morl reads format 2"):
        read_checkpoint(newer.getvalue())
    incomplete = io.BytesIO()
    torch.save({"checkpoint_format": 2, "agent": {"config": {}}, "metadata": {}}, incomplete)
    with pytest.raises(CheckpointError, match="missing obs_shape, num_actions"):
        load_agent(incomplete.getvalue())


def test_a_checkpoint_of_the_wrong_shape_is_refused_in_one_line():
    state = _learner().state_dict()
    state["online"] = {name: value[..., :1] for name, value in state["online"].items()}
    with pytest.raises(CheckpointError, match="does not hold a usable learner") as error:
        load_agent({"agent": state, "metadata": {}})
    _one_line(error)


def test_an_old_format_checkpoint_is_refused_with_what_to_do_and_can_be_upgraded(tmp_path):
    agent = _learner(prioritized=True, n_step=2)
    _feed(agent, 60, seed=0)
    old = tmp_path / "run" / "checkpoint.pt"
    old.parent.mkdir()
    # Format 1 as it was written before: numpy arrays pickled as numpy objects, no format key.
    torch.save({"agent": agent.state_dict(include_replay=True), "metadata": {"m": 1}}, old)
    with pytest.raises(CheckpointError) as error:
        load_agent(old.parent)
    message = _one_line(error)
    assert "old checkpoint format 1" in message
    assert "rerun the training" in message and "upgrade_trusted_checkpoint" in message
    without_arrays = tmp_path / "no_replay.pt"
    torch.save({"agent": agent.state_dict(), "metadata": {}}, without_arrays)
    with pytest.raises(CheckpointError, match="old checkpoint format 1.*upgrade_trusted"):
        read_checkpoint(without_arrays)

    upgrade_trusted_checkpoint(old.parent)
    clone, metadata = load_agent(old, continue_episodes=True)
    assert metadata == {"m": 1}
    assert len(clone.replay) == len(agent.replay)
    assert clone.train_step() == agent.train_step()
    with pytest.raises(CheckpointError, match="current format already"):
        upgrade_trusted_checkpoint(old)


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_bytes_round_trip_with_replay_continues_bit_identically(tmp_path, backend):
    agent = _learner(prioritized=True, n_step=3, dueling=True, backend=backend)
    _feed(agent, 80, seed=1)
    path = save_checkpoint(tmp_path / "checkpoint.pt", agent, {"run": "x"}, include_replay=True)
    clone, metadata = load_agent(path, continue_episodes=True)
    assert metadata == {"run": "x"}
    assert clone.rng.bit_generator.state == agent.rng.bit_generator.state
    saved, restored = agent.replay.state_dict(), clone.replay.state_dict()
    assert saved.keys() == restored.keys()
    for key, value in saved.items():
        assert np.asarray(restored[key]).dtype == np.asarray(value).dtype, key
        np.testing.assert_array_equal(restored[key], value, err_msg=key)
    # Both go on with the same data: the same actions, losses and weights at every step.
    for copy in (agent, clone):
        _feed(copy, 40, seed=2)
    assert clone.updates == agent.updates and clone.last_loss == agent.last_loss
    obs = np.random.default_rng(3).standard_normal((5, OBS)).astype(np.float32)
    np.testing.assert_array_equal(clone.q_values(obs), agent.q_values(obs))
    for name, value in agent.online.state_dict().items():
        assert torch.equal(clone.online.state_dict()[name], value), name


def test_objects_a_safe_checkpoint_cannot_hold_are_refused_when_saving():
    with pytest.raises(CheckpointError, match=r"cannot store metadata\['when'\], a set"):
        checkpoint_bytes(_learner(), {"when": {1, 2}})
