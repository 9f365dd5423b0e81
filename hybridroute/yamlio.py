"""Strict YAML reading with source locations.

The spec is untrusted text. We compose the YAML node graph with PyYAML's *safe* machinery and
refuse, before anything is constructed, every feature a spec never needs and an attacker likes:
explicit tags (``!!python/object``), anchors and aliases (billion-laughs), merge keys, duplicate
keys, several documents, deep nesting and large input. What comes out is plain Python data
(dict, list, str, int, float, bool, None) plus a map from each value's path to its location.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.events import AliasEvent, CollectionStartEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from .errors import SpecError, SpecProblem

MAX_BYTES = 1 << 20  #: 1 MiB: a spec is a page of text, never megabytes
MAX_DEPTH = 32  #: nesting depth of mappings and sequences

Path = tuple[str | int, ...]


@dataclass(frozen=True)
class Location:
    """1-based line and column of a value (or key) in the source."""

    line: int
    col: int


@dataclass(frozen=True)
class Document:
    """A parsed YAML document: its data and where each part of it came from.

    ``values[path]`` is where the value at ``path`` starts; ``keys[path]`` is where the key that
    names it starts (for mapping entries only). ``plain[path]`` is true for a single-line plain
    scalar, whose columns map one-to-one onto the source, so errors inside an expression can
    point at the exact character.
    """

    file: str
    data: Any
    values: dict[Path, Location]
    keys: dict[Path, Location]
    plain: dict[Path, bool]

    def where(self, path: Path, *, key: bool = False) -> Location:
        """Location of ``path``, falling back to its nearest located ancestor."""
        table = self.keys if key else self.values
        p = path
        while p:
            if p in table:
                return table[p]
            if p in self.values:
                return self.values[p]
            p = p[:-1]
        return self.values.get((), Location(1, 1))


def _problem(file: str, mark: Any, message: str, expected: str = "", field: str = "") -> SpecProblem:
    line = mark.line + 1 if mark is not None else 1
    col = mark.column + 1 if mark is not None else 1
    return SpecProblem(file, line, col, field, message, expected)


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader whose composer refuses aliases, anchors, explicit tags and deep nesting."""

    def __init__(self, stream: str, file: str):
        super().__init__(stream)
        self._file = file
        self._depth = 0

    def _refuse(self, mark: Any, message: str, expected: str) -> None:
        raise SpecError([_problem(self._file, mark, message, expected)])

    def compose_node(self, parent: Node | None, index: Any) -> Node:  # type: ignore[override]
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            self._refuse(event.start_mark, f"YAML alias '*{event.anchor}' is not allowed", "write the value out")
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            self._refuse(event.start_mark, f"YAML anchor '&{anchor}' is not allowed", "write the value out")
        tag = getattr(event, "tag", None)
        if tag is not None:
            self._refuse(event.start_mark, f"YAML tag '{tag}' is not allowed", "plain values without tags")
        if isinstance(event, CollectionStartEvent):
            self._depth += 1
            if self._depth > MAX_DEPTH:
                self._refuse(event.start_mark, "nesting is too deep", f"at most {MAX_DEPTH} levels")
        try:
            return Composer.compose_node(self, parent, index)
        finally:
            if isinstance(event, CollectionStartEvent):
                self._depth -= 1


_SCALARS = yaml.SafeLoader("")  # only its scalar constructors are used; it never reads input


def _scalar(node: ScalarNode) -> Any:
    tag = node.tag
    if tag == "tag:yaml.org,2002:null":
        return None
    if tag == "tag:yaml.org,2002:bool":
        return _SCALARS.construct_yaml_bool(node)
    if tag == "tag:yaml.org,2002:int":
        return _SCALARS.construct_yaml_int(node)
    if tag == "tag:yaml.org,2002:float":
        return _SCALARS.construct_yaml_float(node)
    # str, and everything else YAML 1.1 would turn into objects (timestamps, ...): keep the text.
    return str(node.value)


class _Builder:
    def __init__(self, file: str):
        self.file = file
        self.values: dict[Path, Location] = {}
        self.keys: dict[Path, Location] = {}
        self.plain: dict[Path, bool] = {}
        self.problems: list[SpecProblem] = []

    def build(self, node: Node, path: Path) -> Any:
        self.values[path] = Location(node.start_mark.line + 1, node.start_mark.column + 1)
        if isinstance(node, ScalarNode):
            self.plain[path] = node.style is None and "\n" not in node.value
            return _scalar(node)
        if isinstance(node, SequenceNode):
            return [self.build(child, path + (i,)) for i, child in enumerate(node.value)]
        if isinstance(node, MappingNode):
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, ScalarNode):
                    self.problems.append(_problem(self.file, key_node.start_mark, "a key must be a plain name", "a string key"))
                    continue
                if key_node.tag == "tag:yaml.org,2002:merge":
                    self.problems.append(_problem(self.file, key_node.start_mark, "YAML merge key '<<' is not allowed", "write the fields out"))
                    continue
                key = str(key_node.value)
                field = ".".join(str(p) for p in path + (key,))
                if key in out:
                    first = self.keys[path + (key,)]
                    self.problems.append(
                        _problem(self.file, key_node.start_mark, f"duplicate key '{key}'",
                                 f"each key once; first given at line {first.line}", field)
                    )
                    continue
                self.keys[path + (key,)] = Location(key_node.start_mark.line + 1, key_node.start_mark.column + 1)
                out[key] = self.build(value_node, path + (key,))
            return out
        raise AssertionError(f"unknown YAML node {type(node).__name__}")  # pragma: no cover


def read_yaml(text: str | bytes, file: str) -> Document:
    """Parse one YAML document strictly.

    Args:
        text: the source, as read from ``file``.
        file: the name used in error messages.

    Returns:
        the :class:`Document`.

    Raises:
        SpecError: for oversize input, invalid UTF-8 or YAML, and every refused feature.
    """
    if isinstance(text, bytes):
        if len(text) > MAX_BYTES:
            raise SpecError([SpecProblem(file, 1, 1, "", f"the file is {len(text)} bytes", f"at most {MAX_BYTES} bytes")])
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise SpecError([SpecProblem(file, 1, 1, "", f"not UTF-8 text ({exc.reason} at byte {exc.start})", "a UTF-8 YAML file")]) from None
    if len(text.encode("utf-8")) > MAX_BYTES:
        raise SpecError([SpecProblem(file, 1, 1, "", "the file is too large", f"at most {MAX_BYTES} bytes")])
    loader = _StrictLoader(text, file)
    try:
        root = loader.get_single_node()
    except SpecError:
        raise
    except yaml.composer.ComposerError as exc:
        # get_single_node raises this for a second document.
        raise SpecError([_problem(file, exc.problem_mark, "more than one YAML document", "one document")]) from None
    except yaml.MarkedYAMLError as exc:
        raise SpecError([_problem(file, exc.problem_mark, f"invalid YAML: {exc.problem}", "valid YAML")]) from None
    except yaml.YAMLError as exc:  # pragma: no cover - reader errors without marks
        raise SpecError([SpecProblem(file, 1, 1, "", f"invalid YAML: {exc}", "valid YAML")]) from None
    finally:
        loader.dispose()
    if root is None:
        raise SpecError([SpecProblem(file, 1, 1, "", "the file is empty", "a YAML mapping of spec fields")])
    builder = _Builder(file)
    data = builder.build(root, ())
    if builder.problems:
        raise SpecError(builder.problems)
    return Document(file, data, builder.values, builder.keys, builder.plain)
