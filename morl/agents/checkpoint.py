"""Agent checkpoints as bytes: weights, optimiser, config, counters, random state, replay."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import torch

from morl.agents.config import AgentConfig
from morl.agents.learner import OffPolicyLearner
from morl.io import atomic_write_bytes


def checkpoint_bytes(
    learner: OffPolicyLearner,
    metadata: dict[str, Any] | None = None,
    include_replay: bool = False,
) -> bytes:
    """Serialise the learner's state (and JSON-able ``metadata``, e.g. the run config)."""
    buffer = io.BytesIO()
    torch.save({"agent": learner.state_dict(include_replay), "metadata": metadata or {}}, buffer)
    return buffer.getvalue()


def save_checkpoint(
    path: str | os.PathLike[str],
    learner: OffPolicyLearner,
    metadata: dict[str, Any] | None = None,
    include_replay: bool = False,
) -> Path:
    """Write a checkpoint atomically: a crash mid-write leaves the previous one intact."""
    return atomic_write_bytes(path, checkpoint_bytes(learner, metadata, include_replay))


def read_checkpoint(source: bytes | str | os.PathLike[str]) -> dict[str, Any]:
    """The raw checkpoint dict ({"agent": ..., "metadata": ...}) from bytes or a file."""
    if isinstance(source, bytes | bytearray):
        handle: Any = io.BytesIO(source)
    else:
        path = Path(source)
        if path.is_dir():
            path = path / "checkpoint.pt"
        if not path.is_file():
            raise FileNotFoundError(f"no checkpoint at {path}")
        handle = path
    # The checkpoint holds numpy random state and plain containers besides tensors.
    return torch.load(handle, map_location="cpu", weights_only=False)


def load_learner(
    source: bytes | str | os.PathLike[str] | dict[str, Any],
    device: str = "cpu",
    continue_episodes: bool = False,
) -> tuple[OffPolicyLearner, dict[str, Any]]:
    """Rebuild a learner from a checkpoint; returns it and the checkpoint's metadata.

    ``continue_episodes``: see ``OffPolicyLearner.load_state_dict`` (by default the saved
    partial n-step windows end as truncations, for training on freshly reset envs).
    """
    raw = source if isinstance(source, dict) else read_checkpoint(source)
    state = raw["agent"]
    from morl import scalarizers

    scalarizer = scalarizers.from_config(state["scalarizer"])
    config = AgentConfig.from_dict(state["config"])
    learner = OffPolicyLearner(
        config,
        tuple(state["obs_shape"]),
        state["num_actions"],
        state["reward_dim"],
        scalarizer,
        total_steps=state["total_steps"],
        num_envs=state["num_envs"],
        seed=state["seed"],
        device=device,
    )
    if learner.vector_mode != state["vector_mode"]:
        raise ValueError("checkpoint's vector_mode does not match its config")
    learner.load_state_dict(state, continue_episodes=continue_episodes)
    return learner, raw.get("metadata", {})
