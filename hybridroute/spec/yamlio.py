"""Strict YAML reading with source locations.

The spec is untrusted text. We compose the YAML node graph with PyYAML's *safe* machinery and
refuse every feature a spec never needs and an attacker likes: explicit tags (``!!python/object``),
anchors and aliases (billion-laughs), merge keys, duplicate keys, several documents, deep nesting
and large input. Nothing is ever constructed from a tag: scalars are turned into Python values by
this module, from their text. What comes out is plain Python data (dict, list, str, int, float,
bool, None) plus a map from each value's path to its location.

Refusals that leave the rest of the document readable (a tag, an anchor, an alias, a merge key, a
duplicate key, a number YAML cannot represent) are collected, so that a spec's problems are all
reported at once; the refused value is replaced by None (aliases are never followed).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.events import AliasEvent, CollectionStartEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from hybridroute.errors import SpecError, SpecProblem

MAX_BYTES = 1 << 20  #: 1 MiB: a spec is a page of text, never megabytes
MAX_DEPTH = 32  #: nesting depth of mappings and sequences

Path = tuple[str | int, ...]


@dataclass(frozen=True)
class Location:
    """1-based line and column of a value (or key) in the source."""

    line: int
    col: int


class SourceFloat(float):
    """A float read from YAML that remembers its text, so that ``0.1`` can become exactly 1/10
    (and ``3.14159265358979323846`` keep its digits) in :func:`hybridroute.spec.expr.number`."""

    source: str

    def __new__(cls, value: float, source: str) -> SourceFloat:
        out = super().__new__(cls, value)
        out.source = source
        return out


@dataclass(frozen=True)
class Scalar:
    """Where a scalar's text is in the source: ``start``/``end`` are indices into it, ``style``
    is YAML's (None plain, ``'`` or ``"`` quoted, ``|`` or ``>`` block)."""

    value: str
    start: int
    end: int
    style: str | None


@dataclass(frozen=True)
class Document:
    """A parsed YAML document: its data and where each part of it came from.

    ``values[path]`` is where the value at ``path`` starts; ``keys[path]`` is where the key that
    names it starts (for mapping entries only). ``plain[path]`` is true for a single-line plain
    scalar, whose columns map one-to-one onto the source. :meth:`locate` maps a character of any
    scalar's value back to the source (plain, quoted and block scalars alike), so errors inside
    an expression point at the exact line and column.

    ``problems`` are the refusals collected while reading (empty unless read with
    ``collect=True``); ``refused`` are the paths whose values were left out because of them.
    """

    file: str
    data: Any
    values: dict[Path, Location]
    keys: dict[Path, Location]
    plain: dict[Path, bool]
    source: str = ""
    scalars: dict[Path, Scalar] = field(default_factory=dict)
    problems: tuple[SpecProblem, ...] = ()
    refused: frozenset[Path] = frozenset()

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

    def locate(self, path: Path, offset: int) -> Location:
        """Location of character ``offset`` (0-based) of the scalar value at ``path``.

        The value's non-blank characters are matched one by one with the non-blank characters
        of its source text (YAML folding only changes blanks). When they do not match (escape
        sequences in a double-quoted scalar), the start of the value is returned.
        """
        start = self.where(path)
        sc = self.scalars.get(path)
        if sc is None or not self.source:
            return start
        body_start, body_end = sc.start, sc.end
        if sc.style in ("'", '"'):
            body_start, body_end = sc.start + 1, sc.end - 1
        elif sc.style in ("|", ">"):
            newline = self.source.find("\n", sc.start, sc.end)
            if newline < 0:
                return start
            body_start = newline + 1
        value_chars = [i for i, ch in enumerate(sc.value) if not ch.isspace()]
        source_chars = [i for i in range(body_start, body_end) if not self.source[i].isspace()]
        if sc.style == "'":  # '' in the source is one ' in the value
            source_chars = _drop_doubled_quotes(self.source, source_chars)
        if len(value_chars) != len(source_chars) or any(
            sc.value[v] != self.source[s] for v, s in zip(value_chars, source_chars, strict=True)
        ):
            return start
        if not value_chars:
            return start
        # the first non-blank character at or after offset (or just past the last one)
        k = next((j for j, v in enumerate(value_chars) if v >= offset), None)
        index = source_chars[k] if k is not None else source_chars[-1] + 1
        return self._location(index)

    def _location(self, index: int) -> Location:
        line = self.source.count("\n", 0, index) + 1
        col = index - (self.source.rfind("\n", 0, index) + 1) + 1
        return Location(line, col)


def _drop_doubled_quotes(source: str, indices: list[int]) -> list[int]:
    out: list[int] = []
    skip = False
    for j, i in enumerate(indices):
        if skip:
            skip = False
            continue
        out.append(i)
        if source[i] == "'" and j + 1 < len(indices) and indices[j + 1] == i + 1 and source[i + 1] == "'":
            skip = True
    return out


def _problem(file: str, mark: Any, message: str, expected: str = "", field: str = "") -> SpecProblem:
    line = mark.line + 1 if mark is not None else 1
    col = mark.column + 1 if mark is not None else 1
    return SpecProblem(file, line, col, field, message, expected)


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader whose composer refuses aliases, anchors, explicit tags and deep nesting.

    Aliases are replaced by a null value (never followed), anchors and tags are dropped;
    each refusal is remembered by the id of the node it concerns, for :class:`_Builder` to
    report at the node's path. Too deep nesting stops reading at once.
    """

    def __init__(self, stream: str, file: str):
        super().__init__(stream)
        self._file = file
        self._depth = 0
        self.refusals: dict[int, tuple[Any, str, str]] = {}  # id(node) -> (mark, message, expected)
        self._nodes: list[Node] = []  # keeps refused nodes alive, so their ids stay unique

    def compose_node(self, parent: Node | None, index: Any) -> Node:  # type: ignore[override]
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            self.get_event()
            node = ScalarNode("tag:yaml.org,2002:null", "", event.start_mark, event.end_mark)
            self._refused(node, event.start_mark, f"YAML alias '*{event.anchor}' is not allowed", "write the value out")
            return node
        refusal = None
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            refusal = (event.start_mark, f"YAML anchor '&{anchor}' is not allowed", "write the value out")
            event.anchor = None  # dropped: aliases to it are refused anyway
        tag = getattr(event, "tag", None)
        if tag is not None:  # "!" (non-specific) too: a spec needs no tag at all
            shown = "!!" + tag[len(_YAML_TAGS):] if tag.startswith(_YAML_TAGS) else tag  # as the user wrote it
            refusal = refusal or (event.start_mark, f"YAML tag '{shown}' is not allowed", "plain values without tags")
            event.tag = None  # resolved as if untagged; nothing is ever constructed from a tag
        if isinstance(event, CollectionStartEvent):
            self._depth += 1
            if self._depth > MAX_DEPTH:
                raise SpecError([_problem(self._file, event.start_mark, "nesting is too deep", f"at most {MAX_DEPTH} levels")])
        try:
            node = Composer.compose_node(self, parent, index)
        finally:
            if isinstance(event, CollectionStartEvent):
                self._depth -= 1
        if refusal is not None:
            self._refused(node, *refusal)
        return node

    def _refused(self, node: Node, mark: Any, message: str, expected: str) -> None:
        self._nodes.append(node)
        self.refusals[id(node)] = (mark, message, expected)


_YAML_TAGS = "tag:yaml.org,2002:"
_SCALARS = yaml.SafeLoader("")  # only its scalar constructors are used; it never reads input
_AMBIGUOUS_OCTAL = re.compile(r"[-+]?0[0-9_]+\Z")  # YAML 1.1 reads 010 as 8, YAML 1.2 as 10


class _Builder:
    def __init__(self, file: str, refusals: dict[int, tuple[Any, str, str]]):
        self.file = file
        self.refusals = refusals
        self.values: dict[Path, Location] = {}
        self.keys: dict[Path, Location] = {}
        self.plain: dict[Path, bool] = {}
        self.scalars: dict[Path, Scalar] = {}
        self.problems: list[SpecProblem] = []
        self.refused: set[Path] = set()

    def refuse(self, path: Path, mark: Any, message: str, expected: str) -> None:
        self.problems.append(_problem(self.file, mark, message, expected, dotted(path)))
        self.refused.add(path)

    def build(self, node: Node, path: Path) -> Any:
        self.values[path] = Location(node.start_mark.line + 1, node.start_mark.column + 1)
        refusal = self.refusals.get(id(node))
        if refusal is not None:
            self.refuse(path, *refusal)
        if isinstance(node, ScalarNode):
            self.plain[path] = node.style is None and "\n" not in node.value
            self.scalars[path] = Scalar(str(node.value), node.start_mark.index, node.end_mark.index, node.style)
            return None if refusal is not None else self.scalar(node, path)
        if isinstance(node, SequenceNode):
            return [self.build(child, path + (i,)) for i, child in enumerate(node.value)]
        if isinstance(node, MappingNode):
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, ScalarNode) or id(key_node) in self.refusals:
                    self.problems.append(_problem(self.file, key_node.start_mark, "a key must be a plain name", "a string key"))
                    continue
                if key_node.tag == "tag:yaml.org,2002:merge":
                    self.problems.append(_problem(self.file, key_node.start_mark, "YAML merge key '<<' is not allowed",
                                                  "write the fields out", dotted(path + ("<<",))))
                    continue
                key = str(key_node.value)
                if key in out or path + (key,) in self.keys:
                    first = self.keys[path + (key,)]
                    self.problems.append(
                        _problem(self.file, key_node.start_mark, f"duplicate key '{key}'",
                                 f"each key once; first given at line {first.line}", dotted(path + (key,)))
                    )
                    continue
                self.keys[path + (key,)] = Location(key_node.start_mark.line + 1, key_node.start_mark.column + 1)
                out[key] = self.build(value_node, path + (key,))
            return out
        raise AssertionError(f"unknown YAML node {type(node).__name__}")  # pragma: no cover

    def scalar(self, node: ScalarNode, path: Path) -> Any:
        tag = node.tag
        if tag == "tag:yaml.org,2002:null":
            return None
        if tag == "tag:yaml.org,2002:bool":
            return _SCALARS.construct_yaml_bool(node)
        if tag in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float") and ":" in node.value:
            self.refuse(path, node.start_mark, f"'{node.value}' is a base-60 number in YAML 1.1 (1:30 is read as 90)",
                        "a decimal number, or quotes around text")
            return None
        if tag == "tag:yaml.org,2002:int":
            if _AMBIGUOUS_OCTAL.match(node.value):
                self.refuse(path, node.start_mark, f"'{node.value}' is ambiguous (YAML 1.1 reads it as octal)",
                            "a number without leading zeros, or 0o... for octal")
                return None
            try:
                return _SCALARS.construct_yaml_int(node)
            except ValueError:  # more digits than Python converts (sys.get_int_max_str_digits)
                self.refuse(path, node.start_mark, "integer is too long", "a number of at most 40 digits")
                return None
        if tag == "tag:yaml.org,2002:float":
            return SourceFloat(_SCALARS.construct_yaml_float(node), str(node.value))
        # str, and everything else YAML 1.1 would turn into objects (timestamps, ...): keep the text.
        return str(node.value)


def dotted(path: Path) -> str:
    """A path as users write a field: ``("guard", "h")`` is ``guard.h``, ``("coordinates", 1)`` is ``coordinates[1]``."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + p
    return out


def _reader_location(text: str, position: int) -> tuple[int, int]:
    line = text.count("\n", 0, position) + 1
    col = position - (text.rfind("\n", 0, position) + 1) + 1
    return line, col


def _yaml_problem(file: str, exc: yaml.MarkedYAMLError) -> SpecProblem:
    """PyYAML's error, located where a user would fix it, with a hint for the usual causes."""
    problem = str(exc.problem or "")
    context = str(exc.context or "")
    if "quoted scalar" in context and "end of stream" in problem and exc.context_mark is not None:
        # PyYAML points past the end of the file; the quote that is never closed is where to look
        return _problem(file, exc.context_mark, "invalid YAML: this quote is never closed", "a closing quote on the same value")
    if "'\\t'" in problem or "\t" in problem:
        return _problem(file, exc.problem_mark, f"invalid YAML: {problem}",
                        "tabs are not allowed in YAML indentation: indent with spaces")
    if ("mapping values are not allowed" in problem or "expected <block end>" in problem
            or "could not find expected ':'" in problem or "did not find expected key" in problem):
        return _problem(file, exc.problem_mark, f"invalid YAML: {problem}",
                        "check the indentation: keys of one mapping line up, and a value containing ': ' "
                        "must be quoted")
    return _problem(file, exc.problem_mark, f"invalid YAML: {problem}", "valid YAML")


def read_yaml(text: str | bytes, file: str, *, collect: bool = False) -> Document:
    """Parse one YAML document strictly.

    Args:
        text: the source, as read from ``file``.
        file: the name used in error messages.
        collect: return refusals that leave the document readable in ``Document.problems``
            instead of raising them (the spec loader reports them with its own problems).

    Returns:
        the :class:`Document`.

    Raises:
        SpecError: for oversize input, invalid UTF-8 or YAML, deep nesting, and (unless
            ``collect``) every refused feature.
    """
    if isinstance(text, bytes):
        if len(text) > MAX_BYTES:
            raise SpecError([SpecProblem(file, 1, 1, "", "the file is larger than 1 MiB", f"at most {MAX_BYTES} bytes")])
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise SpecError([SpecProblem(file, 1, 1, "", f"not UTF-8 text ({exc.reason} at byte {exc.start})", "a UTF-8 YAML file")]) from None
    if len(text) > MAX_BYTES or len(text.encode("utf-8")) > MAX_BYTES:
        raise SpecError([SpecProblem(file, 1, 1, "", "the file is larger than 1 MiB", f"at most {MAX_BYTES} bytes")])
    loader: _StrictLoader | None = None
    try:
        loader = _StrictLoader(text, file)  # its reader refuses non-printable characters at once
        root = loader.get_single_node()
    except SpecError:
        raise
    except yaml.composer.ComposerError as exc:
        # get_single_node raises this for a second document.
        raise SpecError([_problem(file, exc.problem_mark, "more than one YAML document", "one document")]) from None
    except yaml.MarkedYAMLError as exc:
        raise SpecError([_yaml_problem(file, exc)]) from None
    except yaml.reader.ReaderError as exc:
        line, col = _reader_location(text, exc.position)
        raise SpecError([SpecProblem(file, line, col, "", f"character U+{exc.character:04X} is not allowed in YAML"
                                     if isinstance(exc.character, int) else f"invalid YAML: {exc.reason}",
                                     "printable text")]) from None
    except yaml.YAMLError as exc:  # pragma: no cover - other errors without marks
        raise SpecError([SpecProblem(file, 1, 1, "", f"invalid YAML: {exc}", "valid YAML")]) from None
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops nesting long before Python's limit
        raise SpecError([SpecProblem(file, 1, 1, "", "nesting is too deep", f"at most {MAX_DEPTH} levels")]) from None
    finally:
        if loader is not None:
            loader.dispose()
    if root is None:
        raise SpecError([SpecProblem(file, 1, 1, "", "the file is empty", "a YAML mapping of spec fields")])
    builder = _Builder(file, loader.refusals)
    data = builder.build(root, ())
    doc = Document(file, data, builder.values, builder.keys, builder.plain, text, builder.scalars,
                   tuple(builder.problems), frozenset(builder.refused))
    if builder.problems and not collect:
        raise SpecError(builder.problems)
    return doc
