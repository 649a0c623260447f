"""seegrasp's C++ exceptions arrive as Python classes a caller can tell apart."""

import math

import pytest

import seegrasp


def test_the_classes_subclass_the_builtin_exceptions_callers_already_catch():
    assert issubclass(seegrasp.Error, RuntimeError)
    assert issubclass(seegrasp.FileError, seegrasp.Error)
    assert issubclass(seegrasp.FileError, OSError)
    assert issubclass(seegrasp.FormatError, ValueError)
    assert issubclass(seegrasp.ConfigError, ValueError)
    assert not issubclass(seegrasp.FormatError, OSError)
    assert not issubclass(seegrasp.FileError, ValueError)
    assert not issubclass(seegrasp.ConfigError, seegrasp.FormatError)
    assert seegrasp.FileError.__module__ == "seegrasp"


def test_a_missing_file_is_a_file_error_naming_it(tmp_path):
    missing = tmp_path / "none.safetensors"
    with pytest.raises(seegrasp.FileError) as caught:
        seegrasp.Model.load(missing)
    assert str(missing) in str(caught.value)


def test_a_malformed_file_is_a_format_error_naming_it(tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{\"a\": 1}")
    with pytest.raises(seegrasp.FormatError) as caught:
        seegrasp.Model.load(bad)
    assert str(bad) in str(caught.value)


def test_a_bad_configuration_value_is_a_config_error_with_the_cpp_message():
    with pytest.raises(seegrasp.ConfigError) as caught:
        seegrasp.Model.random("quick", width_multiplier=math.inf)
    assert str(caught.value) == "architecture.width_multiplier = inf: expected a number in [1e-06, 4]"
    with pytest.raises(seegrasp.ConfigError, match="expected \"paper\" or \"quick\""):
        seegrasp.Model.random("huge")
