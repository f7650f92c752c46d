"""The registry of scalarizers by name: built-ins, in-process registrations and entry-point plugins.

A third-party package adds a scalarizer by declaring an entry point in the group
``morl.scalarizers``; its name is the scalarizer's name and its object is a ``Scalarizer`` subclass
or any callable returning a ``Scalarizer``::

    [project.entry-points."morl.scalarizers"]
    worst_case = "my_package.scalarizers:WorstCase"

after which ``morl.scalarizers.get("worst_case", ...)`` finds it. Plugins are looked up lazily and
looked up again when ``sys.path`` changes or a name is not found, so a distribution installed while
the process runs is found too. Built-in names take precedence over plugins.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import inspect
import json
import sys
import warnings
from collections.abc import Callable, Mapping
from typing import Any

from .base import Scalarizer
from .chebyshev import Chebyshev
from .lexicographic import Lexicographic
from .linear import Linear
from .presets import gymnasium, thesis
from .validation import describe

__all__ = [
    "ENTRY_POINT_GROUP",
    "UnknownScalarizerError",
    "available",
    "from_config",
    "get",
    "parse",
    "refresh",
    "register",
    "unregister",
]

ENTRY_POINT_GROUP = "morl.scalarizers"
"""The entry-point group in which third-party scalarizers are declared."""

Factory = Callable[..., Scalarizer]

_BUILTINS: dict[str, Factory] = {
    "linear": Linear,
    "chebyshev": Chebyshev,
    "lexicographic": Lexicographic,
    "gymnasium": gymnasium,
    "thesis": thesis,
}
_REGISTERED: dict[str, Factory] = {}
_PLUGINS: dict[str, importlib.metadata.EntryPoint] = {}
_PLUGIN_FACTORIES: dict[str, Factory] = {}
_plugins_scanned_for: tuple[str, ...] | None = None


class UnknownScalarizerError(ValueError, LookupError):
    """A scalarizer name that no built-in, registration or plugin provides."""


def register(name: str, factory: Factory, *, replace: bool = False) -> None:
    """Register ``factory`` (a Scalarizer subclass or a callable returning one) as ``name``.

    This is the in-process counterpart of an entry point; built-in names cannot be taken.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"name={describe(name)} is not allowed; expected a non-empty str, no ':'")
    if name in _BUILTINS:
        raise ValueError(f"name={name!r} is a built-in scalarizer and cannot be registered again")
    if name in _REGISTERED and not replace:
        raise ValueError(f"name={name!r} is registered already; pass replace=True to replace it")
    # A Scalarizer instance is callable (its utility) but is not a factory of scalarizers.
    if isinstance(factory, Scalarizer) or not callable(factory):
        raise ValueError(
            f"factory={describe(factory)} is not allowed; expected a Scalarizer subclass or a "
            "callable returning a Scalarizer"
        )
    _REGISTERED[name] = factory


def unregister(name: str) -> None:
    """Remove a scalarizer added with ``register`` (nothing happens for a name not registered)."""
    _REGISTERED.pop(name, None)


def refresh() -> None:
    """Forget what is known of entry-point plugins, so that the next look-up scans again."""
    global _plugins_scanned_for
    importlib.invalidate_caches()
    _PLUGINS.clear()
    _PLUGIN_FACTORIES.clear()
    _plugins_scanned_for = None


def _scan_plugins() -> None:
    # The cache is keyed on sys.path: a path entry added or removed changes what is installed.
    global _plugins_scanned_for
    key = tuple(sys.path)
    if _plugins_scanned_for == key:
        return
    _PLUGINS.clear()
    _PLUGIN_FACTORIES.clear()
    for entry_point in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if entry_point.name in _BUILTINS or entry_point.name in _PLUGINS:
            continue  # built-ins win; of duplicates the first on sys.path wins, as for imports
        _PLUGINS[entry_point.name] = entry_point
    _plugins_scanned_for = key


def _plugin_factory(name: str) -> Factory:
    factory = _PLUGIN_FACTORIES.get(name)
    if factory is None:
        entry_point = _PLUGINS[name]
        try:
            factory = entry_point.load()
        except Exception as error:
            raise ImportError(
                f"scalarizer plugin {name!r} ({entry_point.value}, entry-point group "
                f"{ENTRY_POINT_GROUP!r}) failed to load: {error}"
            ) from error
        if isinstance(factory, Scalarizer) or not callable(factory):
            raise TypeError(
                f"scalarizer plugin {name!r} ({entry_point.value}) is {describe(factory)}; expected "
                "a Scalarizer subclass or a callable returning a Scalarizer"
            )
        _PLUGIN_FACTORIES[name] = factory
    return factory


def _names() -> list[str]:
    _scan_plugins()
    return sorted({*_BUILTINS, *_REGISTERED, *_PLUGINS})


def _factory(name: str) -> tuple[Factory, str]:
    if not isinstance(name, str):
        raise UnknownScalarizerError(
            f"scalarizer name {describe(name)} is not a str; available: {', '.join(_names())}"
        )
    if name in _BUILTINS:
        return _BUILTINS[name], "built-in"
    if name in _REGISTERED:
        return _REGISTERED[name], "registered"
    _scan_plugins()
    if name not in _PLUGINS:
        refresh()  # a distribution may have been installed since the last scan
        _scan_plugins()
    if name in _PLUGINS:
        return _plugin_factory(name), f"plugin {_PLUGINS[name].value}"
    names = _names()
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise UnknownScalarizerError(
        f"unknown scalarizer {name!r}{hint}; available: {', '.join(names)}"
    )


def _parameters(factory: Factory) -> dict[str, inspect.Parameter]:
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):
        return {}
    return {
        name: parameter
        for name, parameter in signature.parameters.items()
        if parameter.kind not in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD)
    }


def _accepts_any_keyword(factory: Factory) -> bool:
    try:
        parameters = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return True
    return any(parameter.kind is parameter.VAR_KEYWORD for parameter in parameters)


def get(name: str, /, **params: Any) -> Scalarizer:
    """The scalarizer ``name`` built with ``params``, or the scalarizer of a whole spec string.

    ``get("linear", weights=[1, 0, 1, 1])``, ``get("linear:[1,0,1,1]")`` and
    ``get("linear:weights=[1,0,1,1]")`` are the same scalarizer: a name holding ``:`` is read with
    the grammar of ``parse`` (the one the CLI and study files use), and then takes no ``params``.

    Raises:
        UnknownScalarizerError: no scalarizer has that name (the message lists the available ones
            and suggests the closest).
        ValueError: a parameter is unknown, missing or has a value that is not allowed.
    """
    # No registered name holds ':' (register refuses one), so a ':' always means a spec string.
    if isinstance(name, str) and ":" in name:
        if params:
            raise ValueError(
                f"scalarizer spec {name.strip()!r} already gives its parameters; pass "
                f"{', '.join(sorted(params))} inside the spec or use get(NAME, **params), not both"
            )
        return parse(name)
    if isinstance(name, str) and name != name.strip():
        name = name.strip()  # " thesis" from a config file is the spec "thesis", as in parse
    factory, source = _factory(name)
    parameters = _parameters(factory)
    if not _accepts_any_keyword(factory):
        unknown = sorted(set(params) - set(parameters))
        if unknown:
            allowed = ", ".join(parameters) or "none"
            raise ValueError(
                f"scalarizer {name!r} has no parameter {unknown[0]!r}; its parameters: {allowed}"
            )
    missing = [
        key
        for key, parameter in parameters.items()
        if parameter.default is parameter.empty
        and key not in params
        and parameter.kind is not parameter.POSITIONAL_ONLY
    ]
    if missing:
        raise ValueError(
            f"scalarizer {name!r} needs parameter {missing[0]!r}; its parameters: "
            f"{', '.join(parameters)}"
        )
    scalarizer = factory(**params)
    if not isinstance(scalarizer, Scalarizer):
        raise TypeError(
            f"scalarizer {name!r} ({source}) returned {describe(scalarizer)}; expected a "
            "morl.scalarizers.Scalarizer"
        )
    if not scalarizer.name:
        scalarizer.name = name  # a plugin class that left its name empty answers to its entry
    return scalarizer


def _summary(factory: Factory) -> str:
    doc = inspect.getdoc(factory) or ""
    return doc.strip().split("\n\n")[0].replace("\n", " ")


def available() -> dict[str, dict[str, Any]]:
    """Every scalarizer by name: ``{name: {"summary", "source", "params"}}``, sorted by name.

    ``params`` maps each parameter to ``{"required": bool, "default": value}`` (no default when
    required). ``source`` is ``"built-in"``, ``"registered"`` or ``"plugin MODULE:OBJECT"``. A
    plugin that fails to load is left out with a warning.
    """
    refresh()  # a listing should show what is installed now
    listing: dict[str, dict[str, Any]] = {}
    for name in _names():
        try:
            factory, source = _factory(name)
        except (ImportError, TypeError) as error:
            warnings.warn(str(error), RuntimeWarning, stacklevel=2)
            continue
        params: dict[str, dict[str, Any]] = {}
        for key, parameter in _parameters(factory).items():
            if parameter.default is parameter.empty:
                params[key] = {"required": True}
            else:
                params[key] = {"required": False, "default": parameter.default}
        listing[name] = {"summary": _summary(factory), "source": source, "params": params}
    return listing


def from_config(config: Mapping[str, Any] | Scalarizer | str) -> Scalarizer:
    """The scalarizer of a config ``{"name": NAME, "params": {...}}``, as ``to_config()`` writes.

    A ``Scalarizer`` is returned as is and a str goes to ``parse``, so a field of a study file or
    a checkpoint may hold any of the three.
    """
    if isinstance(config, Scalarizer):
        return config
    if isinstance(config, str):
        return parse(config)
    if not isinstance(config, Mapping):
        raise ValueError(
            f"scalarizer config {describe(config)} is not allowed; expected a mapping "
            '{"name": ..., "params": {...}}, a spec string or a Scalarizer'
        )
    extra = sorted(set(config) - {"name", "params"})
    if extra:
        raise ValueError(
            f"scalarizer config has unknown key {extra[0]!r}; allowed keys: name, params"
        )
    if "name" not in config:
        raise ValueError('scalarizer config has no "name"; allowed keys: name, params')
    params = config.get("params") or {}
    if not isinstance(params, Mapping):
        raise ValueError(
            f"scalarizer config params={describe(params)} is not allowed; expected a mapping "
            "parameter -> value"
        )
    return get(config["name"], **dict(params))


def parse(spec: str) -> Scalarizer:
    """The scalarizer of a command-line spec: ``NAME`` or ``NAME:key=value;key=value``
    (see ``parse_spec``)."""
    name, params = parse_spec(spec)
    return get(name, **params)


def parse_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """The name and the parameters a spec gives: ``NAME`` or ``NAME:key=value;key=value``.

    Values are JSON (``linear:weights=[1,0,1,1];objectives=["a","b","c","d"]``). A JSON value
    first, without ``key=``, is the scalarizer's first parameter: ``linear:[1,0,1,1]`` sets the
    weights, ``lexicographic:[2,0,1,3]`` the order.
    """
    if not isinstance(spec, str):
        raise ValueError(f"scalarizer spec {describe(spec)} is not a str")
    name, _, rest = spec.strip().partition(":")
    name = name.strip()
    if not name:
        raise ValueError(f"scalarizer spec {spec!r} has no name; expected NAME or NAME:key=value")
    factory, _ = _factory(name)
    params: dict[str, Any] = {}
    decoder = json.JSONDecoder()
    position = 0
    text = rest.strip()
    first = True
    while position < len(text):
        if first and text[position] in '[{"-0123456789tfn' and not _looks_like_key(text):
            positional = list(_parameters(factory))
            if not positional:
                raise ValueError(f"scalarizer spec {spec!r}: {name!r} takes no parameters")
            key = positional[0]
        else:
            key, equals, _ = text[position:].partition("=")
            if not equals:
                raise ValueError(
                    f"scalarizer spec {spec!r}: {text[position:]!r} is not key=value; expected "
                    "NAME:key=value;key=value with JSON values"
                )
            key = key.strip()
            position = text.index("=", position) + 1
        while position < len(text) and text[position].isspace():
            position += 1
        try:
            value, position = decoder.raw_decode(text, position)
        except json.JSONDecodeError:
            raise ValueError(
                f"scalarizer spec {spec!r}: the value of {key!r} at {text[position:]!r} is not "
                'JSON; write numbers as 1.5, lists as [1,0], strings in double quotes ("fuel")'
            ) from None
        if key in params:
            raise ValueError(f"scalarizer spec {spec!r} gives {key!r} twice")
        params[key] = value
        while position < len(text) and text[position].isspace():
            position += 1
        if position < len(text):
            if text[position] != ";":
                raise ValueError(
                    f"scalarizer spec {spec!r}: expected ';' between parameters at "
                    f"{text[position:]!r}"
                )
            position += 1
            while position < len(text) and text[position].isspace():
                position += 1
        first = False
    return name, params


def _looks_like_key(text: str) -> bool:
    key, equals, _ = text.partition("=")
    return bool(equals) and key.strip().isidentifier()
