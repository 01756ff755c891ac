"""Road profile files: ERD, CSV and OpenCRG.

A :class:`ProfileSet` is one or more elevation channels (m) on one uniform
distance grid (m), for example the left and right wheel tracks of a
profiler run. Inside it everything is SI; the readers convert units and the
writers convert back.

Formats
-------
ERD (``.erd``)
    The text road-profile exchange format of UMTRI RoadRuf and FHWA ProVAL,
    as found in LTPP files: ``ERDFILEV2.00``, a comma-separated layout line,
    8-column keyword lines, ``END``, then the samples. Only files that
    compute X from a start and an interval (layout field 3 = -1) are read.
CSV (``.csv``)
    A header naming each column with its unit (``left_mm``, ``left [mm]`` or
    ``left (mm)``), a distance column and one column per channel.
OpenCRG (``.crg``)
    The ASAM curved regular grid, ASCII ``LRFI`` form, for a straight road:
    a grid of elevation over distance ``u`` and lateral position ``v`` (left
    positive). :func:`write_crg` spreads the channels across the road width;
    :func:`crg_tracks` reads elevations back at lateral positions.

Every writer is atomic: the file appears complete under its final name or
not at all (an existing file of that name is left as it was).
:func:`read_profile` and :func:`write_profile` choose the format from the
file suffix.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpms import _validation
from rpms import units as _units
from rpms.io.files import atomic_text
from rpms.measuring.algorithm import Profile

__all__ = [
    "ProfileSet",
    "crg_tracks",
    "read_crg",
    "read_csv",
    "read_erd",
    "read_profile",
    "write_crg",
    "write_csv",
    "write_erd",
    "write_profile",
]

# ===================================================================== units
def _unit_scale(text: str, *, distance: bool) -> float | None:
    """Metres per ``text`` unit (:data:`rpms.units.UNITS`: elevations m, mm,
    in, ft; distances also km, mi), or None if it is not a known unit."""
    return _units.factor("distance" if distance else "elevation", text)


def _known_units(distance: bool) -> str:
    return ", ".join(_units.names("distance" if distance else "elevation"))


# =================================================================== numbers
# Stricter than float(): no "nan", "inf" or "1_000", which float() accepts
# and which are never elevations. D exponents come from Fortran writers.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?")
_SEPARATORS = re.compile(r"[,\s]+")


def _parse_number(token: str) -> float | None:
    token = token.strip()
    if not _NUMBER.fullmatch(token):
        return None
    return float(token.replace("d", "e").replace("D", "e"))


def _file_error(path: Path, line_no: int, message: str) -> ValueError:
    return ValueError(f"{path}:{line_no}: {message}")


def _read_lines(path: Path) -> list[str]:
    """The file's lines without line ends; line ``k`` (1-based) is ``[k - 1]``."""
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        # Older profiler software writes titles in a Windows code page.
        text = raw.decode("latin-1")
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


# ==================================================================== grids
# Samples may sit this fraction of a step off the uniform grid: far above
# the rounding of distances printed with 12 significant digits, far below
# a missing or doubled sample.
_GRID_RTOL = 1e-3


def _grid_problem(d: np.ndarray) -> tuple[int, str] | None:
    """Why ``d`` (m) is not a strictly increasing uniform grid, as the index
    of the first offending sample and a message; None if it is one."""
    steps = np.diff(d)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        k = int(bad[0]) + 1
        return k, (
            f"must be strictly increasing; sample {k} ({d[k]} m) does not follow "
            f"sample {k - 1} ({d[k - 1]} m)"
        )
    typical = float(np.median(steps))
    bad = np.flatnonzero(np.abs(steps - typical) > _GRID_RTOL * typical)
    if bad.size:
        k = int(bad[0]) + 1
        return k, (
            f"must be uniformly spaced; sample {k} ({d[k]} m) is {steps[k - 1]:.6g} m after "
            f"sample {k - 1}, the spacing elsewhere is {typical:.6g} m"
        )
    dx = (d[-1] - d[0]) / (d.size - 1)
    off = np.abs(d - (d[0] + dx * np.arange(d.size)))
    bad = np.flatnonzero(off > _GRID_RTOL * dx)
    if bad.size:
        k = int(bad[0])
        return k, (
            f"must be uniformly spaced; sample {k} ({d[k]} m) is {off[k]:.3g} m off the grid "
            f"{d[0]} m + k * {dx:.6g} m"
        )
    return None


def _uniform_grid(d: np.ndarray) -> np.ndarray:
    """The exact grid through the first and last of the nearly uniform ``d``."""
    return d[0] + (d[-1] - d[0]) / (d.size - 1) * np.arange(d.size)


# =============================================================== ProfileSet
def _channel_name(key: object) -> str:
    if not isinstance(key, str) or not key.strip() or key != key.strip() or any(c in key for c in "\r\n\t"):
        raise ValueError(
            f"channels: name {key!r} must be a non-empty one-line string without surrounding spaces"
        )
    return key


@dataclass(frozen=True, eq=False)
class ProfileSet:
    """Elevation channels on one uniform distance grid.

    ``distance``: sample positions, m, strictly increasing and uniformly
    spaced (at least two). ``channels``: channel name -> elevation, m, one
    value per distance. ``header``: text keywords carried from and to files
    (``TITLE``, ``DATE``, ...; a value with line breaks is a keyword given
    on several lines; keys starting with ``_`` are informational and never
    written). ``name``: a label, by default the file name for files read.
    Arrays are copied and made read-only.
    """

    distance: np.ndarray
    channels: dict[str, np.ndarray]
    header: dict[str, str] = field(default_factory=dict)
    name: str = "profiles"

    def __post_init__(self) -> None:
        d = _validation.vector("distance", self.distance, min_len=2)
        problem = _grid_problem(d)
        if problem is not None:
            raise ValueError(f"distance: {problem[1]}")
        if not isinstance(self.channels, Mapping) or not self.channels:
            raise ValueError("channels: expected a non-empty mapping of name -> elevation (m)")
        channels = {}
        for key, values in self.channels.items():
            name = _channel_name(key)
            z = _validation.vector(f"channel {name!r}", values)
            if z.size != d.size:
                raise ValueError(f"channel {name!r}: {z.size} values, but distance has {d.size}")
            channels[name] = _validation.frozen(z)
        header = {}
        for key, value in dict(self.header).items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise TypeError(f"header: keys and values must be str, got {key!r}: {value!r}")
            header[key] = value
        object.__setattr__(self, "distance", _validation.frozen(d))
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "header", header)
        object.__setattr__(self, "name", str(self.name))

    @property
    def dx(self) -> float:
        """Sample spacing, m."""
        return float((self.distance[-1] - self.distance[0]) / (self.distance.size - 1))

    @property
    def length(self) -> float:
        """Last minus first distance, m."""
        return float(self.distance[-1] - self.distance[0])

    @property
    def n(self) -> int:
        """Number of samples per channel."""
        return int(self.distance.size)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.channels)

    def channel(self, name: str) -> Profile:
        """One channel as a :class:`rpms.measuring.algorithm.Profile`."""
        if name not in self.channels:
            raise KeyError(f"no channel {name!r}; channels are {list(self.channels)}")
        return Profile(self.distance, self.channels[name], name=name)

    @classmethod
    def from_profiles(
        cls,
        *profiles,
        names: Sequence[str] | None = None,
        name: str = "profiles",
        header: Mapping[str, str] | None = None,
    ) -> ProfileSet:
        """Profiles on the same distance grid (anything with ``distance`` and
        ``elevation`` in m, such as :class:`~rpms.measuring.algorithm.Profile` or
        :class:`~rpms.Road`) as channels named by ``names`` or, without it,
        by each profile's ``name``."""
        if not profiles:
            raise ValueError("profiles: give at least one profile")
        if names is None:
            names = [str(getattr(p, "name", f"ch{i + 1}")) for i, p in enumerate(profiles)]
        else:
            names = list(names)
            if len(names) != len(profiles):
                raise ValueError(f"names: {len(names)} names for {len(profiles)} profiles")
        ref = np.asarray(profiles[0].distance, dtype=float)
        step = abs(float(ref[-1] - ref[0])) / max(ref.size - 1, 1) if ref.size else 0.0
        channels: dict[str, np.ndarray] = {}
        for i, (p, label) in enumerate(zip(profiles, names)):
            arg = f"profiles[{i}] ({label!r})"
            d = np.asarray(p.distance, dtype=float)
            if d.shape != ref.shape:
                raise ValueError(f"{arg}: {d.size} samples, but profiles[0] has {ref.size}")
            if i and np.max(np.abs(d - ref)) > 1e-6 * step:
                raise ValueError(
                    f"{arg}: not on the distance grid of profiles[0] (differs by up to "
                    f"{np.max(np.abs(d - ref)):.3g} m)"
                )
            if label in channels:
                raise ValueError(f"{arg}: channel name {label!r} is used twice; pass distinct names=")
            channels[label] = p.elevation
        return cls(ref, channels, dict(header or {}), name)

    def to_pandas(self):
        """A DataFrame with ``distance_m`` and one ``<channel>_m`` column per
        channel (names made safe as in :func:`write_csv`)."""
        import pandas as pd

        columns = {"distance_m": self.distance}
        columns.update(zip(_csv_column_names(self.names), self.channels.values()))
        return pd.DataFrame(columns)


def _as_profile_set(profiles) -> ProfileSet:
    if isinstance(profiles, ProfileSet):
        # Checked again: the channels dict can have been changed since.
        return ProfileSet(profiles.distance, profiles.channels, profiles.header, profiles.name)
    if hasattr(profiles, "distance") and hasattr(profiles, "elevation"):
        return ProfileSet.from_profiles(profiles, name=str(getattr(profiles, "name", "profiles")))
    raise TypeError(f"profiles: expected a ProfileSet or a Profile, got {type(profiles).__name__}")


def _unique_names(raw: Sequence[str]) -> list[str]:
    """Blank names become ``ch<k>``; repeats get ``_2``, ``_3``, ..."""
    out: list[str] = []
    for i, name in enumerate(raw):
        base = name.strip() or f"ch{i + 1}"
        candidate, k = base, 2
        while candidate in out:
            candidate, k = f"{base}_{k}", k + 1
        out.append(candidate)
    return out




# ====================================================================== ERD
_ERD_SIGNATURE = "ERDFILEV2.00"
_ERD_PER_CHANNEL = ("UNITSNAM", "SHORTNAM", "LONGNAME")
# Keywords write_erd derives from the data; header copies of them are not written.
_ERD_DERIVED = frozenset({"TITLE", "SHORTNAM", "LONGNAME", "UNITSNAM", "XUNITS", "XSTART", "END"})
_ERD_KEYWORD = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,7}")
# LTPP files carry 1, 5 and -1 in fields 4, 5 and 7; they are written alike
# for readers that expect them, and ignored on reading.
_ERD_LAYOUT_FIELDS_4_5_7 = (1, 5, -1)


@dataclass(frozen=True)
class _ErdLayout:
    nchan: int
    npts: int
    dx: float  # XUNITS
    fields: tuple[str, ...]


def _layout_int(path: Path, fields: list[str], k: int, what: str, minimum: int) -> int:
    v = _parse_number(fields[k])
    if v is None or v != int(v) or v < minimum:
        raise _file_error(
            path, 2, f"layout field {k + 1} ({what}): expected an integer >= {minimum}, got {fields[k]!r}"
        )
    return int(v)


def _parse_erd_layout(path: Path, line: str) -> _ErdLayout:
    fields = [f for f in _SEPARATORS.split(line.strip()) if f]
    if len(fields) < 6:
        raise _file_error(
            path, 2,
            f"expected the layout line 'NCHAN, NPTS, -1, 1, 5, DX, -1,' (at least 6 numbers), got {line.strip()!r}",
        )
    nchan = _layout_int(path, fields, 0, "number of channels", 1)
    npts = _layout_int(path, fields, 1, "samples per channel", 2)
    x_column = _parse_number(fields[2])
    if x_column is None:
        raise _file_error(path, 2, f"layout field 3: expected -1, got {fields[2]!r}")
    if x_column != -1:
        raise _file_error(
            path, 2,
            f"layout field 3 is {fields[2]}: files storing X as a column are not supported "
            "(expected -1: X computed from the start and the interval)",
        )
    dx = _parse_number(fields[5])
    if dx is None or not dx > 0:
        raise _file_error(path, 2, f"layout field 6 (sample interval): expected a positive number, got {fields[5]!r}")
    return _ErdLayout(nchan, npts, dx, tuple(fields))


def _split_erd_keyword(line: str) -> tuple[str, str]:
    """(keyword, rest of the line with the value or the per-channel fields)."""
    head = line[:8]
    if len(head) == 8 and not any(c.isspace() for c in head):
        return head, line[8:]
    keyword = line.split(None, 1)[0]
    if line.startswith(keyword) and not line[len(keyword):8].strip():
        return keyword, line[8:]
    return keyword, line.lstrip()[len(keyword):]


def _split_channel_fields(path: Path, line_no: int, keyword: str, raw: str, nchan: int) -> list[str]:
    """Per-channel values: 8-character fields as written, or separated by
    runs of spaces (wider LONGNAME fields), or by single spaces."""
    text = raw.rstrip()
    by_runs = re.split(r"\s{2,}", text.strip())
    if len(by_runs) == nchan:
        return by_runs
    if 8 * (nchan - 1) < len(text) <= 8 * nchan:  # the last field is not empty
        return [text[8 * i : 8 * i + 8].strip() for i in range(nchan)]
    by_spaces = text.split()
    if len(by_spaces) == nchan:
        return by_spaces
    raise _file_error(path, line_no, f"{keyword}: expected {nchan} values (one per channel), got {text.strip()!r}")


def _erd_header_lines(path: Path, lines: list[str]) -> tuple[list[tuple[int, str, str]], int]:
    """The keyword lines after the layout line as (line number, keyword,
    raw value), and the index of the first data line."""
    keywords = []
    for i in range(2, len(lines)):
        if not lines[i].strip():
            continue
        keyword, raw = _split_erd_keyword(lines[i])
        if keyword.upper() == "END":
            return keywords, i + 1
        keywords.append((i + 1, keyword.upper(), raw))
    raise _file_error(path, max(len(lines), 2), "expected an END line closing the header, reached the end of the file")


def _read_number_stream(path: Path, lines: list[str], start: int, count: int, expected: str) -> np.ndarray:
    """``count`` numbers from ``lines[start:]``, separated by whitespace and/or
    commas, in any line layout."""
    values = np.empty(count)
    n = 0
    for i in range(start, len(lines)):
        tokens = [t for t in _SEPARATORS.split(lines[i].strip()) if t]
        if not tokens:
            continue
        if n + len(tokens) > count:
            raise _file_error(path, i + 1, f"expected {expected}, found more values")
        for token in tokens:
            v = _parse_number(token)
            if v is None:
                raise _file_error(path, i + 1, f"expected a number, got {token!r}")
            values[n] = v
            n += 1
    if n < count:
        raise _file_error(path, max(len(lines), start), f"expected {expected}, the file ends after {n}")
    return values


def read_erd(path) -> ProfileSet:
    """An ERD file (text, X computed from a start and an interval).

    Elevations are converted from ``UNITSNAM`` (m, mm, in, ft) and distance
    from ``XUNITS`` (m, ft, km, mi) to m; both keywords are required.
    Distance starts at ``XSTART`` (in XUNITS) if given, else 0. Channel
    names come from ``LONGNAME``, else ``SHORTNAM``, else ``ch1``, ``ch2``,
    ... Other keywords go to ``header`` (repeated keywords joined by line
    breaks), with the layout line's fields under ``"_layout"``.
    """
    path = Path(path)
    lines = _read_lines(path)
    first = lines[0].strip() if lines else ""
    if not first.upper().startswith("ERDFILEV2"):
        raise _file_error(path, 1, f"expected the ERD signature {_ERD_SIGNATURE!r}, got {first!r}")
    if len(lines) < 2:
        raise _file_error(path, 2, "expected the layout line 'NCHAN, NPTS, -1, 1, 5, DX, -1,', the file ends")
    layout = _parse_erd_layout(path, lines[1])
    keywords, data_start = _erd_header_lines(path, lines)

    header = {"_layout": ",".join(layout.fields)}
    per_channel: dict[str, tuple[int, list[str]]] = {}
    x_scale = x_start = None
    for line_no, keyword, raw in keywords:
        if keyword in _ERD_PER_CHANNEL:
            per_channel[keyword] = (line_no, _split_channel_fields(path, line_no, keyword, raw, layout.nchan))
        elif keyword == "XUNITS":
            x_scale = _unit_scale(raw, distance=True)
            if x_scale is None:
                raise _file_error(path, line_no, f"XUNITS: unknown unit {raw.strip()!r}, expected one of {_known_units(True)}")
        elif keyword == "XSTART":
            x_start = _parse_number(raw)
            if x_start is None:
                raise _file_error(path, line_no, f"XSTART: expected a number, got {raw.strip()!r}")
        else:
            value = raw.strip()
            header[keyword] = f"{header[keyword]}\n{value}" if keyword in header else value

    end_line = data_start  # 1-based number of the END line
    if "UNITSNAM" not in per_channel:
        raise _file_error(path, end_line, "expected a UNITSNAM line before END: the elevation units are unknown")
    if x_scale is None:
        raise _file_error(path, end_line, "expected an XUNITS line before END: the distance units are unknown")
    units_line, units = per_channel["UNITSNAM"]
    scales = []
    for unit in units:
        scale = _unit_scale(unit, distance=False)
        if scale is None:
            raise _file_error(path, units_line, f"UNITSNAM: unknown unit {unit!r}, expected one of {_known_units(False)}")
        scales.append(scale)

    expected = f"{layout.npts} samples x {layout.nchan} channels = {layout.npts * layout.nchan} values"
    data = _read_number_stream(path, lines, data_start, layout.npts * layout.nchan, expected)
    data = data.reshape(layout.npts, layout.nchan) * np.array(scales)
    names_from = per_channel.get("LONGNAME") or per_channel.get("SHORTNAM")
    names = _unique_names(names_from[1] if names_from else [""] * layout.nchan)
    distance = ((x_start or 0.0) + layout.dx * np.arange(layout.npts)) * x_scale
    channels = {name: data[:, k] for k, name in enumerate(names)}
    return ProfileSet(distance, channels, header, name=path.stem)


def _erd_line(keyword: str, value: str) -> str:
    return f"{keyword:<8}{value}".rstrip()


def _erd_name_fields(names: Sequence[str]) -> tuple[str, str]:
    """(SHORTNAM, LONGNAME) values: names cut to 8-character fields, and full
    names in fields of at least 8 characters always ending in two spaces."""
    for name in names:
        if re.search(r"\s{2,}", name):
            raise ValueError(f"channel {name!r}: ERD name fields cannot hold runs of spaces")
    short = "".join(f"{n[:8]:<8}" for n in names)
    long = "".join(n.ljust(max(8, len(n) + 2)) for n in names)
    return short, long


def _erd_keyword_lines(header: Mapping[str, str]) -> list[str]:
    """The header's own keywords, one line per line of each value."""
    lines = []
    for key, value in header.items():
        if key.startswith("_") or key.upper() in _ERD_DERIVED:
            continue
        if not _ERD_KEYWORD.fullmatch(key):
            raise ValueError(
                f"header: key {key!r} cannot be an ERD keyword (1 to 8 letters, digits or _, starting with a letter)"
            )
        lines.extend(_erd_line(key.upper(), part) for part in value.split("\n"))
    return lines


def _erd_layout_line(nchan: int, npts: int, dx: float) -> str:
    f4, f5, f7 = _ERD_LAYOUT_FIELDS_4_5_7
    return f"{nchan:7d},{npts:7d},{-1:7d},{f4:7d},{f5:7d},{dx:13.12g},{f7:7d},"


def write_erd(path, profiles: ProfileSet, *, units: str = "mm", title: str | None = None) -> None:
    """Writes ``profiles`` as a text ERD file.

    ``units``: elevation units written (m, mm, in, ft); distance is always
    written in m (``XUNITS m``) from ``XSTART`` at the grid's spacing.
    ``title``: the TITLE line (default: the header's TITLE, else the name).
    The layout line is ``NCHAN, NPTS, -1, 1, 5, DX, -1,``: fields 4, 5 and
    7 are written as LTPP files have them and ignored by :func:`read_erd`.
    Channel names go to SHORTNAM (cut to 8 characters) and, complete, to
    LONGNAME; every other header keyword is written back. Values carry 10
    significant digits.
    """
    profiles = _as_profile_set(profiles)
    unit = _units.canonical(units)
    scale = _unit_scale(unit, distance=False)
    if scale is None:
        raise ValueError(f"units: unknown unit {units!r}, expected one of {_known_units(False)}")
    title = profiles.header.get("TITLE", profiles.name).split("\n")[0] if title is None else str(title)
    if "\n" in title or "\r" in title:
        raise ValueError("title: must be a single line")
    short, long = _erd_name_fields(profiles.names)
    lines = [
        _ERD_SIGNATURE,
        _erd_layout_line(len(profiles.channels), profiles.n, profiles.dx),
        _erd_line("TITLE", title),
        _erd_line("SHORTNAM", short),
        _erd_line("LONGNAME", long),
        _erd_line("UNITSNAM", f"{unit:<8}" * len(profiles.channels)),
        _erd_line("XUNITS", "m"),
        _erd_line("XSTART", f"{profiles.distance[0]:.12g}"),
        *_erd_keyword_lines(profiles.header),
        "",
        "END",
    ]
    data = np.column_stack(list(profiles.channels.values())) / scale
    with atomic_text(path) as fh:
        fh.write("\n".join(lines) + "\n")
        np.savetxt(fh, data, fmt=" %.10g", delimiter="")


# ====================================================================== CSV
_BRACKETED_UNIT = re.compile(r"(.*?)\s*(?:\[\s*([^\]]*?)\s*\]|\(\s*([^)]*?)\s*\))")
_SUFFIX_UNIT = re.compile(r"(.+)_([A-Za-z]+)")
_DISTANCE_NAMES = ("distance", "station", "x")


def _split_column_unit(cell: str) -> tuple[str, str | None, bool]:
    """(name, unit, whether the unit was bracketed) of a header cell;
    ``name_unit`` only counts when ``unit`` is a known unit."""
    m = _BRACKETED_UNIT.fullmatch(cell)
    if m:
        return m.group(1), m.group(2) if m.group(2) is not None else m.group(3), True
    m = _SUFFIX_UNIT.fullmatch(cell)
    if m and _unit_scale(m.group(2), distance=True) is not None:
        return m.group(1), m.group(2), False
    return cell, None, False


def _safe_name(name: str, k: int) -> str:
    return re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_") or f"ch{k + 1}"


def _csv_column_names(names: Sequence[str]) -> list[str]:
    """``<name>_m`` headers with names reduced to letters, digits and ``_``
    and made distinct from each other and from ``distance``."""
    taken = {"distance"}
    out = []
    for k, name in enumerate(names):
        base = candidate = _safe_name(name, k)
        i = 2
        while candidate.lower() in taken:
            candidate, i = f"{base}_{i}", i + 1
        taken.add(candidate.lower())
        out.append(f"{candidate}_m")
    return out


def write_csv(path, profiles: ProfileSet) -> None:
    """Writes ``distance_m,<channel>_m,...`` with a header line; channel names
    are reduced to letters, digits and ``_``. Distances carry 12 significant
    digits (they are large next to the step), elevations 10. The header
    keywords are not written."""
    profiles = _as_profile_set(profiles)
    columns = ["distance_m", *_csv_column_names(profiles.names)]
    data = np.column_stack([profiles.distance, *profiles.channels.values()])
    fmt = ["%.12g"] + ["%.10g"] * len(profiles.channels)
    with atomic_text(path) as fh:
        fh.write(",".join(columns) + "\n")
        np.savetxt(fh, data, fmt=fmt, delimiter=",")


@dataclass(frozen=True)
class _CsvTable:
    header: list[str]
    header_line: int
    rows: list[tuple[int, list[str]]]  # (line number, cells)


def _read_csv_table(path: Path) -> _CsvTable:
    text = "\n".join(_read_lines(path))
    reader = csv.reader(io.StringIO(text))
    header = None
    header_line = 0
    rows = []
    for row in reader:
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header, header_line = [c.strip() for c in row], reader.line_num
            continue
        while len(row) > len(header) and not row[-1].strip():
            row = row[:-1]  # trailing delimiters
        if len(row) != len(header):
            raise _file_error(
                path, reader.line_num,
                f"expected {len(header)} cells as in the header (line {header_line}), got {len(row)}",
            )
        rows.append((reader.line_num, row))
    if header is None:
        raise _file_error(path, 1, "expected a header line naming the columns, the file is empty")
    if len(rows) < 2:
        raise _file_error(path, header_line, "expected at least two data lines after the header")
    return _CsvTable(header, header_line, rows)


def _distance_column_index(path: Path, table: _CsvTable, names: list[str], distance_column) -> int:
    header = table.header
    if distance_column is None:
        for j, name in enumerate(names):
            if name.strip().lower().startswith(_DISTANCE_NAMES):
                return j
        raise _file_error(
            path, table.header_line,
            f"expected a distance column (named distance*, station* or x*) in {header}; pass distance_column=",
        )
    if isinstance(distance_column, int) and not isinstance(distance_column, bool):
        if not 0 <= distance_column < len(header):
            raise ValueError(f"distance_column: column {distance_column} not in {len(header)} columns")
        return distance_column
    for j, (cell, name) in enumerate(zip(header, names)):
        if distance_column in (cell, name):
            return j
    raise _file_error(path, table.header_line, f"distance_column: no column {distance_column!r} in {header}")


def _column_scale(path: Path, line_no: int, cell: str, unit: str | None, units, *, distance: bool) -> float:
    if isinstance(units, Mapping):
        name = _split_column_unit(cell)[0]
        unit = units.get(cell, units.get(name, unit))
    elif unit is None and units is not None:
        unit = units
    known = _known_units(distance)
    if unit is None:
        raise _file_error(
            path, line_no,
            f"column {cell!r}: no unit; write it as name_m, name [m] or name (m) with a unit of {known}, or pass units=",
        )
    scale = _unit_scale(unit, distance=distance)
    if scale is None:
        raise _file_error(path, line_no, f"column {cell!r}: unknown unit {unit!r}, expected one of {known}")
    return scale


def _csv_column_values(path: Path, table: _CsvTable, j: int) -> np.ndarray:
    values = np.empty(len(table.rows))
    for k, (line_no, row) in enumerate(table.rows):
        v = _parse_number(row[j])
        if v is None:
            raise _file_error(path, line_no, f"column {table.header[j]!r}: expected a number, got {row[j]!r}")
        values[k] = v
    return values


def read_csv(path, *, distance_column: str | int | None = None, units: str | Mapping[str, str] | None = None) -> ProfileSet:
    """A CSV file with a header line naming each column and its unit.

    Header cells are ``name_unit``, ``name [unit]`` or ``name (unit)`` with
    a unit of m, mm, in or ft (the distance column also km, mi).
    ``distance_column``: header cell, name or 0-based index; by default the
    first column named ``distance*``, ``station*`` or ``x*``. Every other
    column whose first value is a number becomes a channel named by its
    header name; text columns are skipped. ``units``: the unit of columns
    whose header names none, or a mapping from header cell or name to unit
    (overriding the header). Distances must be uniformly spaced; they are
    snapped to the exact grid through the first and last (removing the
    rounding of printed values). Blank lines and lines starting with ``#``
    are skipped.
    """
    path = Path(path)
    table = _read_csv_table(path)
    split = [_split_column_unit(cell) for cell in table.header]
    names = [name for name, _, _ in split]
    j_d = _distance_column_index(path, table, names, distance_column)
    first_row = table.rows[0][1]
    numeric = [j for j in range(len(table.header)) if j != j_d and _parse_number(first_row[j]) is not None]
    if not numeric:
        raise _file_error(path, table.header_line, f"expected numeric channel columns besides {table.header[j_d]!r}")

    scale = _column_scale(path, table.header_line, table.header[j_d], split[j_d][1], units, distance=True)
    d = _csv_column_values(path, table, j_d) * scale
    problem = _grid_problem(d)
    if problem is not None:
        raise _file_error(path, table.rows[problem[0]][0], f"column {table.header[j_d]!r}: {problem[1]}")
    channels = {}
    for j, name in zip(numeric, _unique_names([names[j] for j in numeric])):
        scale = _column_scale(path, table.header_line, table.header[j], split[j][1], units, distance=False)
        channels[name] = _csv_column_values(path, table, j) * scale
    return ProfileSet(_uniform_grid(d), channels, {}, name=path.stem)


# ================================================================== OpenCRG
_CRG_FIELD = 10  # characters per LRFI value
_CRG_PER_LINE = 8  # LRFI values per 80-character line
_CRG_DECIMALS = 6  # for |z| < 10 m; fewer for larger values
_CRG_LIMIT = 1e6  # m; larger values do not fit 10 characters
_CRG_SEPARATOR = "$" * 72
# write_crg records the channels in $CT comment lines so crg_tracks can find
# them again; other CRG readers see an ordinary comment.
_CRG_TRACK_LINE = re.compile(r"rpms track v=(\S+) name=(\".*\")")
_CRG_FORMATS = {"R": (10, 8), "D": (20, 4)}  # #:?RFI and #:?DFI: field width, values per line


def _crg_v_grid(width: float, dv: float) -> np.ndarray:
    steps = width / dv
    nv = round(steps) + 1
    if nv < 2 or abs(nv - 1 - steps) > 1e-6:
        raise ValueError(f"dv: {dv} m does not divide the width {width} m into whole steps")
    return np.linspace(-width / 2, width / 2, nv)


def _crg_track_positions(profiles: ProfileSet, track_positions, width: float, dv: float) -> np.ndarray:
    n = len(profiles.channels)
    if track_positions is None:
        if n > 2:
            raise ValueError(f"track_positions: required for {n} channels (defaults exist for one or two)")
        track_positions = (0.0,) if n == 1 else (0.75, -0.75)
    p = _validation.vector("track_positions", track_positions)
    if p.size != n:
        raise ValueError(f"track_positions: {p.size} positions for {n} channels")
    half = width / 2
    outside = np.flatnonzero(np.abs(p) > half * (1 + 1e-12))
    if outside.size:
        raise ValueError(f"track_positions: {p[outside[0]]} m lies outside the road (v from {-half} to {half} m)")
    if n > 1:
        if np.any(np.diff(np.sort(p)) <= 1e-9 * width):
            raise ValueError(f"track_positions: positions must be distinct, got {p.tolist()}")
        # Off a grid line the file's surface would not pass through the track.
        k = (p + half) / dv
        off = np.flatnonzero(np.abs(k - np.round(k)) > 1e-6)
        if off.size:
            raise ValueError(
                f"track_positions: {p[off[0]]} m is not on the lateral grid ({-half} m + k * {dv} m); "
                "choose dv so that every track lies on a grid line"
            )
    return p


def _crg_weights(positions: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Channel indices ``lo``, ``hi`` and weight ``t`` such that the surface
    at ``v`` is ``(1 - t) z[lo] + t z[hi]``: linear between neighbouring
    tracks, constant beyond the outermost."""
    order = np.argsort(positions)
    p = positions[order]
    if p.size == 1:
        zero = np.zeros(v.size, dtype=int)
        return zero, zero, np.zeros(v.size)
    j = np.clip(np.searchsorted(p, v, side="right") - 1, 0, p.size - 2)
    t = np.clip((v - p[j]) / (p[j + 1] - p[j]), 0.0, 1.0)
    return order[j], order[j + 1], t


def _crg_check_range(profiles: ProfileSet) -> None:
    for name, z in profiles.channels.items():
        k = int(np.argmax(np.abs(z)))
        if abs(z[k]) >= _CRG_LIMIT:
            raise ValueError(
                f"channel {name!r}: elevation {z[k]} m at {profiles.distance[k]} m does not fit a "
                f"10-character CRG field (|z| < {_CRG_LIMIT:g} m)"
            )


def _crg_field(value: float) -> str:
    """``value`` in 10 characters with a leading space, as many decimals as fit."""
    for decimals in range(_CRG_DECIMALS, -1, -1):
        text = f"{value:.{decimals}f}"
        if len(text) < _CRG_FIELD:
            return text.rjust(_CRG_FIELD)
    raise ValueError(f"{value} m does not fit a 10-character CRG field")


def _crg_record_format(nv: int) -> str:
    """A %-format for one record of ``nv`` values below 10 m in magnitude."""
    lines = [min(_CRG_PER_LINE, nv - i) for i in range(0, nv, _CRG_PER_LINE)]
    return "".join("%10.6f" * k + "\n" for k in lines)


def _crg_record(values: np.ndarray, fast_format: str) -> str:
    """One cross section: lines of up to 8 fields, starting on a new line."""
    if np.max(np.abs(values)) < 9.9999:  # the usual case, all at full precision
        return fast_format % tuple(values.tolist())
    fields = [_crg_field(x) for x in values.tolist()]
    return "".join(
        "".join(fields[i : i + _CRG_PER_LINE]) + "\n" for i in range(0, len(fields), _CRG_PER_LINE)
    )


def _crg_comment_lines(profiles: ProfileSet, comment: str | None, positions: np.ndarray) -> list[str]:
    if comment is None:
        comment = profiles.header.get("COMMENT") or profiles.header.get("TITLE") or profiles.name
    lines = str(comment).splitlines()
    for line in lines:
        if line.lstrip().startswith("$") or _CRG_TRACK_LINE.fullmatch(line.strip()):
            raise ValueError(f"comment: line {line!r} would be read as CRG structure")
    lines += [
        f"rpms track v={v:+.6f} name={json.dumps(name)}" for name, v in zip(profiles.names, positions)
    ]
    return lines


def _crg_header(profiles: ProfileSet, width: float, dv: float, nv: int, comments: list[str]) -> str:
    u0, du = profiles.distance[0], profiles.dx
    lines = [
        "$CT",
        *comments,
        "$",
        "$ROAD_CRG",
        f"REFERENCE_LINE_START_U   = {u0:.12g}",
        f"REFERENCE_LINE_END_U     = {profiles.distance[-1]:.12g}",
        f"REFERENCE_LINE_INCREMENT = {du:.12g}",
        f"LONG_SECTION_V_RIGHT     = {-width / 2:.12g}",
        f"LONG_SECTION_V_LEFT      = {width / 2:.12g}",
        f"LONG_SECTION_V_INCREMENT = {dv:.12g}",
        "$",
        "$KD_DEFINITION",
        "#:LRFI",
        f"U:reference line u,m,{u0:.12g},{du:.12g}",
        *(f"D:long section {k + 1},m" for k in range(nv)),
        "$",
        _CRG_SEPARATOR,
    ]
    return "\n".join(lines) + "\n"


def write_crg(
    path,
    profiles: ProfileSet,
    *,
    width: float = 3.0,
    track_positions: Sequence[float] | None = None,
    dv: float = 0.05,
    comment: str | None = None,
) -> None:
    """Writes a straight road as an ASCII OpenCRG file (``#:LRFI``).

    The grid runs along the distance grid of ``profiles`` (u, m) and across
    ``width`` (m) from v = -width/2 (right) to +width/2 (left) in steps of
    ``dv`` (m), which must divide the width. One channel is that elevation
    across the whole width. With several, channel k is the elevation at
    lateral position ``track_positions[k]`` (m, left positive; default
    (+0.75, -0.75) for two channels, required for more), linear in v
    between neighbouring tracks and constant outside them. The positions
    must be distinct, inside the width and, for two or more channels, on
    the v grid, so that the file reproduces every track exactly.

    Values are written in 10-character fields, 8 to a line, with 6
    decimals below 10 m and fewer above (|z| must stay below 1e6 m).
    ``comment`` (text, default: the header's COMMENT or TITLE, else the
    name) goes to the ``$CT`` block, followed by one ``rpms track`` line
    per channel that :func:`crg_tracks` reads back.
    """
    profiles = _as_profile_set(profiles)
    width = _validation.positive("width", width)
    dv = _validation.positive("dv", dv)
    v = _crg_v_grid(width, dv)
    positions = _crg_track_positions(profiles, track_positions, width, dv)
    _crg_check_range(profiles)
    header = _crg_header(profiles, width, dv, v.size, _crg_comment_lines(profiles, comment, positions))
    lo, hi, t = _crg_weights(positions, v)
    z = np.column_stack(list(profiles.channels.values()))
    fast_format = _crg_record_format(v.size)
    with atomic_text(path) as fh:
        fh.write(header)
        for start in range(0, profiles.n, 4096):
            block = z[start : start + 4096]
            surface = block[:, lo] * (1.0 - t) + block[:, hi] * t
            fh.writelines(_crg_record(row, fast_format) for row in surface)


@dataclass
class _CrgHeader:
    road: dict[str, tuple[int, str]] = field(default_factory=dict)  # KEY -> (line, value)
    format: tuple[int, str] | None = None  # (line, code)
    u_line: tuple[int, str] | None = None
    columns: list[tuple[int, str]] = field(default_factory=list)  # (line, D: body)
    comments: list[str] = field(default_factory=list)
    tracks: list[tuple[str, float]] = field(default_factory=list)
    data_start: int = 0  # index of the first data line


@dataclass(frozen=True)
class _CrgGrid:
    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    comments: list[str]
    tracks: list[tuple[str, float]]


def _crg_section(path: Path, line_no: int, tag: str) -> str | None:
    tag = tag.split("!", 1)[0].strip().upper()
    if tag == "$":
        return None
    if tag.startswith("$ROAD_CRG_FILE"):
        raise _file_error(path, line_no, "$ROAD_CRG_FILE: CRG files that include other files are not supported")
    for prefix, section in (("$ROAD_CRG_", "other"), ("$ROAD_CRG", "road"), ("$CT", "comment"), ("$KD_DEFINITION", "kd")):
        if tag.startswith(prefix):
            return section
    return "other"


def _crg_comment(head: _CrgHeader, line: str) -> None:
    m = _CRG_TRACK_LINE.fullmatch(line.strip())
    if m:
        v = _parse_number(m.group(1))
        if v is not None:
            head.tracks.append((json.loads(m.group(2)), v))
            return
    if line.strip():
        head.comments.append(line.rstrip())


def _crg_header_lines(path: Path, lines: list[str]) -> _CrgHeader:
    head = _CrgHeader()
    section = None
    for i, line in enumerate(lines):
        line_no, stripped = i + 1, line.strip()
        if stripped.startswith("$$$$"):
            head.data_start = i + 1
            return head
        if section == "comment" and not stripped.startswith("$"):
            _crg_comment(head, line)
            continue
        if not stripped or stripped.startswith("*"):
            continue
        if stripped.startswith("$"):
            section = _crg_section(path, line_no, stripped)
            continue
        body = stripped.split("!", 1)[0].strip()
        if not body:
            continue
        if section == "road":
            key, sep, value = body.partition("=")
            if not sep:
                raise _file_error(path, line_no, f"expected KEY = value in $ROAD_CRG, got {body!r}")
            head.road[key.strip().upper()] = (line_no, value.strip())
        elif section == "kd":
            kind = body[:2].upper()
            if kind == "#:":
                head.format = (line_no, body[2:].strip().upper())
            elif kind == "U:":
                head.u_line = (line_no, body[2:])
            elif kind == "D:":
                head.columns.append((line_no, body[2:]))
    raise _file_error(path, max(len(lines), 1), "expected a '$$$$' line ending the header, reached the end of the file")


def _crg_road_number(path: Path, head: _CrgHeader, key: str) -> float | None:
    if key not in head.road:
        return None
    line_no, text = head.road[key]
    v = _parse_number(text.split()[0] if text.split() else "")
    if v is None:
        raise _file_error(path, line_no, f"{key}: expected a number, got {text!r}")
    return v


def _crg_u_axis(path: Path, head: _CrgHeader) -> tuple[float, float]:
    """(first u, increment), m, from $ROAD_CRG and the U: line, which must agree."""
    start = _crg_road_number(path, head, "REFERENCE_LINE_START_U")
    inc = _crg_road_number(path, head, "REFERENCE_LINE_INCREMENT")
    inc_line = head.road.get("REFERENCE_LINE_INCREMENT", (head.data_start, ""))[0]
    if head.u_line is not None:
        line_no, body = head.u_line
        parts = [p.strip() for p in body.split(",")]
        if len(parts) >= 4:
            u_start, u_inc = _parse_number(parts[2]), _parse_number(parts[3])
            if u_start is None or u_inc is None:
                raise _file_error(path, line_no, f"U: expected 'name,unit,start,increment', got {body.strip()!r}")
            for label, given, own in (("start", start, u_start), ("increment", inc, u_inc)):
                if given is not None and abs(given - own) > 1e-9 * max(1.0, abs(own)):
                    raise _file_error(path, line_no, f"U: {label} {own} disagrees with $ROAD_CRG ({given})")
            start, inc, inc_line = u_start, u_inc, line_no
    # The OpenCRG defaults.
    start = 0.0 if start is None else start
    inc = 0.01 if inc is None else inc
    if not inc > 0:
        raise _file_error(path, inc_line, f"u increment must be positive, got {inc}")
    return start, inc


def _crg_long_section(path: Path, line_no: int, body: str) -> tuple[float, bool] | None:
    """(number or v position, whether a position) of a ``D:`` line that is a
    long section; None for channels that do not change the elevation."""
    lower = body.lower()
    if "long section" not in lower:
        if "reference line" in lower and any(w in lower for w in ("slope", "banking", " x", " y", " u")):
            raise _file_error(
                path, line_no,
                f"D:{body.strip()}: reference line slope, banking and x/y/u channels are not supported",
            )
        return None  # heading (phi) and other channels only place the road in x, y
    rest = body[lower.index("long section") + len("long section"):]
    by_position = "at v" in rest.lower()
    if by_position:
        rest = rest.split("=", 1)[1] if "=" in rest else ""
    number_text, _, unit = rest.partition(",")
    number = _parse_number(number_text)
    if number is None:
        raise _file_error(path, line_no, f"D:{body.strip()}: expected a long section number or 'at v = position'")
    if unit.strip().lower() != "m":
        raise _file_error(path, line_no, f"D:{body.strip()}: long section unit must be m, got {unit.strip()!r}")
    return number, by_position


def _crg_v_axis(path: Path, head: _CrgHeader) -> tuple[np.ndarray, np.ndarray]:
    """(v, m, ascending; data column of each v)."""
    sections = []
    for column, (line_no, body) in enumerate(head.columns):
        found = _crg_long_section(path, line_no, body)
        if found is not None:
            sections.append((found[0], found[1], column, line_no))
    first_line = head.columns[0][0] if head.columns else head.data_start
    if len(sections) < 2:
        raise _file_error(path, first_line, f"expected at least two 'D:long section' channels, got {len(sections)}")
    if len({s[1] for s in sections}) > 1:
        raise _file_error(path, first_line, "long sections mix numbers and 'at v =' positions")
    sections.sort()
    columns = np.array([s[2] for s in sections])
    if sections[0][1]:
        v = np.array([s[0] for s in sections])
        if np.any(np.diff(v) <= 0):
            raise _file_error(path, first_line, "two long sections share one v position")
        return v, columns
    numbers = [s[0] for s in sections]
    if numbers != list(range(1, len(numbers) + 1)):
        raise _file_error(path, first_line, "long section numbers must run 1, 2, 3, ...")
    right = _crg_road_number(path, head, "LONG_SECTION_V_RIGHT")
    inc = _crg_road_number(path, head, "LONG_SECTION_V_INCREMENT")
    right = 0.0 if right is None else right  # the OpenCRG defaults
    inc = 0.01 if inc is None else inc
    if not inc > 0:
        raise _file_error(path, head.road["LONG_SECTION_V_INCREMENT"][0], f"LONG_SECTION_V_INCREMENT must be positive, got {inc}")
    v = right + inc * np.arange(len(numbers))
    left = _crg_road_number(path, head, "LONG_SECTION_V_LEFT")
    if left is not None and abs(left - v[-1]) > 1e-6 * max(1.0, abs(left)):
        raise _file_error(
            path, head.road["LONG_SECTION_V_LEFT"][0],
            f"LONG_SECTION_V_LEFT = {left} but {len(numbers)} long sections from {right} m by {inc} m end at {v[-1]:.9g} m",
        )
    return v, columns


def _crg_value(token: str) -> float | None:
    """A data value; OpenCRG marks a missing value (NaN) with asterisks."""
    token = token.strip()
    if token.startswith("*") or token.lower() == "nan":
        return math.nan
    return _parse_number(token)


_PLAIN_FIELDS = re.compile(r"[0-9 +\-.eE]*")


def _crg_fixed_records_fast(data: list[tuple[int, str]], nch: int, width: int, per_line: int) -> np.ndarray | None:
    """:func:`_crg_fixed_records` for the usual file of plain numbers, parsed
    by numpy; None when anything needs the careful path (missing-value
    marks, malformed fields, incomplete records)."""
    per_record = -(-nch // per_line)
    if len(data) % per_record:
        return None
    text = "".join(t[: per_line * width].ljust(per_line * width) for _, t in data)
    # Only characters of plain numbers, so numpy's lenient parser cannot
    # accept what _parse_number refuses (nan, inf, 1_000).
    if not _PLAIN_FIELDS.fullmatch(text):
        return None
    cells = np.frombuffer(text.encode("ascii"), dtype=f"S{width}").reshape(-1, per_record * per_line)
    if cells[:, nch:].size and np.any(np.char.strip(cells[:, nch:]) != b""):
        return None
    try:
        return cells[:, :nch].astype(float)
    except ValueError:
        return None


def _crg_fixed_records(path: Path, data: list[tuple[int, str]], nch: int, width: int, per_line: int) -> np.ndarray:
    """Records of ``nch`` values in ``width``-character fields, ``per_line``
    to a line, each record starting on a new line."""
    fast = _crg_fixed_records_fast(data, nch, width, per_line)
    if fast is not None:
        return fast
    per_record = -(-nch // per_line)
    if len(data) % per_record:
        raise _file_error(
            path, data[-1][0],
            f"incomplete record: each record is {per_record} lines of up to {per_line} values ({nch} in all)",
        )
    out = np.empty((len(data) // per_record, nch))
    for r in range(out.shape[0]):
        for k in range(per_record):
            line_no, text = data[r * per_record + k]
            count = min(per_line, nch - k * per_line)
            for f in range(count):
                cell = text[f * width : (f + 1) * width]
                value = _crg_value(cell)
                if value is None:
                    raise _file_error(
                        path, line_no,
                        f"expected a number in columns {f * width + 1}-{(f + 1) * width}, got {cell!r}",
                    )
                out[r, k * per_line + f] = value
            extra = text[count * width : per_line * width]
            if extra.strip():
                raise _file_error(path, line_no, f"expected {count} values on this line, found more: {extra.strip()!r}")
    return out


def _crg_stream_records(path: Path, data: list[tuple[int, str]], nch: int) -> np.ndarray:
    """Whitespace-separated values, read as a stream of records of ``nch``."""
    values = []
    for line_no, text in data:
        for token in text.split():
            value = _crg_value(token)
            if value is None:
                raise _file_error(path, line_no, f"expected a number, got {token!r}")
            values.append(value)
    if len(values) % nch:
        raise _file_error(
            path, data[-1][0],
            f"expected whole records of {nch} values, got {len(values)} values ({len(values) % nch} left over)",
        )
    return np.array(values).reshape(-1, nch)


def _crg_records(path: Path, head: _CrgHeader, lines: list[str]) -> np.ndarray:
    data = [(i + 1, lines[i]) for i in range(head.data_start, len(lines)) if lines[i].strip()]
    if not data:
        raise _file_error(path, head.data_start, "expected data after the '$$$$' line, the file ends")
    nch = len(head.columns)
    if head.format is None:
        return _crg_stream_records(path, data, nch)
    line_no, code = head.format
    if len(code) < 3 or code[1] not in _CRG_FORMATS or code[2] not in "FB":
        raise _file_error(path, line_no, f"#:{code}: unknown data format, expected e.g. LRFI")
    if code[2] == "B":
        raise _file_error(path, line_no, f"#:{code}: binary CRG data is not supported, only formatted text (LRFI, LDFI)")
    width, per_line = _CRG_FORMATS[code[1]]
    try:
        return _crg_fixed_records(path, data, nch, width, per_line)
    except ValueError as fixed_error:
        # Some writers separate values by spaces instead of fixed fields.
        try:
            return _crg_stream_records(path, data, nch)
        except ValueError:
            raise fixed_error from None


def _parse_crg(path) -> _CrgGrid:
    path = Path(path)
    lines = _read_lines(path)
    head = _crg_header_lines(path, lines)
    u0, du = _crg_u_axis(path, head)
    v, columns = _crg_v_axis(path, head)
    records = _crg_records(path, head, lines)
    u = u0 + du * np.arange(records.shape[0])
    end = _crg_road_number(path, head, "REFERENCE_LINE_END_U")
    if end is not None and abs(end - u[-1]) > 0.5 * du:
        raise _file_error(
            path, head.road["REFERENCE_LINE_END_U"][0],
            f"REFERENCE_LINE_END_U = {end} but the data holds {u.size} cross sections from {u0} m by {du} m, "
            f"ending at {u[-1]:.9g} m",
        )
    return _CrgGrid(u, v, records[:, columns], head.comments, head.tracks)


def read_crg(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An ASCII OpenCRG file as ``(u, v, z)``: distances along the reference
    line ``u`` (m, shape (nu,)), lateral positions ``v`` (m, left positive,
    ascending, shape (nv,)) and elevations ``z`` (m, shape (nu, nv); NaN
    where the file marks a value missing).

    Reads :func:`write_crg` files and tolerates case-insensitive keys,
    ``*`` comment lines, ``!`` comments, LDFI fields, whitespace-separated
    values and ``D:long section at v = ...`` positions. Binary files,
    included files and reference line slope or banking channels are
    refused; a heading (phi) channel is ignored, since it only places the
    road in x and y, and so are ``$ROAD_CRG_MODS`` modifiers.
    """
    grid = _parse_crg(path)
    return grid.u, grid.v, grid.z


def _interpolate_v(v: np.ndarray, z: np.ndarray, position: float) -> np.ndarray:
    j = int(np.clip(np.searchsorted(v, position, side="right") - 1, 0, v.size - 2))
    t = (position - v[j]) / (v[j + 1] - v[j])
    # On a grid line take the column itself, so a missing neighbour cannot leak in.
    if t <= 1e-9:
        return z[:, j].copy()
    if t >= 1 - 1e-9:
        return z[:, j + 1].copy()
    return (1.0 - t) * z[:, j] + t * z[:, j + 1]


def crg_tracks(path, positions: Sequence[float] | Mapping[str, float] | None = None) -> ProfileSet:
    """Elevations of an OpenCRG file along lines of constant v, linear in v
    between long sections, as a :class:`ProfileSet` over u.

    ``positions``: lateral positions (m, left positive) as a sequence
    (channels named ``v+0.750`` ...) or a mapping name -> position; by
    default the tracks :func:`write_crg` recorded in the file.
    """
    path = Path(path)
    grid = _parse_crg(path)
    if positions is None:
        if not grid.tracks:
            raise ValueError(
                f"{path}: positions: the file records no tracks (no 'rpms track' comment lines); "
                "pass the lateral positions (m)"
            )
        named = grid.tracks
    elif isinstance(positions, Mapping):
        named = [(str(k), _validation.finite(f"positions[{k!r}]", x)) for k, x in positions.items()]
    else:
        values = _validation.vector("positions", positions)
        named = [(f"v{x:+.3f}", float(x)) for x in values]
    lo, hi = grid.v[0], grid.v[-1]
    channels = {}
    for name, x in named:
        if not lo - 1e-9 <= x <= hi + 1e-9:
            raise ValueError(f"positions: {name!r} at v = {x} m lies outside the grid ({lo} to {hi} m)")
        channels[name] = _interpolate_v(grid.v, grid.z, x)
    header = {"COMMENT": "\n".join(grid.comments)} if grid.comments else {}
    try:
        return ProfileSet(grid.u, channels, header, name=path.stem)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# ================================================================= dispatch
_READERS = {".erd": read_erd, ".csv": read_csv, ".crg": crg_tracks}
_WRITERS = {".erd": write_erd, ".csv": write_csv, ".crg": write_crg}


def _suffix(path, table: Mapping) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in table:
        raise ValueError(f"{path}: unknown file type {Path(path).suffix!r}; known suffixes are {', '.join(table)}")
    return suffix


def read_profile(path, **kw) -> ProfileSet:
    """Reads ``path`` by its suffix: ``.erd`` (:func:`read_erd`), ``.csv``
    (:func:`read_csv`) or ``.crg`` (:func:`crg_tracks`), any case; ``kw``
    go to that reader."""
    return _READERS[_suffix(path, _READERS)](path, **kw)


def write_profile(path, profiles: ProfileSet, **kw) -> None:
    """Writes ``profiles`` by the suffix of ``path``: ``.erd``
    (:func:`write_erd`), ``.csv`` (:func:`write_csv`) or ``.crg``
    (:func:`write_crg`), any case; ``kw`` go to that writer."""
    _WRITERS[_suffix(path, _WRITERS)](path, profiles, **kw)
