"""Thresholded lexicographic ordering (TLO) of value vectors."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from .base import Scalarizer
from .validation import describe, is_real_number

__all__ = ["Lexicographic"]


class Lexicographic(Scalarizer):
    """Thresholded lexicographic ordering (TLO); an ordering only, it has no utility.

    ``order = (o_1, ..., o_d)`` ranks the objectives, most important first, and ``t_i`` is the
    optional threshold of objective ``i``. Two value vectors ``a`` and ``b`` are compared by the
    keys below, one after the other; the first key that differs decides, larger wins:

    1. for ``k = 1 .. d-1``: ``min(a_{o_k}, t_{o_k})`` (the raw ``a_{o_k}`` where ``o_k`` has no
       threshold): beyond its threshold an objective is "good enough" and stops counting;
    2. the last objective ``a_{o_d}``, unclipped (it takes no threshold);
    3. remaining ties: the raw values ``a_{o_k}`` of the thresholded objectives, in order;
    4. in ``best``, a tie on every key goes to the lowest action index.

    Without thresholds this is plain lexicographic order. NaN ranks below every number.

    Worked example, ``order = (0, 1)`` and ``thresholds = {0: 10}``, actions::

        a = (12, 1)   b = (15, 0)   c = (8, 9)
        key 1, min(v_0, 10):   10, 10, 8  ->  c is out (it misses the threshold)
        key 2, v_1:             1,  0     ->  a wins

    so ``best = 0`` (``a``), where plain lexicographic order picks ``b`` (15 > 12). With
    ``b = (15, 1)`` instead, ``a`` and ``b`` tie on keys 1 and 2, and key 3 (raw ``v_0``: 12 < 15)
    gives ``b``.

    A consequence, when every objective but the last has a threshold (the usual TLO set-up): an
    action that meets every threshold beats one that misses any, and among actions that miss
    some, the one that meets the longer run of thresholds, counted in order, wins.

    Args:
        order: a permutation of the objectives, by index or (with ``objectives``) by name.
        thresholds: ``t``, a mapping objective (index or name) -> number, or a list with one entry
            (a number or None) per objective index; None or empty for plain lexicographic order.
        objectives: optional objective names, one per objective, in the reward vector's order.
    """

    name: ClassVar[str] = "lexicographic"

    def __init__(
        self,
        order: Sequence[int | str],
        thresholds: Mapping[int | str, float] | Sequence[float | None] | None = None,
        objectives: Sequence[str] | None = None,
    ) -> None:
        if isinstance(order, (str, bytes)) or not isinstance(order, Sequence) or not order:
            raise ValueError(
                f"order={describe(order)} is not allowed; expected a non-empty list that ranks "
                "every objective once (indices or names)"
            )
        super().__init__(len(order), objectives)
        indices = tuple(self.objective_index(item, parameter="order") for item in order)
        if sorted(indices) != list(range(self.num_objectives)):
            repeated = sorted({self.objective_label(i) for i in indices if indices.count(i) > 1})
            raise ValueError(
                f"order={describe(list(order))} is not a permutation: it repeats "
                f"{', '.join(map(str, repeated))}; each of the {self.num_objectives} objectives "
                "must appear exactly once"
            )
        self._order = indices
        self._thresholds = self._check_thresholds(thresholds)
        # The comparison keys of the rule above, as (objective, threshold or None) pairs.
        self._keys: tuple[tuple[int, float | None], ...] = (
            tuple((objective, self._thresholds.get(objective)) for objective in indices[:-1])
            + ((indices[-1], None),)
            + tuple(
                (objective, None) for objective in indices[:-1] if objective in self._thresholds
            )
        )

    def _check_thresholds(self, thresholds: Any) -> dict[int, float]:
        if thresholds is None:
            return {}
        if isinstance(thresholds, Mapping):
            items = [
                (self.objective_index(key, parameter=f"thresholds[{key!r}]"), key, value)
                for key, value in thresholds.items()
            ]
        elif isinstance(thresholds, Sequence) and not isinstance(thresholds, (str, bytes)):
            if len(thresholds) != self.num_objectives:
                raise ValueError(
                    f"thresholds={describe(thresholds)} has {len(thresholds)} entries; a list "
                    f"needs one per objective ({self.num_objectives}), None where there is none"
                )
            items = [(i, i, value) for i, value in enumerate(thresholds) if value is not None]
        else:
            raise ValueError(
                f"thresholds={describe(thresholds)} is not allowed; expected a mapping objective "
                "-> number, a list with a number or None per objective, or None"
            )
        checked: dict[int, float] = {}
        last = self._order[-1]
        allowed = ", ".join(str(self.objective_label(i)) for i in self._order[:-1]) or "none"
        for index, key, value in items:
            if index in checked:
                raise ValueError(f"thresholds: objective {key!r} is given more than once")
            if not is_real_number(value):
                raise ValueError(
                    f"thresholds[{key!r}]={describe(value)} is not allowed; expected a number "
                    "(not NaN)"
                )
            if index == last:
                raise ValueError(
                    f"thresholds[{key!r}]: {self.objective_label(last)!r} is last in order and is "
                    f"compared unclipped, so it takes no threshold; allowed: {allowed}"
                )
            checked[index] = float(value)
        return dict(sorted(checked.items()))

    @property
    def order(self) -> tuple[int, ...]:
        """The objective indices, most important first."""
        return self._order

    @property
    def thresholds(self) -> dict[int, float]:
        """``{objective index: t_i}`` for the thresholded objectives (a copy)."""
        return dict(self._thresholds)

    @property
    def comparison_keys(self) -> tuple[tuple[int, float | None], ...]:
        """The keys of the rule, in order: ``(objective, threshold)``; None means unclipped."""
        return self._keys

    def best(self, q: Any) -> Any:
        """The TLO-greatest action of ``q[..., A, d]``: int64 ``[...]``, ties to the lowest index."""
        values = self.as_action_values(q)
        alive = np.ones(values.shape[:-1], dtype=bool)
        for objective, threshold in self._keys:
            key = values[..., objective]
            if threshold is not None:
                key = np.minimum(key, threshold)
            key = np.where(alive & ~np.isnan(key), key, -np.inf)
            alive &= key == key.max(axis=-1, keepdims=True)
        return np.argmax(alive, axis=-1).astype(np.int64)[()]

    def params(self) -> dict[str, Any]:
        """``{"order": [...], "thresholds": {...}, "objectives": [...] | None}``.

        Objectives appear by name where names are known, else by index (threshold keys as
        strings, as JSON requires).
        """
        return {
            "order": [self.objective_label(i) for i in self._order],
            "thresholds": {
                str(self.objective_label(i)): value for i, value in self._thresholds.items()
            },
            "objectives": list(self.objectives) if self.objectives is not None else None,
        }
