"""The pieces of a one-line error message that say what is allowed: the closest allowed name
(``suggest``) and the list of allowed names (``allowed_list``). A leaf: it imports no other
``morl`` module, so that every layer can word its errors the same way."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def suggest(name: object, allowed: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest allowed name, or an empty string."""
    if not isinstance(name, str):
        return ""
    matches = difflib.get_close_matches(name, list(allowed), n=1, cutoff=0.6)
    return f"; did you mean '{matches[0]}'?" if matches else ""


def allowed_list(allowed: Iterable[str]) -> str:
    """A sorted, comma-separated list of allowed names."""
    return ", ".join(sorted(allowed))


def unknown_name(kind: str, name: object, allowed: Iterable[str]) -> str:
    """The message for an unknown key, agent, env or scalarizer, with the closest valid name."""
    allowed = list(allowed)
    return f"unknown {kind} {name!r}{suggest(name, allowed)} (allowed: {allowed_list(allowed)})"
