"""The table-driven refusal tests' one runner.

Each ``tests/refusals/test_<area>.py`` holds a table of :class:`Case`
(a bad input through the API) and :class:`CliCase` (the same through the
command line) and runs them here (:func:`table_tests`). A case holds the input to exactly one
outcome: a named error (its type and the words the message must contain:
the parameter, the file, the hint) or a named warning, and never a
traceback, an abort, a hang, a silent result or a changed file.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from rpms.cli import main


@dataclass(frozen=True)
class Case:
    """A bad input through the API: ``call(tmp_path)`` must raise ``error``
    (or, with ``warning`` set and ``error`` None, warn with it) with every
    string of ``names`` in the message; the files of ``untouched`` (paths
    relative to ``tmp_path``, made by ``setup``) keep their bytes."""

    id: str
    call: Callable[[Path], object]
    names: Sequence[str]
    error: type[BaseException] | None = ValueError
    warning: type[Warning] | None = None
    setup: Callable[[Path], object] | None = None
    untouched: Sequence[str] = ()


@dataclass(frozen=True)
class CliCase:
    """A bad input through ``rpms``: ``argv(tmp_path)`` must exit with
    ``code`` (2: a refusal) and print every string of ``names`` on stderr,
    with no traceback; with ``code`` 0, ``names`` are warnings it printed."""

    id: str
    argv: Callable[[Path], list[str]]
    names: Sequence[str]
    code: int = 2
    setup: Callable[[Path], object] | None = None
    untouched: Sequence[str] = ()
    cwd: str | None = field(default=None)  #: a folder of tmp_path to run in (relative paths)


def snapshot(root: Path, paths: Sequence[str]) -> dict[str, object]:
    """Per path: the bytes' digest of a file, the sorted snapshot of a
    folder's files, or None when absent."""
    out: dict[str, object] = {}
    for rel in paths:
        p = root / rel
        if p.is_file():
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        elif p.is_dir():
            out[rel] = sorted((str(q.relative_to(p)), hashlib.sha256(q.read_bytes()).hexdigest() if q.is_file() else "/")
                              for q in p.rglob("*"))
        else:
            out[rel] = None
    return out


def _names_in(message: str, names: Sequence[str], case_id: str) -> None:
    missing = [n for n in names if n not in message]
    assert not missing, f"{case_id}: {missing} not in the message:\n{message}"


def run_case(case: Case, tmp_path: Path) -> None:
    if case.setup is not None:
        case.setup(tmp_path)
    before = snapshot(tmp_path, case.untouched)
    if case.error is not None:
        with pytest.raises(case.error) as info:
            case.call(tmp_path)
        _names_in(str(info.value), case.names, case.id)
    else:
        assert case.warning is not None, f"{case.id}: a case expects an error or a warning"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            case.call(tmp_path)
        hits = [str(w.message) for w in caught if issubclass(w.category, case.warning)]
        assert hits, f"{case.id}: no {case.warning.__name__} (got {[str(w.message) for w in caught]})"
        _names_in("\n".join(hits), case.names, case.id)
    assert snapshot(tmp_path, case.untouched) == before, f"{case.id}: a file changed"


def run_cli_case(case: CliCase, tmp_path: Path, capsys, monkeypatch) -> None:
    if case.setup is not None:
        case.setup(tmp_path)
    if case.cwd is not None:
        monkeypatch.chdir(tmp_path / case.cwd)
    before = snapshot(tmp_path, case.untouched)
    capsys.readouterr()
    code = main(case.argv(tmp_path) + _quiet(case.argv(tmp_path)))
    err = capsys.readouterr().err
    assert code == case.code, f"{case.id}: exit {code}, expected {case.code}; stderr:\n{err}"
    assert "Traceback" not in err, f"{case.id}: a traceback:\n{err}"
    _names_in(err, case.names, case.id)
    assert snapshot(tmp_path, case.untouched) == before, f"{case.id}: a file changed"


def _quiet(argv: list[str]) -> list[str]:
    """``--no-progress`` for the commands that take it and were not given it."""
    takes = {"paper", "study", "certify"}
    return ["--no-progress"] if argv and argv[0] in takes and "--no-progress" not in argv else []


def ids(cases) -> list[str]:
    return [c.id for c in cases]


def table_tests(cases: Sequence[Case], cli: Sequence[CliCase]):
    """The two tests of a refusal table, one per case: a module binds them
    as ``test_api, test_cli = table_tests(CASES, CLI)``."""

    @pytest.mark.parametrize("case", cases, ids=ids(cases))
    def test_api(case, tmp_path):
        run_case(case, tmp_path)

    @pytest.mark.parametrize("case", cli, ids=ids(cli))
    def test_cli(case, tmp_path, capsys, monkeypatch):
        run_cli_case(case, tmp_path, capsys, monkeypatch)

    return test_api, test_cli
