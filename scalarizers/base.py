"""The scalarizer protocol: how a vector of objective values becomes a preference.

A scalarizer with ``d`` objectives offers

- ``utility(v)``: ``[..., d] -> [...]``, a real number per value vector, where one exists;
- ``best(q)``: ``[..., A, d] -> [...]``, the index of the preferred action among ``A`` value
  vectors. Every scalarizer has it; by default it is ``argmax_a utility(q[..., a, :])``.

Both work on any batch shape ``[...]``. ``best`` breaks ties by the lowest action index and ranks
NaN below every number, so it is a total, reproducible rule.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from .validation import check_integer, check_objective_names, describe

__all__ = ["NoUtilityError", "Scalarizer"]


class NoUtilityError(TypeError):
    """Raised by ``utility`` on a scalarizer that only ranks (such as lexicographic orderings)."""


class Scalarizer:
    """Base class of every scalarizer, built-in or plugin.

    A subclass sets the class attribute ``name`` (its registry name), calls
    ``super().__init__(num_objectives, objectives)``, implements ``params()`` (its constructor
    arguments as JSON values, so that ``cls(**params())`` rebuilds it) and overrides ``utility``
    (for ``u(v)``-type scalarizers, which then get ``best(q) = argmax_a u(q_a)`` for free) or
    ``best`` (for orderings without a utility), or both.

    Scalarizers are immutable; two are equal when their ``to_config()`` are equal.

    Attributes:
        name: the registry name, as used by ``morl.scalarizers.get`` (the class's, or the
            preset's or plugin entry's that made the instance).
        num_objectives: ``d``, the length of the value vectors it takes.
        objectives: the objective names in order, or None where not given.
        is_linear: True where ``utility(v) = v @ weights``, so that a learner may scalarize rewards
            before learning instead of learning vector values.
    """

    # A class sets it; a named preset (Linear.preset) or a plugin entry sets it on the instance.
    name: str = ""
    is_linear: ClassVar[bool] = False

    def __init__(self, num_objectives: int, objectives: Sequence[str] | None = None) -> None:
        self.num_objectives = check_integer("num_objectives", num_objectives, 1)
        self.objectives = check_objective_names(objectives, self.num_objectives)

    # -- the protocol -------------------------------------------------------------------------
    @property
    def weights(self) -> np.ndarray | None:
        """The weights ``w`` of a linear scalarizer (``u(v) = v @ w``), float64; else None."""
        return None

    @property
    def has_utility(self) -> bool:
        """Whether ``utility`` is defined (it is not for pure orderings such as lexicographic)."""
        return type(self).utility is not Scalarizer.utility

    def utility(self, v: Any) -> Any:
        """Utility ``u(v)`` of value vectors ``v[..., d]``, an array ``[...]`` (a float for one v)."""
        raise NoUtilityError(
            f"scalarizer {self.name!r} ranks actions but has no utility; use best(q) instead"
        )

    def __call__(self, v: Any) -> Any:
        """``s(v)`` is ``s.utility(v)``, as indicator objects are called on what they measure.

        Raises:
            NoUtilityError: the scalarizer only ranks actions (lexicographic); use ``best(q)``.
        """
        # Through self.utility, so a subclass's utility (or its NoUtilityError) is what runs.
        return self.utility(v)

    def best(self, q: Any) -> Any:
        """Greedy action ``argmax_a u(q[..., a, :])`` for ``q[..., A, d]``: an int array ``[...]``.

        Ties go to the lowest index; a NaN utility ranks below every number.
        """
        values = self.as_action_values(q)
        utilities = np.asarray(self.utility(values), dtype=np.float64)
        return argmax_lowest(utilities)

    def params(self) -> dict[str, Any]:
        """The constructor parameters as JSON values: ``type(self)(**self.params())`` equals self."""
        raise NotImplementedError(f"{type(self).__name__} must implement params()")

    def to_config(self) -> dict[str, Any]:
        """``{"name": name, "params": params()}``, JSON-able; ``from_config`` turns it back."""
        return {"name": self.name, "params": self.params()}

    # -- helpers for subclasses and users -----------------------------------------------------
    def as_values(self, v: Any) -> np.ndarray:
        """``v`` as a float array whose last axis has length ``num_objectives``; else ValueError."""
        values = _as_float_array(v)
        if values.ndim < 1 or values.shape[-1] != self.num_objectives:
            raise ValueError(
                f"v has shape {values.shape}; scalarizer {self.name!r} expects the last axis to "
                f"have length {self.num_objectives}{self._objective_hint()}"
            )
        return values

    def as_action_values(self, q: Any) -> np.ndarray:
        """``q`` as a float array ``[..., A, d]`` with ``A >= 1`` and ``d = num_objectives``."""
        values = _as_float_array(q)
        if values.ndim < 2 or values.shape[-1] != self.num_objectives or values.shape[-2] < 1:
            raise ValueError(
                f"q has shape {values.shape}; scalarizer {self.name!r} expects [..., A, "
                f"{self.num_objectives}] with at least one action{self._objective_hint()}"
            )
        return values

    def check_compatible(
        self, num_objectives: int, objectives: Sequence[str] | None = None, *, where: str = "env"
    ) -> None:
        """Raise ValueError unless this scalarizer fits ``where``'s objective count and names."""
        if num_objectives != self.num_objectives:
            raise ValueError(
                f"scalarizer {self.name!r} takes {self.num_objectives} objectives"
                f"{self._objective_hint()}, but the {where} has {num_objectives}"
            )
        if objectives is not None and self.objectives is not None:
            if tuple(objectives) != self.objectives:
                raise ValueError(
                    f"scalarizer {self.name!r} has objectives {list(self.objectives)}, but the "
                    f"{where} has {list(objectives)}; the names and their order must match"
                )

    def objective_index(self, key: int | str, *, parameter: str) -> int:
        """The index of objective ``key`` (an index, or a name where names are known)."""
        if isinstance(key, str):
            if self.objectives is not None and key in self.objectives:
                return self.objectives.index(key)
            if key.lstrip("-").isdigit():
                key = int(key)
            else:
                allowed = (
                    ", ".join(self.objectives)
                    if self.objectives is not None
                    else f"indices 0..{self.num_objectives - 1} (no objective names were given)"
                )
                close = difflib.get_close_matches(key, self.objectives or (), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ValueError(
                    f"{parameter}: {key!r} is not an objective{hint}; allowed: {allowed}"
                )
        if isinstance(key, bool) or not isinstance(key, (int, np.integer)):
            raise ValueError(
                f"{parameter}: {describe(key)} is not an objective; expected an index or a name"
            )
        if not 0 <= key < self.num_objectives:
            names = f" ({', '.join(self.objectives)})" if self.objectives is not None else ""
            raise ValueError(
                f"{parameter}: index {int(key)} is not an objective; allowed: "
                f"0..{self.num_objectives - 1}{names}"
            )
        return int(key)

    def objective_label(self, index: int) -> str | int:
        """The name of objective ``index`` where names are known, else the index itself."""
        return self.objectives[index] if self.objectives is not None else index

    def _objective_hint(self) -> str:
        return f" ({', '.join(self.objectives)})" if self.objectives is not None else ""

    # -- value semantics ----------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Scalarizer):
            return NotImplemented
        return type(self) is type(other) and self.to_config() == other.to_config()

    def __hash__(self) -> int:
        cached = self.__dict__.get("_hash")
        if cached is None:
            cached = hash((type(self), json.dumps(self.to_config(), sort_keys=True)))
            self.__dict__["_hash"] = cached
        return cached

    def __repr__(self) -> str:
        params = ", ".join(f"{key}={value!r}" for key, value in self.params().items())
        if self.name and self.name != getattr(type(self), "name", ""):
            params = f"name={self.name!r}" + (f", {params}" if params else "")
        return f"{type(self).__name__}({params})"


def _as_float_array(x: Any) -> np.ndarray:
    # Floating inputs keep their dtype (no copy of a float32 batch); anything else becomes float64.
    array = np.asarray(x)
    if not np.issubdtype(array.dtype, np.floating):
        array = array.astype(np.float64)
    return array


def argmax_lowest(scores: np.ndarray) -> Any:
    """``argmax`` over the last axis with NaN ranked lowest and ties to the lowest index.

    Returns an int64 array of shape ``scores.shape[:-1]`` (a numpy integer for 1-D scores).
    """
    scores = np.where(np.isnan(scores), -np.inf, scores)
    return np.argmax(scores, axis=-1).astype(np.int64)[()]
