"""A problem file's YAML document: read, parsed with the safe loader, and checked before the
schema sees it.

* The file must be a UTF-8 text file of at most :data:`MAX_BYTES` (a folder, an unreadable
  file, binary or non-UTF-8 input are one-line errors naming the file).
* YAML is parsed by :class:`UniqueKeyLoader`, PyYAML's safe loader (no object tags) refusing
  duplicate keys; syntax errors keep their line and column.
* :func:`check_document` refuses deep nesting, alias bombs, recursive aliases and non-finite
  numbers anywhere (naming the key).

Errors are :class:`sphere_opt.core.errors.ConfigError`.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import yaml

from ..core.errors import ConfigError


def _error(msg: str) -> ConfigError:
    return ConfigError(msg)


MAX_DEPTH = 32  # nesting levels of a problem file (the schema needs 5)
# 500 flow openers in a row: refused before the parser, which takes seconds over thousands of levels (a
# shallower excess is refused after it, with the key that holds it)
DEEP_FLOW = re.compile(r"(?:[\[{]\s*){500}")
MAX_NODES = 200_000  # scalars and containers after expanding aliases
MAX_BYTES = 10_000_000


class UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader (no object tags), refusing a key given twice in one mapping."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the safe loader refuses it below
                    continue
                if dup:
                    mark = key_node.start_mark
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (line {mark.line + 1}, column {mark.column + 1})", mark
                    )
        return super().construct_mapping(node, deep=deep)


def _read_text(path: Path) -> str:
    """The file's text, or a one-line ConfigError naming it."""
    from .files import read_bytes

    # a regular file only (a FIFO would block, /dev/zero never ends), read no further than MAX_BYTES
    raw = read_bytes(path, MAX_BYTES)
    if b"\0" in raw:
        raise _error(f"{path}: a binary file, not a YAML problem file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _error(f"{path}: not UTF-8 text (byte {exc.start}): not a YAML problem file") from None


def _yaml_message(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    what = " ".join(str(getattr(exc, "problem", None) or exc).split())
    if isinstance(exc, yaml.reader.ReaderError):
        return f"not a YAML text file ({exc.reason} at position {exc.position})"
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    if "duplicate key" in what:
        return what
    return f"invalid YAML{where}: {what}"


def _parse_yaml(text: str, path: Path):
    """The YAML document (safe loader, unique keys), or a one-line ConfigError with the place."""
    if DEEP_FLOW.search(text):
        raise _error(f"{path}: nested too deeply (a problem file needs at most {MAX_DEPTH} levels)")
    try:
        return yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise _error(f"{path}: {_yaml_message(exc)}") from None
    except RecursionError:
        raise _error(f"{path}: nested too deeply (a problem file needs at most {MAX_DEPTH} levels)") from None


def check_document(data, path: Path | str = "") -> None:
    """Refuse what the schema should never see: nesting deeper than :data:`MAX_DEPTH`, more than
    :data:`MAX_NODES` nodes after expanding aliases (a 'billion laughs'), recursive aliases, and
    non-finite numbers (``.inf``, ``.nan``) anywhere; the error names the key."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def walk(o, where: str, depth: int) -> int:
        if isinstance(o, float) and not np.isfinite(o):
            raise _error(f"{path}: {where or 'document'}: must be a finite number, got {o}")
        if not isinstance(o, (dict, list)):
            return 1
        if depth > MAX_DEPTH:
            raise _error(f"{path}: {where}: nested more than {MAX_DEPTH} levels deep")
        if id(o) in active:
            raise _error(f"{path}: {where}: a recursive alias (a value that contains itself)")
        if id(o) in sizes:
            return sizes[id(o)]
        active.add(id(o))
        items = o.items() if isinstance(o, dict) else enumerate(o)
        n = 1
        for k, v in items:
            n += walk(v, f"{where}.{k}" if where else str(k), depth + 1)
            if n > MAX_NODES:
                raise _error(
                    f"{path}: {where or 'document'}: more than {MAX_NODES} values "
                    f"(after expanding aliases): not a problem file"
                )
        active.discard(id(o))
        sizes[id(o)] = n
        return n

    walk(data, "", 0)


def read_document(path: str | Path):
    """Read, parse and check a problem file's YAML (see :func:`check_document`)."""
    path = Path(path)
    data = _parse_yaml(_read_text(path), path)
    check_document(data, path)
    return data
