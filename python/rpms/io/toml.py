"""TOML files: read with the file named in every error, and written (the
subset rpms's files use) so that reading gives back the same data.

The standard library reads TOML but does not write it (and tomli_w is not a
dependency): :func:`dumps` writes tables, tables of tables, arrays of
tables, inline tables, arrays and scalars.
"""

from __future__ import annotations

import json
import math
import numbers
import re
import tomllib
from pathlib import Path

from rpms.io.files import publish


class TomlError(ValueError):
    """A file that is not valid TOML; the message names the file."""


def load(path) -> dict:
    """The TOML file ``path`` as a dict.

    Raises
    ------
    TomlError
        The file is not UTF-8 text or not valid TOML (the message names the
        file and, for TOML, the line and column).
    OSError
        The file cannot be read.
    """
    path = Path(path)
    with path.open("rb") as fh:
        raw = fh.read()
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise TomlError(f"{path} is not a TOML text file (not UTF-8 at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise TomlError(f"{path} is not valid TOML: {exc}") from None


def write(path, data: dict) -> None:
    """Writes ``data`` as TOML to ``path``, published atomically (a reader
    never sees half a file)."""
    text = dumps(data)
    publish(path, lambda tmp: tmp.write_text(text))


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def dumps(data: dict) -> str:
    """``data`` (a dict as tomllib returns it) as TOML text that reads back
    equal: ``tomllib.loads(dumps(d)) == d``."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items() if not _is_table(v) and not _is_tables(v)]
    for k, v in data.items():
        if _is_table(v):
            _table(lines, [k], v)
        elif _is_tables(v):
            for item in v:
                lines += ["", f"[[{_key(k)}]]", *(f"{_key(a)} = {_value(b)}" for a, b in item.items())]
    return "\n".join(lines).lstrip("\n") + "\n"


def _is_table(v) -> bool:
    return isinstance(v, dict)


def _is_tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(lines: list, path: list, table: dict) -> None:
    """``[path]`` with its keys; a table whose values are all tables (the
    vehicles) becomes ``[path.name]`` sub-tables, other dicts inline."""
    if table and all(isinstance(v, dict) for v in table.values()):
        for k, v in table.items():
            _table(lines, [*path, k], v)
        return
    lines += ["", "[" + ".".join(map(_key, path)) + "]", *(f"{_key(k)} = {_value(v)}" for k, v in table.items())]


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _string(k)


def _string(s: str) -> str:
    # JSON's escapes are TOML's, except that TOML also wants DEL escaped.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _value(v) -> str:
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        v = float(v)
        if math.isnan(v):
            return "nan"
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"{type(v).__name__}: cannot be written to TOML ({v!r})")
