"""Thresholded lexicographic ordering (TLO) of value vectors."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from .base import Scalarizer
from .validation import check_non_negative_number, describe, is_real_number

__all__ = ["Lexicographic"]


class Lexicographic(Scalarizer):
    """Thresholded lexicographic ordering (TLO) with optional slack; an ordering, no utility.

    ``order = (o_1, ..., o_d)`` ranks the objectives, most important first; ``t_i`` is the
    optional threshold of objective ``i`` and ``s_i >= 0`` its optional slack (0 where not
    given). ``best`` narrows the set of candidate actions, starting from all of them, with one
    key after the other; larger is better:

    1. for ``k = 1 .. d-1``, the key ``min(c_{o_k} + q_{o_k}, t_{o_k})`` (no ``min`` where
       ``o_k`` has no threshold): beyond its threshold an objective is "good enough" and stops
       counting. ``c`` is the reward already accrued in the episode (``accrued``; 0 unless
       given), so a threshold bounds the episode's whole return, not only its future part;
    2. the last objective ``q_{o_d}``, unclipped (it takes neither threshold nor slack);
    3. remaining ties: the raw ``q_{o_k}`` of the thresholded objectives, in order;
    4. a tie on every key goes to the lowest action index.

    At each key the candidates that stay are those within the key's slack of the best
    candidate: ``key(a) >= max_{a' candidate} key(a') - s``. Slack 0 keeps the exact ties
    only; without slack and thresholds this is plain lexicographic order. NaN ranks below
    every number.

    Why slack: with learned values the higher objectives almost never tie exactly, so a
    slack-free order is decided by the first objective alone, its estimation noise included.
    Where that objective is sparse (the lander's landing, +-100 once per episode) its action
    values differ by noise at most states and the later objectives never get a say. A slack
    of about the noise level lets them decide among actions the first objective cannot tell
    apart, while an action that really is worse on it (by more than the slack) stays out.
    This is slack-based lexicographic action selection as in Wray et al. (2015) and
    Skalse et al. (2022).

    Worked example, ``order = (0, 1)`` and ``thresholds = {0: 10}``, actions::

        a = (12, 1)   b = (15, 0)   c = (8, 9)
        key 1, min(v_0, 10):   10, 10, 8  ->  c is out (it misses the threshold)
        key 2, v_1:             1,  0     ->  a wins

    so ``best = 0`` (``a``), where plain lexicographic order picks ``b`` (15 > 12). With
    ``b = (15, 1)`` instead, ``a`` and ``b`` tie on keys 1 and 2, and key 3 (raw ``v_0``: 12 < 15)
    gives ``b``. With ``slack = {0: 2}`` as well, ``c`` (8 >= 10 - 2) stays in at key 1 and wins
    key 2 with 9; with ``accrued = (3, 0)``, ``c``'s key 1 is ``min(3 + 8, 10) = 10``, a tie.

    A consequence, when every objective but the last has a threshold and no slack (the usual
    TLO set-up): an action that meets every threshold beats one that misses any, and among
    actions that miss some, the one that meets the longer run of thresholds, counted in
    order, wins.

    Args:
        order: a permutation of the objectives, by index or (with ``objectives``) by name.
        thresholds: ``t``, a mapping objective (index or name) -> number, or a list with one entry
            (a number or None) per objective index; None or empty for plain lexicographic order.
        slack: ``s``, in the same forms as ``thresholds``, each a number >= 0; None or empty for
            none.
        objectives: optional objective names, one per objective, in the reward vector's order.
    """

    name = "lexicographic"

    def __init__(
        self,
        order: Sequence[int | str],
        thresholds: Mapping[int | str, float] | Sequence[float | None] | None = None,
        objectives: Sequence[str] | None = None,
        slack: Mapping[int | str, float] | Sequence[float | None] | None = None,
    ) -> None:
        if isinstance(order, (str, bytes)) or not isinstance(order, Sequence) or not order:
            raise ValueError(
                f"order={describe(order)} is not allowed; expected a non-empty list that ranks "
                "every objective once (indices or names)"
            )
        super().__init__(len(order), objectives)
        count = len(order)
        for item in order:
            # The count comes from the order itself, so "allowed: 0..0" for order=[9] would
            # hide the real rule: the order lists every objective of the env.
            if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
                if not 0 <= item < count:
                    raise ValueError(
                        f"order={describe(list(order))}: index {int(item)} is out of range; an "
                        f"order ranks every objective of the env exactly once, so its {count} "
                        f"entr{'y' if count == 1 else 'ies'} must be a permutation of "
                        f"0..{count - 1} (allowed: all d objectives' indices for an env with d, "
                        "e.g. [0, 2, 3, 1] for the lander's 4, or their names)"
                    )
        indices = tuple(self.objective_index(item, parameter="order") for item in order)
        if sorted(indices) != list(range(self.num_objectives)):
            repeated = sorted({self.objective_label(i) for i in indices if indices.count(i) > 1})
            raise ValueError(
                f"order={describe(list(order))} is not a permutation: it repeats "
                f"{', '.join(map(str, repeated))}; each of the {self.num_objectives} objectives "
                "must appear exactly once"
            )
        self._order = indices
        self._thresholds = self._per_objective("thresholds", thresholds)
        self._slack = self._per_objective("slack", slack)
        # The comparison keys of the rule above: (objective, threshold or None, slack).
        self._keys: tuple[tuple[int, float | None, float], ...] = (
            tuple(
                (objective, self._thresholds.get(objective), self._slack.get(objective, 0.0))
                for objective in indices[:-1]
            )
            + ((indices[-1], None, 0.0),)
            + tuple(
                (objective, None, 0.0)
                for objective in indices[:-1]
                if objective in self._thresholds
            )
        )

    def _per_objective(self, parameter: str, given: Any) -> dict[int, float]:
        """``thresholds`` or ``slack`` as ``{objective index: number}``, checked."""
        if given is None:
            return {}
        if isinstance(given, Mapping):
            items = [
                (self.objective_index(key, parameter=f"{parameter}[{key!r}]"), key, value)
                for key, value in given.items()
            ]
        elif isinstance(given, Sequence) and not isinstance(given, (str, bytes)):
            if len(given) != self.num_objectives:
                raise ValueError(
                    f"{parameter}={describe(given)} has {len(given)} entries; a list "
                    f"needs one per objective ({self.num_objectives}), None where there is none"
                )
            items = [(i, i, value) for i, value in enumerate(given) if value is not None]
        else:
            raise ValueError(
                f"{parameter}={describe(given)} is not allowed; expected a mapping objective "
                "-> number, a list with a number or None per objective, or None"
            )
        checked: dict[int, float] = {}
        last = self._order[-1]
        allowed = ", ".join(str(self.objective_label(i)) for i in self._order[:-1]) or "none"
        for index, key, value in items:
            if index in checked:
                raise ValueError(f"{parameter}: objective {key!r} is given more than once")
            if parameter == "slack":
                check_non_negative_number(f"{parameter}[{key!r}]", value)
            elif not is_real_number(value):
                raise ValueError(
                    f"{parameter}[{key!r}]={describe(value)} is not allowed; expected a number "
                    "(not NaN)"
                )
            if index == last:
                raise ValueError(
                    f"{parameter}[{key!r}]: {self.objective_label(last)!r} is last in order and "
                    f"decides exactly, so it takes no {parameter}; allowed: {allowed}"
                )
            checked[index] = float(value)
        if parameter == "slack":
            # Slack 0 is no slack: left out, so that both spell one scalarizer.
            checked = {index: value for index, value in checked.items() if value > 0}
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
    def slack(self) -> dict[int, float]:
        """``{objective index: s_i}`` for the objectives with slack (a copy)."""
        return dict(self._slack)

    @property
    def comparison_keys(self) -> tuple[tuple[int, float | None, float], ...]:
        """The keys of the rule, in order: ``(objective, threshold, slack)``; a threshold of
        None means unclipped."""
        return self._keys

    def best(self, q: Any, accrued: Any = None) -> Any:
        """The greatest action of ``q[..., A, d]`` under the rule above: int64 ``[...]``.

        ``accrued``: the reward ``c[..., d]`` already collected in each episode, added to ``q``
        where a threshold clips it (it cannot change the other keys); None for 0.
        """
        *_, alive = self._narrowing(q, accrued)  # the last key's candidates, without a stack
        return np.argmax(alive, axis=-1).astype(np.int64)[()]

    def candidates(self, q: Any, accrued: Any = None) -> np.ndarray:
        """The candidate actions left after each key of the rule: bool ``[..., K, A]`` for
        ``q[..., A, d]``, row ``k`` after ``comparison_keys[k]``. ``best`` is the first action
        of the last row; the rows show which key narrowed the choice (``accrued`` as in
        ``best``)."""
        return np.stack(list(self._narrowing(q, accrued)), axis=-2)

    def _narrowing(self, q: Any, accrued: Any) -> Iterator[np.ndarray]:
        """The candidates ``[..., A]`` after each key in turn (the rule of the class docstring)."""
        values = self.as_action_values(q)
        extra = None if accrued is None else self.as_values(accrued)
        alive = np.ones(values.shape[:-1], dtype=bool)
        for objective, threshold, slack in self._keys:
            key = values[..., objective]
            if threshold is not None:
                if extra is not None:
                    key = key + extra[..., objective, None]
                key = np.minimum(key, threshold)
            key = np.where(alive & ~np.isnan(key), key, -np.inf)
            alive = alive & (key >= key.max(axis=-1, keepdims=True) - slack)
            yield alive

    def params(self) -> dict[str, Any]:
        """``{"order": [...], "thresholds": {...}, "objectives": [...] | None}``, and
        ``"slack": {...}`` where there is slack (so that the configs, and the study run ids
        hashed from them, of orderings without slack stay as they were).

        Objectives appear by name where names are known, else by index (keys as strings, as
        JSON requires).
        """
        params: dict[str, Any] = {
            "order": [self.objective_label(i) for i in self._order],
            "thresholds": self._labelled(self._thresholds),
            "objectives": list(self.objectives) if self.objectives is not None else None,
        }
        if self._slack:
            params["slack"] = self._labelled(self._slack)
        return params

    def _labelled(self, values: dict[int, float]) -> dict[str, float]:
        return {str(self.objective_label(i)): value for i, value in values.items()}
