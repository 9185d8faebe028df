"""Shared validators and error messages: one line, naming the field and range."""

import math

import numpy as np
import pytest

from uvms.errors import ConfigError, FileFormatError, UVMSError
from uvms.validation import (
    check_nonnegative,
    check_positive,
    check_range,
    check_real,
    check_state,
    check_vector,
)


def test_config_error_message_names_field_and_range():
    err = ConfigError("controller.L", "out of range, got -1", "(0, 0.1] s")
    assert str(err) == "controller.L: out of range, got -1 (allowed: (0, 0.1] s)"
    assert err.field == "controller.L"
    assert isinstance(err, UVMSError) and isinstance(err, ValueError)
    assert "\n" not in str(err)


def test_file_format_error_has_line_number():
    err = FileFormatError("paper.fis", 12, "unknown term 'XL'")
    assert str(err) == "paper.fis:12: unknown term 'XL'"
    assert str(FileFormatError("x.fll", None, "empty")) == "x.fll: empty"


@pytest.mark.parametrize("bad", [math.nan, math.inf, "abc", None, True])
def test_check_real_rejects_non_numbers(bad):
    with pytest.raises(ConfigError, match=r"^m_v: must be"):
        check_real("m_v", bad)


def test_check_range_bounds_and_message():
    assert check_range("L", 0.001, 0.0, 0.1, low_open=True) == 0.001
    with pytest.raises(ConfigError, match=r"L: out of range, got 0 \(allowed: \(0, 0\.1\] s\)"):
        check_range("L", 0.0, 0.0, 0.1, low_open=True, unit="s")
    with pytest.raises(ConfigError, match=r"\[0, inf\)"):
        check_nonnegative("rho", -1)
    with pytest.raises(ConfigError, match=r"\(0, inf\) kg"):
        check_positive("m_v", -100.0, unit="kg")


def test_check_vector_shapes_and_entries():
    assert check_vector("E", [2, 2, 1, 1], 4) == (2.0, 2.0, 1.0, 1.0)
    with pytest.raises(ConfigError, match=r"E: must have 4 entries, got 3"):
        check_vector("E", [1, 2, 3], 4)
    with pytest.raises(ConfigError, match=r"E\[1\]: must be >= 0"):
        check_vector("E", [1, -2], nonnegative=True)
    with pytest.raises(ConfigError, match=r"E: must be a list"):
        check_vector("E", "1,2")


def test_check_state_shape_and_finiteness():
    out = check_state("q", [0, 1, 2, 3], 4)
    assert out.dtype == np.float64 and out.flags.c_contiguous
    with pytest.raises(ConfigError, match=r"q: must have shape \(4,\), got \(3,\)"):
        check_state("q", [0, 1, 2], 4)
    with pytest.raises(ConfigError, match=r"qd: must be finite"):
        check_state("qd", [0, np.nan, 0, 0], 4)
