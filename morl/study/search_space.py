"""A study's search space: the searched parameters as agent overrides, and as Optuna stores them.

Pure functions of the schema's :class:`morl.study.schema.SearchParameter`, without Optuna: the
study's validation checks a search with them before anything runs, and :mod:`morl.study.search`
samples with them.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from morl.study.schema import SearchParameter

NETWORK_PARAMETERS = ("hidden_layers", "hidden_width")
"""Searched together, they set ``hidden_sizes`` to ``hidden_layers`` layers of ``hidden_width``."""


def network_parameters_problem(
    parameters: dict[str, SearchParameter], overrides: dict[str, Any]
) -> str | None:
    """Why the searched network parameters do not make a network, or None."""
    given = [name for name in NETWORK_PARAMETERS if name in parameters]
    if not given:
        return None
    if len(given) == 1:
        return "hidden_layers and hidden_width set hidden_sizes together; search both or neither"
    if "hidden_sizes" in parameters or "hidden_sizes" in overrides:
        return "hidden_layers and hidden_width replace hidden_sizes; do not also give hidden_sizes"
    for name in NETWORK_PARAMETERS:
        if parameters[name].type == "float":
            return f"{name} counts something; make it an int or categorical parameter"
    return None


def encoded_choice(choice: Any) -> Any:
    """A categorical choice as Optuna stores it."""
    # Optuna's choices are scalars; a list (a layer layout, say) travels as its JSON text.
    return json.dumps(choice) if isinstance(choice, (list, dict)) else choice


def _decoded(choice: Any, choices: list[Any]) -> Any:
    for original in choices:
        if encoded_choice(original) == choice:
            return original
    return choice


def overrides_of(params: dict[str, Any], parameters: dict[str, SearchParameter]) -> dict[str, Any]:
    """The agent overrides a trial's Optuna ``params`` stand for."""
    overrides: dict[str, Any] = {}
    for name, value in params.items():
        parameter = parameters[name]
        if parameter.type == "categorical":
            assert parameter.choices is not None
            value = _decoded(value, parameter.choices)
        elif parameter.type == "int":
            value = int(value)
        else:
            value = float(value)
        overrides[name] = value
    if all(name in overrides for name in NETWORK_PARAMETERS):
        layers = int(overrides.pop("hidden_layers"))
        width = int(overrides.pop("hidden_width"))
        overrides["hidden_sizes"] = [width] * layers
    return overrides


def extreme_overrides(parameters: dict[str, SearchParameter]) -> list[tuple[str, dict[str, Any]]]:
    """Overrides at the ends of every range and at every choice, each beside the parameter it
    tests: a value the agent's config refuses is found before any trial runs."""
    corners: list[tuple[str, dict[str, Any]]] = []
    network = all(name in parameters for name in NETWORK_PARAMETERS)
    for name, parameter in parameters.items():
        if network and name in NETWORK_PARAMETERS:
            continue
        for value in _ends(parameter):
            corners.append((name, overrides_of({name: value}, {name: parameter})))
    if network:
        layers, width = (parameters[name] for name in NETWORK_PARAMETERS)
        for count in _ends(layers):
            for size in _ends(width):
                params = {"hidden_layers": count, "hidden_width": size}
                corners.append(("hidden_layers", overrides_of(params, parameters)))
    return corners


def _ends(parameter: SearchParameter) -> list[Any]:
    if parameter.type == "categorical":
        assert parameter.choices is not None
        return [encoded_choice(choice) for choice in parameter.choices]
    return [parameter.low, parameter.high]
