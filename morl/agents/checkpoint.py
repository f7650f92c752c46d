"""Agent checkpoints as bytes: weights, optimiser, config, counters, random state, replay.

A checkpoint is opened with ``torch.load(..., weights_only=True)``, so opening one never runs
code, whoever wrote it: it may hold only tensors, numbers, strings, bytes and plain containers.
Numpy arrays and scalars (replay contents, n-step windows) are stored as tensors inside a small
marker dict and come back as numpy with their exact dtype, so a restored learner continues
bit-identically.
"""

from __future__ import annotations

import io
import os
import pickle
import re
import warnings
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
import torch

from morl.io import DamagedFileError, atomic_write_bytes, read_verified

__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointError",
    "checkpoint_bytes",
    "load_agent",
    "read_checkpoint",
    "save_checkpoint",
    "upgrade_trusted_checkpoint",
]

CHECKPOINT_FORMAT = 2
"""The layout written now. Format 1 (no ``checkpoint_format`` key) pickled numpy objects and
could only be opened with code execution allowed; it is refused."""

_ARRAY = "__morl_ndarray__"  # marks a numpy array stored as a tensor
_SCALAR = "__morl_npscalar__"  # marks a numpy scalar (a 0-d array) stored as a tensor


class CheckpointError(ValueError):
    """A checkpoint that is corrupt, truncated, unsafe to open or of a format this morl cannot read.

    The message is one line: which checkpoint, what is wrong with it, and what to do.
    """


def checkpoint_bytes(
    agent: Any,
    metadata: dict[str, Any] | None = None,
    include_replay: bool = False,
) -> bytes:
    """Serialise an agent's state, the algorithm that made it, and JSON-able ``metadata``
    (e.g. the run config)."""
    from morl.agents.registry import algorithm_of_agent

    payload = {
        "checkpoint_format": CHECKPOINT_FORMAT,
        "algorithm": algorithm_of_agent(agent).name,
        "agent": _encode(agent.state_dict(include_replay), "agent"),
        "metadata": _encode(metadata or {}, "metadata"),
    }
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return buffer.getvalue()


def save_checkpoint(
    path: str | os.PathLike[str],
    agent: Any,
    metadata: dict[str, Any] | None = None,
    include_replay: bool = False,
) -> Path:
    """Write a checkpoint atomically: a crash mid-write leaves the previous one intact."""
    return atomic_write_bytes(path, checkpoint_bytes(agent, metadata, include_replay))


def read_checkpoint(source: bytes | str | os.PathLike[str]) -> dict[str, Any]:
    """The checkpoint dict ``{"agent": ..., "metadata": ...}`` from bytes, a file or a run folder.

    A file is checked against the sha256 that its run folder recorded when it was written
    (``morl.io.read_verified``: done.json or run.json beside it), where one did.

    Raises:
        FileNotFoundError: there is no checkpoint at the path.
        CheckpointError: the checkpoint is damaged (not the file that was written), corrupt,
            truncated, of an old or unknown format, or holds objects whose unpickling could run
            code (nothing of it is run).
    """
    handle, where = _open(source)
    if not isinstance(handle, io.BytesIO):
        try:
            handle = io.BytesIO(read_verified(handle))
        except DamagedFileError as error:
            raise CheckpointError(
                f"checkpoint {where} is damaged: it {error.problem}; nothing of it was used; "
                "write it again (rerun the training that made it)"
            ) from None
    try:
        with warnings.catch_warnings():
            # torch warns about foreign pickle protocols before refusing them; the refusal says it.
            warnings.filterwarnings("ignore", message="Detected pickle protocol")
            raw = torch.load(handle, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as error:
        raise _refusal(where, error) from None
    except Exception as error:  # a truncated zip, a stray file: torch raises many kinds
        raise CheckpointError(
            f"checkpoint {where} is corrupt or truncated and cannot be read ({_first_line(error)}); "
            "write it again (rerun the training)"
        ) from None
    return _checked(raw, where)


def upgrade_trusted_checkpoint(
    path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None
) -> Path:
    """Rewrite a format-1 checkpoint in the current format (in place unless ``out`` is given).

    Format 1 can only be opened by unpickling arbitrary objects, which runs whatever code the
    file holds: call this only on a file you wrote yourself or otherwise trust.
    """
    source = Path(path)
    if source.is_dir():
        source = source / "checkpoint.pt"
    if not source.is_file():
        raise FileNotFoundError(f"no checkpoint at {source}")
    # The one deliberate unsafe load, on the caller's word that the file is trusted.
    raw = torch.load(source, map_location="cpu", weights_only=False)
    if isinstance(raw, dict) and raw.get("checkpoint_format") == CHECKPOINT_FORMAT:
        raise CheckpointError(f"checkpoint {source} is in the current format already")
    if not isinstance(raw, dict) or not isinstance(raw.get("agent"), dict):
        raise CheckpointError(
            f"{source} is not a morl checkpoint (expected a dict with 'agent' and 'metadata')"
        )
    payload = {
        "checkpoint_format": CHECKPOINT_FORMAT,
        "agent": _encode(raw["agent"], "agent"),
        "metadata": _encode(raw.get("metadata") or {}, "metadata"),
    }
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return atomic_write_bytes(Path(out) if out is not None else source, buffer.getvalue())


def load_agent(
    source: bytes | str | os.PathLike[str] | dict[str, Any],
    device: str = "cpu",
    continue_episodes: bool = False,
) -> tuple[Any, dict[str, Any]]:
    """Rebuild an agent of whichever algorithm made the checkpoint; returns it and the
    checkpoint's metadata.

    ``continue_episodes``: see the agent's ``load_state_dict`` (by default, partial n-step
    windows or rollouts are closed or dropped, for training on freshly reset envs).

    Raises:
        CheckpointError: the checkpoint cannot be read (see ``read_checkpoint``) or does not
            hold an agent that can be rebuilt.
    """
    from morl.agents.registry import ALGORITHMS

    if isinstance(source, dict):
        raw, where = source, "(in memory)"
    else:
        raw, where = read_checkpoint(source), _describe_source(source)
    name = raw.get("algorithm", "dqn_family")
    algorithm = ALGORITHMS.get(name)
    if algorithm is None:
        raise CheckpointError(
            f"checkpoint {where} was made by algorithm {name!r}, which this morl does not have "
            f"(it has: {', '.join(ALGORITHMS)})"
        )
    state = raw.get("agent")
    missing = [
        key for key in algorithm.state_keys if not isinstance(state, dict) or key not in state
    ]
    if missing:
        raise CheckpointError(
            f"checkpoint {where} holds no complete learner state (missing {', '.join(missing)})"
        )
    try:
        agent_class = algorithm.agent_class
        if algorithm.class_for is not None:
            # A variant with a class of its own (Envelope within the DQN core), chosen by the
            # config as when it was built.
            agent_class = algorithm.agent_class_for(
                algorithm.config_class.from_dict(state["config"])
            )
        agent = agent_class.from_state_dict(
            state, device=device, continue_episodes=continue_episodes
        )
    except CheckpointError:
        raise
    except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as error:
        # torch's shape-mismatch errors span many lines; the first says what is wrong.
        raise CheckpointError(
            f"checkpoint {where} does not hold a usable learner: {_first_line(error)}"
        ) from None
    return agent, raw.get("metadata", {})


# -- safe encoding ---------------------------------------------------------------------------
def _encode(value: Any, path: str) -> Any:
    """``value`` with numpy arrays and scalars as marked tensors; anything else not plain refused.

    Refusing at save time keeps an unreadable checkpoint from ever being written.
    """
    if value is None or isinstance(value, bool | int | float | str | bytes | torch.Tensor):
        return value
    if isinstance(value, np.ndarray):
        return {_ARRAY: _as_tensor(value, path)}
    if isinstance(value, np.generic):
        return {_SCALAR: _as_tensor(np.asarray(value), path)}
    if isinstance(value, dict):
        encoded = {key: _encode(item, f"{path}[{key!r}]") for key, item in value.items()}
        return OrderedDict(encoded) if isinstance(value, OrderedDict) else encoded
    if isinstance(value, list | tuple):
        items = [_encode(item, f"{path}[{index}]") for index, item in enumerate(value)]
        return items if isinstance(value, list) else tuple(items)
    raise CheckpointError(
        f"cannot store {path}, a {type(value).__name__}, in a checkpoint; allowed: tensors, "
        "numpy arrays and scalars, numbers, strings, bytes, None, dicts, lists and tuples"
    )


def _as_tensor(array: np.ndarray, path: str) -> torch.Tensor:
    try:
        # A copy, so that the checkpoint never aliases the live replay buffer.
        return torch.from_numpy(np.array(array, copy=True, order="C"))
    except TypeError:
        raise CheckpointError(
            f"cannot store {path}, a numpy array of dtype {array.dtype}, in a checkpoint; "
            "allowed: numeric and bool dtypes in native byte order"
        ) from None


def _decode(value: Any) -> Any:
    """Inverse of ``_encode``: marked tensors become numpy arrays and scalars again."""
    if isinstance(value, dict):
        if len(value) == 1 and isinstance(next(iter(value.values())), torch.Tensor):
            (key, tensor) = next(iter(value.items()))
            if key == _ARRAY:
                return tensor.numpy()
            if key == _SCALAR:
                return tensor.numpy()[()]
        decoded = {key: _decode(item) for key, item in value.items()}
        return OrderedDict(decoded) if isinstance(value, OrderedDict) else decoded
    if isinstance(value, list):
        return [_decode(item) for item in value]
    if isinstance(value, tuple):
        return tuple(_decode(item) for item in value)
    return value


# -- reading -----------------------------------------------------------------------------------
def _open(source: bytes | str | os.PathLike[str]) -> tuple[Any, str]:
    if isinstance(source, bytes | bytearray):
        return io.BytesIO(source), "(bytes)"
    path = Path(source)
    if path.is_dir():
        path = path / "checkpoint.pt"
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    return path, str(path)


def _describe_source(source: bytes | str | os.PathLike[str]) -> str:
    if isinstance(source, bytes | bytearray):
        return "(bytes)"
    path = Path(source)
    return str(path / "checkpoint.pt" if path.is_dir() else path)


def _refusal(where: str, error: Exception) -> CheckpointError:
    """The one-line error for a checkpoint that the safe unpickler would not open."""
    text = str(error)
    found = re.search(r"GLOBAL ([\w.]+)", text)
    if found is None:
        # torch's message opens with advice to load unsafely; the reason comes after this tag.
        reason = re.search(r"WeightsUnpickler error:\s*(\S[^\n]*)", text)
        return CheckpointError(
            f"checkpoint {where} is corrupt or not a morl checkpoint (the safe unpickler stopped: "
            f"{reason.group(1).strip() if reason else _first_line(error)}); nothing of it was run; "
            "write it again (rerun the training)"
        )
    name = found.group(1)
    if name.startswith("numpy."):
        return CheckpointError(
            f"checkpoint {where} holds pickled numpy objects ({name}), as morl's old checkpoint "
            "format 1 did; it was not opened, because unpickling could run code: rerun the "
            "training to write it again, or, if you trust the file, convert it once with "
            "morl.agents.checkpoint.upgrade_trusted_checkpoint(path)"
        )
    return CheckpointError(
        f"checkpoint {where} would import {name} when opened, which no morl checkpoint does; "
        "refused unopened (a checkpoint may hold only tensors, numbers, strings and containers)"
    )


def _checked(raw: Any, where: str) -> dict[str, Any]:
    if not isinstance(raw, dict) or not isinstance(raw.get("agent"), dict):
        found = sorted(map(str, raw)) if isinstance(raw, dict) else type(raw).__name__
        raise CheckpointError(
            f"{where} is not a morl checkpoint (expected a dict with 'agent' and 'metadata'; "
            f"found {found})"
        )
    version = raw.get("checkpoint_format")
    if version is None:
        raise CheckpointError(
            f"checkpoint {where} is in morl's old checkpoint format 1, which is no longer read "
            "because opening it needed code execution; rerun the training to write it again, "
            "or, if you trust the file, convert it once with "
            "morl.agents.checkpoint.upgrade_trusted_checkpoint(path)"
        )
    if version != CHECKPOINT_FORMAT:
        raise CheckpointError(
            f"checkpoint {where} has checkpoint_format={version!r}; this morl reads format "
            f"{CHECKPOINT_FORMAT} (a newer morl may have written it)"
        )
    return {
        "algorithm": str(raw.get("algorithm", "dqn_family")),
        "agent": _decode(raw["agent"]),
        "metadata": _decode(raw.get("metadata") or {}),
    }


def _first_line(error: BaseException) -> str:
    text = str(error).strip() or type(error).__name__
    return text.splitlines()[0].strip()
