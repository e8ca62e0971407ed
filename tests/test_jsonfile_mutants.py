"""`lostmetric.jsonfile`: the exact message of each refusal (file, line and column, byte, key),
the size and depth limits at their bounds, and `require`'s type checks."""

from __future__ import annotations

import os

import pytest

import lostmetric.jsonfile as jsonfile
from lostmetric.errors import InputError
from lostmetric.jsonfile import parse_json, read_json, require, require_regular_file


def _message(text: str) -> str:
    with pytest.raises(InputError) as info:
        parse_json(text, "x.json")
    return str(info.value)


def test_a_syntax_error_names_line_then_column():
    assert _message('{\n  "a": 1,\n  }') == (
        "x.json: line 3 column 3: "
        "not valid JSON (Expecting property name enclosed in double quotes)"
    )
    assert _message("[1, 2") == "x.json: line 1 column 6: not valid JSON (Expecting ',' delimiter)"


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("[NaN]", "NaN is not a finite JSON number"),
        ('{"a": -Infinity}', "-Infinity is not a finite JSON number"),
        ("[Infinity]", "Infinity is not a finite JSON number"),
        ("[1e400]", "number '1e400' is out of the double range"),
        ("[-1e999]", "number '-1e999' is out of the double range"),
    ],
)
def test_numbers_must_be_finite(text, reason):
    assert _message(text) == f"x.json: not valid JSON ({reason})"


def test_an_integer_too_long_to_convert_is_refused_without_pythons_advice():
    """Python's message goes on with "; use sys.set_int_max_str_digits()": not for our users."""
    assert _message("9" * 5001) == (
        "x.json: not valid JSON (Exceeds the limit (4300 digits) for integer string conversion: "
        "value has 5001 digits)"
    )


def test_finite_large_numbers_are_kept():
    assert parse_json('{"a": [1e308, -1e308, 4.9e-324]}') == {"a": [1e308, -1e308, 4.9e-324]}


def test_depth_counts_every_level_of_objects_and_lists():
    limit = jsonfile.MAX_JSON_DEPTH
    mixed = '{"a": [' * (limit // 2) + "1" + "]}" * (limit // 2)
    assert parse_json(mixed) is not None  # exactly the limit
    deeper = '{"a": [' * (limit // 2) + "{}" + "]}" * (limit // 2)
    assert _message(deeper) == f"x.json: JSON nested deeper than {limit} levels"


def test_the_size_limit_is_inclusive(tmp_path, monkeypatch):
    monkeypatch.setattr(jsonfile, "MAX_JSON_BYTES", 10)
    exact = tmp_path / "exact.json"
    exact.write_text('{"a": 123}')  # 10 bytes
    assert read_json(exact) == {"a": 123}
    over = tmp_path / "over.json"
    over.write_text('{"a": 1234}')
    with pytest.raises(InputError) as info:
        read_json(over)
    assert str(info.value) == f"{over}: JSON file of 11 bytes is larger than the limit of 10"


def test_a_file_that_is_not_utf8_names_the_first_bad_byte(tmp_path):
    path = tmp_path / "g.json"
    path.write_bytes(b'{"a": "\xc3\x28"}')  # a 2-byte sequence broken at its second byte
    with pytest.raises(InputError) as info:
        read_json(path)
    assert str(info.value) == f"{path}: not a UTF-8 text file (byte 7)"


def test_a_leading_byte_order_mark_is_dropped(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b'\xef\xbb\xbf{"a": 1}')
    assert read_json(path) == {"a": 1}


def test_a_folder_a_fifo_and_a_missing_file_are_named(tmp_path):
    with pytest.raises(InputError) as info:
        read_json(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a folder, expected a file"
    with pytest.raises(InputError) as info:
        require_regular_file(tmp_path / "none.json")
    assert str(info.value) == f"{tmp_path / 'none.json'}: file not found"
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.json")
        with pytest.raises(InputError) as info:
            read_json(tmp_path / "pipe.json")
        assert str(info.value).endswith("pipe.json: not a regular file (a device, FIFO or socket)")


def test_require_refuses_a_bool_for_an_int_and_names_the_key():
    with pytest.raises(InputError) as info:
        require({"n_frames": True}, "n_frames", int, "run.json", "an integer")
    assert str(info.value) == "run.json: n_frames: n_frames must be an integer, got true"
    assert info.value.where == "n_frames"
    assert require({"flag": True}, "flag", (bool, int), "run.json", "a flag") is True
    assert require({"n": 3}, "n", int, "run.json", "an integer") == 3


def test_require_shows_the_wrong_value_cut_to_60_characters():
    with pytest.raises(InputError) as info:
        require({"name": "x" * 100}, "name", int, "d.json", "an integer")
    assert str(info.value) == f"d.json: name: name must be an integer, got {'x' * 60!r}"
    with pytest.raises(InputError) as info:
        require({"runs": [1, 2]}, "runs", str, "d.json", "a name")
    assert str(info.value) == "d.json: runs: runs must be a name, got [1, 2]"


def test_require_of_a_missing_key():
    assert require({}, "meta", dict, "run.json", "an object", optional=True) is None
    with pytest.raises(InputError) as info:
        require({}, "meta", dict, "run.json", "an object")
    assert str(info.value) == "run.json: missing key 'meta'"
