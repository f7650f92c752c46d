"""Study-file errors that say what is wrong, where (field path and line), and what is allowed.

Every problem found in a study file becomes a :class:`StudyIssue` (a field path and a message).
:class:`StudyValidationError` gathers all of them, so one run of ``morl study`` reports every
mistake at once, each as ``FILE:LINE: PATH: MESSAGE``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

Location = tuple[str | int, ...]


@dataclass(frozen=True)
class StudyIssue:
    """One problem in a study file: the field path (keys and list indices) and what is wrong."""

    location: Location
    message: str

    @property
    def path(self) -> str:
        """The field path written as ``agents[0].preset``."""
        return format_location(self.location)


class StudyValidationError(ValueError):
    """A study file failed validation; ``issues`` lists every problem with its line."""

    def __init__(self, source: str, issues: Sequence[StudyIssue], lines: Sequence[int | None]):
        self.source = source
        self.issues = tuple(issues)
        self.lines = tuple(lines)
        super().__init__(self.report())

    def report(self) -> str:
        """All problems, one per line, as ``FILE:LINE: PATH: MESSAGE``."""
        count = len(self.issues)
        head = f"{self.source}: {count} error{'s' if count != 1 else ''} in the study file"
        body = []
        for issue, line in zip(self.issues, self.lines, strict=True):
            where = f"{self.source}:{line}" if line is not None else self.source
            path = f" {issue.path}:" if issue.location else ""
            body.append(f"{where}:{path} {issue.message}")
        return "\n".join([head, *body])


def format_location(location: Location) -> str:
    """Write a field path as ``envs[0].kwargs.gravity``."""
    text = ""
    for part in location:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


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


def line_of(root: yaml.Node | None, location: Location) -> int | None:
    """The 1-based line in the YAML text of the node at ``location``.

    Where the path ends in a key that is not in the file (a missing field), the line of the
    deepest node that exists is given: the mapping the key belongs in.
    """
    node = root
    if node is None:
        return None
    line = node.start_mark.line + 1
    for part in location:
        child, key_node = _child(node, part)
        if child is None:
            return key_node.start_mark.line + 1 if key_node is not None else line
        node = child
        # A key's own line is where an editor should point, even for a block value below it.
        line = (key_node or child).start_mark.line + 1
    return line


def _child(node: yaml.Node, part: str | int) -> tuple[yaml.Node | None, yaml.Node | None]:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if key_node.value == str(part):
                return value_node, key_node
    elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
        if 0 <= part < len(node.value):
            return node.value[part], None
    return None, None


def compose_yaml(text: str) -> yaml.Node | None:
    """The YAML node tree of ``text`` (positions included), or None for an empty file."""
    return yaml.compose(text, Loader=yaml.SafeLoader)


def duplicate_keys(root: yaml.Node | None) -> tuple[list[StudyIssue], list[int]]:
    """Every key that appears more than once in one mapping of the YAML tree, with its line.

    YAML loaders keep the last of two equal keys without a word, so a study with ``steps:``
    twice would silently run with the second value. Each issue names both lines.
    """
    issues: list[StudyIssue] = []
    lines: list[int] = []

    def visit(node: yaml.Node, location: Location) -> None:
        if isinstance(node, yaml.MappingNode):
            first_line: dict[str, int] = {}
            for key_node, value_node in node.value:
                key = str(key_node.value)
                line = key_node.start_mark.line + 1
                if key in first_line:
                    earlier = first_line[key]
                    where = (
                        f"twice on line {line}"
                        if earlier == line
                        else f"on lines {earlier} and {line}"
                    )
                    issues.append(
                        StudyIssue(
                            (*location, key),
                            f"duplicate key {key!r} {where}; a key may appear once in each "
                            "mapping: keep one of them",
                        )
                    )
                    lines.append(line)
                else:
                    first_line[key] = line
                visit(value_node, (*location, key))
        elif isinstance(node, yaml.SequenceNode):
            for index, item in enumerate(node.value):
                visit(item, (*location, index))

    if root is not None:
        visit(root, ())
    return issues, lines


def raise_issues(source: str | Path, root: yaml.Node | None, issues: Sequence[StudyIssue]) -> None:
    """Raise a :class:`StudyValidationError` for ``issues`` when there are any."""
    if issues:
        lines = [line_of(root, issue.location) for issue in issues]
        raise StudyValidationError(str(source), issues, lines)
