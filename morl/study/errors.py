"""Study-file errors that say what is wrong, where (field path and line), and what is allowed.

Every problem found in a study file becomes a :class:`StudyIssue` (a field path and a message).
:class:`StudyValidationError` gathers all of them, so one run of ``morl study`` reports every
mistake at once, each as ``FILE:LINE: PATH: MESSAGE``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


MAX_DEPTH = 64
"""The deepest nesting of lists and mappings a study file may have; real ones stay under 10."""


def compose_yaml(text: str) -> yaml.Node | None:
    """The YAML node tree of ``text`` (positions included), or None for an empty file.

    Aliases stay shared nodes here, so a tree that expands to billions of values is still small;
    :func:`size_issues` measures it before anything walks it expanded.
    """
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except RecursionError:
        # PyYAML's composer recurses once per level; a few hundred levels exhaust the stack.
        raise yaml.composer.ComposerError(
            problem=f"nested too deeply (allowed: at most {MAX_DEPTH} levels of lists and mappings)"
        ) from None


def construct_yaml(root: yaml.Node | None) -> Any:
    """The Python value of a composed YAML tree, as ``yaml.safe_load`` gives it.

    Built from the nodes already composed instead of parsing the text a second time; an
    alias becomes the same object as its anchor, as in safe_load. Call it after
    :func:`size_issues` and :func:`duplicate_keys`: merge keys (``<<``) are flattened in place.
    """
    if root is None:
        return None
    return yaml.constructor.SafeConstructor().construct_document(root)


def size_issues(
    root: yaml.Node | None, max_values: int, how_to_raise: str
) -> tuple[list[StudyIssue], list[int]]:
    """A problem where the tree nests deeper than :data:`MAX_DEPTH` levels, where an alias
    refers to a node that contains it, or where the tree holds more than ``max_values`` values
    with every alias expanded (a "billion laughs" file: nine copies of nine copies of ...).

    Each node is measured once, its aliases' sizes summed from the shared nodes, so this takes
    time linear in the file, not in the expansion. ``how_to_raise`` ends the size message.
    """
    if root is None:
        return [], []
    sizes: dict[int, int] = {}
    on_path: set[int] = set()  # nodes being measured: the path from the root, in DFS order
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 1, False)]
    while stack:
        node, depth, children_done = stack.pop()
        key = id(node)
        if children_done:
            children = _children(node)
            size = 1 + sum(sizes[id(child)] for child in children)
            on_path.discard(key)
            sizes[key] = size
            if size > max_values:
                return [
                    StudyIssue(
                        (),
                        f"this {_kind(node)} holds {size:,} YAML values once its aliases are "
                        f"expanded, above the limit of {max_values:,} values per study file "
                        f"({how_to_raise})",
                    )
                ], [node.start_mark.line + 1]
            continue
        if key in sizes:
            continue
        if depth > MAX_DEPTH:
            return [
                StudyIssue(
                    (),
                    f"nested more than {MAX_DEPTH} levels deep (allowed: at most {MAX_DEPTH} "
                    "levels of lists and mappings)",
                )
            ], [node.start_mark.line + 1]
        on_path.add(key)
        stack.append((node, depth, True))
        for child in _children(node):
            if id(child) in on_path:
                return [
                    StudyIssue(
                        (),
                        f"an alias here refers to the {_kind(child)} that contains it (line "
                        f"{child.start_mark.line + 1}), which would repeat without end; "
                        "allowed: an alias of a value whose anchor closes before the alias",
                    )
                ], [node.start_mark.line + 1]
            if id(child) not in sizes:
                stack.append((child, depth + 1, False))
    return [], []


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _kind(node: yaml.Node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "mapping"
    return "list" if isinstance(node, yaml.SequenceNode) else "value"


def duplicate_keys(root: yaml.Node | None) -> tuple[list[StudyIssue], list[int]]:
    """Every key that appears more than once in one mapping of the YAML tree, with its line.

    YAML loaders keep the last of two equal keys without a word, so a study with ``steps:``
    twice would silently run with the second value. Each issue names both lines. A node that
    aliases repeat is checked once, at its first path: walking every expansion of nested
    aliases would take exponential time.
    """
    issues: list[StudyIssue] = []
    lines: list[int] = []
    seen: set[int] = set()

    def visit(node: yaml.Node, location: Location) -> None:
        if id(node) in seen:
            return
        seen.add(id(node))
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
