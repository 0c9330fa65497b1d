"""Format files: the built-in ones load, and every unknown or bad entry is named in the error."""

from __future__ import annotations

import math

import pytest

from shipid.errors import InputError
from shipid.io import BUILTIN_FORMATS, load_format, parse_format
from support import format_dict, toml_text, write_format


@pytest.mark.parametrize("name", BUILTIN_FORMATS)
def test_builtin_formats_load(name):
    fmt = load_format(name)
    assert fmt.velocities == "earth"
    assert fmt.rudder_sign == "physical" and fmt.rudder_positive == "port"
    assert "delta_c" not in fmt.columns and fmt.units["n"] in ("rpm", "rps")


def test_hsva_is_model_scale_and_marin_is_rebuilt():
    hsva, marin = load_format("hsva"), load_format("marin")
    assert hsva.froude_factor == 45.7 and hsva.delimiter is None and hsva.encoding == "cp1252"
    assert math.isclose(hsva.froude("u"), math.sqrt(45.7))
    assert math.isclose(hsva.froude("r"), 1 / math.sqrt(45.7))
    assert hsva.froude("psi") == 1.0 and hsva.froude("x") == 45.7
    assert marin.froude_factor is None and marin.froude("u") == 1.0
    assert marin.rebuild_rate is not None and abs(1 / marin.rebuild_rate - 0.135265) < 1e-5


def test_format_file_from_a_path(tmp_path):
    fmt = load_format(write_format(tmp_path / "lab.toml", units={"psi": "deg"}))
    assert fmt.units["psi"] == "deg" and fmt.factor("psi") == math.pi / 180
    assert fmt.name == "lab" and fmt.delimiter == "\t" and fmt.names is not None


def test_unknown_format_name():
    with pytest.raises(InputError, match=r"'nosuch'.*marin, hsva"):
        load_format("nosuch")


BAD = [
    ({"extra": {"a": 1}}, "unknown table or key 'extra'"),
    ({"source": {"separator": ","}}, r"unknown key\(s\) in \[source\]: separator"),
    ({"columns": {"heave": "Z"}}, r"unknown channel\(s\) in \[columns\]: heave"),
    ({"units": {"psi": "grad"}}, "unknown unit 'grad' for channel 'psi'"),
    ({"units": {"u": "deg"}}, "unit 'deg' does not fit channel 'u'"),
    ({"units": {"n": "rpm"}}, r"\[units\] gives 'n', which \[columns\] does not map"),
    ({"units": {"r": None}}, r"lacks the unit of channel\(s\) r"),
    ({"columns": {"delta": None}, "units": {"delta": None}}, r"lacks channel\(s\) delta"),
    ({"columns": {"r": "YAW"}}, "names no source column: r = 'YAW'"),
    ({"source": {"header_row": 1}}, "exactly one of 'columns' and 'header_row'"),
    ({"source": {"columns": None, "header_row": 3}}, "header_row 3 is not within"),
    ({"source": {"encoding": "klingon"}}, "encoding 'klingon' is not a known encoding"),
    ({"source": {"header_lines": -1}}, "header_lines must be an integer >= 0"),
    ({"frame": {"velocities": "ned"}}, "frame.velocities must be one of body, earth"),
    ({"frame": {"axes": "z-sideways"}}, "frame.axes must be one of z-down, z-up, got 'z-sideways'"),
    ({"columns": {"v": None}, "units": {"v": None}}, "maps 'u' but not 'v'"),
    ({"columns": {"u": None}, "units": {"u": None}}, "maps 'v' but not 'u'"),
    ({"columns": {"r": None}}, r"\[units\] gives 'r', which \[columns\] does not map"),
    ({"scale": {"froude_factor": 0}}, "scale.froude_factor must be a positive number"),
    ({"time": {"rebuild": "fast"}}, "time.rebuild must be a positive number"),
    ({"rudder": {"sign": "nautical"}}, "rudder.sign must be one of model, physical"),
    ({"rudder": {"positive": "up"}}, "rudder.positive must be one of starboard, port"),
]


@pytest.mark.parametrize(("tables", "message"), BAD)
def test_bad_format_files_are_named(tmp_path, tables, message):
    path = write_format(tmp_path / "bad.toml", **tables)
    with pytest.raises(InputError, match=message) as error:
        load_format(path)
    assert str(path) in str(error.value)


def test_missing_table_and_invalid_toml():
    document = format_dict()
    del document["frame"]
    with pytest.raises(InputError, match=r"lab.toml: missing table \[frame\]"):
        parse_format(toml_text(document), "lab.toml")
    with pytest.raises(InputError, match=r"lab.toml: invalid TOML"):
        parse_format("[source\n", "lab.toml")


def test_axes_default_to_z_down_and_z_up_is_reported(tmp_path):
    assert load_format(write_format(tmp_path / "lab.toml")).axes == "z-down"
    fmt = load_format(write_format(tmp_path / "up.toml", frame={"axes": "z-up"}))
    assert fmt.axes == "z-up" and "y, v, psi, r negated (z-up axes)" in fmt.transformations()
