"""The one safe YAML reader of genmos: mission files, CreateAgent / CreatePlanner configs, worlds.

``yaml.safe_load`` builds no arbitrary objects, but it still accepts what can take a process
down or hide a mistake, so :func:`load` adds bounds on top of PyYAML's safe loader:

- a size bound on the text (:data:`MAX_BYTES`);
- a nesting bound (:data:`MAX_DEPTH`): deep nesting would otherwise end in a RecursionError;
- an alias bound (:data:`MAX_NODES`): anchors and aliases are allowed (``defaults: &d {...}``,
  ``<<: *d``), but the document expanded (every alias counted as a copy of what it names) may
  hold at most that many nodes; a "billion laughs" of a few hundred bytes, which expands to
  hundreds of millions of nodes, is refused before anything walks it; self-referencing aliases
  are refused;
- duplicate keys in a mapping are refused (PyYAML lets the last one win silently);
- bytes that are not UTF-8 are refused with the byte offset and line; integers too long to
  convert are refused like any other syntax error.

Every refusal is a :class:`YamlError` (a ``ValueError``) whose message starts with
``source:line:column:``; nothing else escapes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 1 << 20  # 1 MiB: a mission or config is a few kB
MAX_DEPTH = 64  # nesting of mappings and lists (a mission uses about 6)
MAX_NODES = 100_000  # nodes of the document with every alias expanded

_MERGE_TAG = "tag:yaml.org,2002:merge"


class YamlError(ValueError):
    """YAML that genmos refuses: syntax, size, depth, aliases, duplicate keys, encoding."""

    def __init__(
        self,
        problem: str,
        source: str = "<text>",
        line: int | None = None,
        column: int | None = None,
    ):
        self.problem, self.source, self.line, self.column = problem, source, line, column
        where = source
        if line is not None:
            where += f":{line}" + (f":{column}" if column is not None else "")
        super().__init__(f"{where}: {problem}")


def _at(mark) -> tuple[int | None, int | None]:
    return (mark.line + 1, mark.column + 1) if mark is not None else (None, None)


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader with a nesting bound while composing and no duplicate keys when constructing."""

    max_depth = MAX_DEPTH

    def __init__(self, stream, source: str = "<text>"):
        super().__init__(stream)
        self._depth = 0
        self.source = source

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > self.max_depth:
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"nested deeper than {self.max_depth} levels (lists and mappings)",
                    event.start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue  # '<<: *base' merges; explicit keys may override merged ones
                key = self.construct_object(key_node, deep=False)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # unhashable: SafeConstructor reports it
                if first is not key_node:
                    raise YamlError(
                        f"duplicate key {_short(key)} (first at line {first.start_mark.line + 1}); "
                        "a key may appear once in a mapping",
                        self.source,
                        *_at(key_node.start_mark),
                    )
        return super().construct_mapping(node, deep=deep)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value) if not isinstance(value, str) or len(value) <= limit else repr(value[:limit])
    return text if len(text) <= limit + 2 else text[:limit] + "…"


def expanded_size(node: yaml.Node, limit: int = MAX_NODES) -> int:
    """Nodes of ``node`` with every alias expanded (a shared node counts once per use), computed
    over the distinct nodes only (so in time linear in the text); raises ``ValueError`` for a
    node that contains itself. Stops counting past ``limit`` (returns a number > limit)."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(n: yaml.Node) -> int:
        key = id(n)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise ValueError("an alias refers to a node that contains it (a recursive alias)")
        active.add(key)
        total = 1
        if isinstance(n, yaml.SequenceNode):
            children = n.value
        elif isinstance(n, yaml.MappingNode):
            children = [c for kv in n.value for c in kv]
        else:
            children = []
        for child in children:
            total += size(child)
            if total > limit:
                break
        active.discard(key)
        sizes[key] = total = min(total, limit + 1)
        return total

    return size(node)


def decode(data: bytes, source: str = "<text>") -> str:
    """UTF-8 bytes (an optional BOM dropped) as text; :class:`YamlError` with the byte offset and
    line of the first byte that is not UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise YamlError(
            f"not UTF-8 text: byte {exc.start} (0x{data[exc.start]:02x}) {exc.reason}; "
            "save the file as UTF-8",
            source,
            line,
        ) from None


def load(
    text: str | bytes,
    source: str = "<text>",
    *,
    max_bytes: int = MAX_BYTES,
    max_depth: int = MAX_DEPTH,
    max_nodes: int = MAX_NODES,
) -> tuple[Any, yaml.Node | None]:
    """Parse one YAML document within the bounds above; returns (data, node tree) (the node tree
    gives line numbers; both are None for an empty document). Raises :class:`YamlError`."""
    size = len(text)  # characters: a lower bound of the UTF-8 bytes
    if size <= max_bytes and isinstance(text, str):
        size = len(text.encode("utf-8", "surrogatepass"))
    if size > max_bytes:
        raise YamlError(f"{size} bytes, more than the {max_bytes} allowed", source)
    if isinstance(text, bytes | bytearray):
        text = decode(bytes(text), source)
    try:
        loader = _BoundedLoader(text, source)  # the reader checks the characters here
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        char = exc.character if isinstance(exc.character, int) else ord(exc.character)
        raise YamlError(
            f"character U+{char:04X} is not allowed in YAML (control characters); remove it",
            source,
            line,
            column,
        ) from None
    loader.max_depth = max_depth
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        try:
            n = expanded_size(node, max_nodes)
        except ValueError as exc:
            raise YamlError(str(exc), source, *_at(node.start_mark)) from None
        if n > max_nodes:
            raise YamlError(
                f"the document expands to more than {max_nodes} values through its aliases "
                "(*name); write the values out or use fewer aliases",
                source,
                *_at(node.start_mark),
            )
        return loader.construct_document(node), node
    except YamlError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or str(exc)
        raise YamlError(f"YAML syntax error: {problem}", source, *_at(mark)) from None
    except yaml.YAMLError as exc:  # ReaderError (control characters) and the like
        raise YamlError(f"YAML syntax error: {exc}", source) from None
    except (ValueError, RecursionError, OverflowError) as exc:  # e.g. a 5000-digit integer
        raise YamlError(f"YAML value error: {_short(str(exc), 200)}", source) from None
    finally:
        loader.dispose()


def load_file(
    path: str | os.PathLike,
    source: str | None = None,
    *,
    kind: str = "YAML",
    error: Callable[[list[str], str], Exception] | None = None,
    **bounds,
) -> tuple[Any, Any]:
    """:func:`load` on a file's bytes (never reads more than the size bound); ``source`` names
    the file in messages (default: its name).

    Without ``error``, ``OSError`` and :class:`YamlError` pass through. With it (a
    :class:`genmos.problems.Problems` class such as ``MissionError``), a file that cannot be read
    raises ``error(["cannot read the <kind> file: <why>"], path)`` and refused YAML
    ``error([message], source)``: what each kind of file's reader reports."""
    path = Path(path)
    source = source or path.name
    max_bytes = bounds.get("max_bytes", MAX_BYTES)
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        if error is None:
            raise
        raise error([f"cannot read the {kind} file: {exc.strerror or exc}"], str(path)) from None
    try:
        return load(data, source, **bounds)
    except YamlError as exc:
        if error is None:
            raise
        raise error([str(exc)], source) from None
