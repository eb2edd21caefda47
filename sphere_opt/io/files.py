"""Bounded, checked reading of the files a user points at: problem files, their ``extends:`` bases,
csv paths and samples, and result folders (result.json, trajectory.csv).

Every file must be a regular file (a folder, a FIFO, a device such as ``/dev/zero`` is refused
before it is opened: a FIFO would block, a device never ends) of at most a size limit, and what it
holds is checked before it is used. Errors are one-line :class:`ConfigError` naming the file
(exit status 2): the same from every command that reads it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError, os_error_message

CSV_MAX_BYTES = 20_000_000  # a csv of 100,000 rows of a few numbers is ~5 MB; result CSVs ~40 columns
CSV_MAX_ROWS = 100_000  # input points and samples: an NLP built on more does not finish in minutes
RESULT_MAX_BYTES = 500_000_000  # a result folder's files: the size guard keeps runs to a few GB in memory


def regular_file(path: str | os.PathLike[str], max_bytes: int) -> Path:
    """``path`` when it is a regular file of at most ``max_bytes``; a ConfigError naming it otherwise."""
    path = Path(path)
    try:
        st = path.stat()
    except OSError as exc:
        raise ConfigError(os_error_message(path, exc)) from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{path}: is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{path}: not a regular file (a FIFO, a device or a socket cannot be read as one)")
    if st.st_size > max_bytes:
        raise ConfigError(f"{path}: larger than {max_bytes / 1e6:g} MB: refused")
    return path


def read_bytes(path: str | os.PathLike[str], max_bytes: int) -> bytes:
    """The bytes of the regular file ``path`` (:func:`regular_file`), at most ``max_bytes`` even if
    it grows while read."""
    path = regular_file(path, max_bytes)
    try:
        with path.open("rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise ConfigError(os_error_message(path, exc)) from None
    if len(raw) > max_bytes:
        raise ConfigError(f"{path}: larger than {max_bytes / 1e6:g} MB: refused")
    return raw


def read_text(path: str | os.PathLike[str], max_bytes: int) -> str:
    """:func:`read_bytes` decoded as UTF-8 (a ConfigError for binary input)."""
    raw = read_bytes(path, max_bytes)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def check_csv(path: str | os.PathLike[str], max_rows: int = CSV_MAX_ROWS) -> Path:
    """``path`` when it is a regular text file of at most :data:`CSV_MAX_BYTES` and ``max_rows`` data
    rows (the readers of csv paths and samples then parse it)."""
    text = read_text(path, CSV_MAX_BYTES)
    rows = sum(1 for line in text.splitlines()[1:] if line.strip())
    if rows > max_rows:
        raise ConfigError(f"{path}: {rows} rows, more than the {max_rows} a problem takes")
    return Path(path)


def read_table(path: str | os.PathLike[str], max_bytes: int = RESULT_MAX_BYTES) -> tuple[list[str], np.ndarray]:
    """A numeric CSV table: its header and its rows (n, columns) as floats, n >= 2; a ConfigError
    naming the file for no header, fewer than two rows, ragged or non-numeric rows."""
    text = read_text(path, max_bytes)
    rows = [r for r in csv.reader(io.StringIO(text, newline="")) if r]
    if not rows:
        raise ConfigError(f"{path}: empty (no header)")
    head = rows[0]
    if len(rows) < 3:
        raise ConfigError(f"{path}: {len(rows) - 1} data rows; a trajectory has two at least")
    if any(len(r) != len(head) for r in rows[1:]):
        bad = next(k for k, r in enumerate(rows[1:], 2) if len(r) != len(head))
        raise ConfigError(f"{path}: row {bad} has not the {len(head)} columns of the header")
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError:
        raise ConfigError(f"{path}: a value that is not a number") from None
    return head, data


def finite_columns(path: str | os.PathLike[str], head: list[str], data: np.ndarray, names) -> None:
    """Refuse non-finite values in the columns ``names`` of a table (the time, state and torques of
    a trajectory: a NaN row is a damaged file, not a motion)."""
    for name in names:
        if name in head:
            col = data[:, head.index(name)]
            if not np.all(np.isfinite(col)):
                raise ConfigError(
                    f"{path}: column {name} has a non-finite value (row {int(np.argmin(np.isfinite(col))) + 2})"
                )
    if "t" in head or "raw.t" in head:
        t = data[:, head.index("raw.t" if "raw.t" in head else "t")]
        if np.all(np.isfinite(t)) and not np.all(np.diff(t) > 0):
            raise ConfigError(f"{path}: the times are not increasing")


# result.json's keys a reader uses, and their JSON types
RESULT_KEYS: dict[str, tuple[type, ...]] = {"solver": (str,), "status": (str,), "message": (str,), "metrics": (dict,)}
OPTIONAL_KEYS: dict[str, tuple[type, ...]] = {
    "problem_source": (dict,),
    "problem": (str,),
    "model": (str,),
    "params_robot": (dict,),
    "stats": (dict,),
    "settings": (dict,),
    "extra": (dict,),
    "metrics_override": (dict,),
    "replay": (dict,),
    "solver_status": (str,),
    "control_params": (list, type(None)),
}


def read_result_json(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """A result folder's result.json, checked: a JSON object with the keys readers use, of their
    types (``problem_source`` a mapping with a ``config`` mapping); a ConfigError naming the file."""
    folder = Path(folder)
    path = folder / "result.json"
    if not path.exists() and not path.is_symlink():
        raise ConfigError(f"{folder}: no result.json (not a result folder)")
    text = read_text(path, RESULT_MAX_BYTES)
    try:
        d = json.loads(text, parse_constant=lambda c: math.nan)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(d, dict):
        raise ConfigError(f"{path}: not a result (a JSON {type(d).__name__}, not an object)")
    for key in RESULT_KEYS:
        if key not in d:
            raise ConfigError(f"{path}: no {key!r} key: not a result, or a damaged one")
    for key, kinds in {**RESULT_KEYS, **OPTIONAL_KEYS}.items():
        if key in d and not isinstance(d[key], kinds):
            raise ConfigError(
                f"{path}: {key} must be a {' or '.join(k.__name__ for k in kinds)}, got {type(d[key]).__name__}"
            )
    src = d.get("problem_source")
    if src is not None and not isinstance(src.get("config"), dict):
        raise ConfigError(f"{path}: problem_source.config must be a mapping (the problem file's data)")
    if src is not None and not isinstance(src.get("base_dir", "."), str):
        raise ConfigError(f"{path}: problem_source.base_dir must be a folder name")
    return d
