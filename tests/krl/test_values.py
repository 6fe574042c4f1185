"""KRL literal values parsed with the project grammar (krlopt.krl.values)."""

import pytest

from krlopt.errors import KrlSyntaxError
from krlopt.krl.model import Aggregate
from krlopt.krl.values import parse_aggregate, parse_value


def test_axis_aggregate():
    agg = parse_aggregate("{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}")
    assert [agg.number(f"a{i}") for i in range(1, 7)] == [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7]
    assert agg.type_name is None


def test_pose_with_type_prefix_and_status_turn():
    agg = parse_aggregate("{E6POS: X 1200,Y 0,Z 1500,A 0,B 90,C 0,S 2,T 35}")
    assert agg.type_name == "E6POS"
    assert agg.get("S") == 2 and isinstance(agg.get("S"), int)
    assert agg.number("Z") == 1500.0


def test_nested_load():
    agg = parse_aggregate("{CM {X 1,Y 2,Z 3,A 0,B 0,C 0},M 60,J {X 1,Y 2,Z 3}}")
    assert isinstance(agg.get("CM"), Aggregate)
    assert agg.get("CM").number("Z") == 3.0
    assert agg.number("M") == 60.0
    assert agg.get("J").number("Y") == 2.0


def test_fdat_enum_string_bool():
    agg = parse_aggregate('{TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE,POINT2[] " ",TQ_STATE FALSE}')
    assert agg.get("IPO_FRAME") == "#BASE"
    assert agg.get("POINT2[]") == " "
    assert agg.get("TQ_STATE") is False


@pytest.mark.parametrize(
    "text, expected",
    [("1.0E-3", 0.001), ("-1.5e+2", -150.0), (".5", 0.5), ("'B1010'", 10), ("'H1F'", 31), ("true", True),
     ("42", 42), ("+7", 7), ('"a;b{c}"', "a;b{c}"), ("#cdis", "#cdis")],
)
def test_scalar_literals(text, expected):
    value = parse_value(text)
    assert value == expected and type(value) is type(expected)


def test_error_carries_line_column_and_caret():
    with pytest.raises(KrlSyntaxError) as info:
        parse_aggregate("{A1 1,\n A2 oops}", source="option --start")
    err = info.value
    assert (err.path, err.line, err.column) == ("option --start", 2, 5)
    assert err.context == " A2 oops}\n    ^"
    assert str(err).startswith("option --start:2:5:")


@pytest.mark.parametrize("text", ["{A1 1", "{A1 1 2}", "5", "", "{A1 1,,A2 2}"])
def test_malformed_is_a_syntax_error(text):
    with pytest.raises(KrlSyntaxError) as info:
        parse_aggregate(text)
    assert info.value.line is not None and info.value.column is not None
