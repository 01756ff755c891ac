"""CSV (``.csv``) road-profile files as a :class:`~rpms.io.profile_set.ProfileSet`:
a distance column and one column per channel, each header naming its unit
(parsed by :mod:`rpms.io.csv_columns`, the parser :meth:`rpms.Road.from_csv`
uses too).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from rpms.io.csv_columns import (CsvTable, column_scale, column_values, csv_column_names, distance_column_index,
                                 read_table, split_column_unit)
from rpms.io.files import atomic_text
from rpms.io.profile_set import ProfileSet, as_profile_set
from rpms.io.text import grid_problem, parse_number, uniform_grid, unique_names

__all__ = ["read_csv", "write_csv"]


def write_csv(path, profiles: ProfileSet) -> None:
    """Writes ``distance_m,<channel>_m,...`` with a header line; channel names
    are reduced to letters, digits and ``_``. Distances carry 12 significant
    digits (they are large next to the step), elevations 10. The header
    keywords are not written."""
    profiles = as_profile_set(profiles)
    columns = ["distance_m", *csv_column_names(profiles.names)]
    data = np.column_stack([profiles.distance, *profiles.channels.values()])
    fmt = ["%.12g"] + ["%.10g"] * len(profiles.channels)
    with atomic_text(path) as fh:
        fh.write(",".join(columns) + "\n")
        np.savetxt(fh, data, fmt=fmt, delimiter=",")


def _given_unit(units, cell: str, name: str, j: int) -> tuple[str | None, str]:
    """The unit ``units`` gives column ``j`` (header ``cell``, ``name``) and
    how to name that argument."""
    if isinstance(units, Mapping):
        for key in (cell, name, j):
            if key in units:
                return units[key], f"units[{key!r}]"
        return None, "units="
    # A single unit is for the columns whose header names none.
    return (units if split_column_unit(cell)[1] is None else None), "units"


def read_csv(path, *, distance_column: str | int | None = None, units: str | Mapping | None = None,
             delimiter: str = ",") -> ProfileSet:
    """A CSV file with a header line naming each column and its unit.

    Parameters
    ----------
    path : str or Path
    distance_column : str or int, optional
        Header cell, name or 0-based index of the distance column; by default
        the first column named ``distance*``, ``station*`` or ``x*``.
    units : str or mapping, optional
        The unit of columns whose header names none, or a mapping from
        header cell, name or 0-based index to unit. A unit given for a column
        whose header names another is refused (ValueError naming both).
    delimiter : str
        Between cells.

    Returns
    -------
    ProfileSet
        Every column other than the distance whose first value is a number,
        as a channel named by its header name (text columns are skipped),
        in m; distances (m) must be uniformly spaced, and are snapped to the
        exact grid through the first and last (removing the rounding of
        printed values).

    Header cells are ``name_unit``, ``name [unit]`` or ``name (unit)`` with
    a unit of m, mm, in or ft (the distance column also km, mi). Blank lines
    and lines starting with ``#`` are skipped.
    """
    table = read_table(Path(path), delimiter)
    names = [split_column_unit(cell)[0] for cell in table.header]
    j_d = distance_column_index(table, names, distance_column)
    first_row = table.rows[0][1]
    numeric = [j for j in range(len(table.header)) if j != j_d and parse_number(first_row[j]) is not None]
    if not numeric:
        raise table.error(table.header_line, f"expected numeric channel columns besides {table.header[j_d]!r}")
    d = _scaled(table, names, j_d, units, distance=True)
    problem = grid_problem(d)
    if problem is not None:
        raise table.error(table.rows[problem[0]][0], f"column {table.header[j_d]!r}: {problem[1]}")
    channels = {name: _scaled(table, names, j, units, distance=False)
                for j, name in zip(numeric, unique_names([names[j] for j in numeric]))}
    return ProfileSet(uniform_grid(d), channels, {}, name=table.path.stem)


def _scaled(table: CsvTable, names: list[str], j: int, units, *, distance: bool) -> np.ndarray:
    given, arg = _given_unit(units, table.header[j], names[j], j)
    return column_values(table, j) * column_scale(table, j, given, arg, distance=distance)
