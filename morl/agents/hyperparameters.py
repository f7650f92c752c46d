"""What every algorithm's config dataclass shares: documented fields, overrides by name with
their types checked, and the gradient-step backends.

The base of the three families' configs (:mod:`morl.agents.dqn.config`,
:mod:`morl.agents.actor_critic.config`, :mod:`morl.agents.ddpg.config`), which import none of one
another.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import field
from typing import Any

BACKENDS = ("auto", "numpy", "torch")


class UnknownHyperparameterError(KeyError):
    """An override names no hyperparameter; the message lists the valid names."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def _doc(text: str, **kwargs: Any) -> Any:
    """A dataclass field whose documentation travels in its metadata (shown by ``describe``)."""
    return field(metadata={"doc": text}, **kwargs)


class Hyperparameters:
    """What every algorithm's config dataclass shares: documented fields, and overrides by name
    with the types checked and CLI strings parsed."""

    # Every family's config has this field (its own dataclass field, with its own wording);
    # the plain annotation here declares it for the methods below and adds no field.
    backend: str

    def _checker(self) -> tuple[list[str], Any]:
        """A list of problems and ``need(ok, name, allowed)``, which adds one when not ok."""
        problems: list[str] = []

        def need(ok: bool, name: str, allowed: str) -> None:
            if not ok:
                problems.append(f"{name}={getattr(self, name)!r} (allowed: {allowed})")

        return problems, need

    def num_envs_problem(self, num_envs: int) -> str | None:
        """Why this learner cannot train on ``num_envs`` parallel envs, or None if it can (any
        number, unless an algorithm's config says otherwise)."""
        return None

    def numpy_by_default(self) -> bool:
        """Whether ``backend: auto`` takes the numpy step on the CPU (every family's default
        but where a config says otherwise, e.g. for wide networks)."""
        return True

    def resolved_backend(
        self, device: Any, numpy_implemented: bool = True, learner: str = "this learner"
    ) -> str:
        """The gradient-step backend the config's ``backend`` gives on ``device`` (a
        ``torch.device``): 'auto' resolved (numpy on the CPU where the learner implements it
        and ``numpy_by_default``, else torch), and a numpy backend it cannot run refused."""
        backend = self.backend
        if backend == "auto":
            use_numpy = device.type == "cpu" and numpy_implemented and self.numpy_by_default()
            backend = "numpy" if use_numpy else "torch"
        if backend == "numpy" and device.type != "cpu":
            raise ValueError(f"backend 'numpy' runs on the CPU only, not on {device}")
        if backend == "numpy" and not numpy_implemented:
            raise ValueError(
                f"backend 'numpy' does not implement {learner}'s network "
                "(allowed: backend='torch' or 'auto')"
            )
        return backend

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Names of every hyperparameter, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def describe(cls) -> dict[str, str]:
        """Each hyperparameter's documentation, by name."""
        return {f.name: f.metadata["doc"] for f in dataclasses.fields(cls)}

    def with_overrides(self, overrides: dict[str, Any]) -> Any:
        """A copy with ``overrides`` applied; strings (from the CLI) are parsed as JSON values."""
        unknown = sorted(set(overrides) - set(self.names()))
        if unknown:
            raise UnknownHyperparameterError(
                f"unknown agent hyperparameter(s) {unknown}; valid names: {', '.join(self.names())}"
            )
        kinds = {f.name: str(f.type) for f in dataclasses.fields(self)}
        values = {name: _coerce(name, raw, kinds[name]) for name, raw in overrides.items()}
        return dataclasses.replace(self, **values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of every hyperparameter (tuples become lists)."""
        out = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Any:
        """Inverse of ``to_dict`` (unknown keys are an error that lists the valid names)."""
        return cls().with_overrides(data)


# What each annotation accepts, in words and with an example (for error messages).
_EXPECTED = {
    "float": "a number, e.g. 0.001 or 1e-3",
    "float | None": "a number, e.g. 10.0, or none",
    "int": "an integer, e.g. 64",
    "int | None": "an integer, e.g. 50000, or none",
    "bool": "true or false",
    "bool | None": "true, false or none",
    "tuple[int, ...]": "a list of ints, e.g. [64,64,32]",
    "tuple[float, ...] | None": "a list of numbers, e.g. [1.0, 0.99], or none",
}


def _coerce(name: str, raw: Any, kind: str) -> Any:
    """Parse and type-check one override; ``kind`` is the field's annotation, e.g. ``int | None``."""
    expected = _EXPECTED.get(kind, "a string" if kind.startswith("str") else kind)

    def wrong() -> ValueError:
        return ValueError(f"{name}={raw!r}: expected {expected}")

    value = raw
    if isinstance(raw, str) and not kind.startswith("str"):
        text = raw.strip()
        if text.lower() in ("none", "null"):
            value = None
        elif text.lower() in ("true", "false"):
            value = text.lower() == "true"
        elif text.lower() in ("nan", "inf", "-inf", "+inf"):
            value = float(text)
        else:
            try:
                value = json.loads(text)
            except json.JSONDecodeError as error:
                raise ValueError(f"cannot parse {name}={raw!r}: expected {expected}") from error
    if value is None:
        if "None" not in kind:
            raise ValueError(f"{name}=None is not allowed: expected {expected}")
        return None
    if kind.startswith("tuple[float"):
        if not isinstance(value, list | tuple) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            raise wrong()
        return tuple(float(v) for v in value)
    if kind.startswith("tuple"):
        if not isinstance(value, list | tuple) or not all(
            isinstance(v, int) and not isinstance(v, bool) for v in value
        ):
            raise wrong()
        return tuple(int(v) for v in value)
    if kind.startswith("bool"):
        if not isinstance(value, bool):
            raise wrong()
        return value
    if kind.startswith("int"):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise wrong()
        return value
    if kind.startswith("float"):
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise wrong()
        return float(value)
    if not isinstance(value, str):
        raise wrong()
    return value
