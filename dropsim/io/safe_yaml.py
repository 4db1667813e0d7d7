"""The one way dropsim reads a YAML file: bounded in size, nesting, alias expansion and time.

Every scenario, parafoil or other input file goes through :func:`read_yaml_file`, which

* opens only a regular file (a FIFO, a device such as ``/dev/zero`` or a socket is refused
  without being read, so nothing can hang or fill the memory), of at most
  :data:`MAX_FILE_BYTES`;
* parses with a safe loader (no arbitrary Python objects) that refuses duplicate keys,
  reads ``1e3`` as a float (as YAML 1.2 does), supports merge keys (``<<: *anchor``, the
  explicit keys of the mapping win), bounds the nesting depth at :data:`MAX_DEPTH`, the
  nodes at :data:`MAX_NODES` and the nodes that aliases add at :data:`MAX_ALIAS_NODES` (an
  "alias bomb" of nested anchors is refused before anything is built), and refuses an alias
  of an anchor inside itself.

Problems are a :class:`YamlFileError` with a location (``line 3, column 5``, or '') and a
reason of one short line; :mod:`dropsim.io.fields` turns it into its
``ScenarioError``. The limits are documented in ``docs/reference/exit-codes.md#input-limits``.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "MAX_ALIAS_NODES",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "YamlFileError",
    "cut",
    "read_text_file",
    "read_yaml_file",
]

#: Largest input file read [bytes]: 256 KiB, some 60 times the largest shipped scenario
#: (PyYAML's pure-Python parser takes seconds for the densest file of that size).
MAX_FILE_BYTES = 256 << 10
#: Most nodes (scalars, lists, mappings) in a document, counted as they are parsed so that
#: the parser stops early (at about 2 s of CPU): a wind table of 2,500 rows fits.
MAX_NODES = 20_000
#: Deepest nesting of mappings and lists (a scenario uses 5 levels).
MAX_DEPTH = 32
#: Most nodes that aliases may add to a document when expanded (each use of ``*name``
#: counts the nodes of what it names, its own aliases expanded).
MAX_ALIAS_NODES = 10_000
#: Longest text of a value or a parser message echoed in an error [characters].
MAX_ECHO = 60

_MERGE_TAG = "tag:yaml.org,2002:merge"


class YamlFileError(ValueError):
    """A YAML file that cannot be read or parsed.

    Attributes
    ----------
    where : str
        ``line L, column C`` of the problem, or '' for the file as a whole.
    reason : str
        One line: what was wrong (values and parser messages cut to a short length).
    """

    def __init__(self, where: str, reason: str) -> None:
        self.where = where
        self.reason = " ".join(reason.split())
        super().__init__(f"{where}: {self.reason}" if where else self.reason)


def cut(text: str, limit: int = MAX_ECHO) -> str:
    """``text`` on one line, cut to at most ``limit`` characters (an ellipsis marks a cut).

    Parameters
    ----------
    text : str
        Any text; its line breaks and runs of white space become single spaces.
    limit : int
        The most characters returned.
    """
    one = " ".join(str(text).split())
    return one if len(one) <= limit else one[: max(0, limit - 3)] + "..."


def read_text_file(
    path: Path,
    *,
    max_bytes: int = MAX_FILE_BYTES,
    what: str = "file",
    limit: str = "dropsim.io.safe_yaml.MAX_FILE_BYTES",
) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes`` bytes (``limit`` names that
    bound in the message of a file too large): :func:`read_bytes_file`, decoded.

    Parameters
    ----------
    path : Path
        The file.
    max_bytes : int
        Largest size read [bytes].
    what : str
        What the file is, for messages ("scenario", "sounding", ...).
    limit : str
        The name of the size bound, for the message of a file too large.

    Raises
    ------
    YamlFileError
        Missing, a directory, not a regular file, too large, unreadable or not UTF-8.
    """
    data = read_bytes_file(path, max_bytes=max_bytes, what=what, limit=limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlFileError("", f"not UTF-8 text (byte {exc.start})") from None


def read_bytes_file(
    path: Path,
    *,
    max_bytes: int = MAX_FILE_BYTES,
    what: str = "file",
    limit: str = "dropsim.io.safe_yaml.MAX_FILE_BYTES",
) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` bytes (``limit`` names that
    bound in the message of a file too large; a GeoTIFF is read so).

    The file is opened without blocking (a FIFO does not wait for a writer) and checked to
    be a regular file before a byte is read; at most ``max_bytes + 1`` bytes are read, so a
    file that grows while being read is still refused.

    Parameters
    ----------
    path : Path
        The file.
    max_bytes : int
        The largest size accepted [bytes].
    what : str
        What the file is, for the messages (``expected a <what>``).
    limit : str
        The name of the bound ``max_bytes`` is, for the message of a file too large.

    Raises
    ------
    YamlFileError
        Missing, a directory, not a regular file, too large or unreadable.
    """
    fd = _open_without_waiting(path, what)
    try:
        return _read_regular_file(fd, max_bytes=max_bytes, what=what, limit=limit)
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise YamlFileError("", f"is a directory, expected a {what}") from None
        raise YamlFileError("", f"cannot read the file ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def _open_without_waiting(path: Path, what: str) -> int:
    """A read-only descriptor of ``path``, opened without blocking (a FIFO does not wait
    for a writer)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        return os.open(path, flags)
    except FileNotFoundError:
        raise YamlFileError("", "file not found") from None
    except IsADirectoryError:
        raise YamlFileError("", f"is a directory, expected a {what}") from None
    except OSError as exc:
        raise YamlFileError("", f"cannot read the file ({exc.strerror or exc})") from None


def _read_regular_file(fd: int, *, max_bytes: int, what: str, limit: str) -> bytes:
    """At most ``max_bytes`` bytes of the regular file open at ``fd``: anything else, or a
    larger file (even one that grows while it is read), is refused."""
    mode = os.fstat(fd).st_mode
    if stat.S_ISDIR(mode):
        raise YamlFileError("", f"is a directory, expected a {what}")
    if not stat.S_ISREG(mode):
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device or socket"
        raise YamlFileError("", f"is {kind}, not a regular file; expected a {what}")
    if os.fstat(fd).st_size > max_bytes:
        raise YamlFileError("", _too_large(max_bytes, limit))
    chunks: list[bytes] = []
    size = 0
    while size <= max_bytes:
        try:
            chunk = os.read(fd, max_bytes + 1 - size)
        except BlockingIOError:  # pragma: no cover - a regular file does not block
            continue
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    if size > max_bytes:
        raise YamlFileError("", _too_large(max_bytes, limit))
    return b"".join(chunks)


def _too_large(max_bytes: int, limit: str = "dropsim.io.safe_yaml.MAX_FILE_BYTES") -> str:
    return (
        f"larger than the {max_bytes // 1024} KiB ({max_bytes} bytes) limit of an input file "
        f"({limit})"
    )


def _too_deep() -> str:
    return f"nested deeper than {MAX_DEPTH} levels (dropsim.io.safe_yaml.MAX_DEPTH)"


class _Loader(yaml.SafeLoader):
    """Safe loader with duplicate-key refusal, YAML 1.2 floats, merge keys, and bounds on
    nesting and alias expansion."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> its node count, aliases expanded
        self._alias_nodes = 0
        self._nodes = 0

    def fetch_flow_collection_start(self, TokenClass: Any) -> None:
        # Bounded already while scanning: the scanner's work per token grows with the depth
        # of open brackets, so 1,400 of them cost seconds before the composer saw one.
        if self.flow_level >= MAX_DEPTH:
            raise yaml.scanner.ScannerError(None, None, _too_deep(), self.get_mark())
        super().fetch_flow_collection_start(TokenClass)

    def compose_node(self, parent: Any, index: Any) -> Any:
        peek_event: Callable[[], Any] = self.peek_event  # (untyped in the stubs)
        mark = peek_event().start_mark
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)
            size = self._sizes.get(id(node))
            if size is None:
                raise yaml.composer.ComposerError(
                    None, None, "an alias used inside its own anchor (recursive data)", mark
                )
            self._alias_nodes += size
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"aliases expand to more than {MAX_ALIAS_NODES} nodes "
                    "(dropsim.io.safe_yaml.MAX_ALIAS_NODES); write the values out",
                    mark,
                )
            return node
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise yaml.composer.ComposerError(
                None,
                None,
                f"more than {MAX_NODES} values (dropsim.io.safe_yaml.MAX_NODES)",
                mark,
            )
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise yaml.composer.ComposerError(None, None, _too_deep(), mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._sizes[id(n)] for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._sizes[id(k)] + self._sizes[id(v)] for k, v in node.value)
        else:
            size = 1
        self._sizes[id(node)] = size
        return node

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                except TypeError:
                    continue  # an unhashable key: reported by the base constructor
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while reading a mapping",
                        node.start_mark,
                        f"duplicate key {cut(repr(key))}",
                        key_node.start_mark,
                    )
                seen.add(key)
            self.flatten_mapping(node)  # merge keys: merged pairs first, explicit keys win
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_yaml(text: str) -> Any:
    """Parse one YAML document with the bounded safe loader.

    Raises
    ------
    YamlFileError
        Malformed YAML, too deep, an alias bomb, a duplicate key or a value that cannot be
        built (e.g. an integer of more than 4300 digits, a date that does not exist), or a
        text longer than :data:`MAX_FILE_BYTES` (text stored in a results file, say).
    """
    if len(text) > MAX_FILE_BYTES:
        raise YamlFileError("", _too_large(MAX_FILE_BYTES))
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass: no arbitrary objects
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context or "malformed YAML"
        raise YamlFileError(where, f"invalid YAML: {cut(problem, 160)}") from None
    except yaml.YAMLError as exc:
        raise YamlFileError("", f"invalid YAML: {cut(str(exc), 160)}") from None
    except (ValueError, OverflowError) as exc:  # a scalar that cannot be built
        raise YamlFileError("", f"invalid YAML value: {cut(str(exc), 160)}") from None


def read_yaml_file(path: Path, *, what: str = "YAML file") -> tuple[Any, str]:
    """Read and parse a YAML file within the limits of this module.

    Parameters
    ----------
    path : Path
        The file.
    what : str
        What the file is, for the messages (``expected a <what>``).

    Returns
    -------
    (object, str)
        The parsed document and the file's text.

    Raises
    ------
    YamlFileError
    """
    text = read_text_file(path, what=what)
    return parse_yaml(text), text
