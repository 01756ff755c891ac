"""The shared argument checks: memory limits and estimates."""

import pytest

import rpms._validation as _checks


def test_memory_limit_parses_sizes_and_defaults_to_half_the_machine(monkeypatch):
    assert _checks.memory_limit_bytes("4GB") == 4e9
    assert _checks.memory_limit_bytes("512 MiB") == 512 * 2**20
    assert _checks.memory_limit_bytes(1e9) == 1e9
    monkeypatch.delenv(_checks.MEMORY_LIMIT_ENV, raising=False)
    phys = _checks.physical_memory_bytes()
    assert phys is not None and _checks.memory_limit_bytes() == phys // 2
    monkeypatch.setenv(_checks.MEMORY_LIMIT_ENV, "2GiB")
    assert _checks.memory_limit_bytes() == 2 * 2**30


@pytest.mark.parametrize("bad", ["lots", "4 parsecs", "-1GB", 0, -5.0])
def test_bad_memory_limits_name_the_parameter(bad):
    with pytest.raises(ValueError, match="^memory_limit: "):
        _checks.memory_limit_bytes(bad)


def test_check_memory_refuses_with_estimate_and_limit():
    _checks.check_memory("draws", 1e9, 2e9)  # within the limit: no error
    with pytest.raises(ValueError, match=r"^draws: needs about 6.82 TiB of memory, over the limit of 1.86 GiB"):
        _checks.check_memory("draws", 7.5e12, 2e9)


@pytest.mark.parametrize("value, low", [(True, 0), (2.0, 0), ("3", 0), (-1, 0), (0, 1), (49, 50)])
def test_count_refuses_what_is_not_a_whole_number_in_range(value, low):
    with pytest.raises(ValueError, match="^draws: must be "):
        _checks.count("draws", value, low)


def test_count_takes_python_and_numpy_integers():
    import numpy as np

    assert _checks.count("draws", np.int64(7), 1) == 7 and type(_checks.count("seed", 0)) is int
