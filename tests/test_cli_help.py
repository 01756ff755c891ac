"""What a newcomer reads: rpms --version, help text on every option, an
example per command that parses, the model page agreeing with the model."""

import argparse
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rpms
from rpms.cli import EXAMPLES, build_parser

DOCS = Path(__file__).resolve().parents[1] / "docs" / "model.md"


def commands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_version_prints_the_package_version():
    proc = subprocess.run([sys.executable, "-m", "rpms.cli", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"rpms {rpms.__version__}"


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_option_of_every_command_has_help(name):
    for action in commands()[name]._actions:
        assert action.help and action.help.strip(), f"rpms {name} {action.option_strings or action.dest}: no help"


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_numeric_option_names_its_unit(name):
    units = r", (m|mm|km/h|N|s|Hz|m/km|fraction)\b"
    for action in commands()[name]._actions:
        if action.type is float:
            assert re.search(units, action.help), f"rpms {name} {action.option_strings}: no unit in {action.help!r}"


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_command_shows_an_example_that_parses(name):
    parser = commands()[name]
    assert name in EXAMPLES and f"rpms {name}" in parser.epilog
    for example in EXAMPLES[name]:
        argv = shlex.split(example, comments=True)
        assert argv[:2] == ["rpms", name]
        args = build_parser().parse_args(argv[1:])
        assert args.command == name


def test_model_page_gives_the_modal_check_the_model_meets():
    text = DOCS.read_text()
    m = re.search(r"natural\s+frequencies ([\d.]+), ([\d.]+), ([\d.]+) and ([\d.]+) Hz", text)
    assert m, "docs/model.md: no modal check"
    documented = np.array([float(v) for v in m.groups()])
    computed = rpms.HalfCar.paper().natural_frequencies().frequency_hz
    np.testing.assert_allclose(computed, documented, rtol=7e-4)
    for section in ("Half car", "Quarter car", "Full car", "Sensors", "measuring chain", "Metrics"):
        assert section in text


def test_the_package_exports_every_public_name_lazily():
    import importlib

    for name in rpms.__all__:
        assert getattr(rpms, name) is not None
    assert rpms.PhysicsWarning is importlib.import_module("rpms.vehicles.simulation").PhysicsWarning
    assert rpms.plotting.plot_psd  # a submodule after a bare import rpms
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        rpms.nonsense


def test_the_command_line_starts_without_the_analysis_stack():
    # The parser too: a refusal of bad input should not wait for the engine.
    heavy = ("pandas", "matplotlib", "scipy.signal", "rpms.study.paper", "rpms.study.engine")
    code = f"import sys, rpms.cli; rpms.cli.build_parser(); print(sorted(m for m in {heavy!r} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_a_function_named_as_its_module_stays_the_function():
    import rpms
    import rpms.metrics.roughness  # noqa: F401  (binds the submodule on the package)

    assert callable(rpms.iri) and rpms.iri.__module__ == "rpms.metrics.roughness"
